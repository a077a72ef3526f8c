"""The robot's limits and its tracking of a command, against independent integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.robot import DifferentialDriveRobot, poses_along

ROBOT = DifferentialDriveRobot()


def test_defaults_are_the_dovs_groups_robot() -> None:
    assert ROBOT.radius == 0.3 and ROBOT.v_max == 0.7
    assert ROBOT.w_max == pytest.approx(3.14, abs=0.005)
    assert ROBOT.a_v == 0.3 and ROBOT.a_w == pytest.approx(1.35, abs=0.01)


@pytest.mark.parametrize("field", ["radius", "wheel_base", "wheel_speed_max", "wheel_accel_max"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_bad_robot_parameters_are_rejected(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        DifferentialDriveRobot(**{field: value})


def test_robot_parameters_take_numpys_numbers_and_not_bools() -> None:
    assert DifferentialDriveRobot(radius=np.float32(0.3)).radius == pytest.approx(0.3)
    with pytest.raises(ValueError, match="radius"):
        DifferentialDriveRobot(radius=True)  # type: ignore[arg-type]


@given(st.floats(-1, 1), st.floats(-1, 1))
def test_action_command_round_trip(a0: float, a1: float) -> None:
    v, w = ROBOT.action_to_command([a0, a1])
    assert 0.0 <= v <= ROBOT.v_max and abs(w) <= ROBOT.w_max
    np.testing.assert_allclose(ROBOT.command_to_action(v, w), [a0, a1], atol=1e-6)


@given(st.floats(0, 2), st.floats(-5, 5))
def test_admissible_keeps_the_radius_and_the_wheel_limit(v: float, w: float) -> None:
    va, wa = ROBOT.admissible(v, w)
    right, left = ROBOT.wheel_speeds(va, wa)
    assert max(abs(right), abs(left)) <= ROBOT.wheel_speed_max * (1 + 1e-12)
    assert va * w == pytest.approx(v * wa, abs=1e-12)  # same ray v / w in the (w, v) plane


def wheel_profile(start: float, target: float, accel: float, t: float) -> float:
    """The speed of a wheel that accelerates at ``accel`` from ``start`` toward ``target`` and holds it."""
    return start + float(np.clip(target - start, -accel * t, accel * t))


@settings(max_examples=40, deadline=None)
@given(st.floats(0, 0.7), st.floats(-3.0, 3.0), st.floats(0, 0.7), st.floats(-3.1, 3.1), st.floats(0.05, 3.0))
def test_tracking_matches_wheel_limited_integration(v0: float, w0: float, vc: float, wc: float, period: float) -> None:
    v0, w0 = ROBOT.admissible(v0, w0)
    segments, (v_end, w_end) = ROBOT.track(v0, w0, vc, wc, period)
    assert sum(s.duration for s in segments) == pytest.approx(period, abs=1e-12)
    start_r, start_l = ROBOT.wheel_speeds(v0, w0)
    target_r, target_l = ROBOT.wheel_speeds(*ROBOT.admissible(vc, wc))
    a = ROBOT.wheel_accel_max

    def rhs(t: float, s: np.ndarray) -> list[float]:
        v, w = ROBOT.velocities(wheel_profile(start_r, target_r, a, t), wheel_profile(start_l, target_l, a, t))
        return [v * math.cos(s[2]), v * math.sin(s[2]), w]

    times = np.linspace(period / 7, period, 7)
    reference = solve_ivp(rhs, (0, period), [0.3, -0.2, 0.4], t_eval=times, rtol=1e-12, atol=1e-13, max_step=0.01)
    poses = np.array(poses_along((0.3, -0.2, 0.4, v0, w0), segments, list(times)))
    np.testing.assert_allclose(poses.T, reference.y, atol=1e-9)
    v_ref, w_ref = ROBOT.velocities(
        wheel_profile(start_r, target_r, a, period), wheel_profile(start_l, target_l, a, period)
    )
    assert v_end == pytest.approx(v_ref, abs=1e-12) and w_end == pytest.approx(w_ref, abs=1e-12)
    assert v_end >= 0.0


def test_constant_command_drives_the_closed_form_arc() -> None:
    env = DynamicObstaclesEnv(n_obstacles=0, goal_distance=50.0)
    env.reset(seed=0)
    assert env.world is not None
    action = ROBOT.command_to_action(0.5, 0.4)
    v, w = ROBOT.action_to_command(action)  # the float32 action's exact command
    env.world.state = (0.0, 0.0, 0.0, v, w)  # already at the command: a uniform arc from the start
    radius = v / w
    for _ in range(100):
        env.step(action)
        x, y, theta, vs, ws = env.world.state
        t = env.world.time
        assert (vs, ws) == (v, w)
        assert theta == pytest.approx(w * t, abs=1e-9)
        assert x == pytest.approx(radius * math.sin(w * t), abs=1e-9)
        assert y == pytest.approx(radius * (1 - math.cos(w * t)), abs=1e-9)


def test_wheels_never_accelerate_past_their_limit_and_v_stays_nonnegative() -> None:
    env = DynamicObstaclesEnv(n_obstacles=0, goal_distance=100.0)
    env.reset(seed=0)
    assert env.world is not None
    rng = np.random.default_rng(1)
    previous = ROBOT.wheel_speeds(0.0, 0.0)
    for _ in range(1000):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        v, w = env.world.state[3:]
        assert v >= 0.0
        wheels = ROBOT.wheel_speeds(v, w)
        for now, before in zip(wheels, previous, strict=True):
            assert abs(now - before) <= ROBOT.wheel_accel_max * env.dt + 1e-12
            assert abs(now) <= ROBOT.wheel_speed_max + 1e-12
        previous = wheels


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 0.7), st.floats(-3.0, 3.0), st.floats(0, 0.7), st.floats(-3.1, 3.1))
def test_simulated_poses_match_the_closed_form(v0: float, w0: float, vc: float, wc: float) -> None:
    """The simulator's quadrature (poses_along) and the planners' closed form (propagate) drive the same path."""
    from dovs_gym.kinematics import propagate

    v0, w0 = ROBOT.admissible(v0, w0)
    segments, _ = ROBOT.track(v0, w0, vc, wc, 1.0)
    state = (0.5, -1.0, 2.0, v0, w0)
    times = [0.25, 0.5, 0.75, 1.0]
    simulated = np.array(poses_along(state, segments, times))
    closed = []
    for t in times:
        current, left = state, t
        for segment in segments:
            span = min(segment.duration, left)
            current = tuple(float(c) for c in propagate(*current, segment.dv, segment.dw, span))
            left -= span
        closed.append(current[:3])
    np.testing.assert_allclose(simulated, np.array(closed), atol=1e-10)
