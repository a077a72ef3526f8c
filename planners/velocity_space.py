"""The velocity space of the differential-drive robot: circles as rays, admissible speeds, the dynamic window, arcs.

A velocity (v, w) held from the robot's pose drives the circle of curvature ``kappa = w / v`` [1/m] through the
robot, tangent to its heading: radius ``R = v / w``, centre (0, R) in the robot frame, ``kappa > 0`` turning left
and 0 the straight line. Every velocity of one circle lies on the ray ``v = R w`` of the (w, v) plane, which the
DOVS papers name by its angle ``alpha = atan2(v, w)`` in [0, pi]: pi / 2 straight ahead, ever tighter turns to the
left toward 0 and to the right toward pi, and 0 and pi themselves turning on the spot (v = 0).

The wheels' speed limit is the diamond ``v + |w| b / 2 <= v_max`` (`DifferentialDriveRobot.outer_wheel_speed`,
``b`` the wheel base); on the circle of curvature kappa it caps the speed at ``v_max / (1 + |kappa| b / 2)``, and
the wheels' acceleration limit caps the acceleration along it likewise.

Each function takes floats or numpy arrays, as its signature says: the scalar ones do their arithmetic in Python
floats (the planners call them per candidate), the array ones in numpy.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dovs_gym.kinematics import propagate
from dovs_gym.robot import DifferentialDriveRobot

__all__ = [
    "STOPPING_MARGIN",
    "admissible_acceleration",
    "admissible_speed",
    "alpha_of_curvature",
    "alpha_of_radius",
    "arc_points",
    "arc_rollout",
    "curvature_of_alpha",
    "dynamic_window",
    "ray_speed",
    "stopping_horizon",
    "window_bounds",
]

FloatArray = NDArray[np.float64]

STOPPING_MARGIN = 0.5
"""What a check of held velocities adds to the robot's stopping time from full speed [s] (`stopping_horizon`): the
DOVS shield's default horizon, and the DOVS planner's window fallback's check of predicted paths."""


def stopping_horizon(robot: DifferentialDriveRobot, margin: float = STOPPING_MARGIN) -> float:
    """Return the robot's stopping time from full speed, ``v_max / a_v``, plus ``margin`` [s]: 2.83 s for the
    default robot, 1.0 s for CrowdNav's."""
    return robot.v_max / robot.a_v + margin


# --- rays and circles -----------------------------------------------------------------------------------------


@overload
def alpha_of_curvature(kappa: float) -> float: ...
@overload
def alpha_of_curvature(kappa: FloatArray) -> FloatArray: ...
def alpha_of_curvature(kappa: float | FloatArray) -> float | FloatArray:
    """Return the angle alpha [rad] of the ray of the circle of curvature ``kappa`` [1/m]: ``atan2(1, kappa)``."""
    return np.arctan2(1.0, kappa) if isinstance(kappa, np.ndarray) else math.atan2(1.0, kappa)


def alpha_of_radius(radius: float) -> float:
    """Return the angle alpha [rad] of the ray ``v = R w`` for the radius R [m] (inf, the straight line: pi / 2)."""
    return alpha_of_curvature(1.0 / radius) if radius != 0.0 else (math.pi / 2.0)


def curvature_of_alpha(alpha: ArrayLike) -> FloatArray:
    """Return the curvature w / v [1/m] of the rays at angles ``alpha`` [rad], 0 on the rays v = 0 (turning on
    the spot drives no circle; nothing is sampled along them)."""
    sin, cos = _ray_direction(alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sin > 0.0, cos / sin, 0.0)


def ray_speed(alpha: ArrayLike, robot: DifferentialDriveRobot) -> FloatArray:
    """Return the largest admissible speed v [m/s] on the rays at angles ``alpha`` [rad], where they cross the
    diamond's edge: ``v_max sin(alpha) / (sin(alpha) + |cos(alpha)| b / 2)``, 0 turning on the spot."""
    sin, cos = _ray_direction(alpha)
    return robot.v_max * sin / (sin + np.abs(cos) * 0.5 * robot.wheel_base)


def _ray_direction(alpha: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Return (sin, cos) of the ray angles ``alpha`` [rad], rounding off the last ulps at 0, pi/2 and pi."""
    sin, cos = np.sin(alpha), np.cos(alpha)
    return np.where(sin < 1e-12, 0.0, sin), np.where(np.abs(cos) < 1e-12, 0.0, cos)


def admissible_speed(kappa: float, robot: DifferentialDriveRobot) -> float:
    """Return the largest admissible v [m/s] on the circle of curvature ``kappa`` [1/m]: the diamond's edge,
    ``v_max / (1 + |kappa| b / 2)``."""
    return _outer_wheel_limit(robot.wheel_speed_max, kappa, robot)


def admissible_acceleration(kappa: float, robot: DifferentialDriveRobot) -> float:
    """Return the largest linear acceleration [m/s^2] along the circle of curvature ``kappa`` [1/m] (w = kappa v
    throughout), the outer wheel at its limit: ``a / (1 + |kappa| b / 2)``."""
    return _outer_wheel_limit(robot.wheel_accel_max, kappa, robot)


def _outer_wheel_limit(limit: float, kappa: float, robot: DifferentialDriveRobot) -> float:
    """Return the linear speed (or acceleration) along the circle of curvature ``kappa`` at which the outer wheel's
    is ``limit``: that wheel's is ``1 + |kappa| b / 2`` times the robot's."""
    return limit / (1.0 + abs(kappa) * 0.5 * robot.wheel_base)


def arc_points(kappa: ArrayLike, s: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Return the points (x, y) [m] at arc length ``s`` [m] along the robot's circle of curvature ``kappa``.

    The circle goes through the origin tangent to +x with curvature ``kappa = 1 / R = w / v`` [1/m]
    (0: the straight line)::

        x = sin(kappa s) / kappa        y = (1 - cos(kappa s)) / kappa
    """
    kappa, s = np.asarray(kappa, dtype=np.float64), np.asarray(s, dtype=np.float64)
    theta = kappa * s
    half = np.sin(0.5 * theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(kappa != 0.0, np.sin(theta) / kappa, s)
        y = np.where(kappa != 0.0, 2.0 * half * half / kappa, 0.0)
    return x, y


def arc_rollout(v: FloatArray, w: FloatArray, times: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Return the robot's poses (x [m], y [m], theta [rad]), each ``(C, T)``, holding each of ``C`` constant
    velocities (v [m/s], w [rad/s]) from the origin for each of the ``T`` times [s]: exact circular arcs (turning on
    the spot included), by time where `arc_points` goes by arc length."""
    x, y, theta, _, _ = propagate(0.0, 0.0, 0.0, v[:, None], w[:, None], 0.0, 0.0, times[None, :])
    return x, y, theta


# --- the dynamic window ---------------------------------------------------------------------------------------


def window_bounds(
    robot: DifferentialDriveRobot, velocity: tuple[float, float], dt: float
) -> tuple[float, float, float, float]:
    """Return the box (v_lo, v_hi, w_lo, w_hi) [m/s, rad/s] of velocities reachable in one period ``dt`` [s] by
    each of v and w alone: Fox et al.'s dynamic window of separate limits on the two accelerations.

    From ``velocity`` made admissible, ``(v0, w0)``: ``[v0 - a_v dt, v0 + a_v dt] x [w0 - a_w dt, w0 + a_w dt]``,
    clipped to ``[0, v_max] x [-w_max, w_max]``. With this robot's limits on each wheel's acceleration, what one
    period reaches is the diamond inside it, ``|dv| / a_v + |dw| / a_w <= dt``: a change of both at once (toward a
    corner) takes up to two periods, which the env's tracking of the command then drives (as `planners.shield`'s
    window, sampled on the wheels' speeds, does not ask).
    """
    v0, w0 = robot.admissible(*velocity)
    v_lo, v_hi = max(0.0, v0 - robot.a_v * dt), min(robot.v_max, v0 + robot.a_v * dt)
    w_lo, w_hi = max(-robot.w_max, w0 - robot.a_w * dt), min(robot.w_max, w0 + robot.a_w * dt)
    return v_lo, v_hi, w_lo, w_hi


def dynamic_window(
    robot: DifferentialDriveRobot, velocity: tuple[float, float], dt: float, n_v: int, n_w: int
) -> tuple[FloatArray, FloatArray]:
    """Return the candidate velocities (v [m/s], w [rad/s]), 1-d, of the dynamic window (Fox et al., 1997).

    The window is the box of velocities reachable in one period ``dt`` [s] (`window_bounds`), sampled on an
    ``n_v x n_w`` grid (ends included). Of the grid, only the admissible velocities are kept, those inside the
    wheel-speed limit ``v + |w| b / 2 <= v_max``; the current velocity (made admissible) is always among the
    candidates, so the set is never empty.
    """
    v0, w0 = robot.admissible(*velocity)
    v_lo, v_hi, w_lo, w_hi = window_bounds(robot, velocity, dt)
    grid_v, grid_w = np.meshgrid(np.linspace(v_lo, v_hi, n_v), np.linspace(w_lo, w_hi, n_w), indexing="ij")
    v, w = np.append(grid_v.ravel(), v0), np.append(grid_w.ravel(), w0)
    inside = robot.outer_wheel_speed(v, w) <= robot.wheel_speed_max * (1.0 + 1e-12)
    return v[inside], w[inside]
