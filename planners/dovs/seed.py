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
"""

from __future__ import annotations

import math

import numpy as np

from dovs_gym.robot import DifferentialDriveRobot
from planners.dovs.strategy import Situation, Target, admissible_speed
from planners.dovs.trajectories import Stretch, StretchKind, Trajectory, propagate

__all__ = ["generate_traj"]

State = tuple[float, float, float, float, float]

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
    rate = robot.wheel_accel_max / (1.0 + abs(kappa) * 0.5 * robot.wheel_base)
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

    Along C_un the robot's heading turns; the straightening clothoid that follows has a fixed shape, so the line
    it ends on is a function of C_un's duration: the first duration whose line passes through the goal ahead.
    """
    x3, y3, theta3, v3, w3 = arc_start
    if v3 <= 0.0:
        return None
    turn = _clothoid(w3, 0.0, robot)
    # The straightening clothoid's displacement in its own start frame.
    dx, dy, dtheta, *_ = (float(c) for c in propagate(0.0, 0.0, 0.0, v3, w3, 0.0, turn.dw, turn.duration))
    # One full turn at most, and no longer than the time any plan would hold an arc.
    period = min(2.0 * math.pi / abs(w3), _LONGEST_ARC) if w3 else 0.0
    tau = np.linspace(0.0, period, max(2, math.ceil(period / 0.1) + 1)) if period else np.zeros(1)
    xs, ys, thetas, *_ = propagate(x3, y3, theta3, v3, w3, 0.0, 0.0, tau)
    c, s = np.cos(thetas), np.sin(thetas)
    line_x, line_y = xs + c * dx - s * dy, ys + s * dx + c * dy
    heading = thetas + dtheta
    ux, uy = np.cos(heading), np.sin(heading)
    gx, gy = goal[0] - line_x, goal[1] - line_y
    miss = ux * gy - uy * gx  # signed distance of the goal from each line
    ahead = ux * gx + uy * gy
    if not period:
        return (0.0, float(ahead[0]) / v3) if abs(miss[0]) < 1e-3 and ahead[0] >= 0.0 else None
    sign_change = np.flatnonzero((np.sign(miss[:-1]) != np.sign(miss[1:])) & (ahead[:-1] > 0.0) & (ahead[1:] > 0.0))
    if not sign_change.size:
        return None
    i = int(sign_change[0])
    # Linear interpolation of the miss between the samples: the line's error is well below a centimetre.
    share = miss[i] / (miss[i] - miss[i + 1])
    duration = float(tau[i] + share * (tau[i + 1] - tau[i]))
    return duration, float(ahead[i] + share * (ahead[i + 1] - ahead[i])) / v3


def generate_traj(
    state: State,
    target: Target,
    situation: Situation,
    goal: tuple[float, float],
    robot: DifferentialDriveRobot,
    horizon: float,
) -> Trajectory:
    """Return the seed trajectory from ``state`` to ``target`` in ``situation``, in the robot frame.

    S1: Cl-C_ac-C_un-Cl-S through the goal when a line out of the target's circle passes through it, else the
    approach and C_un for the horizon. S2: ACl-Cl-C_ac-C_un, C_un held to the horizon.

    Args:
        state: (x, y, theta, v, w) now [m, m, rad, m/s, rad/s] (the robot frame: x = y = theta = 0).
        target: the velocity to reach and its circle.
        situation: S1 or S2.
        goal: the goal in the robot frame [m].
        robot: the robot's limits.
        horizon: how far ahead a trajectory that does not reach the goal is planned [s].
    """
    approach = Trajectory(state, _approach(state, target, situation, robot))
    if situation is Situation.S1:
        aim = _aim_at_goal(approach.end_state, goal, robot)
        if aim is not None:
            hold, straight = aim
            return approach.extended(
                [
                    Stretch(StretchKind.ARC_UNIFORM, 0.0, 0.0, hold),
                    _clothoid(approach.end_state[4], 0.0, robot),
                    Stretch(StretchKind.STRAIGHT, 0.0, 0.0, straight),
                ]
            )
    hold = max(horizon - approach.total_duration, 0.0)
    return approach.extended([Stretch(StretchKind.ARC_UNIFORM, 0.0, 0.0, hold)])
