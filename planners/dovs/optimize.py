"""Section VI of the paper: the stretch times of a trajectory to the goal, optimised under every constraint.

The vector of unknowns is ``t``, the durations of the trajectory's stretches; their accelerations stay those of
the seed. The problem:

- minimise the time to the goal, ``sum(t)``,
- (1), (2): the trajectory ends at the goal, ``x_k = x_goal``, ``y_k = y_goal``;
- (3), (4): continuity: the velocities are continuous by construction (each stretch starts where the last
  ended), and the last clothoid ends with ``w = 0`` to enter the final straight line;
- (5): the differential-drive limits ``v +- w b / 2 <= v_max`` at every stretch's end (the wheel speeds are
  linear within a stretch, so the ends decide);
- (6): ``v >= 0`` at every stretch's end;
- (7): ``t >= 0``, as bounds;
- (8): the clearance to every obstacle, the polygon at its predicted place: the robot's gap is at least
  ``safety`` at sample times over the planning horizon for moving obstacles, and all along for static ones
  (more sparsely past the horizon: `clearance_times`), of the obstacles the planner passes in: those the robot
  could reach within the horizon (`planners.rollout.ObstacleSet.reachable`), so a wall farther than the robot
  drives in a horizon joins the problem as the robot nears it.

scipy's SLSQP solves it from the seed (or the previous period's solution), driven by its own loop here (`_slsqp`,
``minimize``'s numbers without its wrappers), with finite-difference gradients
computed for all unknowns in one vectorised evaluation of the trajectory family (the clearance's from the gap's
gradient, the unit vector from the nearest obstacle point, and the positions' differences).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

try:
    from scipy.optimize._slsqplib import slsqp as _slsqp_step
except ImportError:  # scipy < 1.16, whose SLSQP is Fortran behind another interface
    _slsqp_step = None

from dovs_gym.kinematics import chains_into
from dovs_gym.robot import DifferentialDriveRobot
from planners.dovs.trajectories import Stretch, Trajectory
from planners.rollout import GapQuery, ObstacleSet, clearance_times

__all__ = ["OptimizationResult", "optimize"]

FloatArray = NDArray[np.float64]

_FTOL = 1e-3  # [s] SLSQP's tolerance on the time to the goal
_STEP = 1e-6  # [s] the finite-difference step of the durations
_GAP_CAP = 1.0  # [m] gaps are capped here: an obstacle farther off constrains nothing
_STATIC_REACH = 30.0  # [s] static obstacles are checked this far along the trajectory at most
_STATIC_REACH_FACTOR = 1.5  # ... and to this multiple of the seed's duration (the optimum is near it)
# A warm start is kept when it meets the equalities to _KEEP_EQUAL [m, rad/s] and the inequalities to
# _KEEP_INEQUAL [m, m/s] (an active one holds only to rounding).
_KEEP_EQUAL = 1e-3
_KEEP_INEQUAL = 1e-6


@dataclass(frozen=True)
class OptimizationResult:
    """The optimised trajectory, and whether the solver met every constraint."""

    trajectory: Trajectory
    success: bool
    iterations: int
    message: str


class _Family:
    """Trajectories with fixed stretch accelerations and variable durations, evaluated many at a time."""

    def __init__(self, start: FloatArray, seed: Trajectory, times: FloatArray, rows: int) -> None:
        # The start and the accelerations repeated for the rows evaluated at once (no broadcasting per call).
        self.start = np.tile(start, (rows, 1))
        self.dv = np.tile([s.dv for s in seed.stretches], (rows, 1))
        self.dw = np.tile([s.dw for s in seed.stretches], (rows, 1))
        self.times = np.ascontiguousarray(times, dtype=np.float64)
        self.ends = np.empty((rows, len(seed.stretches) + 1, 5))
        self.states = np.empty((rows, len(times), 5))

    def evaluate(self, durations: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return, for each of the ``rows`` rows of ``durations`` (rows, K) [s], the start and the states at the
        stretches' ends (rows, K + 1, 5) and the states (rows, T, 5) at the sample times (clamped to each
        trajectory's end), in arrays that the next call overwrites."""
        chains_into(self.start, self.dv, self.dw, durations, self.times, self.ends, self.states)
        return self.ends, self.states


class _Constraints:
    """Section VI's constraints at durations ``x`` and at ``x + _STEP e_j`` (rows 0 and 1..k), and their
    finite-difference Jacobians, each computed once for the last ``x`` asked about (SLSQP asks for the values and
    the Jacobians of both kinds of constraint at every iterate)."""

    def __init__(
        self,
        family: _Family,
        goal: tuple[float, float],
        robot: DifferentialDriveRobot,
        horizon_samples: int,
        obstacles: tuple[ObstacleSet, ObstacleSet],
        safety: float,
    ) -> None:
        self.family = family
        self.goal = np.array([goal[0], goal[1], 0.0])
        self.robot = robot
        self.horizon_samples = horizon_samples
        moving, standing = obstacles
        times = family.times
        self.moving = GapQuery(moving, times[:horizon_samples], robot.radius, _GAP_CAP)
        self.standing = GapQuery(standing, times, robot.radius, _GAP_CAP)
        self.safety = safety
        k = family.dv.shape[1]
        self.steps = _STEP * np.eye(k)
        self.variants = np.empty((k + 1, k))  # x, then x + _STEP e_j
        self.key = b""
        self.values: tuple[FloatArray, FloatArray] = (np.zeros(0), np.zeros(0))
        self.derivatives: tuple[FloatArray, FloatArray] | None = None

    def at(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return the equalities (k + 1, 3) [m, m, rad/s] and the inequalities (k + 1, ...) [m/s, m] at x and its
        steps."""
        key = x.tobytes()
        if key != self.key:
            self.variants[0] = x
            np.add(x, self.steps, out=self.variants[1:])
            self.values = self._evaluate(self.variants)
            self.key, self.derivatives = key, None
        return self.values

    def jacobians(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return the Jacobians of the equalities and the inequalities at x, one row per constraint."""
        equal, inequal = self.at(x)
        if self.derivatives is None:
            self.derivatives = (((equal[1:] - equal[0]) / _STEP).T, ((inequal[1:] - inequal[0]) / _STEP).T)
        return self.derivatives

    def _evaluate(self, variants: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return the constraints of each row of durations ``variants`` (k + 1, k) [s]: (1)-(4) the goal and
        w = 0 at the end, (5)-(6) the wheel limits and v >= 0 at every stretch's end, (8) the clearances (row 0's
        gaps exact, the others' to first order from them: `_constraint_rows`)."""
        ends, states = self.family.evaluate(variants)
        moving = self.moving.gaps(states[:1, : self.horizon_samples, :2], with_gradient=True)
        standing = self.standing.gaps(states[:1, :, :2], with_gradient=True)
        rows, k = variants.shape
        equal = np.empty((rows, 3))
        inequal = np.empty((rows, 3 * k + self.horizon_samples + states.shape[1]))
        robot = self.robot
        _constraint_rows(
            ends, states, self.goal, robot.v_max, 0.5 * robot.wheel_base, self.safety, moving, standing, equal, inequal
        )
        return equal, inequal


@numba.njit(cache=True)
def _constraint_rows(
    ends: FloatArray,
    states: FloatArray,
    goal: FloatArray,
    v_max: float,
    half_base: float,
    safety: float,
    moving: tuple[FloatArray, FloatArray],
    standing: tuple[FloatArray, FloatArray],
    equal: FloatArray,
    inequal: FloatArray,
) -> None:
    """Fill ``equal`` (M, 3) and ``inequal`` (M, 3 K + T_h + T) with the constraints of the M trajectories whose
    stretches end in ``ends`` (M, K + 1, 5) and which pass ``states`` (M, T, 5) at the sample times: the end's x, y
    and w less ``goal`` [m, m, rad/s]; ``v_max - v - w b / 2``, ``v_max - v + w b / 2`` and ``v`` at every
    stretch's end [m/s]; the gaps less ``safety`` [m] at the first T_h samples to the ``moving`` obstacles and at
    all T to the ``standing`` ones. Each is a (gaps (1, T'), gradients (1, T', 2)) pair of row 0's positions
    (`GapQuery`): the other rows' gaps are row 0's moved along the gradient by their positions' differences (what
    the finite differences make of them, at a ninth of the distance queries)."""
    k = ends.shape[1] - 1
    for m in range(ends.shape[0]):
        for c, axis in enumerate((0, 1, 4)):
            equal[m, c] = ends[m, k, axis] - goal[c]
        for i in range(k):
            v, w = ends[m, i + 1, 3], ends[m, i + 1, 4]
            inequal[m, i] = v_max - v - w * half_base
            inequal[m, k + i] = v_max - v + w * half_base
            inequal[m, 2 * k + i] = v
        column = 3 * k
        for gaps, gradients in (moving, standing):
            for t in range(gaps.shape[1]):
                step = gradients[0, t, 0] * (states[m, t, 0] - states[0, t, 0]) + gradients[0, t, 1] * (
                    states[m, t, 1] - states[0, t, 1]
                )
                inequal[m, column] = gaps[0, t] + step - safety
                column += 1


def optimize(
    seed: Trajectory,
    goal: tuple[float, float],
    obstacles: ObstacleSet,
    robot: DifferentialDriveRobot,
    horizon: float,
    safety: float,
    warm_start: FloatArray | None = None,
    max_iterations: int = 8,
    sample_period: float = 0.1,
) -> OptimizationResult:
    """Return the trajectory of the seed's kinds whose stretch times minimise the time to ``goal``.

    Args:
        seed: the seed trajectory (S1, ending with a clothoid to w = 0 and a straight line).
        goal: the goal in the robot frame [m].
        obstacles: the obstacles now, moving at their observed velocities.
        robot: the robot's limits.
        horizon: the clearance is required up to this time [s].
        safety: the least gap to an obstacle [m].
        warm_start: durations to start from instead of the seed's (the previous period's solution) [s].
        max_iterations: SLSQP's iteration limit (a feasible iterate short of convergence is still a result, and
            the next period, warm-started from it, goes on).
        sample_period: the clearance's sample spacing within the horizon [s] (`clearance_times`).
    """
    start = seed.start_states[0]
    # Moving obstacles count over the horizon; static ones, whose prediction never goes stale, all the way.
    moving, standing = obstacles.moving_and_static
    reach = max(horizon, min(_STATIC_REACH_FACTOR * seed.total_duration, _STATIC_REACH)) if len(standing) else horizon
    times = clearance_times(reach, horizon, sample_period)
    horizon_samples = int(np.count_nonzero(times <= horizon + 1e-9))  # the times ascend: the horizon's come first
    k = len(seed.stretches)
    family = _Family(start, seed, times, rows=k + 1)
    x0 = np.array([s.duration for s in seed.stretches]) if warm_start is None else np.maximum(warm_start, 0.0)
    constraints = _Constraints(family, goal, robot, horizon_samples, (moving, standing), safety)
    # An equality that no duration moves and that already holds (y and w on a straight seed) is dropped: SLSQP
    # takes a row of zeros for a dependent constraint.
    equal0, inequal0 = constraints.at(x0)
    if warm_start is not None and np.abs(equal0[0]).max() < _KEEP_EQUAL and inequal0[0].min() > -_KEEP_INEQUAL:
        # The last period's optimum, one period on, still reaches the goal and meets every constraint: the obstacles
        # moved as predicted, so it is still the optimum and is kept without iterating.
        return OptimizationResult(_trajectory(seed, x0), True, 0, "warm start kept")
    live = (np.abs(constraints.jacobians(x0)[0]).max(axis=1) > 1e-9) | (np.abs(equal0[0]) > 1e-9)

    def values(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        equal, inequal = constraints.at(x)
        return equal[0][live], inequal[0]

    def jacobians(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        equal, inequal = constraints.jacobians(x)
        return equal[live], inequal

    x, iterations, message = _slsqp(x0, values, jacobians, max_iterations)
    durations = np.maximum(x, 0.0)
    equal, inequal = constraints.at(durations)
    feasible = bool(np.abs(equal[0]).max() < 0.05 and inequal[0].min() > -1e-3)
    return OptimizationResult(_trajectory(seed, durations), feasible, iterations, message)


_EXIT_MESSAGES = {
    0: "Optimization terminated successfully",
    2: "More equality constraints than independent variables",
    3: "More than 3*n iterations in LSQ subproblem",
    4: "Inequality constraints incompatible",
    5: "Singular matrix E in LSQ subproblem",
    6: "Singular matrix C in LSQ subproblem",
    7: "Rank-deficient equality constraint subproblem HFTI",
    8: "Positive directional derivative for linesearch",
    9: "Iteration limit reached",
}


def _slsqp(
    x0: FloatArray,
    values: Callable[[FloatArray], tuple[FloatArray, FloatArray]],
    jacobians: Callable[[FloatArray], tuple[FloatArray, FloatArray]],
    max_iterations: int,
) -> tuple[FloatArray, int, str]:
    """Return SLSQP's durations [s], iterations and exit message for ``min sum(t)`` subject to ``t >= 0`` and to
    the equalities and inequalities that ``values(t)`` returns (``jacobians(t)``: their Jacobians).

    The steps of ``scipy.optimize.minimize(method="SLSQP", bounds=[(0, None)] * k, options={"ftol": 1e-3})``,
    the same numbers, without its wrapping of the objective and constraints (about a millisecond a decision):
    scipy's own solver (``scipy.optimize._slsqplib``, scipy >= 1.16) driven by its reverse-communication loop.
    Where scipy has no such solver, `minimize` itself."""
    k = len(x0)
    if _slsqp_step is None:
        result = minimize(
            lambda x: float(np.sum(x)),
            x0,
            jac=lambda x: np.ones(k),
            method="SLSQP",
            bounds=[(0.0, None)] * k,
            constraints=[
                {"type": "eq", "fun": lambda x: values(x)[0], "jac": lambda x: jacobians(x)[0]},
                {"type": "ineq", "fun": lambda x: values(x)[1], "jac": lambda x: jacobians(x)[1]},
            ],
            options={"maxiter": max_iterations, "ftol": _FTOL},
        )
        return result.x, int(result.nit), str(result.message)
    x = np.clip(x0.astype(np.float64), 0.0, np.inf)
    equal, inequal = values(x)
    meq, m = len(equal), len(equal) + len(inequal)
    state: dict[str, float | int] = {
        **dict.fromkeys(("alpha", "f0", "gs", "h1", "h2", "h3", "h4", "t", "t0"), 0.0),
        **dict.fromkeys(("exact", "inconsistent", "reset", "iter", "line", "mode"), 0),
        "acc": _FTOL,
        "tol": 10.0 * _FTOL,
        "itermax": max_iterations,
        "m": m,
        "meq": meq,
        "n": k,
    }
    # The solver's workspace, sized as minimize sizes it (its subproblems' worst case).
    size = k * (k + 1) // 2 + 3 * m * k - (m + 5 * k + 7) * meq + 9 * m + 8 * k * k + 35 * k + meq * meq + 28
    buffer = np.zeros(max(size + (2 * k * (k + 1) if m == meq else 0), 1))
    indices = np.zeros(max(m + 2 * k + 2, 1), dtype=np.int32)
    multipliers = np.zeros(max(1, m + 2 * k + 2))
    normals = np.zeros((max(1, m), k), order="F")
    levels = np.zeros(max(1, m))
    lower, upper = np.zeros(k), np.full(k, np.nan)
    objective, gradient = float(np.sum(x)), np.ones(k)
    levels[:meq], levels[meq:m] = equal, inequal
    normals[:meq], normals[meq:m] = jacobians(x)
    while True:
        _slsqp_step(state, objective, gradient, normals, levels, x, multipliers, lower, upper, buffer, indices)
        if state["mode"] == 1:  # the objective and the constraints wanted at the new x
            objective = float(np.sum(x))
            levels[:meq], levels[meq:m] = values(x)
        if state["mode"] == -1:  # ... and their gradients
            gradient = np.ones(k)
            normals[:meq], normals[meq:m] = jacobians(x)
        if abs(state["mode"]) != 1:
            return x, int(state["iter"]), _EXIT_MESSAGES[int(state["mode"])]


def _trajectory(seed: Trajectory, durations: FloatArray) -> Trajectory:
    """Return the trajectory of the seed's start and stretches with the given durations [s]."""
    stretches = [Stretch(s.kind, s.dv, s.dw, float(t)) for s, t in zip(seed.stretches, durations, strict=True)]
    return Trajectory(seed.start_states[0], stretches)
