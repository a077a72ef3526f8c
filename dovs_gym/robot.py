"""The differential-drive robot: its specification and the tracking of a velocity command under wheel limits.

A differential-drive disc has two wheels a wheel base ``b`` apart. Its linear and angular velocities follow from
the wheel speeds ``v_r`` (right) and ``v_l`` (left)::

    v = (v_r + v_l) / 2        w = (v_r - v_l) / b

so the wheel-speed limit ``|v_r|, |v_l| <= wheel_speed_max`` is the diamond ``|v| + |w| * b / 2 <= wheel_speed_max``
in the (w, v) plane, and each wheel's acceleration limit ``a`` gives ``a_v = a`` (both wheels together: an
anti-clothoid) and ``a_w = 2 a / b`` (wheels in opposite directions: a clothoid).

The robot never drives backwards: commands have ``v >= 0``, the upper half of the diamond.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["DifferentialDriveRobot", "WheelSegment", "is_finite_real", "is_real"]


def is_real(value: object) -> bool:
    """Return whether ``value`` is a real number, Python's or numpy's (a bool is not: ``True`` is no length)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_finite_real(value: object) -> bool:
    """Return whether ``value`` is a real number (`is_real`) that is a finite float: not NaN or infinite, nor an
    integer too large for a float (``10**400``)."""
    try:
        return is_real(value) and math.isfinite(value)  # type: ignore[arg-type]
    except OverflowError:
        return False


Speed = TypeVar("Speed", float, NDArray[np.float64])


@dataclass(frozen=True)
class WheelSegment:
    """A stretch of constant accelerations of the robot within a control period.

    Attributes:
        duration: length of the stretch [s].
        dv: linear acceleration held over the stretch [m/s^2].
        dw: angular acceleration held over the stretch [rad/s^2].
    """

    duration: float
    dv: float
    dw: float


@dataclass(frozen=True)
class DifferentialDriveRobot:
    """The specification of a differential-drive disc robot.

    The defaults are those of the DOVS group's public code: radius 0.3 m, ``v_max`` 0.7 m/s,
    ``w_max`` = 0.7 / 0.223 = 3.139 rad/s, ``a_v`` 0.3 m/s^2 and ``a_w`` = 2 * 0.3 / 0.446 = 1.345 rad/s^2.

    Args:
        radius: radius of the robot's disc [m].
        wheel_base: distance between the two wheels, ``b`` [m].
        wheel_speed_max: largest speed of either wheel over the ground [m/s].
        wheel_accel_max: largest acceleration of either wheel [m/s^2].
    """

    radius: float = 0.3
    wheel_base: float = 0.446
    wheel_speed_max: float = 0.7
    wheel_accel_max: float = 0.3

    def __post_init__(self) -> None:
        for name in ("radius", "wheel_base", "wheel_speed_max", "wheel_accel_max"):
            value = getattr(self, name)
            if not (is_finite_real(value) and value > 0):
                raise ValueError(f"DifferentialDriveRobot.{name} must be a finite number > 0, got {value!r}")

    @property
    def v_max(self) -> float:
        """The largest linear velocity, reached driving straight [m/s]."""
        return self.wheel_speed_max

    @property
    def w_max(self) -> float:
        """The largest angular velocity, reached turning on the spot [rad/s]."""
        return 2.0 * self.wheel_speed_max / self.wheel_base

    @property
    def a_v(self) -> float:
        """The largest linear acceleration, both wheels accelerating together [m/s^2]."""
        return self.wheel_accel_max

    @property
    def a_w(self) -> float:
        """The largest angular acceleration, the wheels accelerating in opposite directions [rad/s^2]."""
        return 2.0 * self.wheel_accel_max / self.wheel_base

    # --- actions and commands -----------------------------------------------------------------------------

    def action_to_command(self, action: ArrayLike) -> tuple[float, float]:
        """Return the velocity command (v [m/s], w [rad/s]) of an action in [-1, 1]^2.

        ``action[0]`` maps linearly onto v in [0, v_max], ``action[1]`` onto w in [-w_max, w_max]; values outside
        [-1, 1] are clipped. The command may lie outside the wheel-speed diamond: `admissible` projects it.
        """
        a0, a1 = (min(max(float(a), -1.0), 1.0) for a in np.asarray(action, dtype=np.float64).reshape(2))
        return 0.5 * (a0 + 1.0) * self.v_max, a1 * self.w_max

    def actions_to_commands(self, actions: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the commands (v [m/s], w [rad/s]) of actions (..., 2): `action_to_command` for arrays (the
        scalar one stays in Python floats, since the env calls it every step)."""
        clipped = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
        return 0.5 * (clipped[..., 0] + 1.0) * self.v_max, clipped[..., 1] * self.w_max

    def command_to_action(self, v: float, w: float) -> NDArray[np.float32]:
        """Return the float32 action in [-1, 1]^2 whose command is (v [m/s], w [rad/s]), clipped to the limits."""
        a0 = 2.0 * v / self.v_max - 1.0
        a1 = w / self.w_max
        return np.clip(np.array([a0, a1], dtype=np.float32), -1.0, 1.0)

    def commands_to_actions(self, v: ArrayLike, w: ArrayLike) -> NDArray[np.float32]:
        """Return the float32 actions (..., 2) of commands: `command_to_action` for arrays of v and w."""
        a0 = 2.0 * np.asarray(v, dtype=np.float64) / self.v_max - 1.0
        a1 = np.asarray(w, dtype=np.float64) / self.w_max
        return np.clip(np.stack([a0, a1], axis=-1).astype(np.float32), -1.0, 1.0)

    def wheel_speeds(self, v: float, w: float) -> tuple[float, float]:
        """Return the wheel speeds (v_r, v_l) [m/s] of the velocities (v [m/s], w [rad/s])."""
        half_base = 0.5 * self.wheel_base
        return v + w * half_base, v - w * half_base

    def velocities(self, v_r: Speed, v_l: Speed) -> tuple[Speed, Speed]:
        """Return the velocities (v [m/s], w [rad/s]) of the wheel speeds (v_r, v_l) [m/s], floats or numpy arrays."""
        return 0.5 * (v_r + v_l), (v_r - v_l) / self.wheel_base

    def outer_wheel_speed(self, v: Speed, w: Speed) -> Speed:
        """Return the faster wheel's speed [m/s] at (v [m/s] >= 0, w [rad/s]), ``v + |w| b / 2``, for floats or
        numpy arrays: the velocity is inside the wheel-speed diamond where it is at most ``wheel_speed_max``."""
        return v + abs(w) * (0.5 * self.wheel_base)

    def admissible(self, v: float, w: float) -> tuple[float, float]:
        """Return the command (v, w) brought inside the admissible set, keeping its radius of curvature v / w.

        The admissible set is the upper half of the wheel-speed diamond: ``v >= 0`` and
        ``v + |w| * b / 2 <= wheel_speed_max`` (`outer_wheel_speed`). A command outside is scaled toward the origin
        along its ray in the (w, v) plane, so the robot still drives the commanded circle, as slowly as its wheels
        require.
        """
        v = max(v, 0.0)
        excess = self.outer_wheel_speed(v, w) / self.wheel_speed_max
        if excess > 1.0:
            return v / excess, w / excess
        return v, w

    def _wheel_ramp(self, speed: float, target: float, period: float) -> tuple[float, float, float]:
        """Return a wheel's acceleration [m/s^2], its time to reach ``target`` (at most ``period``) [s] and its
        speed after ``period`` [m/s], from ``speed`` [m/s]."""
        gap = target - speed
        rate = math.copysign(self.wheel_accel_max, gap) if gap else 0.0
        arrival = abs(gap) / self.wheel_accel_max
        if arrival <= period:
            return rate, arrival, target
        return rate, period, speed + rate * period

    # --- tracking ---------------------------------------------------------------------------------------------

    def track(
        self, v: float, w: float, v_cmd: float, w_cmd: float, period: float
    ) -> tuple[list[WheelSegment], tuple[float, float]]:
        """Return the stretches of constant acceleration that track a command for ``period`` [s], and the
        velocities (v [m/s], w [rad/s]) at its end.

        Each wheel accelerates at the limit toward its target speed and then holds it: the fastest tracking the
        wheels allow, and never faster. While both wheels accelerate in opposite directions the robot drives a
        clothoid, in the same direction an anti-clothoid, and with one wheel settled an arc with both linear and
        angular acceleration; once both have settled, a uniform arc. The command is first made admissible.

        Args:
            v, w: current velocities [m/s], [rad/s].
            v_cmd, w_cmd: commanded velocities [m/s], [rad/s].
            period: time to cover [s].

        Returns:
            One to three segments whose durations add up to ``period``, and the final velocities (a wheel that
            reached its target holds it exactly).
        """
        v_cmd, w_cmd = self.admissible(v_cmd, w_cmd)
        right, left = self.wheel_speeds(v, w)
        right_target, left_target = self.wheel_speeds(v_cmd, w_cmd)
        # Each wheel's acceleration [m/s^2], the time [s] it takes to reach its target, and its final speed [m/s].
        a_r, arrive_r, right_end = self._wheel_ramp(right, right_target, period)
        a_l, arrive_l, left_end = self._wheel_ramp(left, left_target, period)
        first, second = sorted((arrive_r, arrive_l))
        segments = []
        if first > 0.0:
            segments.append(WheelSegment(first, *self.velocities(a_r, a_l)))
        if second > first:
            # One wheel has settled; the other still accelerates.
            rates = (0.0, a_l) if arrive_r <= first else (a_r, 0.0)
            segments.append(WheelSegment(second - first, *self.velocities(*rates)))
        if period > second:
            segments.append(WheelSegment(period - second, 0.0, 0.0))
        if right_end == right_target and left_end == left_target:
            return segments, (v_cmd, w_cmd)  # exactly, not through the wheels' rounding
        v_end, w_end = self.velocities(right_end, left_end)
        return segments, (max(v_end, 0.0), w_end)


# Gauss-Legendre rule of 3 nodes on [0, 1]. Over an interval of at most _MAX_INTERVAL the robot's heading turns by
# at most ~0.16 rad and the rule integrates its motion to ~1e-13 m.
_GL_NODES = (0.5 - math.sqrt(0.15), 0.5, 0.5 + math.sqrt(0.15))
_GL_WEIGHTS = (5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0)
_MAX_INTERVAL = 0.05  # [s]

Pose = tuple[float, float, float]
State = tuple[float, float, float, float, float]


def advance(state: State, dv: float, dw: float, duration: float) -> State:
    """Return the state (x, y, theta, v, w) after holding the accelerations (dv, dw) for ``duration`` [s].

    The velocities and the heading are exact polynomials in time; the position integrals
    x = x0 + int v cos(theta), y = y0 + int v sin(theta) are taken by Gauss-Legendre quadrature on pieces of at
    most 0.05 s, exact to ~1e-13 m per piece. `dovs_gym.kinematics.propagate` is the closed form of the same
    motion; this scalar rule is what the simulator steps with because it is several times cheaper per step (a
    period's poses take ~8 us, one `propagate` call ~20 us), and the tests hold the two together.

    Args:
        state: (x [m], y [m], theta [rad], v [m/s], w [rad/s]).
        dv: linear acceleration [m/s^2].
        dw: angular acceleration [rad/s^2].
        duration: time to advance [s], >= 0.
    """
    x, y, theta, v, w = state
    pieces = max(1, math.ceil(duration / _MAX_INTERVAL - 1e-9))
    h = duration / pieces
    half_dw = 0.5 * dw
    (n0, n1, n2), (b0, b1, b2) = _GL_NODES, _GL_WEIGHTS
    for _ in range(pieces):
        # The three nodes unrolled: this runs several times per env step.
        t0, t1, t2 = n0 * h, n1 * h, n2 * h
        a0 = theta + (w + half_dw * t0) * t0
        a1 = theta + (w + half_dw * t1) * t1
        a2 = theta + (w + half_dw * t2) * t2
        s0, s1, s2 = b0 * h * (v + dv * t0), b1 * h * (v + dv * t1), b2 * h * (v + dv * t2)
        x += s0 * math.cos(a0) + s1 * math.cos(a1) + s2 * math.cos(a2)
        y += s0 * math.sin(a0) + s1 * math.sin(a1) + s2 * math.sin(a2)
        theta += (w + half_dw * h) * h
        v += dv * h
        w += dw * h
    return x, y, theta, v, w


def poses_along(state: State, segments: list[WheelSegment], times: list[float]) -> list[Pose]:
    """Return the robot's poses (x [m], y [m], theta [rad]) at sorted ``times`` [s] along ``segments``.

    Args:
        state: (x, y, theta, v, w) at time 0 [m, m, rad, m/s, rad/s].
        segments: stretches of constant acceleration from time 0 (see `DifferentialDriveRobot.track`).
        times: sorted times in (0, total duration]; a time past the end (by rounding) gives the end pose.
    """
    poses: list[Pose] = []
    now = 0.0
    pending = iter(times)
    query = next(pending, None)
    for number, segment in enumerate(segments):
        end = now + segment.duration
        last = number == len(segments) - 1
        while query is not None and (query <= end or last):
            state = advance(state, segment.dv, segment.dw, min(query, end) - now)
            now = min(query, end)
            poses.append(state[:3])
            query = next(pending, None)
        state = advance(state, segment.dv, segment.dw, end - now)
        now = end
    return poses
