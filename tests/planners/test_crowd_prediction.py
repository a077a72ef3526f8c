"""Predicted paths in the clearance checks, and the crowd simulation that predicts them, against the env's crowd."""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator

import gymnasium as gym
import numpy as np
import pytest

import dovs_gym
from dovs_gym.geometry import PolygonEdges, point_polygon_distance
from planners.base import Observation
from planners.crowd_prediction import crowd_paths, held_paths
from planners.rollout import MAX_MARGIN, ObstacleSet, PredictedPaths, prediction_spread, rollout_gaps
from planners.tracking import Estimates, ObstacleTracker, ego_motion

pytest.importorskip("pyrvo")

Array = np.ndarray  # type: ignore[type-arg]


def crossing_obstacles(**kwargs: object) -> ObstacleSet:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=8, observe_turn_rates=True, **kwargs)
    observation, _ = env.reset(seed=3)
    return ObstacleSet.from_observation(observation)


@pytest.mark.parametrize("motion", ["linear", "unicycle"])
def test_paths_along_lines_and_arcs_give_their_gaps(motion: str) -> None:
    turning = {"obstacle_motion": "unicycle", "turn_rate": (0.2, 0.5)} if motion == "unicycle" else {}
    obstacles = crossing_obstacles(**turning)
    assert motion == "linear" or np.all(obstacles.turn_rates != 0.0)
    times = 0.2 * np.arange(1, 26)
    held, _ = held_paths(obstacles, np.concatenate([[0.0], times]))
    paths = PredictedPaths(held - obstacles.centres[:, None, :], 0.2, np.ones(len(obstacles), dtype=bool))
    points = np.random.default_rng(0).uniform(-4.0, 4.0, (50, len(times), 2))
    expected = rollout_gaps(points, times, obstacles, 0.3, cap=10.0)
    # A path moves its polygon without turning it: a vertex strays at most its radius times the turn from where
    # the turning polygon has it.
    strays = obstacles.radii.max() * np.abs(obstacles.turn_rates).max() * times
    assert np.all(
        np.abs(rollout_gaps(points, times, obstacles.along(paths), 0.3, cap=10.0) - expected) <= strays + 1e-9
    )


def test_gaps_along_a_path_between_its_samples_and_after_it() -> None:
    obstacles = crossing_obstacles()
    rng = np.random.default_rng(1)
    steps = rng.normal(0.0, 0.2, (len(obstacles), 6, 2))
    steps[:, 0] = 0.0
    paths = PredictedPaths(np.cumsum(steps, axis=1), 0.5, np.ones(len(obstacles), dtype=bool))
    times = np.array([0.0, 0.1, 0.7, 1.25, 2.5, 3.3, 4.0])  # between samples, on them, and past the last (2.5 s)
    points = rng.uniform(-4.0, 4.0, (20, len(times), 2))
    gaps = rollout_gaps(points, times, obstacles.along(paths), 0.3, cap=10.0)
    for k, t in enumerate(times):
        j = min(int(t / 0.5), 4)
        displacement = paths.displacements[:, j] + (t / 0.5 - j) * (
            paths.displacements[:, j + 1] - paths.displacements[:, j]
        )
        moved = obstacles.polygons + displacement[:, None, :]
        edges = PolygonEdges.of(moved)
        brute = [point_polygon_distance(p, moved, edges).min() - 0.3 for p in points[:, k]]
        assert gaps[:, k] == pytest.approx(brute, abs=1e-9)


def test_a_standing_obstacle_on_a_path_moves_and_reaches_along_it() -> None:
    obstacles = crossing_obstacles(n_static=2)
    standing = np.flatnonzero(~np.any(obstacles.velocities, axis=1))
    assert len(standing) == 2
    k = int(standing[0])
    gap = float(point_polygon_distance(np.zeros(2), obstacles.polygons[k : k + 1])[0])
    assert gap > 0.5
    # Predicted to walk straight at the robot, covering its gap in the 2 s horizon.
    displacements = np.zeros((len(obstacles), 3, 2))
    toward = -obstacles.centres[k] / np.hypot(*obstacles.centres[k])
    displacements[k] = toward * gap * np.arange(3)[:, None] / 2.0
    on_path = np.zeros(len(obstacles), dtype=bool)
    on_path[k] = True
    walking = obstacles.along(PredictedPaths(displacements, 1.0, on_path))
    assert len(walking.moving_and_static[1]) == 1 and len(obstacles.moving_and_static[1]) == 2

    def reaches(o: ObstacleSet) -> bool:
        kept = o.reachable(0.3, 0.0, 2.0)
        return any(np.array_equal(p, obstacles.polygons[k]) for p in kept.polygons)

    assert reaches(walking) and not reaches(obstacles)


def crowd_env(seed: int, periods: int, **kwargs: object) -> gym.Env:  # type: ignore[type-arg]
    """Return an env reset with ``seed`` after the robot has driven ``periods`` periods ahead."""
    env = gym.make(dovs_gym.ENV_ID, **kwargs)
    env.reset(seed=seed)
    action = env.unwrapped.robot.command_to_action(0.5, 0.1)  # type: ignore[attr-defined]
    for _ in range(periods):
        env.step(action)
    return env


def world_in_robot_frame(env: gym.Env) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # type: ignore[type-arg]
    """Return the crowd's positions, goals (world order) and the matrix that turns world vectors into the robot's
    frame (row vectors times it)."""
    world = env.unwrapped.world  # type: ignore[attr-defined]
    x, y, theta, *_ = world.state
    to_robot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    return (world.obstacle_positions() - (x, y)) @ to_robot, (world.obstacle_goals() - (x, y)) @ to_robot, to_robot


def agent(position: tuple[float, float], goal: tuple[float, float], speed: float) -> dict[str, object]:
    motion = {"type": "crowd", "goal": list(goal), "preferred_speed": speed}
    return {"shape": {"circle": 0.3}, "position": list(position), "motion": motion}


# Two pairs of discs that meet head on, each heading for a goal so far off that its preferred velocity holds.
HEAD_ON = {
    "goal": [8.0, 0.0],
    "obstacles": [
        agent((3.0, -2.5), (3.1, 100.0), 1.0),
        agent((3.1, 2.5), (3.0, -100.0), 0.8),
        agent((-1.0, 1.5), (100.0, 1.4), 1.0),
        agent((6.0, 1.4), (-100.0, 1.5), 0.9),
    ],
}


def test_the_crowd_simulation_with_the_true_preferences_is_the_envs_crowd() -> None:
    env = crowd_env(seed=0, periods=3, scenario=HEAD_ON)
    world = env.unwrapped.world  # type: ignore[attr-defined]
    observation = env.unwrapped.observer.observe(world)[0]  # type: ignore[attr-defined]
    obstacles = ObstacleSet.from_observation(observation)
    positions, goals, to_robot = world_in_robot_frame(env)
    # The world's agents in the observation's order (nearest first).
    order = [int(np.argmin(np.hypot(*(positions - c).T))) for c in obstacles.centres]
    offsets = goals[order] - positions[order]
    speeds = world.drivers[0].preferred_speeds
    preferred = offsets / np.hypot(*offsets.T)[:, None] * speeds[order, None]
    paths = crowd_paths(obstacles, preferred, np.ones(len(obstacles), dtype=bool), 0.2, 2.0)
    future = copy.deepcopy(world)
    truth = [world.obstacle_positions()[order]]
    for _ in range(10):
        future.step(0.0, 0.0)  # the robot is invisible to the crowd: its motion changes nothing
        truth.append(future.obstacle_positions()[order])
    moved = (np.array(truth) - truth[0]) @ to_robot
    error = np.hypot(*(paths.displacements - moved.transpose(1, 0, 2)).T)
    assert error.max() < 1e-3, error.max()
    # The line prediction is off by then: they have swerved.
    lines = obstacles.velocities[:, None, :] * paths.step * np.arange(11)[None, :, None]
    assert np.hypot(*(lines - moved.transpose(1, 0, 2)).T).max() > 0.05


def test_the_backward_steps_are_steps_of_every_agent() -> None:
    """`preferred_velocities` takes the lines of one RVO2 step and solves ORCA's program for each candidate: each
    gives the agents it estimates, bit for bit, what a fresh RVO2 step of every agent gives."""
    from dovs_gym.crowd import OrcaSettings, add_agent, new_simulator
    from planners.crowd_prediction import _orca_lines

    rng = np.random.default_rng(5)
    settings, dt = OrcaSettings(), 0.25
    for _ in range(20):
        n = int(rng.integers(2, 13))
        centres, radii = rng.uniform(-2.0, 2.0, (n, 2)), rng.uniform(0.2, 0.4, n)
        lasts, top = rng.normal(0.0, 0.6, (n, 2)), rng.uniform(0.5, 1.5, n)
        rows = np.sort(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False))
        lines = _orca_lines(centres, radii, top, lasts, rows, dt, settings)
        for _ in range(3):
            preferred = rng.normal(0.0, 0.8, (len(rows), 2))
            sim = new_simulator(settings, dt)
            agents = [add_agent(sim, settings, *row) for row in zip(centres, radii, top, lasts, strict=True)]
            for k, velocity in zip(rows.tolist(), preferred, strict=True):
                sim.set_agent_pref_velocity(agents[k], tuple(velocity))
            sim.do_step()
            fresh = np.array([sim.get_agent_velocity(agents[k]).to_tuple() for k in rows.tolist()])
            assert np.array_equal(lines.velocities(np.arange(len(rows)), preferred), fresh)


def test_the_backward_step_has_the_static_obstacles_as_polygons() -> None:
    """A static obstacle is in the backward step as RVO2's polygon obstacle, as the env's crowd has it (as a disc
    agent it constrained the agents otherwise: a fifth to a half of their steps off on the crowd family)."""
    from dovs_gym.crowd import OrcaSettings, add_agent, add_polygons, distinct_vertices, new_simulator
    from planners.crowd_prediction import _orca_lines

    rng = np.random.default_rng(6)
    settings, dt = OrcaSettings(), 0.25
    square = 0.4 * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    for _ in range(10):
        n = 6
        centres, radii = rng.uniform(-2.0, 2.0, (n, 2)), np.full(n, 0.3)
        lasts, top = rng.normal(0.0, 0.6, (n, 2)), rng.uniform(0.5, 1.5, n)
        walls = np.arange(n) >= 4
        lasts[walls] = 0.0
        polygons = centres[:, None, :] + square
        rows = np.arange(4)
        lines = _orca_lines(centres, np.where(walls, 0.57, radii), top, lasts, rows, dt, settings, (walls, polygons))
        preferred = rng.normal(0.0, 0.8, (len(rows), 2))
        sim = new_simulator(settings, dt)
        people = zip(centres[rows], radii[rows], top[rows], lasts[rows], strict=True)
        agents = [add_agent(sim, settings, *row) for row in people]
        add_polygons(sim, [distinct_vertices(polygon) for polygon in polygons[walls]])
        for agent, velocity in zip(agents, preferred, strict=True):
            sim.set_agent_pref_velocity(agent, tuple(velocity))
        sim.do_step()
        fresh = np.array([sim.get_agent_velocity(agent).to_tuple() for agent in agents])
        assert np.array_equal(lines.velocities(np.arange(len(rows)), preferred), fresh)


def test_the_tracker_knows_the_obstacles_never_seen_moving() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crowd", n_static=3)
    observation, _ = env.reset(seed=0)
    tracker = ObstacleTracker(env.unwrapped.dt, preferences=True)  # type: ignore[attr-defined]
    stand = env.unwrapped.robot.command_to_action(0.0, 0.0)  # type: ignore[attr-defined]
    for _ in range(5):
        tracker.update(observation, (0.0, 0.0, 0.0))
        observation, *_ = env.step(stand)
    tracker.update(observation, (0.0, 0.0, 0.0))
    real = observation["obstacle_mask"] > 0.5
    static = ~np.any(observation["obstacle_velocities"][real] != 0.0, axis=1)
    # The statics (and only they, the agents all walking by now) have never moved.
    assert static.sum() == 3 and np.array_equal(~tracker._tracks.moved, static)


def tracked_periods(
    seeds: range, periods: int, **tracker: float
) -> Iterator[tuple[int, int, gym.Env, Observation, Estimates]]:  # type: ignore[type-arg]
    """Yield, for each of the first ``periods`` periods of circle_crossing's ``seeds`` (the robot driving slowly
    ahead; an `ObstacleTracker` estimating preferences, with the ``tracker`` settings, new each episode), the seed,
    the period, the env, the observation and the tracker's estimates."""
    env = gym.make(dovs_gym.ENV_ID, scenario="circle_crossing", robot="crowdnav")
    robot, dt = env.unwrapped.robot, env.unwrapped.dt  # type: ignore[attr-defined]
    action = robot.command_to_action(0.3, 0.0)
    executed = robot.action_to_command(action)
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        tracking, last = ObstacleTracker(dt, preferences=True, **tracker), None
        for period in range(periods):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            estimates = tracking.update(observation, ego_motion(robot, dt, last, executed, velocity) if last else None)
            yield seed, period, env, observation, estimates
            last = velocity
            observation, *_ = env.step(action)


def tracked_humans(**tracker: float) -> Iterator[tuple[int, Estimates, Observation, int, int, Array, Array]]:
    """Yield, for each of `tracked_periods`' first 30 periods of seeds 0-2 and each real slot, the seed, the
    tracker's estimates, the observation, the slot, the human nearest it (its index in the world) and that human's
    position and goal in the robot frame [m]."""
    for seed, _, env, observation, estimates in tracked_periods(range(3), 30, **tracker):
        positions, goals, _ = world_in_robot_frame(env)
        real = np.flatnonzero(observation["obstacle_mask"] > 0.5)
        polygons = observation["obstacles"][real]
        centres = 0.5 * (polygons.min(axis=1) + polygons.max(axis=1))
        for slot, centre in zip(real, centres, strict=True):
            human = int(np.argmin(np.hypot(*(positions - centre).T)))
            yield seed, estimates, observation, int(slot), human, positions[human], goals[human]


def test_the_tracker_finds_the_crowds_preferred_velocities() -> None:
    """The tracker's preferred velocities (ORCA's step run backwards) point to the humans' goals, where their
    velocities, turned aside for each other, do not."""
    errors, baseline = [], []
    for _, estimates, observation, slot, _, position, goal in tracked_humans():
        to_goal = goal - position
        if not estimates.reactive[slot] or np.hypot(*to_goal) < 1.5:
            continue
        for found, into in (
            (estimates.preferred_velocities[slot], errors),
            (observation["obstacle_velocities"][slot], baseline),
        ):
            into.append(
                abs(math.remainder(math.atan2(found[1], found[0]) - math.atan2(to_goal[1], to_goal[0]), 2 * math.pi))
            )
    assert len(errors) > 100
    assert np.degrees(np.median(errors)) < 3.0 and np.degrees(np.median(baseline)) > 3.0, (
        np.degrees(np.median(errors)),
        np.degrees(np.median(baseline)),
    )
    assert np.percentile(errors, 90) < 0.5 * np.percentile(baseline, 90)


def slowed_humans_preferences(slowed_speed: float) -> tuple[list[float], list[float]]:
    """Return, over the periods of `tracked_humans` in which a human far from its goal moves slower than the fastest
    it has been seen by more than 0.1 m/s, how far the tracker's preferred velocity for it and its velocity are from
    its true preferred velocity (1 m/s toward its goal) [m/s]."""
    found, velocities = [], []
    fastest: dict[tuple[int, int], float] = {}  # by seed and human
    for seed, estimates, observation, slot, human, position, goal in tracked_humans(slowed_speed=slowed_speed):
        speed = float(np.hypot(*observation["obstacle_velocities"][slot]))
        fastest[seed, human] = max(fastest.get((seed, human), 0.0), speed)
        to_goal = goal - position
        if np.hypot(*to_goal) < 1.5 or not 0.1 < speed < fastest[seed, human] - 0.1:
            continue
        preferred = to_goal / np.hypot(*to_goal)
        found.append(float(np.hypot(*(estimates.preferred_velocities[slot] - preferred))))
        velocities.append(float(np.hypot(*(observation["obstacle_velocities"][slot] - preferred))))
    return found, velocities


def test_a_human_held_back_by_others_is_predicted_to_speed_up_again() -> None:
    """A human that ORCA slows smoothly for the others moves as steadily as its arc predicts, but prefers to walk
    faster toward its goal: once it is slower than the fastest it has been seen, the tracker tries the crowd model on
    it, whose preferred velocity is near its true one. Without that (a slowing that is never enough), the humans
    that have not swerved visibly keep their velocity as their preference, far from it."""
    found, velocities = slowed_humans_preferences(slowed_speed=0.05)
    assert len(found) > 50
    assert np.percentile(found, 90) < 0.15 < 0.3 < np.median(velocities), (found, np.median(velocities))
    held, _ = slowed_humans_preferences(slowed_speed=10.0)
    assert np.mean(np.array(held) > 0.3) > 0.1 and max(found) < 0.3, (np.mean(np.array(held) > 0.3), max(found))


def test_a_crowd_agents_margin_is_the_crowd_models_error() -> None:
    """The humans of circle_crossing are planned with the crowd model's paths, so the margins kept to them are set
    by the crowd model's velocity errors, which are much smaller than their arcs': the reactive ones have both, the
    others the arc's alone; without the crowd model, every margin is the arc's."""
    env = gym.make(dovs_gym.ENV_ID, scenario="circle_crossing", robot="crowdnav")
    robot, dt = env.unwrapped.robot, env.unwrapped.dt  # type: ignore[attr-defined]
    action = robot.command_to_action(0.3, 0.1)
    executed = robot.action_to_command(action)
    crowd_model, arcs = [], []
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        tracker, last = ObstacleTracker(dt, preferences=True), None
        for _ in range(30):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            estimates = tracker.update(observation, ego_motion(robot, dt, last, executed, velocity) if last else None)
            crowd = np.isfinite(estimates.model_errors)
            assert not (crowd & ~estimates.reactive).any()
            errors = estimates.prediction_errors(crowds=True)
            np.testing.assert_array_equal(errors[~crowd], estimates.velocity_errors[~crowd])
            np.testing.assert_array_equal(estimates.prediction_errors(crowds=False), estimates.velocity_errors)
            crowd_model += errors[crowd].tolist()
            arcs += estimates.velocity_errors[crowd].tolist()
            last = velocity
            observation, *_ = env.step(action)
    assert len(crowd_model) > 100
    assert np.percentile(crowd_model, 90) < 0.5 * np.percentile(arcs, 90), (
        np.percentile(crowd_model, 90),
        np.percentile(arcs, 90),
    )


def crowd_prediction_misses(least_model_error: float, ahead: int = 10) -> Array:
    """Return, for each crowd-model prediction of a human of circle_crossing ``ahead`` periods on (`tracked_periods`
    of seeds 3-5, predictions from their first 30 periods), whether the human ends up farther from it than the
    margin the planner keeps to it then (`prediction_spread` of `Estimates.prediction_errors`, capped at
    `MAX_MARGIN`), with the tracker's ``least_model_error``."""
    predictions: list[tuple[int, int, int, Array, float]] = []  # (seed, period, human, place in the world, margin)
    places: dict[tuple[int, int], Array] = {}  # the humans' places in the world by seed and period [m]
    for seed, period, env, observation, estimates in tracked_periods(
        range(3, 6), 30 + ahead + 1, least_model_error=least_model_error
    ):
        world = env.unwrapped.world  # type: ignore[attr-defined]
        places[seed, period] = world.obstacle_positions().copy()
        if period >= 30:
            continue
        dt = env.unwrapped.dt  # type: ignore[attr-defined]
        real = observation["obstacle_mask"] > 0.5
        obstacles = ObstacleSet.from_observation(observation, prediction_spread(estimates.prediction_errors(True), dt))
        reactive = estimates.reactive[real]
        paths = crowd_paths(obstacles, estimates.preferred_velocities[real], reactive, dt, ahead * dt)
        positions, _, to_robot = world_in_robot_frame(env)
        for j in np.flatnonzero(reactive):
            human = int(np.argmin(np.hypot(*(positions - obstacles.centres[j]).T)))
            place = (obstacles.centres[j] + paths.displacements[j, ahead]) @ to_robot.T + world.state[:2]
            margin = min(obstacles.spread[j] * (ahead * dt) ** 1.5, MAX_MARGIN)
            predictions.append((seed, period, human, place, margin))
    return np.array([np.hypot(*(places[s, t + ahead][h] - p)) > m for s, t, h, p, m in predictions])


def test_the_margins_kept_to_crowd_agents_are_about_one_standard_deviation_of_the_crowd_models_errors() -> None:
    """The crowd model explains the humans' last few periods exactly more often than not, but not their next
    seconds. With its least error, the margins kept to them (`prediction_spread`: one standard deviation) are as
    often passed as one of a normal error in the plane should be (exp(-1), 37 %) or less; with the errors of the last
    periods alone, most predictions have no margin and are passed."""
    misses = crowd_prediction_misses(least_model_error=0.02)
    assert len(misses) > 100
    assert 0.1 < misses.mean() < math.exp(-1.0), misses.mean()
    assert crowd_prediction_misses(least_model_error=0.0).mean() > 0.6


def reactive_share(seeds: range, **kwargs: object) -> float:
    """Return the share of real obstacle slots over the episodes' periods that the tracker, estimating
    preferences, takes as reactive (the robot driving slowly ahead)."""
    env = gym.make(dovs_gym.ENV_ID, **kwargs)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt  # type: ignore[attr-defined]
    action = robot.command_to_action(0.3, 0.1)
    executed = robot.action_to_command(action)
    reactive, slots = 0, 0
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        tracker, last = ObstacleTracker(dt, preferences=True), None
        for _ in range(60):
            velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
            estimates = tracker.update(observation, ego_motion(robot, dt, last, executed, velocity) if last else None)
            real = observation["obstacle_mask"] > 0.5
            reactive, slots = reactive + int(estimates.reactive[real].sum()), slots + int(real.sum())
            last = velocity
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return reactive / slots


def test_crowd_agents_are_reactive_and_turning_discs_and_lines_are_not() -> None:
    """The crowd model is kept for the obstacles it explains better than their arcs: ORCA's humans, not the discs
    that turn and bounce off the walls of `arcs`, nor straight crossers."""
    assert reactive_share(range(3), scenario="circle_crossing", robot="crowdnav") > 0.5
    assert reactive_share(range(3), scenario="arcs", n_obstacles=6) < 0.1
    assert reactive_share(range(3), scenario="crossing", n_obstacles=12) == 0.0
