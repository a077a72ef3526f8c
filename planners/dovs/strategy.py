"""Section V of the paper: the goal mapped into velocity space, and the choice of situation S1 or S2.

A circular path through the robot tangent to its heading, of radius R, is the ray ``v = R w`` of the (w, v)
plane; we index rays by their angle ``alpha = atan2(v, w)`` in [0, pi] (pi / 2 the straight line, 0 and pi
turning on the spot to the left (w > 0) and to the right), as the model does (`planners.velocity_space`).

- `goal_map`: R_goal, the circle through the robot and the (sub)goal.
- `detect_obj`: S1 when the upper velocities of the rays near R_goal are free (the robot can pass before the
  obstacles), S2 when they are not (it slows down and lets them pass).
- `upper_velocities` / `new_goal`: the candidate targets of each situation: for S1 the highest free velocity
  of each ray (V3), for S2 the fastest velocity under the obstacles' DOV on each ray (R_new-goal and its V4),
  nearest to R_goal first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from planners.dovs.model import DOVS

__all__ = [
    "Situation",
    "Target",
    "detect_obj",
    "goal_map",
    "new_goal",
    "upper_velocities",
]

FloatArray = NDArray[np.float64]


class Situation(IntEnum):
    """The paper's two situations."""

    S1 = 1
    """Upper velocities free: pass before the obstacles."""
    S2 = 2
    """Upper velocities not free: slow down and let them pass."""


@dataclass(frozen=True)
class Target:
    """A velocity to drive toward, on a circle of the model.

    Attributes:
        alpha: the ray's angle in the (w, v) plane [rad].
        kappa: the circle's curvature w / v, positive turning left [1/m].
        v: the target's linear velocity [m/s]; its angular velocity is ``kappa * v``.
        upper: whether it is its ray's highest admissible velocity (S1's V3) or one under the DOV (S2's).
    """

    alpha: float
    kappa: float
    v: float
    upper: bool

    @property
    def w(self) -> float:
        """The target's angular velocity [rad/s]."""
        return self.kappa * self.v


def goal_map(goal: tuple[float, float]) -> float:
    """Return R_goal [m]: the radius of the circle through the robot, tangent to its heading, through ``goal``.

    ``R = (x^2 + y^2) / (2 y)`` for the goal at (x, y) in the robot frame: positive turning left, inf straight
    ahead (or straight behind, where no such circle reaches the goal before a full turn).
    """
    x, y = goal
    if y == 0.0:
        return math.inf
    return (x * x + y * y) / (2.0 * y)


def _rays_nearest(dovs: DOVS, alpha_goal: float) -> NDArray[np.int_]:
    """Return the model's rays sorted by their angle's distance from ``alpha_goal``, nearest first."""
    return np.argsort(np.abs(dovs.alpha - alpha_goal), kind="stable")


def _forbidden(dovs: DOVS) -> dict[int, list[tuple[float, float]]]:
    """Return, for each ray with any, its merged forbidden speed intervals [m/s] within the admissible set."""
    ray, lo, hi = dovs.union()
    intervals: dict[int, list[tuple[float, float]]] = {}
    for r, a, b in zip(ray.tolist(), lo.tolist(), hi.tolist(), strict=True):
        intervals.setdefault(r, []).append((a, b))
    return intervals


def upper_velocities(dovs: DOVS, alpha_goal: float, tolerance: float = 1e-6) -> list[Target]:
    """Return the S1 candidates: on each ray whose highest admissible velocity is free, that velocity (V3),
    nearest to R_goal first.

    Args:
        dovs: the model.
        alpha_goal: the angle of R_goal's ray [rad].
        tolerance: a forbidden interval ending this close below the top still blocks it [m/s].
    """
    forbidden = _forbidden(dovs)
    targets = []
    for r in _rays_nearest(dovs, alpha_goal).tolist():
        top = float(dovs.v_adm[r])
        if top <= 0.0 or any(hi >= top - tolerance for _, hi in forbidden.get(r, [])):
            continue
        targets.append(Target(float(dovs.alpha[r]), float(dovs.kappa[r]), top, upper=True))
    return targets


def new_goal(dovs: DOVS, alpha_goal: float, static: frozenset[int] = frozenset(), slack: float = 0.05) -> list[Target]:
    """Return the S2 candidates (R_new-goal): on each ray blocked below its top, the fastest speed of each free gap
    that a moving obstacle's DOV bounds from above, nearest to R_goal first.

    The lowest gap lets every obstacle on the ray pass first (the paper's "reduce the velocity to V2"); each gap
    above it passes behind the obstacles below it and before those above. A gap that a static obstacle bounds
    gives none: waiting lets a moving obstacle pass, but never a static one (creeping toward it only slows down
    as it nears), and a static obstacle forbids every faster speed.

    Args:
        dovs: the model.
        alpha_goal: the angle of R_goal's ray [rad].
        static: the observation slots of the static obstacles.
        slack: the candidate stays this far inside its gap, from the forbidden speeds on either side [m/s].
    """
    static_floor: dict[int, float] = {}
    for r, v1, slot in zip(dovs.ray.tolist(), dovs.v1.tolist(), dovs.obstacle.tolist(), strict=True):
        if slot in static:
            static_floor[r] = min(v1, static_floor.get(r, math.inf))
    forbidden = _forbidden(dovs)
    targets = []
    for r in _rays_nearest(dovs, alpha_goal).tolist():
        floor = -slack  # the first gap starts at v = 0
        for lo, hi in forbidden.get(r, []):
            if lo >= static_floor.get(r, math.inf) - 1e-9:
                break
            speed = lo - slack
            if speed > max(floor + slack, 0.0):
                targets.append(Target(float(dovs.alpha[r]), float(dovs.kappa[r]), speed, upper=False))
            floor = hi
    return targets


def detect_obj(upper: list[Target], alpha_goal: float, spread: float = math.radians(20.0)) -> Situation:
    """Return S1 if some ray within ``spread`` [rad] of R_goal's is free up to its highest admissible velocity
    (among ``upper``, the model's `upper_velocities`), S2 otherwise."""
    return Situation.S1 if any(abs(t.alpha - alpha_goal) <= spread for t in upper) else Situation.S2
