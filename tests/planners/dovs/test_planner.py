"""The DOVS planner: each step of Table I on hand-built cases, the constraints of its trajectories, robustness."""

from __future__ import annotations

import copy
import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import dovs_gym
import planners.dovs.optimize as optimize_module
import planners.dovs.planner as planner_module
from dovs_gym.env import ROBOTS, DynamicObstaclesEnv
from dovs_gym.evaluation import run_episode
from dovs_gym.geometry import point_polygon_distance
from dovs_gym.robot import DifferentialDriveRobot
from dovs_gym.scenarios import Obstacle, Scene
from planners import DOVSPlanner
from planners.dovs import compute_dovs
from planners.dovs.optimize import optimize
from planners.dovs.seed import generate_traj, reaches_goal
from planners.dovs.strategy import Situation, Target, detect_obj, goal_map, upper_velocities
from planners.dovs.trajectories import Stretch, StretchKind, Trajectory
from planners.rollout import ObstacleSet, rollout_gaps
from tests.scene_envs import scene_env

ROBOT = DifferentialDriveRobot()


def wall_scene(start_y: float) -> Scene:
    """A 0.6 m x 2 m bar crossing the robot's path at x = 2.5 m, moving +y at 0.5 m/s; its front at
    ``start_y + 1`` [m] at t = 0."""
    bar = np.array([[-0.3, -1.0], [0.3, -1.0], [0.3, 1.0], [-0.3, 1.0]])
    return Scene((0.0, 0.0, 0.0), (8.0, 0.0), (Obstacle(bar, np.array([2.5, start_y]), np.array([0.0, 0.5])),))


def drive(scene: Scene, planner: DOVSPlanner) -> tuple[list[dict], dict]:
    """Run the planner on a fixed scene; return per-step records and the last info."""
    env = scene_env(scene)
    observation, info = env.reset(seed=0)
    planner.reset()
    steps = []
    for _ in range(250):
        action = planner.act(observation)
        plan = planner.last_plan
        assert plan is not None
        steps.append({"situation": plan.situation, "pose": info["robot_pose"], "v": observation["velocity"][0]})
        observation, _, terminated, truncated, info = env.step(action)
        steps[-1]["time"] = info["time"]
        if terminated or truncated:
            break
    return steps, info


def test_goal_map_is_the_circle_through_the_goal() -> None:
    for gx, gy in [(3.0, 1.0), (2.0, -2.0), (-1.0, 0.5)]:
        radius = goal_map((gx, gy))
        assert gx**2 + (gy - radius) ** 2 == pytest.approx(radius**2)  # centre (0, R), through the origin
    assert goal_map((5.0, 0.0)) == math.inf


def test_only_s2_is_safe_the_planner_slows_and_passes_behind() -> None:
    # The bar's front reaches the path at 1.8 s, its back clears it at 7 s: the robot cannot pass before it.
    steps, info = drive(wall_scene(start_y=-2.2), DOVSPlanner(ROBOT, 0.2))
    assert info["is_success"] and not info["collision"]
    assert steps[0]["situation"] is Situation.S2
    # While the bar blocks the path, the robot stays well below full speed...
    assert max(s["v"] for s in steps if s["time"] < 4.5) < 0.8 * ROBOT.v_max
    # ... and it crosses the bar's line behind the bar (the bar moves +y: its back edge is at -3.2 + 0.5 t).
    passing = next(s for s in steps if s["pose"][0] > 2.5)
    assert passing["pose"][1] + ROBOT.radius < -3.2 + 0.5 * passing["time"]


def test_s1_is_safe_the_planner_accelerates_past() -> None:
    # The bar's front reaches the path at 6.6 s; at full speed the robot is past x = 3.1 m by 5.5 s.
    steps, info = drive(wall_scene(start_y=-4.6), DOVSPlanner(ROBOT, 0.2))
    assert info["is_success"] and not info["collision"]
    assert steps[0]["situation"] is Situation.S1
    passing = next(s for s in steps if s["pose"][0] > 2.5 + 0.3 + 0.3)
    assert passing["time"] < 6.6
    assert max(s["v"] for s in steps) > 0.95 * ROBOT.v_max


def test_detect_obj_on_the_two_cases() -> None:
    for start_y, expected in [(-2.2, Situation.S2), (-4.6, Situation.S1)]:
        observation, _ = scene_env(wall_scene(start_y)).reset(seed=0)
        dovs = compute_dovs(observation, ROBOT, 5.0)
        assert detect_obj(upper_velocities(dovs, math.pi / 2), math.pi / 2) is expected


def observation_of(scene: Scene) -> dict[str, np.ndarray]:
    observation, _ = scene_env(scene).reset(seed=0)
    return observation


def assert_continuous_and_admissible(trajectory: Trajectory) -> None:
    """v >= 0, inside the wheel-speed limits, and a curvature w / v without jumps."""
    t = np.linspace(0.0, trajectory.total_duration, 2001)
    _, _, _, vs, ws = trajectory.evaluate(t)
    assert np.all(vs >= -1e-12)
    assert np.all(vs + np.abs(ws) * ROBOT.wheel_base / 2 <= ROBOT.v_max + 1e-9)
    # Curvature w / v is continuous: no jump between samples beyond what the accelerations allow.
    moving = vs > 0.05
    kappa = ws[moving] / vs[moving]
    assert np.max(np.abs(np.diff(kappa))) < 0.05


@pytest.mark.parametrize(("v0", "w0"), [(0.0, 0.0), (0.5, 0.3), (0.7, 0.0), (0.3, -1.0)])
def test_seed_is_continuous_admissible_and_reaches_the_goal(v0: float, w0: float) -> None:
    goal = (7.0, 1.0)  # outside the target's circle: a line out of it reaches the goal
    target = Target(alpha=1.4, kappa=math.cos(1.4) / math.sin(1.4), v=0.6, upper=True)
    (seed,) = generate_traj((0.0, 0.0, 0.0, v0, w0), target, Situation.S1, goal, ROBOT, holds=(5.0,))
    trajectory = seed.trajectory
    kinds = [s.kind for s in trajectory.stretches]
    assert kinds[-3:] == [StretchKind.ARC_UNIFORM, StretchKind.CLOTHOID, StretchKind.STRAIGHT]
    assert seed.committed == trajectory.total_duration  # straight to the goal: all of it is the plan
    x, y, _, _, w = trajectory.end_state
    assert (x, y) == pytest.approx(goal, abs=1e-9)  # the line through the goal is solved in closed form
    assert w == pytest.approx(0.0, abs=1e-12)  # the straight line is entered with w = 0
    assert_continuous_and_admissible(trajectory)


@pytest.mark.parametrize(("v0", "w0"), [(0.7, 0.0), (0.5, 0.3)])
def test_s2_seed_slows_holds_then_resumes_s1_to_the_goal(v0: float, w0: float) -> None:
    goal = (6.0, -2.0)
    kappa = -0.1  # a slight right turn, held at 0.3 m/s while the obstacles pass
    target = Target(alpha=math.atan2(1.0, kappa), kappa=kappa, v=0.3, upper=False)
    seeds = generate_traj((0.0, 0.0, 0.0, v0, w0), target, Situation.S2, goal, ROBOT, holds=(1.5, 5.0))
    assert [seed.committed for seed in seeds] == pytest.approx([1.5, 5.0], abs=1e-9)
    for seed in seeds:
        kinds = [s.kind.value for s in seed.trajectory.stretches]
        assert kinds[:3] == ["ACl", "Cl", "C_un"]  # S2: slow down (the C_ac of no length is left out) and hold
        assert kinds[-3:] == ["C_un", "Cl", "S"]  # S1 resumed: through the goal
        _, _, _, v, w = seed.trajectory.evaluate(seed.committed - 1e-6)
        assert (v, w) == pytest.approx((target.v, target.w), abs=1e-6)  # the target is held until then
        x, y, *_ = seed.trajectory.end_state
        assert (x, y) == pytest.approx(goal, abs=1e-9)  # the line through the goal is solved in closed form
        assert_continuous_and_admissible(seed.trajectory)
        held = seed.held()
        assert held is not None and held.trajectory.total_duration == pytest.approx(seed.committed)
        assert not held.reaches_goal


def test_optimised_trajectory_meets_every_constraint() -> None:
    scene = wall_scene(start_y=-4.6)
    observation = observation_of(scene)
    dovs = compute_dovs(observation, ROBOT, 5.0)
    target = upper_velocities(dovs, math.pi / 2)[0]
    goal = (8.0, 0.0)
    (seed,) = generate_traj((0.0, 0.0, 0.0, 0.0, 0.0), target, Situation.S1, goal, ROBOT, holds=(5.0,))
    obstacles = ObstacleSet.from_observation(observation)
    result = optimize(seed.trajectory, goal, obstacles, ROBOT, horizon=5.0, safety=0.05)
    assert result.success
    trajectory = result.trajectory
    assert trajectory.total_duration <= seed.trajectory.total_duration + 1e-6  # (objective) no slower than the seed
    x, y, _, _, w = trajectory.end_state
    assert math.hypot(x - goal[0], y - goal[1]) < 0.05  # (1), (2)
    assert abs(w) < 1e-3  # (3)
    assert all(s.duration >= 0.0 for s in trajectory.stretches)  # (7)
    t = np.linspace(0.0, trajectory.total_duration, 2001)
    _, _, _, v, w = trajectory.evaluate(t)
    assert np.all(v >= -1e-6)  # (6)
    assert np.all(v + np.abs(w) * ROBOT.wheel_base / 2 <= ROBOT.v_max + 1e-6)  # (5)
    times = np.arange(0.1, 5.0 + 1e-9, 0.1)
    px, py, *_ = trajectory.evaluate(times)
    gaps = rollout_gaps(np.stack([px, py], axis=-1), times, obstacles, ROBOT.radius, cap=1.0)
    assert gaps.min() >= 0.05 - 1e-3  # (8)


def test_the_solver_loop_is_scipy_minimizes_to_the_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """`optimize` drives scipy's SLSQP itself; on the problems of a crossing-12 episode it gives what
    ``scipy.optimize.minimize`` gives, bit for bit (the published tables rest on these numbers)."""
    problems: list[tuple[tuple, dict]] = []

    def recorded(*args, **kwargs):  # type: ignore[no-untyped-def]
        problems.append((args, kwargs))
        return optimize(*args, **kwargs)

    monkeypatch.setattr(planner_module, "optimize", recorded)
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    run_episode(DOVSPlanner.from_env(env), env, seed=3)
    monkeypatch.undo()
    driven = [optimize(*args, **kwargs) for args, kwargs in problems]
    monkeypatch.setattr(optimize_module, "_slsqp_step", None)  # scipy's minimize, as where scipy < 1.16
    by_minimize = [optimize(*args, **kwargs) for args, kwargs in problems]
    assert sum(result.iterations > 0 for result in driven) >= 20
    for ours, theirs in zip(driven, by_minimize, strict=True):
        assert (ours.iterations, ours.message, ours.success) == (theirs.iterations, theirs.message, theirs.success)
        assert [s.duration for s in ours.trajectory.stretches] == [s.duration for s in theirs.trajectory.stretches]


def random_observations(count: int) -> list[dict[str, np.ndarray]]:
    """Observations the env produces: random walks in every scenario, at rest, goal behind, goal reached."""
    rng = np.random.default_rng(0)
    observations = []
    scenarios = ["crossing", "head_on", "overtaking", "random", "static", "mixed", "paper_1"]
    while len(observations) < count:
        env = DynamicObstaclesEnv(scenario=scenarios[len(observations) % len(scenarios)])
        observation, _ = env.reset(seed=int(rng.integers(1 << 20)))
        observations.append(observation)
        for _ in range(30):
            observation, _, terminated, _, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            observations.append(observation)
            if terminated:
                break
    special = dict(observations[0])
    special["goal"] = np.array([-3.0, 0.1], np.float32)  # behind
    observations.append(special)
    reached = dict(observations[1])
    reached["goal"] = np.zeros(2, np.float32)
    observations.append(reached)
    empty = dict(observations[2])
    empty["obstacle_mask"] = np.zeros_like(empty["obstacle_mask"])
    observations.append(empty)
    return observations[: count + 3]


def test_never_raises_and_acts_inside_the_space_deterministically() -> None:
    space = gym.spaces.Box(-1, 1, (2,), np.float32)
    for observation in random_observations(300):
        action = DOVSPlanner(ROBOT, 0.2).act(observation)
        assert space.contains(action)
        np.testing.assert_array_equal(action, DOVSPlanner(ROBOT, 0.2).act(observation))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda o: o.pop("goal"), "goal"),
        (lambda o: o.__setitem__("velocity", np.array([np.nan, 0.0], np.float32)), "velocity"),
        (lambda o: o.__setitem__("goal", np.array([1.0, np.inf], np.float32)), "goal"),
        (lambda o: o.__setitem__("obstacles", np.full_like(o["obstacles"], np.nan)), "obstacle"),
        (lambda o: o.__setitem__("obstacle_velocities", np.zeros((2, 2, 2), np.float32)), "shape"),
    ],
)
def test_malformed_observation_is_a_clear_error(change, message: str) -> None:  # type: ignore[no-untyped-def]
    observation = dict(random_observations(1)[0])
    change(observation)
    with pytest.raises(ValueError, match=message):
        DOVSPlanner(ROBOT, 0.2).predict(observation)


def test_through_sb3_evaluate_policy_single_and_batched() -> None:
    env = Monitor(gym.make(dovs_gym.ENV_ID, n_obstacles=2))  # as SB3 asks: episodes' returns as the env gave them
    planner = DOVSPlanner.from_env(env)
    mean, _ = evaluate_policy(planner, env, n_eval_episodes=2)
    assert mean > 10.0  # reached the goal (+10) with progress
    vec = make_vec_env(dovs_gym.ENV_ID, n_envs=2, env_kwargs={"n_obstacles": 2})
    batched, _ = planner.predict(vec.reset())
    assert batched.shape == (2, 2) and batched.dtype == np.float32


def test_a_short_seeded_evaluation_reaches_the_goal() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    planner = DOVSPlanner.from_env(env)
    outcomes = [run_episode(planner, env, seed).outcome for seed in range(12)]
    assert outcomes.count("success") >= 11 and "collision" not in outcomes


def test_drives_through_subgoals_in_order() -> None:
    subgoals = [(2.5, 2.0), (5.0, -1.5)]
    env = DynamicObstaclesEnv(n_obstacles=0)
    observation, info = env.reset(seed=0)
    planner = DOVSPlanner(ROBOT, 0.2, subgoals=subgoals)
    reached: list[int | None] = [None, None]  # the first step within the subgoal tolerance of each
    for step in range(250):
        observation, _, terminated, truncated, info = env.step(planner.act(observation))
        for i, (sx, sy) in enumerate(subgoals):
            near = math.hypot(info["robot_pose"][0] - sx, info["robot_pose"][1] - sy) < 0.5 + 0.05  # (drift)
            if near and reached[i] is None:
                reached[i] = step
        if terminated or truncated:
            break
    assert info["is_success"]
    first, second = reached
    assert first is not None and second is not None and first < second  # each, and in the order given


def test_seed_on_a_nearly_straight_arc_stays_finite() -> None:
    """At full speed with w = 6.6e-24 rad/s (a circle 1e23 m across, as a static episode produced) the goal off
    the line is out of reach: the seed must not find a spurious line to it 9e6 s long (a regression of the closed
    form)."""
    goal = (2.18, 0.92)
    w = 6.6e-24
    target = Target(alpha=math.atan2(1.0, w / 0.7), kappa=w / 0.7, v=0.7, upper=True)
    for seed in generate_traj((0.0, 0.0, 0.0, 0.7, w), target, Situation.S1, goal, ROBOT, holds=(1.0, 5.0)):
        assert seed.trajectory.total_duration < 60.0
        if seed.reaches_goal:
            x, y, *_ = seed.trajectory.end_state
            assert (x, y) == pytest.approx(goal, abs=1e-6)


def test_the_last_plan_is_driven_on_from_where_the_robot_is() -> None:
    """After an optimised period the planner holds its plan one period on: the stretches not yet over, from the
    robot's observed velocity, a period shorter and still ending near the goal (what it keeps while no new plan is
    much faster)."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    planner = DOVSPlanner.from_env(env)
    observation, _ = env.reset(seed=1)
    for _ in range(20):
        observation, *_ = env.step(planner.act(observation))
        plan = planner.last_plan
        if plan is not None and plan.optimized:
            break
    assert plan is not None and plan.optimized and plan.trajectory is not None
    v, w = (float(c) for c in observation["velocity"])
    continued = planner._memory.warm.continued((0.0, 0.0, 0.0, v, w))
    assert continued is not None
    np.testing.assert_array_equal(continued.start_states[0], [0.0, 0.0, 0.0, v, w])
    assert continued.total_duration == pytest.approx(plan.trajectory.total_duration - 0.2)
    kinds = [s.kind for s in plan.trajectory.stretches]
    assert [s.kind for s in continued.stretches] == kinds[len(kinds) - len(continued.stretches) :]
    x, y, *_ = continued.end_state
    goal = observation["goal"]
    assert math.hypot(x - goal[0], y - goal[1]) < 0.1


def test_a_plan_ending_at_the_goal_on_its_last_turn_still_reaches_it_driven_on() -> None:
    """The optimiser may end a plan at the goal on its last turn, its straight line cut to nothing. Driven on, the
    plan keeps that empty line, the mark of a plan that reaches the goal (without it the next period dropped the
    plan and seeded again without it among the options); the other stretches drop out once they are over."""
    stretches = (
        Stretch(StretchKind.ARC_UNIFORM, 0.0, 0.0, 1.0),
        Stretch(StretchKind.CLOTHOID, 0.0, -0.5, 0.4),
        Stretch(StretchKind.STRAIGHT, 0.0, 0.0, 0.0),
    )
    state = (0.0, 0.0, 0.0, 0.5, 0.2)

    def kinds_left(stretches: tuple[Stretch, ...], durations: list[float]) -> list[StretchKind]:
        continued = planner_module._WarmStart(stretches, np.array(durations)).continued(state)
        assert continued is not None
        return [stretch.kind for stretch in continued.stretches]

    assert kinds_left(stretches, [0.8, 0.4, 0.0]) == [
        StretchKind.ARC_UNIFORM,
        StretchKind.CLOTHOID,
        StretchKind.STRAIGHT,
    ]
    assert kinds_left(stretches, [0.0, 0.3, 0.0]) == [StretchKind.CLOTHOID, StretchKind.STRAIGHT]
    assert kinds_left(stretches, [0.0, 0.0, 0.0]) == [StretchKind.STRAIGHT]
    assert kinds_left(stretches[:2], [0.5, 0.0]) == [StretchKind.ARC_UNIFORM]  # a plan that ends on a turn
    continued = planner_module._WarmStart(stretches, np.array([0.8, 0.4, 0.0])).continued(state)
    assert continued is not None and reaches_goal(continued)


def test_the_plan_is_the_option_that_reaches_the_goal_soonest_once_optimised() -> None:
    """Each period the best clear seed of each situation and the kept plan are optimised, and the plan is the one
    whose trajectory then reaches the goal soonest (a switch of turning side costing its penalty; a kept plan that
    no longer keeps clear and that the optimiser fails to move clear is out): over crossing episodes, in every
    period, and not always the first one tried (the detected situation's)."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    planner = DOVSPlanner.from_env(env)
    not_first = 0
    for seed in range(4):
        observation, _ = env.reset(seed=seed)
        planner.reset()
        for _ in range(250):
            observation, _, terminated, truncated, _ = env.step(planner.act(observation))
            plan = planner.last_plan
            assert plan is not None
            if plan.trajectory is not None and plan.weighed:
                costs = [cost for cost, _ in plan.weighed]
                chosen = next(i for i, (_, trajectory) in enumerate(plan.weighed) if trajectory is plan.trajectory)
                assert costs[chosen] == min(costs)
                not_first += chosen > 0
            if terminated or truncated:
                break
    assert not_first > 0


def test_new_seeds_are_weighed_once_in_reseed_every_periods() -> None:
    """Between the periods that seed, the plan is the kept plan (or a seed the optimiser did not take) driven on
    (its stretches left, the only option weighed) and no model is computed; no more than ``reseed_every - 1`` such
    periods follow one another, and with ``reseed_every=1`` only a kept plan within a tenth of a second of the least
    time to the goal skips them."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    for every in (3, 1):
        planner = DOVSPlanner.from_env(env, reseed_every=every)
        observation, _ = env.reset(seed=5)
        memory = planner.new_memory()
        unseeded, run, longest, periods = 0, 0, 0, 0
        while periods < 250:
            periods += 1
            plan, next_memory = planner.plan(observation, memory)
            if plan.situation is not None and plan.dovs is None:
                unseeded += 1
                run += 1
                assert plan.trajectory is not None and len(plan.weighed) == 1
                assert plan.weighed[0][1] is plan.trajectory
                # The last plan's stretches not yet over (`_WarmStart.continued`, tested on its own above).
                kept = memory.warm.continued((0.0, 0.0, 0.0, 0.0, 0.0))
                assert kept is not None
                assert [s.kind for s in plan.trajectory.stretches] == [s.kind for s in kept.stretches]
                assert next_memory.warm.unseeded == memory.warm.unseeded + 1
                if every == 1:
                    v, w = (float(c) for c in observation["velocity"])
                    least = planner._least_time((0.0, 0.0, 0.0, v, w), tuple(observation["goal"]))
                    assert plan.weighed[0][0] <= least + planner_module._NEAR_BEST + 1e-9
            else:
                run = 0
            longest = max(longest, run)
            memory = next_memory
            observation, _, terminated, truncated, _ = env.step(planner.robot.command_to_action(*plan.command))
            if terminated or truncated:
                break
        if every == 3:
            assert longest == 2 and unseeded > 0.5 * periods
    for wrong in (0, 1.5, True):
        with pytest.raises(ValueError, match="reseed_every"):
            DOVSPlanner(ROBOT, 0.2, reseed_every=wrong)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "wrong",
    [
        {"holds": (-1.0,)},
        {"goal_tolerance": -1.0},
        {"spread": math.nan},
        {"switch_penalty": math.inf},
        {"subgoal_tolerance": 0.0},
        {"subgoals": [(math.nan, 0.0)]},
        {"horizon": "5"},
    ],
)
def test_the_planners_numbers_are_checked(wrong: dict[str, object]) -> None:
    with pytest.raises(ValueError, match=f"DOVSPlanner {next(iter(wrong))} must be a finite number"):
        DOVSPlanner(ROBOT, 0.2, **wrong)  # type: ignore[arg-type]


def test_a_kept_plan_no_longer_clear_is_moved_clear_by_the_optimiser() -> None:
    """The last plan, driven on, meets an obstacle that was not there when it was planned: it is still an option,
    moved clear by the optimiser, and none without the optimiser."""
    far = observation_of(wall_scene(start_y=-30.0))  # the bar reaches the path after a minute: a free run
    goal = (8.0, 0.0)
    for optimise in (True, False):
        planner = DOVSPlanner(ROBOT, 0.2, optimize_trajectory=optimise)
        plan, memory = planner.plan(far)
        assert plan.trajectory is not None and plan.optimized is optimise
        # A period on, the bar is across the path until about 4 s, when the free run would graze its back.
        blocked = dict(observation_of(wall_scene(start_y=-0.75)))
        blocked["velocity"] = np.array(plan.command, dtype=np.float32)
        state = (0.0, 0.0, 0.0, *plan.command)
        obstacles = ObstacleSet.from_observation(blocked)
        kept = planner._kept_plan(state, goal, memory.warm)
        if not optimise:
            assert kept is None  # an unoptimised plan is not kept
            continue
        assert kept is not None and not planner._keeps_clear(kept[2].trajectory, obstacles)
        kept_clear = False
        chosen, _ = planner._fastest([], kept, kept_clear, goal, obstacles, memory.warm, memory.turn)
        assert chosen is not None
        _, _, trajectory, optimized, _ = chosen
        assert optimized and planner._keeps_clear(trajectory, obstacles)
        assert trajectory.total_duration > kept[0]  # it waits for the bar
        assert [s.kind for s in trajectory.stretches] == [s.kind for s in kept[2].trajectory.stretches]


def test_from_inside_an_obstacle_it_drives_out() -> None:
    """The robot's centre inside a static box that reaches 0.6 m ahead and 0.15 m behind: every command is in
    contact now, and the evasion takes the one that gets out soonest, driving, not standing in it."""
    box = np.array([[-0.15, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.15, 0.6]], np.float32)
    observation = {
        "velocity": np.zeros(2, np.float32),
        "goal": np.array([5.0, 0.0], np.float32),
        "obstacles": box[None],
        "obstacle_velocities": np.zeros((1, 2), np.float32),
        "obstacle_mask": np.ones(1, np.float32),
    }
    planner = DOVSPlanner(ROBOT, 0.2)
    planner.predict(observation)
    plan = planner.last_plan
    assert plan is not None and plan.fallback == "evade"
    assert plan.command[0] > 0.0 or abs(plan.command[1]) > 0.0


def test_where_the_margins_leave_every_velocity_in_contact_the_evasion_keeps_clear_of_the_obstacle_itself() -> None:
    """A human 0.8 m ahead has just stopped (CrowdNav's robot at 0.8 m/s behind it): its velocity error of 0.5 m/s
    spreads its predicted place at 0.65 m/s^1.5, so every velocity of the evasion's grid meets its margin within
    0.4 s. Braking clears the human where it stands; the velocity that drives through it is out of the margin
    soonest. The evasion takes one that keeps clear of the obstacle itself."""
    from planners.rollout import clearance_times, first_contact_time

    robot = ROBOTS["crowdnav"]
    disc = 0.3 * np.stack([np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4)], axis=1)
    scene = Scene((0.0, 0.0, 0.0), (6.0, 0.0), (Obstacle(disc, np.array([0.8, -0.3]), np.zeros(2)),))
    observation, _ = DynamicObstaclesEnv(n_obstacles=1, robot=robot).reset(seed=0, options={"scene": scene})
    obstacles = ObstacleSet.from_observation(observation, spread=np.array([0.65]))
    planner, state = DOVSPlanner(robot, 0.2), (0.0, 0.0, 0.0, 0.8, 0.0)
    targets = planner_module._evasion_targets(robot)
    times = clearance_times(planner.horizon, planner.horizon)
    commands, _, gaps = planner._held_rollouts(state, targets, obstacles, times)
    exact = planner._held_rollouts(state, targets, obstacles.without_margins(), times)[2]
    assert first_contact_time(gaps, times).max() <= 0.4
    chosen = commands.index(planner._evade(state, (6.0, 0.0), obstacles))
    assert exact[chosen].min() > 0.0
    assert exact[int(np.argmin(np.sum(gaps <= 0.0, axis=1)))].min() < 0.0  # out of the margin soonest: through it


def test_a_stopping_hypothesis_stands_where_its_obstacle_is_now_until_its_time() -> None:
    """`ObstacleSet.with_stopped` adds a copy of each obstacle asked for, standing where it is now up to its time
    and gone after it; the DOVS holds none of the copies (`unmodelled`), and `without_margins` drops them."""
    box = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
    scene = Scene((0.0, 0.0, 0.0), (6.0, 0.0), (Obstacle(box, np.array([1.0, 0.0]), np.array([1.0, 0.0])),))
    obstacles = ObstacleSet.from_observation(observation_of(scene))
    stopping = obstacles.with_stopped(np.ones(1, dtype=bool), until=0.45)
    assert len(stopping) == 2 and stopping.unmodelled.tolist() == [False, True]
    assert len(stopping.without_margins()) == 1 and not obstacles.unmodelled.any()
    times = np.arange(0.1, 1.0 + 1e-9, 0.1)
    points = np.tile([0.8, 0.6], (len(times), 1))  # 0.4 m beside the box as it stands now, behind it as it moves
    moving = rollout_gaps(points, times, obstacles, ROBOT.radius, cap=1.0)
    both = rollout_gaps(points, times, stopping, ROBOT.radius, cap=1.0)
    standing = times <= 0.45
    np.testing.assert_allclose(both[standing], 0.4 - ROBOT.radius)
    np.testing.assert_array_equal(both[~standing], moving[~standing])
    assert moving[standing].min() > both[standing].max()  # the box itself moves on


def test_crowd_stops_is_on_by_default_for_a_robot_that_stops_quickly() -> None:
    """CrowdNav's robot brakes from full speed in 0.5 s, the default one in 2.3 s."""
    assert DOVSPlanner(ROBOTS["crowdnav"], 0.2).crowd_stops
    assert not DOVSPlanner(ROBOTS["dovs"], 0.2).crowd_stops
    assert DOVSPlanner(ROBOTS["dovs"], 0.2, crowd_stops=True).crowd_stops


def test_plans_keep_clear_of_where_the_crowds_agents_are_for_the_time_to_stop_short_of_them() -> None:
    """Among circle_crossing's humans, every plan keeps the safety gap (to the optimiser's millimetre) to where each
    reactive human is now (`Plan.stopping`), over the time the robot needs to stop short of one that stops
    (`stop_time`). Without ``crowd_stops``, planning from the same observations and memories, some plans pass
    closer."""
    env = gym.make(dovs_gym.ENV_ID, scenario="circle_crossing", robot="crowdnav")
    planner, careless = DOVSPlanner.from_env(env), DOVSPlanner.from_env(env, crowd_stops=False)
    times = np.arange(0.1, planner.stop_time + 1e-9, 0.1)
    kept: list[float] = []
    passed: list[float] = []
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        memory = None
        for _ in range(40):
            plan, next_memory = planner.plan(observation, memory)
            other, _ = careless.plan(observation, memory)
            assert other.stopping is None
            if plan.stopping is not None and plan.stopping.any():
                polygons = np.asarray(observation["obstacles"], dtype=np.float64)[plan.stopping]
                for option, gaps in ((plan, kept), (other, passed)):
                    if option.trajectory is not None:
                        px, py, *_ = option.trajectory.evaluate(times)
                        distance = point_polygon_distance(np.stack([px, py], axis=-1)[:, None], polygons[None])
                        gaps.append(float(distance.min()) - planner.robot.radius)
            memory = next_memory
            observation, _, terminated, truncated, _ = env.step(planner.robot.command_to_action(*plan.command))
            if terminated or truncated:
                break
    assert len(kept) > 50
    assert min(kept) >= planner.safety - 1e-3
    assert min(passed) < planner.safety - 0.05


def test_the_search_for_a_targets_clear_seed_stops_only_where_no_later_seed_is_clear() -> None:
    """`_first_clear` stops at a seed that conflicts within its hold: on the targets of real crossing-12 periods it
    returns what checking every seed in turn returns, and it skips some seeds."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    planner = DOVSPlanner.from_env(env)
    observation, _ = env.reset(seed=3)
    generated, consumed = 0, 0
    for _ in range(30):
        obstacles = ObstacleSet.from_observation(observation)
        state = (0.0, 0.0, 0.0, max(float(observation["velocity"][0]), 0.0), float(observation["velocity"][1]))
        goal = (float(observation["goal"][0]), float(observation["goal"][1]))
        dovs = compute_dovs(observation, planner.robot, planner.horizon)
        alpha_goal = planner_module._goal_alpha(goal, goal_map(goal))
        for target in upper_velocities(dovs, alpha_goal)[:4]:
            for situation in (Situation.S1, Situation.S2):
                seeds = list(generate_traj(state, target, situation, goal, planner.robot, planner._holds))
                every = next((c for c in (planner._clear_part(s, obstacles)[0] for s in seeds) if c is not None), None)
                rest = iter(seeds)
                first = planner._first_clear(rest, obstacles)
                assert (first is None) == (every is None)
                if first is not None and every is not None:
                    assert first.trajectory.stretches == every.trajectory.stretches
                generated += len(seeds)
                consumed += len(seeds) - len(list(rest))
        observation, _, terminated, truncated, _ = env.step(planner.act(observation))
        if terminated or truncated:
            break
    assert generated > 100 and consumed < generated


def test_the_window_fallback_keeps_clear_of_an_obstacles_predicted_path() -> None:
    """The DOVS takes an obstacle on its line; one that a crowd model predicts elsewhere (here a box that stands to
    the left now and is predicted to cross in front of the robot at 1 m/s) is checked along its path: the window
    velocity that heads straight for the goal is free in the DOVS but not of the path, and the fallback takes
    one that keeps the safety gap to it."""
    from planners.rollout import PredictedPaths, clearance_times

    box = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
    scene = Scene((0.0, 0.0, 0.0), (6.0, 0.0), (Obstacle(box, np.array([1.1, 1.5]), np.zeros(2)),))
    observation = dict(observation_of(scene), velocity=np.array([0.4, 0.0], np.float32))
    planner = DOVSPlanner(ROBOT, 0.2)
    dovs = compute_dovs(observation, ROBOT, planner.horizon)
    state, goal = (0.0, 0.0, 0.0, 0.4, 0.0), (6.0, 0.0)
    obstacles = ObstacleSet.from_observation(observation)
    times = PredictedPaths.sample_times(planner.dt, planner.horizon)
    path = PredictedPaths((times[:, None] * np.array([0.0, -1.0]))[None], planner.dt, np.ones(1, dtype=bool))
    crossing = obstacles.along(path)

    kind, straight = planner._fallback(dovs, goal, state, obstacles)
    assert kind == "window" and straight[1] == 0.0  # free of the box where it stands: straight on to the goal
    kind, command = planner._fallback(dovs, goal, state, crossing)
    assert kind == "window" and command != straight
    times = clearance_times(planner.horizon, planner.horizon)
    gaps = planner._held_rollouts(state, [straight, command], crossing, times)[2].min(axis=1)
    assert gaps[0] < planner.safety <= gaps[1]


def _same(a: object, b: object) -> bool:
    """Return whether two values are equal all the way down: arrays element by element (NaN equal to NaN),
    sequences and mappings item by item, dataclasses field by field, other objects attribute by attribute."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        floats = a.dtype.kind == "f" and b.dtype.kind == "f"
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=floats))
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(_same, a, b))  # type: ignore[arg-type]
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if dataclasses.is_dataclass(a):  # its fields (not what a cached property has kept)
        names = [f.name for f in dataclasses.fields(a)]
        return type(a) is type(b) and all(_same(getattr(a, n), getattr(b, n)) for n in names)
    if hasattr(a, "__dict__"):
        return type(a) is type(b) and _same(vars(a), vars(b))
    return a == b or (a != a and b != b)  # NaN


def test_plan_is_pure_and_batched_predict_is_one_planner_per_env() -> None:
    """`plan(observation, memory)` leaves the memory it is given as it was and returns the next; a batch of envs
    through one planner's `predict` acts as one planner per env, each resetting at its own episode's start."""
    envs = [gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6, obstacle_motion="unicycle") for _ in range(3)]
    planner = DOVSPlanner.from_env(envs[0])
    singles = [DOVSPlanner.from_env(env) for env in envs]
    observations = [env.reset(seed=seed)[0] for env, seed in zip(envs, (4, 5, 6), strict=True)]
    starts = np.ones(3, dtype=bool)
    memory = None
    for period in range(12):
        batch = {key: np.stack([o[key] for o in observations]) for key in observations[0]}
        actions, _ = planner.predict(batch, episode_start=starts)
        for i, (single, obs) in enumerate(zip(singles, observations, strict=True)):
            action, _ = single.predict(obs, episode_start=np.array([starts[i]]))
            np.testing.assert_array_equal(actions[i], action)
        if period == 5:  # the pure form: the same memory twice gives the same plan, and is left as it was
            before = copy.deepcopy(planner._memories[0])
            first, memory = planner.plan(observations[0], planner._memories[0])
            again, _ = planner.plan(observations[0], planner._memories[0])
            assert first.command == again.command
            assert _same(planner._memories[0], before) and not _same(memory, before)
        starts = np.array([False, period == 7, False])  # the second env starts a new episode
        if starts[1]:
            observations[1] = envs[1].reset(seed=9)[0]
        for i in (0, 2) if starts[1] else range(3):
            observations[i], *_ = envs[i].step(actions[i])
    assert memory is not None and memory.last is not None


def test_the_crowd_model_is_used_where_rvo2_is_installed(monkeypatch: pytest.MonkeyPatch) -> None:
    import planners.dovs.planner as planner_module

    robot = DifferentialDriveRobot()

    def missing() -> None:
        raise ImportError("no pyrvo")

    monkeypatch.setattr(planner_module, "require_pyrvo", missing)
    with pytest.warns(UserWarning, match="pyrvo is not installed"):
        assert not DOVSPlanner(robot, 0.2).predict_crowds
    assert not DOVSPlanner(robot, 0.2, predict_crowds=False).predict_crowds
    with pytest.raises(ImportError):
        DOVSPlanner(robot, 0.2, predict_crowds=True)
    monkeypatch.setattr(planner_module, "require_pyrvo", lambda: None)
    assert DOVSPlanner(robot, 0.2).predict_crowds
