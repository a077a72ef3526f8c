"""The shield whose check is the DOVS planner's (model predictive shielding): its period ahead, its check and its
place beside the velocity shield."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import dovs_gym
from dovs_gym.benchmark import run_suite
from dovs_gym.cli import main
from dovs_gym.evaluation import run_episode
from dovs_gym.robot import DifferentialDriveRobot
from planners import DOVSPlanner, GoalSeeker
from planners.dovs.planner import _period_on
from planners.plan_shield import PlanShield
from planners.rollout import turning_pivots
from planners.shield import DOVSShield, Shield, ShieldWrapper, make_shield
from planners.tracking import Estimates

ROBOT = DifferentialDriveRobot()


def square(centre: tuple[float, float], half: float = 0.2) -> np.ndarray:
    x, y = centre
    return np.array([[x - half, y - half], [x + half, y - half], [x + half, y + half], [x - half, y + half]])


def observation(
    velocity: tuple[float, float], goal: tuple[float, float], obstacles: list[tuple[np.ndarray, tuple[float, float]]]
) -> dict[str, np.ndarray]:
    """An observation of 3 slots with the obstacles (polygon, velocity) given, the rest masked."""
    polygons = np.zeros((3, dovs_gym.scenarios.MAX_VERTICES, 2), np.float32)
    velocities = np.zeros((3, 2), np.float32)
    mask = np.zeros(3, np.float32)
    for i, (polygon, u) in enumerate(obstacles):
        polygons[i] = np.concatenate([polygon, np.repeat(polygon[-1:], len(polygons[i]) - len(polygon), axis=0)])
        velocities[i], mask[i] = u, 1.0
    return {
        "velocity": np.array(velocity, np.float32),
        "goal": np.array(goal, np.float32),
        "obstacles": polygons,
        "obstacle_velocities": velocities,
        "obstacle_mask": mask,
    }


def test_a_period_on_the_obstacles_move_as_the_planner_predicts_them_and_the_frame_follows_the_robot() -> None:
    seen = observation((0.4, 0.5), (3.0, 1.0), [(square((2.0, 0.0)), (0.0, 0.5)), (square((-1.0, 2.0)), (0.3, 0.0))])
    seen["obstacle_turn_rates"] = np.array([0.5, 0.0, 0.0], np.float32)
    ahead, _ = _period_on(seen, None, ROBOT, 0.2, (0.4, 0.5))
    # The robot holds its velocity: an arc of radius 0.8 m turning 0.1 rad.
    x, y, theta = 0.8 * math.sin(0.1), 0.8 * (1.0 - math.cos(0.1)), 0.1
    c, s = math.cos(theta), math.sin(theta)

    def in_frame(p: np.ndarray) -> np.ndarray:
        d = np.asarray(p, dtype=np.float64) - (x, y)
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)

    np.testing.assert_allclose(ahead["velocity"], (0.4, 0.5), atol=1e-7)
    np.testing.assert_allclose(ahead["goal"], in_frame(np.array([3.0, 1.0])), atol=1e-6)
    # The turning square turns 0.1 rad about its pivot (1, 0): its centre to (1 + cos 0.1, sin 0.1), its velocity
    # turned with it; the other moves on its line.
    centre = np.array([1.0 + math.cos(0.1), math.sin(0.1)])
    turned = centre + (square((0.0, 0.0)) @ np.array([[math.cos(0.1), math.sin(0.1)], [-math.sin(0.1), math.cos(0.1)]]))
    np.testing.assert_allclose(ahead["obstacles"][0, :4], in_frame(turned), atol=1e-6)
    np.testing.assert_allclose(ahead["obstacles"][1, :4], in_frame(square((-0.94, 2.0))), atol=1e-6)
    padding = ahead["obstacles"][0, 4:]  # repeats the last vertex, as the env's does
    np.testing.assert_array_equal(padding, np.repeat(ahead["obstacles"][0, 3:4], len(padding), axis=0))
    u = 0.5 * np.array([-math.sin(0.1), math.cos(0.1)])
    np.testing.assert_allclose(ahead["obstacle_velocities"][0], in_frame(u) - in_frame(np.zeros(2)), atol=1e-6)
    np.testing.assert_allclose(ahead["obstacle_velocities"][1], in_frame([0.3, 0.0]) - in_frame(np.zeros(2)), atol=1e-6)
    assert not ahead["obstacles"][2].any() and not ahead["obstacle_velocities"][2].any()
    assert seen["goal"].tolist() == [3.0, 1.0]  # the observation given is not changed


def test_a_period_on_a_lopsided_polygon_turns_about_the_same_pivot() -> None:
    triangle = np.array([[2.0, 0.0], [2.8, 0.1], [2.1, 0.5]])
    seen = observation((0.0, 0.0), (3.0, 1.0), [(triangle, (0.3, 0.4))])
    seen["obstacle_turn_rates"] = np.array([0.6, 0.0, 0.0], np.float32)

    def pivot(o: dict[str, np.ndarray]) -> np.ndarray:
        polygon = o["obstacles"][:1].astype(np.float64)
        centre = 0.5 * (polygon.min(axis=1) + polygon.max(axis=1))
        return turning_pivots(centre, o["obstacle_velocities"][:1].astype(np.float64), np.array([0.6]))[0]

    # Turning on the spot, the frame turns 0.6 rad in the period; the box's centre moves within the triangle.
    ahead, _ = _period_on(seen, None, ROBOT, 0.2, (0.0, ROBOT.w_max))
    v, w = ROBOT.track(0.0, 0.0, 0.0, ROBOT.w_max, 0.2)[1]
    assert v == 0.0 and w > 0.0
    theta = 0.5 * ROBOT.a_w * 0.2**2  # from rest at the wheels' limit
    c, s = math.cos(theta), math.sin(theta)
    before = pivot(seen)
    np.testing.assert_allclose(pivot(ahead), (c * before[0] + s * before[1], -s * before[0] + c * before[1]), atol=1e-6)


def test_a_period_on_the_estimates_follow_the_frame() -> None:
    seen = observation((0.0, 1.0), (3.0, 0.0), [(square((2.0, 0.0)), (0.0, 0.0))])
    n = 3
    nan = np.full(n, np.nan)
    departures = np.array([[1.0, 0.5, 0.4, 0.2], [np.nan] * 4, [np.nan] * 4])
    preferred = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    estimates = Estimates(
        np.zeros(n), np.zeros(n), preferred, np.zeros(n, bool), departures, np.zeros((n, 2)), nan, nan
    )
    _, moved = _period_on(seen, estimates, ROBOT, 0.2, (0.0, 1.0))
    assert moved is not None
    # Turning on the spot at 1 rad/s for 0.2 s: the frame turns 0.2 rad, the departure comes 0.2 s sooner.
    np.testing.assert_allclose(moved.departures[0], (0.8, 0.3, 0.4, 0.2))
    assert np.isnan(moved.departures[1:]).all()
    np.testing.assert_allclose(moved.preferred_velocities[0], (math.cos(0.2), -math.sin(0.2)))


def test_a_period_on_agrees_with_the_env_on_lines() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt
    rng = np.random.default_rng(5)
    seen, _ = env.reset(seed=3)
    compared = 0
    for _ in range(25):
        action = rng.uniform(-1.0, 1.0, 2).astype(np.float32)
        ahead, _ = _period_on(seen, None, robot, dt, robot.action_to_command(action))
        seen, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
        np.testing.assert_allclose(ahead["goal"], seen["goal"], atol=2e-5)
        np.testing.assert_allclose(ahead["velocity"], seen["velocity"], atol=1e-6)
        # The env sorts its slots nearest first: each obstacle is matched to the nearest predicted.
        real = seen["obstacle_mask"] > 0.5
        for polygon in seen["obstacles"][real]:
            gaps = np.abs(ahead["obstacles"][ahead["obstacle_mask"] > 0.5] - polygon).max(axis=(1, 2))
            assert gaps.min() < 5e-5
            compared += 1
    assert compared > 200


def test_a_free_command_passes_bit_for_bit_and_the_memory_records_it() -> None:
    shield = PlanShield(ROBOT, 0.2)
    seen = observation((0.3, 0.0), (6.0, 0.0), [(square((-3.0, 3.0)), (0.0, 0.0))])
    action = np.array([0.1234567, 0.1], np.float32)
    out, intervention, memory = shield.filter(seen, action)
    assert np.array_equal(out, action) and out is not action and out.dtype == np.float32
    assert not intervention.intervened and intervention.free and intervention.distance == 0.0
    command = ROBOT.action_to_command(action)
    assert memory.last == ((pytest.approx(0.3), 0.0), command)  # the ego-motion of the command that ran
    assert memory.warm.target is None  # the backup's plan is forgotten: the robot is not on it
    _, planned = shield.backup.plan(seen)
    assert planned.warm.target is not None
    assert memory.turn == 1 and planned.turn != 1  # the side the command turned to, not the backup's plan's
    # What the backup remembers is what planning would have left, but its plan and the side it turned to.
    assert memory.route == planned.route and memory.last == ((pytest.approx(0.3), 0.0), command)
    assert all(
        np.array_equal(a, b, equal_nan=True)
        for a, b in zip(memory.tracker._tracks, planned.tracker._tracks, strict=True)
    )


def test_a_command_into_an_obstacle_is_replaced_by_the_planners() -> None:
    shield = PlanShield(ROBOT, 0.2)
    # An obstacle 1 m ahead, coming at 0.5 m/s: full speed ahead meets it; the planner turns away.
    seen = observation((0.7, 0.0), (6.0, 0.0), [(square((1.5, 0.0), 0.3), (-0.5, 0.0))])
    action = np.array([1.0, 0.0], np.float32)
    out, intervention, memory = shield.filter(seen, action)
    plan, planned = shield.backup.plan(seen)
    assert intervention.intervened and intervention.distance > 0.0
    np.testing.assert_array_equal(out, ROBOT.command_to_action(*plan.command))
    assert intervention.shielded == ROBOT.action_to_command(out) and intervention.command == (0.7, 0.0)
    assert memory.last == planned.last
    assert not shield.check.clear_after(seen, None, (0.7, 0.0))
    # The backup's own action, sent by the policy, is not replaced: the check failed, but nothing changed.
    same, unchanged, kept = shield.filter(seen, out)
    assert np.array_equal(same, out) and not unchanged.intervened and unchanged.distance == 0.0
    assert kept.last == planned.last and kept.warm.target is planned.warm.target


def test_the_check_holds_the_period_itself_to_the_gap() -> None:
    # A small square darting across the robot's way within the period, gone by its end: the plan from where the
    # period leads is clear, but the period's own path is not.
    dart = (square((0.4, -0.3), 0.05), (0.0, 4.0))
    checker = DOVSPlanner(ROBOT, 0.2, track_obstacles=False)
    moving = observation((0.7, 0.0), (6.0, 0.0), [dart])
    ahead, _ = _period_on(moving, None, ROBOT, 0.2, (0.7, 0.0))
    assert checker.plan(ahead)[0].fallback is None
    assert not checker.clear_after(moving, None, (0.7, 0.0))
    # Standing, the robot's disc stays 5 cm from the square's path: clear.
    assert checker.clear_after(observation((0.0, 0.0), (6.0, 0.0), [dart]), None, (0.0, 0.0))


def test_clear_after_and_filter_leave_the_memory_as_it_was() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="arcs", n_obstacles=6)
    shield = PlanShield(env.unwrapped.robot, env.unwrapped.dt)
    seen, _ = env.reset(seed=2)
    memory = None
    for _ in range(4):
        action = np.array([0.5, 0.2], np.float32)
        out, _, after = shield.filter(seen, action, memory)
        if memory is not None:
            tracks = [np.copy(field) for field in memory.tracker._tracks]
            durations = np.copy(memory.warm.durations)
            assert shield.filter(seen, action, memory)[0].tolist() == out.tolist()  # the same memory, the same action
            assert all(
                np.array_equal(a, b, equal_nan=True) for a, b in zip(tracks, memory.tracker._tracks, strict=True)
            )
            assert np.array_equal(memory.warm.durations, durations)
        seen, memory = env.step(out)[0], after


def test_the_plan_shield_keeps_a_go_to_goal_policy_from_collisions() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    seeker = GoalSeeker.from_env(env)
    shielded = DOVSShield.from_env(seeker, env, check="plan")
    outcomes = [run_episode(shielded, env, seed).outcome for seed in range(2)]
    assert outcomes == ["success", "success"]  # go-to-goal alone collides on both (the velocity shield's test)
    assert 0 < shielded.interventions < shielded.decisions


def test_the_wrapper_and_evaluate_take_the_plan_check(tmp_path: Path) -> None:
    env = ShieldWrapper(gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6), penalty=0.5, check="plan")
    assert isinstance(env.shield, PlanShield)
    env.reset(seed=1)
    info = env.step(np.array([1.0, 0.0], np.float32))[4]
    assert isinstance(info["shield"]["intervened"], bool) and math.isnan(info["shield"]["time_to_collision"])
    assert info["shield"]["shielded"] == env.unwrapped.robot.action_to_command(info["shield"]["action"])
    out = tmp_path / "goal.json"
    argv = ["evaluate", "--policy", "goal", "--n-obstacles", "6", "--episodes", "1", "--quiet", "--json", str(out)]
    main([*argv, "--shield", "--shield-kwargs", '{"check": "plan", "gap": 0.1}'])
    document = json.loads(out.read_text())
    crowds = env.shield.backup.predict_crowds  # True where the crowd extra (RVO2) is installed
    assert document["shield"] == {
        "kind": "dovs",
        "check": "plan",
        "gap": 0.1,
        "planner": {"horizon": 5.0, "safety": 0.03, "reseed_every": 3, "predict_crowds": crowds},
    }
    assert document["metrics"]["shield_rate"] > 0
    ran = run_suite(["goal"], tmp_path, 1, 0, 1, progress=False, entries=["crossing-6"], shield={"check": "plan"})
    assert list(ran) == [("goal+plan_shield", "crossing-6")]  # apart from the velocity shield's goal+shield
    assert ran[("goal+plan_shield", "crossing-6")]["shield"]["check"] == "plan"


def test_a_shielded_results_code_is_its_shields() -> None:
    from dovs_gym.evaluation import _PROJECT_PACKAGES, _imported_files, shield_module

    root = Path(dovs_gym.__file__).resolve().parents[1]

    def files(options: dict[str, str] | None) -> set[str]:
        found = _imported_files(shield_module(options), set(_PROJECT_PACKAGES))
        return {str(path.relative_to(root)) for path in found}

    # A velocity shield's results do not rest on the planner's code; the planner's check's do.
    assert files(None) == files({}) == files({"check": "velocity"})
    assert "planners/dovs/planner.py" not in files(None) and "planners/dovs/model.py" in files(None)
    assert {"planners/plan_shield.py", "planners/dovs/planner.py", "planners/shield.py"} <= files({"check": "plan"})


def test_the_shields_check_is_named_and_its_options_checked() -> None:
    assert isinstance(make_shield(ROBOT, 0.2), Shield)
    shield = make_shield(ROBOT, 0.2, check="plan", gap=0.05, horizon=4.0)
    assert isinstance(shield, PlanShield)
    assert isinstance(shield.backup, DOVSPlanner) and shield.backup.safety == 0.03 and shield.check.safety == 0.05
    assert shield.backup.horizon == shield.check.horizon == 4.0
    with pytest.raises(ValueError, match="'velocity' or 'plan'"):
        make_shield(ROBOT, 0.2, check="held")
    with pytest.raises(ValueError, match="gap"):
        PlanShield(ROBOT, 0.2, gap=-0.1)
    with pytest.raises(ValueError, match="action"):
        PlanShield(ROBOT, 0.2).filter(observation((0.0, 0.0), (3.0, 0.0), []), np.array([np.nan, 0.0]))
