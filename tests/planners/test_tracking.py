"""The obstacle tracker against the env's true turn rates, and the ego-motion it stands on."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import dovs_gym
from planners.rollout import turning_pivots
from planners.tracking import ObstacleTracker, box_velocities, ego_motion


def tracked_errors(
    seeds: range, command: tuple[float, float], **kwargs: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return, over the episodes' periods (from the third on: a new track's turn rate is reported once it has three
    headings), the tracker's turn rates, the true ones and the speeds of every real obstacle slot, the robot driving
    ``command`` (v, w) and the tracker reading observations without turn rates."""
    env = gym.make(dovs_gym.ENV_ID, observe_turn_rates=True, **kwargs)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt  # type: ignore[attr-defined]
    action = robot.command_to_action(*command)
    executed = robot.action_to_command(action)
    estimates, truths, speeds = [], [], []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        tracker, last = ObstacleTracker(dt), None
        for period in range(60):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            moved = ego_motion(robot, dt, last, executed, velocity) if last is not None else None
            seen = {key: value for key, value in observation.items() if key != "obstacle_turn_rates"}
            rates = tracker.update(seen, moved).turn_rates
            real = observation["obstacle_mask"] > 0.5
            if period >= 2:
                estimates.append(rates[real])
                truths.append(observation["obstacle_turn_rates"][real].astype(np.float64))
                speeds.append(np.hypot(*observation["obstacle_velocities"][real].T))
            last = velocity
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return np.concatenate(estimates), np.concatenate(truths), np.concatenate(speeds)


def test_turn_rates_of_turning_crossers_while_the_robot_turns() -> None:
    estimate, truth, _ = tracked_errors(
        range(3), (0.4, 0.15), scenario="crossing", n_obstacles=12, obstacle_motion="unicycle", turn_rate=(0, 0.52)
    )
    error = np.abs(estimate - truth)
    assert len(error) > 500
    assert np.median(error) < 1e-3 and np.percentile(error, 99) < 0.02, (np.median(error), error.max())


def test_straight_movers_keep_a_zero_turn_rate() -> None:
    estimate, truth, _ = tracked_errors(range(3), (0.5, -0.3), scenario="crossing", n_obstacles=12)
    assert np.all(truth == 0.0) and np.all(estimate == 0.0)


def test_obstacles_that_appear_vanish_and_turn_back_at_walls() -> None:
    """On arcs, seen within 3 m only, discs come and go and turn on the spot at the room's walls: the estimates
    are right most of the time (wrong for the periods after a turn on the spot), and a disc turning on the spot,
    which has no velocity and stays where it is, has none."""
    estimate, truth, speed = tracked_errors(range(6), (0.3, 0.2), scenario="arcs", n_obstacles=12, sensor_range=3.0)
    moving = speed > 0.05
    error = np.abs(estimate - truth)[moving]
    assert len(error) > 500 and np.sum(~moving) > 20
    assert np.median(error) < 1e-3 and np.mean(error < 0.05) > 0.9, (np.median(error), np.mean(error < 0.05))
    assert np.all(estimate[speed == 0.0] == 0.0)


def test_ego_motion_is_the_wheels_tracking_and_else_an_arc() -> None:
    robot = gym.make(dovs_gym.ENV_ID).unwrapped.robot  # type: ignore[attr-defined]
    # Held: a uniform arc of radius v / w.
    dx, dy, dtheta = ego_motion(robot, 0.2, (0.5, 0.5), (0.5, 0.5), (0.5, 0.5))
    assert dtheta == pytest.approx(0.1) and math.hypot(dx, dy) == pytest.approx(2.0 * math.sin(0.05), rel=1e-9)
    # A command the robot did not run (the velocity now is not where it leads): the arc of the mean velocity.
    dx, dy, dtheta = ego_motion(robot, 0.2, (0.5, 0.0), (0.7, 0.0), (0.3, 0.0))
    assert (dx, dy, dtheta) == pytest.approx((0.08, 0.0, 0.0))


def test_masked_slots_and_empty_observations_have_no_turn_rate() -> None:
    tracker = ObstacleTracker(0.2)
    empty = {
        "obstacles": np.zeros((3, 4, 2), np.float32),
        "obstacle_velocities": np.zeros((3, 2), np.float32),
        "obstacle_mask": np.zeros(3, np.float32),
    }
    assert tracker.update(empty, None).turn_rates.tolist() == [0.0, 0.0, 0.0]
    assert tracker.update(empty, (0.1, 0.0, 0.0)).velocity_errors.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="history"):
        ObstacleTracker(0.2, history=1)


def test_velocity_errors_vanish_on_lines_and_arcs_and_not_in_a_crowd() -> None:
    """The velocity's unexplained change is zero for straight and steadily turning movers from their track's first
    pairing on (a change before the track has a turn rate is its turn, not an error), and not for ORCA agents
    avoiding each other."""
    for kwargs, crowd in (
        ({"scenario": "crossing", "n_obstacles": 12}, False),
        ({"scenario": "crossing", "n_obstacles": 12, "obstacle_motion": "unicycle"}, False),
        ({"scenario": "crowd", "n_obstacles": 12}, True),
    ):
        env = gym.make(dovs_gym.ENV_ID, **kwargs)
        robot, dt = env.unwrapped.robot, env.unwrapped.dt  # type: ignore[attr-defined]
        observation, _ = env.reset(seed=1)
        tracker, last, errors = ObstacleTracker(dt), None, []
        action = robot.command_to_action(0.3, 0.1)
        for _ in range(30):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            moved = ego_motion(robot, dt, last, robot.action_to_command(action), velocity) if last else None
            errors.append(tracker.update(observation, moved).velocity_errors)
            last = velocity
            observation, *_ = env.step(action)
        assert (np.max(errors[1:]) > 0.01) == crowd, kwargs


def test_crossers_are_paired_right_while_the_robot_spins() -> None:
    """Straight movers pass close by each other while the robot turns fast: every track keeps its own obstacle
    (a swap would show as a velocity error), as it does only if its place is a point of the obstacle's body."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=30)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt  # type: ignore[attr-defined]
    action = robot.command_to_action(0.1, robot.w_max)
    executed = robot.action_to_command(action)
    errors = []
    for seed in range(2):
        observation, _ = env.reset(seed=seed)
        tracker, last = ObstacleTracker(dt), None
        for _ in range(60):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            moved = ego_motion(robot, dt, last, executed, velocity) if last is not None else None
            errors.append(tracker.update(observation, moved).velocity_errors)
            last = velocity
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    assert len(errors) > 60 and np.max(errors) < 1e-3, np.max(errors)


def test_box_velocities_turn_a_polygon_about_its_own_pivot() -> None:
    """A triangle whose reference point (the one the velocity is of) is off its box's centre turns about a pivot:
    the box centre's velocity found from its centroid's motion over a period gives that pivot back; the env's
    velocity, put at the box's centre, does not."""
    from dovs_gym.geometry import polygon_centroids, rotate

    body = np.array([[0.0, 0.0], [0.6, 0.1], [0.1, 0.4]])  # around the reference point, at the origin
    pivot, rate, dt, angle = np.array([1.0, 3.0]), 0.4, 0.2, 0.3

    def at(turned: float) -> np.ndarray:  # the reference point on its circle about the pivot, the body turned alike
        reference = pivot + rotate(np.array([0.0, -3.0]), turned)
        return rotate(body, angle + turned) + reference

    now, before = at(rate * dt), at(0.0)
    velocity = rate * rotate(at(rate * dt)[0] - pivot, 0.5 * np.pi)  # the reference point's (vertex 0 here)
    velocities = box_velocities(
        now[None], velocity[None], np.array([rate]), polygon_centroids(now[None]), polygon_centroids(before[None]), dt
    )
    box = 0.5 * (now.min(axis=0) + now.max(axis=0))[None]
    np.testing.assert_allclose(
        turning_pivots(box, velocities.astype(np.float64), np.array([rate]))[0], pivot, atol=1e-5
    )
    assert np.linalg.norm(turning_pivots(box, velocity[None], np.array([rate]))[0] - pivot) > 0.05
    # Not turning, not seen before, or turning on the spot: the env's velocity.
    for rates, last, moved in ((np.zeros(1), before, velocity), ([rate], np.full((3, 2), np.nan), velocity)):
        kept = box_velocities(
            now[None], moved[None], np.asarray(rates), polygon_centroids(now[None]), polygon_centroids(last[None]), dt
        )
        np.testing.assert_array_equal(kept, moved[None].astype(np.float32))
    standing = box_velocities(
        now[None], np.zeros((1, 2)), np.array([rate]), polygon_centroids(now[None]), polygon_centroids(before[None]), dt
    )
    np.testing.assert_array_equal(standing, np.zeros((1, 2)))


def test_turning_crossers_are_predicted_where_they_go() -> None:
    """The tracked observation's turning polygons, turned about their pivots (`ObstacleSet`), are where the env's
    turning crossers are 2 s later, the robot driving random commands; with the env's own velocities at their
    boxes' centres they would be off by centimetres."""
    from dovs_gym.geometry import rotate
    from dovs_gym.scenarios import UnicycleMotion
    from planners.rollout import ObstacleSet
    from planners.tracking import tracked

    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12, obstacle_motion="unicycle")
    world_env = env.unwrapped
    robot, dt, ahead = world_env.robot, world_env.dt, 2.0  # type: ignore[attr-defined]
    rng = np.random.default_rng(0)
    errors, before = [], []
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        tracker, last = ObstacleTracker(dt), None
        for period in range(40):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            tracker, seen, _ = tracked(tracker, observation, last, robot)
            world = world_env.world  # type: ignore[attr-defined]
            x, y, theta, *_ = world.state
            to_robot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
            distances = world.obstacle_distances(world.obstacle_positions())
            real = np.flatnonzero(observation["obstacle_mask"] > 0.5)
            if period >= 6:
                predicted, raw = (
                    ObstacleSet.from_observation(seen),
                    ObstacleSet.from_observation(observation | {"obstacle_turn_rates": seen["obstacle_turn_rates"]}),
                )
                for slot, index in zip(real, np.argsort(distances, kind="stable"), strict=False):
                    obstacle = world.obstacles[index]
                    if not isinstance(obstacle.model, UnicycleMotion) or predicted.turn_rates[slot] == 0.0:
                        continue
                    truth = (obstacle.polygon_at(world.time + ahead) - (x, y)) @ to_robot
                    for obstacles, out in ((predicted, errors), (raw, before)):
                        pivot, turn = obstacles.pivots[slot], obstacles.turn_rates[slot] * ahead
                        polygon = rotate(obstacles.polygons[slot] - pivot, turn) + pivot
                        out.append(np.abs(polygon[: len(truth)] - truth).max())
            action = robot.command_to_action(float(rng.uniform(0.1, 0.6)), float(rng.uniform(-1.0, 1.0)))
            last = (velocity, robot.action_to_command(action))
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    assert len(errors) > 200
    assert np.percentile(errors, 90) < 1e-4 and max(errors) < 0.02, (np.percentile(errors, 90), max(errors))
    assert np.percentile(before, 90) > 0.02


def test_the_spread_is_one_standard_deviation_of_a_random_walk_velocity() -> None:
    from planners.rollout import prediction_spread

    rng = np.random.default_rng(0)
    dt, error, t = 0.2, 0.05, 3.0
    periods = int(t / dt)
    kicks = rng.normal(0.0, error, (20000, periods))  # velocity changes, one a period
    position = np.sum(np.cumsum(kicks, axis=1) * dt, axis=1)  # the place's error at t
    assert np.std(position) == pytest.approx(prediction_spread(np.array(error), dt) * t**1.5, rel=0.1)


def test_a_swerving_crowd_agent_is_predicted_on_a_line() -> None:
    """An obstacle whose velocity the arc does not explain (its velocity error over the steady bound) has no turn
    rate: extrapolating a crowd agent's momentary turn over the horizon would send it round a circle."""
    tracker = ObstacleTracker(0.2)
    square = np.array([[2.0, -0.2], [2.4, -0.2], [2.4, 0.2], [2.0, 0.2]], np.float32)
    rates = []
    for k, heading in enumerate([0.0, 0.1, 0.4, 0.2, 0.6]):  # swerves
        observation = {
            "obstacles": (square + np.float32(0.1 * k))[None],
            "obstacle_velocities": np.array([[0.5 * np.cos(heading), 0.5 * np.sin(heading)]], np.float32),
            "obstacle_mask": np.ones(1, np.float32),
        }
        estimates = tracker.update(observation, (0.0, 0.0, 0.0) if k else None)
        rates.append(float(estimates.turn_rates[0]))
    assert rates[-1] == 0.0 and estimates.velocity_errors[0] > tracker.steady_error


def test_discs_that_turn_back_at_a_wall_are_predicted_to_drive_off() -> None:
    """On `arcs`, a disc at the wall stops, turns on the spot by pi and drives back on its arc: its predicted path
    (`departure_paths`) against where the env takes it over the next 3 s, beside predicting that it stands."""
    import copy

    from planners.rollout import ObstacleSet
    from planners.tracking import departure_paths

    errors, standing = [], []
    env = gym.make(dovs_gym.ENV_ID, scenario="arcs", n_obstacles=6)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt  # type: ignore[attr-defined]
    action = robot.command_to_action(0.0, 0.0)
    for seed in range(2):
        observation, _ = env.reset(seed=seed)
        tracker, last = ObstacleTracker(dt), None
        for _ in range(120):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            moved = ego_motion(robot, dt, last, (0.0, 0.0), velocity) if last is not None else None
            departures = tracker.update(observation, moved).departures[observation["obstacle_mask"] > 0.5]
            if np.isfinite(departures[:, 0]).any():
                obstacles = ObstacleSet.from_observation(observation)
                paths = departure_paths(obstacles.centres, departures, dt, 3.0)
                world = env.unwrapped.world  # type: ignore[attr-defined]
                x, y, theta, *_ = world.state
                to_robot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
                now = (world.obstacle_positions() - (x, y)) @ to_robot
                order = [int(np.argmin(np.hypot(*(now - c).T))) for c in obstacles.centres]
                future, truth = copy.deepcopy(world), [world.obstacle_positions()[order]]
                for _ in range(paths.displacements.shape[1] - 1):
                    # A copy that meets the robot ends its periods early (one substep each): the truth ends there.
                    if future.step(0.0, 0.0).elapsed < dt - 1e-12:
                        break
                    truth.append(future.obstacle_positions()[order])
                truly = ((np.array(truth) - truth[0]) @ to_robot).transpose(1, 0, 2)
                for n in np.flatnonzero(paths.on_path):
                    errors.append(np.hypot(*(paths.displacements[n, : len(truth)] - truly[n]).T).max())
                    standing.append(np.hypot(*truly[n].T).max())
            last = velocity
            observation, *_ = env.step(action)
    assert len(errors) > 100
    assert np.median(errors) < 0.05 and np.percentile(errors, 90) < 0.25 * np.percentile(standing, 90)


def test_the_compiled_windows_and_fits_are_the_python_ones() -> None:
    """The tracker's compiled helpers: angles wrapped as `math.remainder` wraps them, windows that keep their last
    values oldest first, and the least-squares slope and root mean square of those values."""
    from planners.tracking import _append, _remainder, _rms, _slope

    rng = np.random.default_rng(2)
    angles = rng.normal(0.0, 20.0, 2000) * 10.0 ** rng.uniform(-3.0, 1.0, 2000)
    assert all(_remainder(a) == math.remainder(a, 2.0 * math.pi) for a in angles.tolist())
    window, count = np.zeros(3), 0
    for value in (1.0, 2.0, 3.0, 4.0):
        count = _append(window, count, value)
    assert count == 3 and window.tolist() == [2.0, 3.0, 4.0]
    assert _rms(window, 2) == math.sqrt((9.0 + 16.0) / 2.0) and _rms(window, 0) == 0.0
    times, headings = np.array([0.0, -0.4, -0.2, 0.0]), np.array([0.0, 0.1, 0.35, 0.5])
    assert _slope(times, headings, 3) == pytest.approx(np.polyfit(times[1:], headings[1:], 1)[0], abs=1e-12)
