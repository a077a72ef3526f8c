"""Every planner takes any finite observation, however far from the env's (non-convex, point-like and segment
obstacles, the robot inside one, any turn rates), and returns an action in bounds; only non-finite values in real
slots and wrong shapes are errors, the same for all."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dovs_gym.robot import DifferentialDriveRobot
from planners import DOVSPlanner, DWAPlanner, GoalSeeker, ORCAPlanner, Planner, VelocityObstaclePlanner

ROBOT = DifferentialDriveRobot()
DT = 0.2
PLANNERS = [DOVSPlanner, DWAPlanner, VelocityObstaclePlanner, ORCAPlanner, GoalSeeker]

coordinate = st.floats(-6.0, 6.0, allow_nan=False, width=32)


@st.composite
def observations(draw: st.DrawFn) -> dict[str, np.ndarray]:
    """An observation of 0 to 5 obstacle slots of 1 to 8 vertices anywhere near the robot (some of them on it),
    points, segments, any polygon in any order, moving at up to 1.5 m/s and turning at up to 1 rad/s; NaN in the
    masked slots."""
    n = draw(st.integers(0, 5))
    v_count = draw(st.integers(1, 8))
    centres = draw(st.lists(st.tuples(coordinate, coordinate), min_size=n, max_size=n))
    obstacles = np.full((n, v_count, 2), np.nan, np.float32)
    mask = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)), np.float32)
    for i, centre in enumerate(centres):
        size = draw(st.sampled_from([0.0, 1e-6, 0.05, 0.5, 2.0]))
        offsets = draw(st.lists(st.tuples(coordinate, coordinate), min_size=v_count, max_size=v_count))
        obstacles[i] = np.asarray(centre) + size / 6.0 * np.asarray(offsets)
    velocities = np.array(draw(st.lists(st.tuples(*[st.floats(-1.5, 1.5)] * 2), min_size=n, max_size=n)), np.float32)
    turn_rates = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)), np.float32)
    v = draw(st.floats(0.0, ROBOT.v_max))
    w = draw(st.floats(-1.0, 1.0)) * (ROBOT.v_max - v) * 2.0 / ROBOT.wheel_base
    observation = {
        "velocity": np.array([v, w], np.float32),
        "goal": np.array(draw(st.tuples(st.floats(-10, 10), st.floats(-10, 10))), np.float32),
        "obstacles": obstacles,
        "obstacle_velocities": velocities.reshape(n, 2),
        "obstacle_mask": mask,
    }
    if draw(st.booleans()):
        observation["obstacle_turn_rates"] = turn_rates
    for key in ("obstacles", "obstacle_velocities"):  # what a masked slot holds does not matter
        observation[key][mask < 0.5] = np.nan
    return observation


@pytest.mark.parametrize("planner_class", PLANNERS)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(observation=observations())
def test_any_finite_observation_gets_an_action_in_bounds(planner_class: type[Planner], observation: dict) -> None:
    planner = planner_class(ROBOT, DT)
    action, _ = planner.predict(observation)
    assert action.shape == (2,) and action.dtype == np.float32
    assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)


@pytest.mark.parametrize("planner_class", PLANNERS)
@pytest.mark.parametrize(
    ("key", "index"), [("obstacles", (0, 1, 0)), ("obstacle_velocities", (0, 1)), ("velocity", 0), ("goal", 1)]
)
def test_a_non_finite_value_in_a_real_slot_is_an_error(planner_class: type[Planner], key: str, index: object) -> None:
    square = np.array([[1.0, -0.2], [1.4, -0.2], [1.4, 0.2], [1.0, 0.2]], np.float32)
    observation = {
        "velocity": np.array([0.3, 0.0], np.float32),
        "goal": np.array([5.0, 0.0], np.float32),
        "obstacles": square[None],
        "obstacle_velocities": np.zeros((1, 2), np.float32),
        "obstacle_mask": np.ones(1, np.float32),
    }
    observation[key][index] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        planner_class(ROBOT, DT).predict(observation)


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_wrong_shapes_are_an_error(planner_class: type[Planner]) -> None:
    observation = {
        "velocity": np.zeros(2, np.float32),
        "goal": np.array([5.0, 0.0], np.float32),
        "obstacles": np.zeros((2, 4, 2), np.float32),
        "obstacle_velocities": np.zeros((3, 2), np.float32),
        "obstacle_mask": np.ones(2, np.float32),
    }
    with pytest.raises(ValueError, match="shapes"):
        planner_class(ROBOT, DT).predict(observation)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: GoalSeeker(ROBOT, DT, heading_gain=float("nan")), "GoalSeeker heading_gain"),
        (lambda: GoalSeeker(ROBOT, DT, heading_gain=-2.0), "GoalSeeker heading_gain"),
        (lambda: DOVSPlanner(ROBOT, DT, max_candidates=2.5), "DOVSPlanner max_candidates must be an integer"),
        (lambda: DWAPlanner(ROBOT, DT, n_v=3.5), "DWAPlanner n_v must be an integer >= 2"),
        (lambda: DWAPlanner(ROBOT, DT, time_step=1e-12), "DWAPlanner time_step must be at least"),
        (lambda: VelocityObstaclePlanner(ROBOT, DT, n_speeds=2.5), "VelocityObstaclePlanner n_speeds"),
    ],
)
def test_bad_options_fail_on_construction(make: Callable[[], Planner], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()


def test_the_shield_takes_a_velocity_no_robot_has() -> None:
    from planners.shield import Shield

    observation = {
        "velocity": np.array([1e10, 0.0], np.float32),  # it tracked from there, over 6.87 TiB of path samples
        "goal": np.array([3.0, 0.0], np.float32),
        "obstacles": np.zeros((1, 8, 2), np.float32),
        "obstacle_velocities": np.zeros((1, 2), np.float32),
        "obstacle_mask": np.zeros(1, np.float32),
    }
    action, intervention, _ = Shield(ROBOT, DT).filter(observation, np.array([1.0, 0.0], np.float32))
    assert action.tolist() == [1.0, 0.0] and not intervention.intervened
