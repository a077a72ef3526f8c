"""The compound trajectories of Section V-C: sequences of stretches of constant accelerations.

Each stretch holds a linear acceleration ``dv`` [m/s^2] and an angular acceleration ``dw`` [rad/s^2] for a
duration [s]; the paper names its kinds by what they hold (Appendix B-D):

==========  ====================================  =============
kind        name                                  accelerations
==========  ====================================  =============
``Cl``      clothoid                              ``dv = 0``
``ACl``     anti-clothoid                         ``dw = 0``
``C_ac``    arc of circle with accelerations      any
``C_un``    uniform arc (at constant velocity)    ``dv = dw = 0``
``S``       straight line (entered with w = 0)    ``dv = dw = 0``
==========  ====================================  =============

Situation S1 chains Cl-C_ac-C_un-Cl-S, S2 ACl-Cl-C_ac-C_un. The velocities are continuous across stretches, so
the curvature ``w / v`` is too. The motion along each stretch is the closed form `propagate` (re-exported here
from `dovs_gym.kinematics`, where the planners' rollouts use it too; the simulator integrates the same motion
by quadrature, `dovs_gym.robot.advance`, several times cheaper per step, and the tests hold the two together).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dovs_gym.kinematics import chain_ends, evaluate_table, propagate

__all__ = ["Stretch", "StretchKind", "Trajectory", "propagate"]

FloatArray = NDArray[np.float64]
State = tuple[float, float, float, float, float]
StateArrays = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


class StretchKind(StrEnum):
    """The paper's kinds of stretch."""

    CLOTHOID = "Cl"
    ANTI_CLOTHOID = "ACl"
    ARC_ACCELERATED = "C_ac"
    ARC_UNIFORM = "C_un"
    STRAIGHT = "S"


# The accelerations each kind holds at zero: (dv, dw).
_HELD_AT_ZERO = {
    StretchKind.CLOTHOID: (True, False),
    StretchKind.ANTI_CLOTHOID: (False, True),
    StretchKind.ARC_ACCELERATED: (False, False),
    StretchKind.ARC_UNIFORM: (True, True),
    StretchKind.STRAIGHT: (True, True),
}


@dataclass(frozen=True)
class Stretch:
    """A stretch of a trajectory along which the accelerations are constant.

    Args:
        kind: the paper's kind (Cl, ACl, C_ac, C_un, S); it must agree with the accelerations, see the table
            of the module's docstring.
        dv: linear acceleration [m/s^2].
        dw: angular acceleration [rad/s^2].
        duration: length of the stretch [s], >= 0.
    """

    kind: StretchKind
    dv: float
    dw: float
    duration: float

    def __post_init__(self) -> None:
        if not isinstance(self.kind, StretchKind):
            raise ValueError(f"Stretch.kind must be a StretchKind, got {self.kind!r}")
        # One sum is finite when all three are (a planner builds dozens of stretches a period); else find which.
        if not math.isfinite(self.dv + self.dw + self.duration):
            for name in ("dv", "dw", "duration"):
                if not math.isfinite(getattr(self, name)):
                    raise ValueError(f"Stretch.{name} must be finite, got {getattr(self, name)!r}")
        if self.duration < 0.0:
            raise ValueError(f"Stretch.duration must be >= 0 [s], got {self.duration!r}")
        no_dv, no_dw = _HELD_AT_ZERO[self.kind]
        if (no_dv and self.dv != 0.0) or (no_dw and self.dw != 0.0):
            needs = " and ".join(name + " = 0" for name, held in (("dv", no_dv), ("dw", no_dw)) if held)
            raise ValueError(f"a {self.kind.value} stretch needs {needs}, got dv={self.dv!r}, dw={self.dw!r}")


class Trajectory:
    """A compound trajectory: an initial state and the stretches driven from it, one after another.

    The state at the start of each stretch is the end of the one before, by `propagate_chain` (its compiled
    shortcut `chain_ends`). `evaluate` and `curvature` take any array of times [s] and are vectorised over it:
    `propagate` from the start of the stretch each time falls in (compiled, `evaluate_table`, for `evaluate`).

    Args:
        start: the initial state (x [m], y [m], theta [rad], v [m/s], w [rad/s]).
        stretches: the stretches, in order; may be empty (the trajectory stays at ``start``).
    """

    def __init__(self, start: Sequence[float], stretches: Sequence[Stretch]) -> None:
        initial = np.array(start, dtype=np.float64)
        if initial.shape != (5,) or not all(map(math.isfinite, initial.tolist())):
            raise ValueError(f"Trajectory start must be 5 finite numbers (x, y, theta, v, w), got {start!r}")
        if not all(isinstance(stretch, Stretch) for stretch in stretches):
            raise ValueError("Trajectory stretches must all be Stretch instances")
        states = np.empty((len(stretches) + 1, 5))
        states[0] = initial
        self._set(tuple(stretches), _parameters(stretches), states, 0)

    def _set(self, stretches: tuple[Stretch, ...], parameters: FloatArray, states: FloatArray, known: int) -> None:
        """Fill in the states after the first ``known + 1`` rows of ``states`` by `chain_ends`, from the
        stretches' ``parameters`` (their durations, dv and dw, shape (3, K))."""
        self._stretches = stretches
        self._parameters = parameters
        durations, dv, dw = parameters
        if known < len(stretches):
            states[known + 1 :] = chain_ends(states[known], dv[known:], dw[known:], durations[known:])[1:]
        self._states = states
        self._start_times = np.empty(len(stretches) + 1)
        self._start_times[0] = 0.0
        np.add.accumulate(durations, out=self._start_times[1:])  # np.cumsum's sums, without its wrapper
        self._table: FloatArray | None = None

    def _lookup_table(self) -> FloatArray:
        """Return what `evaluate` looks up, one column per stretch: its start time, start state, dv and dw; a last
        column holds the end state, so that the end time gives it exactly (built on the first evaluation: the
        pieces a seed is built from never are)."""
        if self._table is None:
            self._table = np.zeros((8, len(self._stretches) + 1))
            self._table[0] = self._start_times
            self._table[1:6] = self._states.T
            self._table[6:, :-1] = self._parameters[1:]
        return self._table

    def extended(self, stretches: Sequence[Stretch]) -> Trajectory:
        """Return this trajectory followed by ``stretches`` (its own states are not computed again)."""
        if not all(isinstance(stretch, Stretch) for stretch in stretches):
            raise ValueError("Trajectory stretches must all be Stretch instances")
        longer = Trajectory.__new__(Trajectory)
        states = np.empty((len(self._stretches) + len(stretches) + 1, 5))
        states[: len(self._states)] = self._states
        parameters = np.concatenate([self._parameters, _parameters(stretches)], axis=1)
        longer._set((*self._stretches, *stretches), parameters, states, len(self._stretches))
        return longer

    @property
    def stretches(self) -> tuple[Stretch, ...]:
        """The stretches, in order."""
        return self._stretches

    @property
    def total_duration(self) -> float:
        """The sum of the stretches' durations [s]."""
        return float(self._start_times[-1])

    @property
    def start_times(self) -> FloatArray:
        """The time at which each stretch starts, then the end time, shape (len(stretches) + 1,) [s]."""
        return self._start_times.copy()

    @property
    def start_states(self) -> FloatArray:
        """The state (x, y, theta, v, w) at the start of each stretch, then the end state, shape
        (len(stretches) + 1, 5) [m, m, rad, m/s, rad/s]."""
        return self._states.copy()

    @property
    def end_state(self) -> State:
        """The state (x [m], y [m], theta [rad], v [m/s], w [rad/s]) at the end of the last stretch."""
        x, y, theta, v, w = self._states[-1].tolist()
        return x, y, theta, v, w

    def evaluate(self, t: ArrayLike) -> StateArrays:
        """Return the state (x, y, theta, v, w) [m, m, rad, m/s, rad/s] at times ``t`` [s], each of the
        shape of ``t``; times are clamped into [0, total_duration].

        At a boundary between two stretches the state is the next stretch's start state.
        """
        times = np.asarray(t, dtype=np.float64)
        x, y, theta, v, w = evaluate_table(self._lookup_table(), times.reshape(-1))
        return (
            x.reshape(times.shape),
            y.reshape(times.shape),
            theta.reshape(times.shape),
            v.reshape(times.shape),
            w.reshape(times.shape),
        )

    def positions(self, times: FloatArray) -> FloatArray:
        """Return the positions (x, y) [m] at ``times`` (T,) [s], shape (T, 2), clamped as in `evaluate`."""
        return np.ascontiguousarray(evaluate_table(self._lookup_table(), np.asarray(times, dtype=np.float64))[:2].T)

    def curvature(self, t: ArrayLike) -> FloatArray:
        """Return the curvature w / v [1/m] at times ``t`` [s] (clamped as in `evaluate`).

        Where v = 0 it is the limit along the stretch: +-inf turning on the spot (w != 0), dw / dv starting
        from rest, and 0 standing still.
        """
        _, _, _, v, w = self.evaluate(t)
        times = np.clip(np.asarray(t, dtype=np.float64), 0.0, self._start_times[-1])
        # The accelerations of the stretch each time falls in (the end's column holds none).
        dv, dw = self._lookup_table()[6:, np.searchsorted(self._start_times, times, side="right") - 1]
        moving = v != 0.0
        return np.select(
            [moving, w != 0.0, dv != 0.0, dw != 0.0],
            [
                w / np.where(moving, v, 1.0),
                np.copysign(np.inf, w),
                dw / np.where(dv != 0.0, dv, 1.0),
                np.copysign(np.inf, dw),
            ],
            default=0.0,
        )


def _parameters(stretches: Sequence[Stretch]) -> FloatArray:
    """Return the stretches' durations [s], dv [m/s^2] and dw [rad/s^2], shape (3, K)."""
    return np.array(
        [[s.duration for s in stretches], [s.dv for s in stretches], [s.dw for s in stretches]], dtype=np.float64
    ).reshape(3, len(stretches))
