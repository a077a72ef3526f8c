"""generate_traj: the seed trajectory of Section V, from the current velocity to a target of the model.

The stretches are driven at the robot's extreme accelerations (the paper's extremal controls, Section III):

- ACl, anti-clothoid: both wheels at -a (or +a): ``dv = -+a_v``, ``dw = 0``.
- Cl, clothoid: the wheels in opposite directions: ``dv = 0``, ``dw = +-a_w``.
- C_ac, arc with accelerations along the target's circle of curvature kappa: ``dw = kappa dv``, with the faster
  wheel at ``a``: ``dv = +-a / (1 + |kappa| b / 2)``.
- C_un, the uniform arc at the target velocity; S, the straight line.

S1 (pass before the obstacles): Cl-C_ac-C_un-Cl-S, the last clothoid straightening out (w = 0) onto the line
through the goal, C_un's and S's durations solved so that the line passes through it. S2 (let them pass):
ACl-Cl-C_ac-C_un, slowing down first and holding a velocity under the obstacles' DOV.

A target held to the horizon is followed by S1 resumed from where the hold ends (the paper: "after the object
passes, the situation S1 is resumed"): Cl-C_ac-C_un-Cl-S on the circle through the goal from there. That is how
an S2 seed, or an S1 seed whose circle turns away from the goal, reaches it: the optimiser can then shorten the
hold to what the obstacles need, and seeds of both situations compare by their time to the goal.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from dovs_gym.kinematics import propagate_scalar
from dovs_gym.robot import DifferentialDriveRobot
from planners.dovs.strategy import Situation, Target
from planners.dovs.trajectories import Stretch, StretchKind, Trajectory
from planners.velocity_space import admissible_acceleration, admissible_speed, alpha_of_curvature

__all__ = ["Seed", "generate_traj", "reaches_goal"]

State = tuple[float, float, float, float, float]

_RESUME_TIGHTER = 1.25  # S1 resumes on a circle this many times as curved as R_goal
_RESUME_TURN = 1.0  # [1/m] the curvature of the tight turn that S1 may resume on, toward the goal's side
_LONGEST_ARC = 30.0  # [s] the longest uniform arc a seed holds before straightening out to the goal


def _clothoid(w_from: float, w_to: float, robot: DifferentialDriveRobot) -> Stretch:
    """Return the clothoid that takes w from ``w_from`` to ``w_to`` [rad/s] at constant v."""
    return Stretch(StretchKind.CLOTHOID, 0.0, math.copysign(robot.a_w, w_to - w_from), abs(w_to - w_from) / robot.a_w)


def _anti_clothoid(v_from: float, v_to: float, robot: DifferentialDriveRobot) -> Stretch:
    """Return the anti-clothoid that takes v from ``v_from`` to ``v_to`` [m/s] at constant w."""
    return Stretch(
        StretchKind.ANTI_CLOTHOID, math.copysign(robot.a_v, v_to - v_from), 0.0, abs(v_to - v_from) / robot.a_v
    )


def _along_circle(v_from: float, v_to: float, kappa: float, robot: DifferentialDriveRobot) -> Stretch:
    """Return the arc with accelerations that takes v from ``v_from`` to ``v_to`` [m/s] keeping w = kappa v."""
    rate = admissible_acceleration(kappa, robot)
    dv = math.copysign(rate, v_to - v_from)
    return Stretch(StretchKind.ARC_ACCELERATED, dv, kappa * dv, abs(v_to - v_from) / rate)


def _approach(state: State, target: Target, situation: Situation, robot: DifferentialDriveRobot) -> list[Stretch]:
    """Return the stretches from the current velocity onto the target's circle and up (or down) to the target.

    In S2 the robot first slows to the target's speed (ACl); in S1 only if it is too fast for the target's
    circle. Then a clothoid onto the circle and the arc with accelerations along it.
    """
    v0, w0 = state[3], state[4]
    entry = min(v0, admissible_speed(target.kappa, robot))
    if situation is Situation.S2:
        entry = min(entry, target.v)
    stretches = [
        _anti_clothoid(v0, entry, robot),
        _clothoid(w0, target.kappa * entry, robot),
        _along_circle(entry, target.v, target.kappa, robot),
    ]
    # A stretch of no length has no direction to optimise from: leave it out.
    return [stretch for stretch in stretches if stretch.duration > 0.0]


def _aim_at_goal(
    arc_start: State, goal: tuple[float, float], robot: DifferentialDriveRobot
) -> tuple[float, float] | None:
    """Return the durations [s] of C_un and S after which the trajectory (C_un, Cl to w = 0, S) reaches the goal,
    or None if no line out of the circle passes through it.

    The straightening clothoid has a fixed shape, so holding C_un for tau turns the line it ends on about the
    circle's centre c by phi = w3 tau. With the line's point q and direction u at tau = 0, the goal g is on the
    turned line when ``cross(u, R(-phi) (g - c) - (q - c)) = 0``, that is ``r sin(gamma - phi - heading) = m``
    with ``g - c = r e^{i gamma}``, ``m = cross(u, q - c)`` and ``heading`` u's angle: two solutions
    ``psi = gamma - phi - heading`` per turn, of which the first ahead of the line's point (``r cos(psi) >
    u . (q - c)``) within one turn and ``_LONGEST_ARC`` wins. Each solution is checked on the line recomputed from
    the arc's end (the centre is far away on a slight turn, and the closed form loses digits there).
    """
    x3, y3, theta3, v3, w3 = arc_start
    if v3 <= 0.0:
        return None
    turn = _clothoid(w3, 0.0, robot)
    # The straightening clothoid's displacement in its own start frame.
    dx, dy, dtheta, *_ = propagate_scalar(0.0, 0.0, 0.0, v3, w3, 0.0, turn.dw, turn.duration)
    c3, s3 = math.cos(theta3), math.sin(theta3)
    qx, qy = x3 + c3 * dx - s3 * dy, y3 + s3 * dx + c3 * dy
    heading = theta3 + dtheta
    ux, uy = math.cos(heading), math.sin(heading)
    if not w3:  # a straight C_un: the line does not turn
        gx, gy = goal[0] - qx, goal[1] - qy
        ahead = ux * gx + uy * gy
        return (0.0, ahead / v3) if abs(ux * gy - uy * gx) < 1e-3 and ahead >= 0.0 else None
    radius = v3 / w3  # signed: the centre is on the left for w3 > 0
    cx, cy = x3 - s3 * radius, y3 + c3 * radius
    gx, gy = goal[0] - cx, goal[1] - cy
    r = math.hypot(gx, gy)
    m = ux * (qy - cy) - uy * (qx - cx)
    if abs(m) > r:
        return None
    base = math.asin(m / r)
    gamma = math.atan2(gy, gx)
    best: tuple[float, float] | None = None
    for psi in (base, math.pi - base):
        tau = math.remainder(gamma - heading - psi, 2.0 * math.pi)
        tau = (tau if w3 > 0.0 else -tau) % (2.0 * math.pi) / abs(w3)
        if tau > _LONGEST_ARC or (best is not None and tau >= best[0]):
            continue
        # The line after holding tau, from the arc's end (not the centre, which is far for a slight turn): it
        # must pass through the goal ahead, else the solution lost itself to rounding.
        phi = w3 * tau
        along_arc, aside = v3 * math.sin(phi) / w3, 2.0 * v3 * math.sin(0.5 * phi) ** 2 / w3
        turn_c, turn_s = math.cos(theta3 + phi), math.sin(theta3 + phi)
        lx = x3 + c3 * along_arc - s3 * aside + turn_c * dx - turn_s * dy
        ly = y3 + s3 * along_arc + c3 * aside + turn_s * dx + turn_c * dy
        vx, vy = math.cos(heading + phi), math.sin(heading + phi)
        to_goal_x, to_goal_y = goal[0] - lx, goal[1] - ly
        ahead = vx * to_goal_x + vy * to_goal_y
        if ahead > 0.0 and abs(vx * to_goal_y - vy * to_goal_x) < 1e-3:
            best = (tau, ahead / v3)
    return best


def reaches_goal(trajectory: Trajectory) -> bool:
    """Return whether a trajectory of this module ends on the straight line through the goal (S), as S1's do."""
    return bool(trajectory.stretches) and trajectory.stretches[-1].kind is StretchKind.STRAIGHT


@dataclass(frozen=True)
class Seed:
    """A seed trajectory and how much of it the plan commits to.

    Attributes:
        trajectory: the seed, in the robot frame.
        committed: the seed's first this many seconds are the plan: all of it for a seed straight to the goal
            (S1 on the target's own circle), the hold to the horizon for one that resumes S1 after it (the rest
            is the way to the goal as seen now) [s].
    """

    trajectory: Trajectory
    committed: float

    @property
    def reaches_goal(self) -> bool:
        """Whether the seed ends on the straight line through the goal."""
        return reaches_goal(self.trajectory)

    def held(self) -> Seed | None:
        """Return the seed cut to what it commits to (the target held, without the way to the goal after it), or
        None for a seed that commits to all of itself."""
        ends = np.cumsum([stretch.duration for stretch in self.trajectory.stretches])
        count = int(np.searchsorted(ends, self.committed + 1e-9, side="right"))
        if count == len(ends):
            return None
        return Seed(Trajectory(self.trajectory.start_states[0], self.trajectory.stretches[:count]), self.committed)


def generate_traj(
    state: State,
    target: Target,
    situation: Situation,
    goal: tuple[float, float],
    robot: DifferentialDriveRobot,
    holds: Sequence[float],
) -> Iterator[Seed]:
    """Yield the seed trajectories from ``state`` to ``target`` in ``situation``, in the robot frame, one at a
    time (the caller stops at the first that suits it).

    S1: Cl-C_ac-C_un-Cl-S through the goal on the target's circle, when a line out of it passes through the goal.
    Else, in S1 and S2 (ACl-Cl-C_ac-C_un), for each hold in increasing order: the target held until then and S1
    resumed from there. Where S1 resumed finds no line through the goal, the seed ends with the hold. Holds no
    longer than the approach are left out (if every one is, the approach is the hold).

    Args:
        state: (x, y, theta, v, w) now [m, m, rad, m/s, rad/s] (the robot frame: x = y = theta = 0).
        target: the velocity to reach and its circle.
        situation: S1 or S2.
        goal: the goal in the robot frame [m].
        robot: the robot's limits.
        holds: the times the target is held before S1 resumes [s] (the planner's horizon among them).
    """
    approach = Trajectory(state, _approach(state, target, situation, robot))
    if situation is Situation.S1 and (direct := _to_goal(approach, goal, robot)) is not None:
        yield Seed(direct, direct.total_duration)
        return
    soonest = approach.total_duration
    for hold in sorted(h for h in holds if h > soonest) or [soonest]:
        held = approach.extended([Stretch(StretchKind.ARC_UNIFORM, 0.0, 0.0, hold - soonest)])
        yield Seed(_resume(held, goal, robot) or held, held.total_duration)


def _to_goal(trajectory: Trajectory, goal: tuple[float, float], robot: DifferentialDriveRobot) -> Trajectory | None:
    """Return ``trajectory`` (ending on a circle) followed by C_un, Cl to w = 0 and S through the goal, or None
    when no line out of its circle passes through the goal."""
    aim = _aim_at_goal(trajectory.end_state, goal, robot)
    if aim is None:
        return None
    hold, straight = aim
    return trajectory.extended(
        [
            Stretch(StretchKind.ARC_UNIFORM, 0.0, 0.0, hold),
            _clothoid(trajectory.end_state[4], 0.0, robot),
            Stretch(StretchKind.STRAIGHT, 0.0, 0.0, straight),
        ]
    )


def _resume(trajectory: Trajectory, goal: tuple[float, float], robot: DifferentialDriveRobot) -> Trajectory | None:
    """Return ``trajectory`` followed by S1 from its end toward the goal, or None if no line reaches it.

    S1 resumes at the highest admissible speed on a circle a little tighter than R_goal from there
    (``_RESUME_TIGHTER`` times its curvature: the approach onto R_goal itself would leave the goal inside the arc
    as often as outside, and no line out of an arc reaches a point inside it), or, when the goal is behind or
    that fails, on a tight turn toward the goal's side (curvature ``_RESUME_TURN``).
    """
    x, y, theta, _, _ = trajectory.end_state
    c, s = math.cos(theta), math.sin(theta)
    ahead, left = c * (goal[0] - x) + s * (goal[1] - y), -s * (goal[0] - x) + c * (goal[1] - y)
    kappas = [math.copysign(_RESUME_TURN, left)]
    if ahead > 0.0:
        kappas.insert(0, _RESUME_TIGHTER * 2.0 * left / (ahead * ahead + left * left))  # 1 / R_goal, tighter
    for kappa in kappas:
        target = Target(alpha_of_curvature(kappa), kappa, admissible_speed(kappa, robot), upper=True)
        approach = trajectory.extended(_approach(trajectory.end_state, target, Situation.S1, robot))
        resumed = _to_goal(approach, goal, robot)
        if resumed is not None:
            return resumed
    return None
