"""Tests of the velocity space the planners share: rays and curvatures, the diamond's edge, the dynamic window
and the arcs, against the wheels' own speeds and the exact circles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dovs_gym.robot import DifferentialDriveRobot
from planners.velocity_space import (
    admissible_acceleration,
    admissible_speed,
    alpha_of_curvature,
    alpha_of_radius,
    arc_points,
    arc_rollout,
    curvature_of_alpha,
    dynamic_window,
    ray_speed,
    window_bounds,
)

ROBOT = DifferentialDriveRobot()
DT = 0.2  # [s]

curvatures = st.floats(-50.0, 50.0, allow_nan=False)


# --- rays and circles -----------------------------------------------------------------------------------------


@given(curvatures)
def test_a_curvature_and_its_ray_angle_agree(kappa: float) -> None:
    alpha = alpha_of_curvature(kappa)
    assert 0.0 < alpha < math.pi
    # The ray v = w / kappa points at alpha: (w, v) = (kappa, 1) up to its length.
    assert alpha == pytest.approx(math.atan2(1.0, kappa))
    assert float(curvature_of_alpha(alpha)) == pytest.approx(kappa, rel=1e-9, abs=1e-9)
    if kappa != 0.0:
        assert alpha_of_radius(1.0 / kappa) == pytest.approx(alpha, rel=1e-15)
    arrays = alpha_of_curvature(np.array([kappa, 2.0 * kappa]))
    assert arrays[0] == pytest.approx(alpha, rel=1e-15)


def test_special_rays() -> None:
    assert alpha_of_radius(math.inf) == alpha_of_radius(-math.inf) == math.pi / 2.0
    assert np.array_equal(curvature_of_alpha([0.0, math.pi / 2.0, math.pi]), [0.0, 0.0, 0.0])
    assert np.array_equal(ray_speed([0.0, math.pi / 2.0, math.pi], ROBOT), [0.0, ROBOT.v_max, 0.0])
    assert curvature_of_alpha(math.pi / 4.0) == pytest.approx(1.0)  # v = w: R = 1 m, turning left
    assert curvature_of_alpha(3.0 * math.pi / 4.0) == pytest.approx(-1.0)


@given(st.floats(1e-6, math.pi - 1e-6))
def test_the_ray_speed_is_on_the_diamond_edge(alpha: float) -> None:
    v = float(ray_speed(alpha, ROBOT))
    kappa = float(curvature_of_alpha(alpha))
    assert ROBOT.outer_wheel_speed(v, kappa * v) == pytest.approx(ROBOT.wheel_speed_max)
    assert v == pytest.approx(admissible_speed(kappa, ROBOT))


@given(curvatures)
def test_admissible_speed_and_acceleration_put_the_outer_wheel_at_its_limit(kappa: float) -> None:
    v = admissible_speed(kappa, ROBOT)
    assert max(map(abs, ROBOT.wheel_speeds(v, kappa * v))) == pytest.approx(ROBOT.wheel_speed_max)
    rate = admissible_acceleration(kappa, ROBOT)  # the wheels' accelerations are the wheel speeds' of (dv, dw)
    assert max(map(abs, ROBOT.wheel_speeds(rate, kappa * rate))) == pytest.approx(ROBOT.wheel_accel_max)
    assert rate <= ROBOT.a_v and v <= ROBOT.v_max


def test_outer_wheel_speed_of_floats_and_arrays() -> None:
    v, w = np.array([0.0, 0.3, 0.7]), np.array([-1.0, 2.0, 0.0])
    outer = ROBOT.outer_wheel_speed(v, w)
    wheels = np.abs(np.array([ROBOT.wheel_speeds(*c) for c in zip(v, w, strict=True)]))
    assert np.allclose(outer, wheels.max(axis=1))
    assert ROBOT.outer_wheel_speed(0.3, 2.0) == outer[1]


def test_arc_points_lie_on_the_circle() -> None:
    s = np.linspace(0.0, 10.0, 50)
    for kappa in (-3.0, -0.5, 1e-9, 0.0, 0.2, 4.0):
        x, y = arc_points(kappa, s)
        if kappa == 0.0:
            assert np.allclose(x, s) and np.allclose(y, 0.0)
        else:
            # On the circle through the origin tangent to +x: kappa (x^2 + y^2) = 2 y, free of the cancellation of
            # |p - centre| = R (whose tolerance at kappa = 1e-9 would be kilometres).
            np.testing.assert_allclose(kappa * (x * x + y * y), 2.0 * y, rtol=0.0, atol=1e-12)
            np.testing.assert_allclose(x, np.sin(kappa * s) / kappa, rtol=1e-12, atol=1e-12)
        step = np.hypot(np.diff(x), np.diff(y))
        assert np.all(step <= np.diff(s) + 1e-12)  # chords no longer than arcs


def test_arc_rollout_ends_on_the_exact_circle() -> None:
    x, y, theta = arc_rollout(np.array([0.5, 0.5, 0.0]), np.array([0.5, 0.0, 1.0]), np.array([1.0, 2.0]))
    # R = v / w = 1 m, turned by w t = 1 rad after 2 s.
    assert (x[0, 1], y[0, 1], theta[0, 1]) == pytest.approx((math.sin(1.0), 1.0 - math.cos(1.0), 1.0), abs=1e-12)
    assert (x[1, 1], y[1, 1], theta[1, 1]) == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    assert (x[2, 1], y[2, 1], theta[2, 1]) == pytest.approx((0.0, 0.0, 2.0), abs=1e-12)


def test_arc_rollout_and_arc_points_trace_the_same_circle() -> None:
    v, w, times = np.array([0.4, 0.6]), np.array([0.8, -1.5]), np.linspace(0.2, 3.0, 15)
    x, y, _ = arc_rollout(v, w, times)
    for i in range(2):
        px, py = arc_points(w[i] / v[i], v[i] * times)
        assert np.allclose(x[i], px, atol=1e-12) and np.allclose(y[i], py, atol=1e-12)


# --- the dynamic window ---------------------------------------------------------------------------------------


def test_window_from_rest_spans_one_period_of_acceleration() -> None:
    v, w = dynamic_window(ROBOT, (0.0, 0.0), DT, 5, 7)
    assert v.min() == 0.0
    assert v.max() == pytest.approx(ROBOT.a_v * DT)  # 0.06 m/s
    assert np.abs(w).max() == pytest.approx(ROBOT.a_w * DT)  # 0.269 rad/s
    assert len(v) == 5 * 7 + 1  # the grid and the current velocity, all admissible
    assert np.any((v == 0.0) & (w == 0.0))


def test_window_at_full_speed_keeps_only_admissible_velocities() -> None:
    v, w = dynamic_window(ROBOT, (ROBOT.v_max, 0.0), DT, 5, 11)
    assert np.all(v + np.abs(w) * ROBOT.wheel_base / 2 <= ROBOT.v_max + 1e-12)
    assert v.min() == pytest.approx(ROBOT.v_max - ROBOT.a_v * DT)
    assert np.any((v == ROBOT.v_max) & (w == 0.0))
    # The wheel limit cuts the box's corners: with |w| = a_w dt the fastest left is v_max - a_w dt b / 2.
    assert len(v) < 5 * 11 + 1
    turning = np.abs(w) > 0.5 * ROBOT.a_w * DT
    assert v[turning].max() <= ROBOT.v_max - 0.5 * ROBOT.a_w * DT * ROBOT.wheel_base / 2 + 1e-12


def test_window_clips_to_the_velocity_limits() -> None:
    v, w = dynamic_window(ROBOT, (0.02, ROBOT.w_max - 0.1), DT, 4, 4)
    assert v.min() == 0.0
    assert w.max() <= ROBOT.w_max
    v_lo, v_hi, w_lo, w_hi = window_bounds(ROBOT, (0.02, ROBOT.w_max - 0.1), DT)
    assert (v_lo, w_hi) == (0.0, ROBOT.w_max)
    assert np.all((v >= v_lo) & (v <= v_hi) & (w >= w_lo) & (w <= w_hi))
