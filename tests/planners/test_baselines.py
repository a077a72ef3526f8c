"""Tests of the rollouts' shared clearance and of the DWA and velocity-obstacle baselines: hand-worked numbers,
brute force, the stable-baselines3 interface, and a seeded comparison on the crossing scenario."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from numpy.typing import NDArray
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

import dovs_gym
from dovs_gym.geometry import point_polygon_distance
from dovs_gym.robot import DifferentialDriveRobot
from dovs_gym.scenarios import Obstacle, Scene
from planners import DWAPlanner, GoalSeeker, ORCAPlanner, Planner, VelocityObstaclePlanner
from planners.base import Observation
from planners.dwa import choose, goal_heading_error
from planners.rollout import ObstacleSet, clearance_times, first_contact_time, rollout_gaps, rollout_gaps_and_gradients
from planners.velocity_obstacle import contact_times, to_unicycle, velocity_candidates
from planners.velocity_space import arc_rollout
from tests.scene_envs import scene_env

ROBOT = DifferentialDriveRobot()
DT = 0.2  # [s]
PLANNERS = [DWAPlanner, VelocityObstaclePlanner, ORCAPlanner]
SQUARE = np.array([[1.0, -0.5], [2.0, -0.5], [2.0, 0.5], [1.0, 0.5]])  # 1 m ahead, 1 m wide [m]


def observation(
    polygons: list[NDArray[np.float64]],
    velocities: list[tuple[float, float]],
    n_slots: int = 4,
    velocity: tuple[float, float] = (0.0, 0.0),
    goal: tuple[float, float] = (6.0, 0.0),
) -> Observation:
    """Return an observation of the polygons (counter-clockwise) [m] with their velocities [m/s], padded to 8
    vertices and ``n_slots`` slots."""
    obstacles = np.zeros((n_slots, 8, 2), np.float32)
    for i, polygon in enumerate(polygons):
        obstacles[i] = np.concatenate([polygon, np.repeat(polygon[-1:], 8 - len(polygon), axis=0)])
    obstacle_velocities = np.zeros((n_slots, 2), np.float32)
    obstacle_velocities[: len(velocities)] = np.reshape(velocities, (-1, 2))
    mask = np.zeros(n_slots, np.float32)
    mask[: len(polygons)] = 1.0
    return {
        "velocity": np.array(velocity, np.float32),
        "goal": np.array(goal, np.float32),
        "obstacles": obstacles,
        "obstacle_velocities": obstacle_velocities,
        "obstacle_mask": mask,
    }


def random_observation(rng: np.random.Generator, n_slots: int = 8) -> Observation:
    """Return a random valid observation: an admissible velocity, a goal anywhere (behind, at the robot, far),
    and 0 to ``n_slots`` random convex polygons, moving or not, some of them overlapping the robot."""
    v = rng.uniform(0.0, ROBOT.v_max)
    w = rng.uniform(-1.0, 1.0) * (ROBOT.v_max - v) / (0.5 * ROBOT.wheel_base)
    bearing = rng.uniform(-math.pi, math.pi)
    goal = rng.choice([0.0, 0.1, 3.0, 50.0]) * np.array([math.cos(bearing), math.sin(bearing)])
    polygons, velocities = [], []
    for _ in range(rng.integers(0, n_slots + 1)):
        k = int(rng.integers(3, 9))
        angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, k))
        size = rng.uniform(0.15, 0.6)
        polygons.append(rng.uniform(-4.0, 4.0, 2) + size * np.stack([np.cos(angles), np.sin(angles)], axis=-1))
        velocities.append(tuple(rng.uniform(-0.8, 0.8, 2) * rng.integers(0, 2)))
    return observation(polygons, velocities, n_slots, (v, w), tuple(goal))


def run_episodes(planner: Planner, seeds: range, n_obstacles: int = 6) -> tuple[float, float]:
    """Return the success and collision rates of ``planner`` on crossing over the seeded episodes."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=n_obstacles)
    outcomes = []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(planner.predict(obs)[0])
        outcomes.append((info["is_success"], info["collision"]))
    success, collision = np.mean(outcomes, axis=0)
    return float(success), float(collision)


# --- rollouts and their clearance -----------------------------------------------------------------------------


def test_gaps_to_a_hand_made_square() -> None:
    obstacles = ObstacleSet.from_observation(
        observation([SQUARE, SQUARE + np.array([0.0, 3.0])], [(0.0, 0.0), (-0.5, 0.0)])
    )
    times = np.array([0.0, 1.0])
    points = np.array([[[0.0, 0.0], [0.0, 0.0]], [[0.0, 3.0], [0.0, 3.0]]])
    gaps = rollout_gaps(points, times, obstacles, ROBOT.radius, cap=2.0)
    # At the origin the static square is 1 m off; at (0, 3) the moving one comes from 1 m to 0.5 m in 1 s.
    assert gaps == pytest.approx(np.array([[0.7, 0.7], [0.7, 0.2]]))
    assert rollout_gaps(points, times, obstacles, ROBOT.radius, cap=0.5) == pytest.approx(
        np.array([[0.5, 0.5], [0.5, 0.2]])
    )
    assert first_contact_time(gaps, times, margin=0.25).tolist() == [math.inf, 1.0]


def test_a_polygon_turning_on_the_spot_is_reachable_by_its_far_end() -> None:
    """A 5 m bar 2 m off, turning on the spot at 0.65 rad/s (a bouncing obstacle at a wall), sweeps through a
    robot that stands still: the obstacles it can touch within the horizon keep it."""
    bar = np.array([[-2.5, -0.05], [2.5, -0.05], [2.5, 0.05], [-2.5, 0.05]]) + np.array([0.0, 2.4])
    spinning = observation([bar], [(0.0, 0.0)])
    spinning["obstacle_turn_rates"] = np.array([0.65, 0.0, 0.0, 0.0], np.float32)
    obstacles = ObstacleSet.from_observation(spinning)
    times = clearance_times(5.0, 5.0)
    gaps = rollout_gaps(np.zeros((1, len(times), 2)), times, obstacles, ROBOT.radius, cap=1.0)
    assert gaps.min() < 0.0  # it reaches the standing robot
    assert len(obstacles.reachable(ROBOT.radius, 0.0, 5.0)) == 1
    assert len(obstacles.reachable(ROBOT.radius, 0.0, 0.5)) == 0  # not in half a second


def test_gaps_match_brute_force() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        obstacles = ObstacleSet.from_observation(random_observation(rng))
        times = np.linspace(0.0, 3.0, 7)
        points = rng.uniform(-3.0, 3.0, (5, len(times), 2))
        cap = 1.0
        expected = np.full(points.shape[:-1], cap)
        for polygon, u in zip(obstacles.polygons, obstacles.velocities, strict=True):
            moved = points - times[:, None] * u
            expected = np.minimum(expected, point_polygon_distance(moved, polygon[None, None]) - ROBOT.radius)
        assert rollout_gaps(points, times, obstacles, ROBOT.radius, cap) == pytest.approx(expected, abs=1e-12)


def test_gaps_of_no_times_and_of_mismatched_points() -> None:
    """No sample times give no gaps (a plan shorter than one sample period); positions that are not one per time
    are an error, not a silent reshape."""
    obstacles = ObstacleSet.from_observation(observation([SQUARE], [(0.0, 0.0)]))
    gaps, gradients = rollout_gaps_and_gradients(np.zeros((3, 0, 2)), np.zeros(0), obstacles, ROBOT.radius, 1.0)
    assert gaps.shape == (3, 0) and gradients.shape == (3, 0, 2)
    assert rollout_gaps(np.zeros((0, 2)), np.zeros(0), obstacles, ROBOT.radius, 1.0).shape == (0,)
    with pytest.raises(ValueError, match="points must be"):
        rollout_gaps(np.zeros((4, 6, 2)), np.zeros(3), obstacles, ROBOT.radius, 1.0)


def test_gap_gradients_match_finite_differences() -> None:
    """The gradients of the gaps with respect to the positions are the finite differences of the gaps, and the
    gaps come out as `rollout_gaps` gives them."""
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(20):
        obstacles = ObstacleSet.from_observation(random_observation(rng))
        times = np.linspace(0.0, 3.0, 7)
        points = rng.uniform(-3.0, 3.0, (5, len(times), 2))
        gaps, gradients = rollout_gaps_and_gradients(points, times, obstacles, ROBOT.radius, 1.0)
        np.testing.assert_array_equal(gaps, rollout_gaps(points, times, obstacles, ROBOT.radius, 1.0))
        step = 1e-7
        for axis in range(2):
            shifted = points.copy()
            shifted[..., axis] += step
            numeric = (rollout_gaps(shifted, times, obstacles, ROBOT.radius, 1.0) - gaps) / step
            clear = (gaps < 1.0 - 1e-6) & (gaps > -ROBOT.radius)  # below the cap, the centre outside
            np.testing.assert_allclose(gradients[..., axis][clear], numeric[clear], atol=1e-5)
            checked += int(clear.sum())
        assert np.all(gradients[gaps >= 1.0] == 0.0)
    assert checked > 100


def test_clearance_times_are_dense_within_the_horizon_and_sparse_after() -> None:
    np.testing.assert_allclose(clearance_times(0.35, 5.0), [0.1, 0.2, 0.3])
    times = clearance_times(7.0, 5.0)
    np.testing.assert_allclose(times[:50], np.arange(1, 51) * 0.1)
    np.testing.assert_allclose(times[50:], [5.5, 6.0, 6.5, 7.0])
    assert clearance_times(3.0, 5.0, period=0.5).tolist() == pytest.approx([0.5, 1.0, 1.5, 2.0, 2.5, 3.0])


def test_gaps_without_obstacles_are_the_cap() -> None:
    obstacles = ObstacleSet.from_observation(observation([], []))
    assert rollout_gaps(np.zeros((3, 4, 2)), np.arange(4.0), obstacles, ROBOT.radius, 1.5).tolist() == [[1.5] * 4] * 3


# --- the DWA's choice ----------------------------------------------------------------------------------------


def test_heading_error_at_the_rollout_end_unless_it_reaches_the_goal() -> None:
    x, y, theta = arc_rollout(np.array([0.5, 0.5, 0.0]), np.array([0.0, 0.5, 0.0]), np.linspace(0.5, 3.0, 6))
    error = goal_heading_error(x, y, theta, np.array([5.0, 0.0]), tolerance=0.3)
    # Straight at the goal: 0. On the unit circle, after 1.5 rad, at (sin 1.5, 1 - cos 1.5). At rest: 0.
    bearing = math.atan2(-(1.0 - math.cos(1.5)), 5.0 - math.sin(1.5))
    assert error == pytest.approx([0.0, bearing - 1.5, 0.0])
    # A goal the straight rollout passes through (at 1 m of its 1.5 m) is reached; one behind is pi off.
    assert goal_heading_error(x, y, theta, np.array([1.0, 0.0]), 0.3)[0] == 0.0
    assert abs(goal_heading_error(x, y, theta, np.array([-1.0, 0.0]), 0.3)[0]) == pytest.approx(math.pi)


def test_choose_prefers_admissible_then_latest_contact() -> None:
    scores = np.array([3.0, 2.0, 1.0])
    clearance = np.array([0.0, 0.4, 0.2])
    assert choose(scores, np.array([1.0, math.inf, math.inf]), clearance) == 1
    assert choose(scores, np.array([1.0, 2.0, 2.0]), clearance) == 1
    assert choose(scores, np.array([1.0, 0.5, 2.0]), clearance) == 2


# --- velocity obstacles ---------------------------------------------------------------------------------------


def test_contact_times_against_a_square() -> None:
    below = np.array([[-0.5, -4.5], [0.5, -4.5], [0.5, -3.5], [-0.5, -3.5]])  # comes up at 1 m/s [m]
    obstacles = ObstacleSet.from_observation(observation([SQUARE, below], [(0.0, 0.0), (0.0, 1.0)]))
    velocities = np.array([[0.5, 0.0], [0.0, 0.5], [0.0, -0.5], [0.0, 0.0], [-0.5, 0.0]])
    times = contact_times(velocities, obstacles, ROBOT.radius, tau=5.0)
    # Ahead, the static square's grown face at x = 0.7 m is reached in 1.4 s. The mover's grown top, 3.2 m
    # below, closes in at 1 m/s on the robot at rest, 1.5 m/s driving down at it, and 0.5 m/s driving away
    # (6.4 s: beyond the horizon); driving backwards the robot leaves its path.
    assert times == pytest.approx([1.4, math.inf, 3.2 / 1.5, 3.2, math.inf])


def test_contact_times_from_within_the_margin_let_the_robot_back_away() -> None:
    # The robot 0.13 m from a wall ahead, inside its 0.15 m margin: driving toward it meets it now, driving along
    # or away from it (or standing) never does, so the VO planner does not head on into the wall.
    wall = np.array([[0.43, -1.0], [0.73, -1.0], [0.73, 1.0], [0.43, 1.0]])
    obstacles = ObstacleSet.from_observation(observation([wall], [(0.0, 0.0)]))
    velocities = np.array([[0.3, 0.0], [0.2, 0.2], [0.0, 0.3], [-0.3, 0.0], [0.0, 0.0]])
    times = contact_times(velocities, obstacles, ROBOT.radius + 0.15, tau=2.0)
    assert times.tolist() == [0.0, 0.0, math.inf, math.inf, math.inf]
    planner = VelocityObstaclePlanner(ROBOT, 0.2)
    v, _ = ROBOT.action_to_command(planner.predict(observation([wall], [(0.0, 0.0)], velocity=(0.3, 0.0)))[0])
    assert v < 0.3  # it brakes (before the fix, every candidate met the wall at once, and it sped up toward it)


def test_contact_times_match_sampled_motion() -> None:
    rng = np.random.default_rng(2)
    tau, radius = 3.0, ROBOT.radius
    steps = np.linspace(0.0, tau, 3001)
    for _ in range(10):
        obstacles = ObstacleSet.from_observation(random_observation(rng))
        velocities = velocity_candidates(ROBOT.v_max, 3, 12)
        times = contact_times(velocities, obstacles, radius, tau)
        for velocity, time in zip(velocities, times, strict=True):
            gap = np.full(len(steps), np.inf)
            for polygon, u in zip(obstacles.polygons, obstacles.velocities, strict=True):
                gap = np.minimum(gap, point_polygon_distance(steps[:, None] * (velocity - u), polygon[None]) - radius)
            touching = np.nonzero(gap <= 0.0)[0]
            if len(touching):
                assert time == pytest.approx(steps[touching[0]], abs=tau / 3000 + 1e-9)
            else:
                assert time == math.inf or gap.min() < 1e-3


def test_to_unicycle_turns_first_and_stays_in_the_window() -> None:
    v, w = to_unicycle(ROBOT, np.array([0.0, -0.7]), (0.0, 0.0), DT, heading_gain=2.0)
    assert v == pytest.approx(0.0, abs=1e-12) and w == pytest.approx(
        -ROBOT.a_w * DT
    )  # a quarter turn right, no speed along the heading
    v, w = to_unicycle(ROBOT, np.array([0.7, 0.0]), (0.3, 0.5), DT, heading_gain=2.0)
    assert v == pytest.approx(0.3 + ROBOT.a_v * DT) and w == pytest.approx(0.5 - ROBOT.a_w * DT)


# --- the planners ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_planner_through_evaluate_policy(planner_class: type[Planner]) -> None:
    """SB3's evaluate_policy drives a planner (one, its memory reset at each episode start) as a plain loop drives
    a fresh planner each episode: the same returns."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    env.reset(seed=0)
    mean, _ = evaluate_policy(planner_class.from_env(env), env, n_eval_episodes=2, warn=False)
    env.reset(seed=0)  # evaluate_policy's episodes are the next two of the env's own generator
    returns = []
    for _ in range(2):
        observation, _ = env.reset()
        planner, total, done = planner_class.from_env(env), 0.0, False
        while not done:
            action, _ = planner.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, _ = env.step(action)
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    assert mean == pytest.approx(np.mean(returns), rel=1e-6)


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_planner_on_batched_observations(planner_class: type[Planner]) -> None:
    vec_env = make_vec_env(dovs_gym.ENV_ID, n_envs=2, seed=0, env_kwargs={"scenario": "crossing", "n_obstacles": 6})
    planner = planner_class.from_env(vec_env.envs[0])
    mean, _ = evaluate_policy(planner, vec_env, n_eval_episodes=2, warn=False)
    assert np.isfinite(mean)
    batch = vec_env.reset()
    actions, _ = planner.predict(batch)
    single = [planner.predict({key: value[i] for key, value in batch.items()})[0] for i in range(2)]
    assert actions.shape == (2, 2) and actions.dtype == np.float32
    np.testing.assert_array_equal(actions, np.stack(single))


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_planner_is_deterministic(planner_class: type[Planner]) -> None:
    runs = []
    for _ in range(2):
        env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
        planner = planner_class.from_env(env)
        obs, _ = env.reset(seed=3)
        actions = []
        for _ in range(40):
            action = planner.predict(obs)[0]
            actions.append(action)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        runs.append(np.stack(actions))
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_planner_actions_in_space_over_random_states(planner_class: type[Planner]) -> None:
    planner = planner_class(ROBOT, DT)
    rng = np.random.default_rng(4)
    states = [random_observation(rng) for _ in range(200)]
    states += [observation([], [], 0), observation([], [], 4), observation([SQUARE], [(0.0, 0.0)], goal=(-3.0, 0.0))]
    states += [observation([SQUARE - np.array([1.0, 0.0])], [(0.0, 0.0)], goal=(0.0, 0.0))]  # in contact, goal reached
    for state in states:
        action = planner.predict(state)[0]
        assert action.shape == (2,) and action.dtype == np.float32
        assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_planner_drives_straight_at_a_free_goal(planner_class: type[Planner]) -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=0)
    success, _ = run_episodes(planner_class.from_env(env), range(2), n_obstacles=0)
    assert success == 1.0


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_planner_beats_goal_seeker_on_crossing(planner_class: type[Planner]) -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    seeds = range(30)
    goal_success, _ = run_episodes(GoalSeeker.from_env(env), seeds)
    success, collision = run_episodes(planner_class.from_env(env), seeds)
    assert success >= 0.8 and success >= goal_success + 0.5, (success, goal_success)
    assert collision <= 0.1


def test_orca_takes_the_goal_velocity_when_free_and_turns_aside_for_a_square() -> None:
    planner = ORCAPlanner(ROBOT, DT)
    free = ObstacleSet.from_observation(observation([], [], goal=(6.0, 0.0)))
    np.testing.assert_allclose(planner.orca_velocity(free, np.array([6.0, 0.0]), 0.7), [0.7, 0.0], atol=1e-6)
    static = ObstacleSet.from_observation(observation([SQUARE], [(0.0, 0.0)], goal=(6.0, 0.0)))  # RVO2's polygon
    new = planner.orca_velocity(static, np.array([6.0, 0.0]), 0.7)
    # Holding the new velocity for 5 s would not bring the robot's disc into the square.
    times = contact_times(new[None], static, ROBOT.radius, 5.0)
    assert np.isinf(times[0]) or times[0] > 4.0, (new, times)
    assert np.hypot(*new) <= ROBOT.v_max + 1e-6
    # A square 3 m ahead coming head-on, a disc round it to RVO2, which expects it to take half of the avoiding:
    # the robot turns aside, and holding its velocity puts contact off.
    head_on = ObstacleSet.from_observation(observation([SQUARE + np.array([2.0, 0.0])], [(-0.5, 0.0)], goal=(6.0, 0.0)))
    new = planner.orca_velocity(head_on, np.array([6.0, 0.0]), 0.7)
    times = contact_times(np.array([new, [0.7, 0.0]]), head_on, ROBOT.radius, 5.0)
    assert abs(new[1]) > 0.1 and times[0] > times[1], (new, times)
    assert np.hypot(*new) <= ROBOT.v_max + 1e-6


def test_dwa_recovers_from_a_static_trap_where_it_used_to_stand() -> None:
    """Facing a 3 m wall 0.35 m ahead, with the goal behind it: every forward arc is inadmissible and the heading
    term holds the robot facing the wall. Without the recovery rule it stands there for the whole episode; with
    it, it turns toward the free direction nearest the goal, drives round the wall and reaches the goal."""
    wall = Obstacle(np.array([[-0.1, -1.5], [0.1, -1.5], [0.1, 1.5], [-0.1, 1.5]]), np.array([0.75, 0.0]), np.zeros(2))
    scene = Scene((0.0, 0.0, 0.0), (3.0, 0.3), (wall,))
    outcomes = {}
    for stuck_speed in (0.0, 0.05):
        env = scene_env(scene)
        planner = DWAPlanner.from_env(env, stuck_speed=stuck_speed)
        observation, _ = env.reset(seed=0)
        for _ in range(250):
            action, _ = planner.predict(observation)
            observation, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        outcomes[stuck_speed] = (info["is_success"], info["collision"], float(np.hypot(*info["robot_pose"][:2])))
    assert outcomes[0.05][:2] == (True, False)
    assert outcomes[0.0][:2] == (False, False) and outcomes[0.0][2] < 0.5  # stood before the wall


def test_bounding_circles_ignore_the_padding_vertices() -> None:
    # A 0.4 m square padded to 8 vertices with its last one, as the env pads: the circle is the square's own.
    square = np.array([[1.0, -0.2], [1.4, -0.2], [1.4, 0.2], [1.0, 0.2]])
    padded = np.concatenate([square, np.repeat(square[-1:], 4, axis=0)])
    obstacles = ObstacleSet.from_observation(
        {"obstacles": padded[None], "obstacle_velocities": np.zeros((1, 2)), "obstacle_mask": np.ones(1)}
    )
    np.testing.assert_allclose(obstacles.centres, [[1.2, 0.0]])
    np.testing.assert_allclose(obstacles.radii, [0.2 * math.sqrt(2)])


def test_gaps_to_turning_obstacles_match_their_turned_polygons() -> None:
    """A turning obstacle's polygon turns rigidly about its pivot (its centre's circle's centre); the gaps are
    those to the turned polygon, and their gradients the finite differences."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(20):
        observed = random_observation(rng)
        observed["obstacle_turn_rates"] = rng.uniform(-0.6, 0.6, len(observed["obstacle_mask"])).astype(np.float32)
        obstacles = ObstacleSet.from_observation(observed)
        times = np.linspace(0.0, 3.0, 7)
        points = rng.uniform(-3.0, 3.0, (5, len(times), 2))
        expected = np.full(points.shape[:-1], 1.0)
        for polygon, u, rate, centre in zip(
            obstacles.polygons, obstacles.velocities, obstacles.turn_rates, obstacles.centres, strict=True
        ):
            pivot = centre + np.array([-u[1], u[0]]) / rate
            for k, t in enumerate(times):
                c, s = math.cos(rate * t), math.sin(rate * t)
                turned = pivot + (polygon - pivot) @ np.array([[c, s], [-s, c]])
                gap = point_polygon_distance(points[:, k], turned[None]) - ROBOT.radius
                expected[:, k] = np.minimum(expected[:, k], gap)
        gaps, gradients = rollout_gaps_and_gradients(points, times, obstacles, ROBOT.radius, 1.0)
        np.testing.assert_allclose(gaps, expected, atol=1e-9)
        for axis in range(2):
            shifted = points.copy()
            shifted[..., axis] += 1e-7
            numeric = (rollout_gaps(shifted, times, obstacles, ROBOT.radius, 1.0) - gaps) / 1e-7
            clear = (gaps < 1.0 - 1e-6) & (gaps > -ROBOT.radius)
            np.testing.assert_allclose(gradients[..., axis][clear], numeric[clear], atol=1e-5)
            checked += int(clear.sum())
    assert checked > 100
