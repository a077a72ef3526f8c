"""Model predictive shielding with the DOVS planner as the backup: a policy's command passes where the planner still
finds a clear plan from where it leads.

Model predictive shielding (Bastani, Li and Solar-Lezama, 2021) lets a policy's action through where a backup
policy could keep the system safe from the state the action leads to, and runs the backup otherwise. Here the
backup is the DOVS planner itself: the check is whether, a period on, a plan keeps clear; the velocity shield
(`planners.shield.Shield`) asks instead whether the command's velocity, held, keeps clear. `make_shield` with
``check="plan"`` builds this one, and `DOVSShield` and `ShieldWrapper` take it as they take the other.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dovs_gym.robot import DifferentialDriveRobot
from planners.base import Observation, check_number, checked
from planners.dovs.planner import DOVSPlanner, Memory
from planners.shield import Intervention, checked_action

__all__ = ["PlanShield"]


class PlanShield:
    """Model predictive shielding with the DOVS planner as the backup: the policy's command where the planner still
    finds a clear plan from where it leads, else the planner's own command.

    Every decision the check, a second planner whose plans keep ``gap`` to every obstacle, asks whether the period
    of the policy's command keeps that gap and leads where a plan still keeps clear of the obstacles as this period
    predicts them (`DOVSPlanner.clear_after`). Where it does, the action passes, bit for bit, and the memory is the
    check's: the obstacles tracked (as the backup tracks them: the planners differ only in their gap), no plan kept,
    since the robot is on none; where it does not, the backup plans (`DOVSPlanner.plan`, its memory carried on) and
    its command is sent. The check's gap, wider than the planner's own 3 cm, stands for what the prediction cannot
    know: a disc that turns back at a wall leaves a plan that passes it 3 cm apart no way out (docs/shield.md
    measures the gaps on `arcs`-12).

    It costs about one planner decision a period where the check passes (the check's, which always seeds) or the
    period itself misses the gap, two where the plan from where it leads fails.

    Args:
        robot: the robot's specification.
        dt: the control period [s].
        gap: the least gap the check keeps to every obstacle [m].
        **planner_options: the backup planner's options (`DOVSPlanner`), the check's too but ``safety``.
    """

    def __init__(self, robot: DifferentialDriveRobot, dt: float, gap: float = 0.15, **planner_options: Any) -> None:
        self.robot = robot
        self.dt = check_number("PlanShield", "dt", dt, minimum=0.0)
        self.gap = check_number("PlanShield", "gap", gap, minimum=0.0, inclusive=True)
        self.planner_options = dict(planner_options)
        self.backup = DOVSPlanner(robot, dt, **planner_options)
        self.check = DOVSPlanner(robot, dt, **{**planner_options, "safety": gap})

    def settings(self) -> dict[str, Any]:
        """Return the shield's settings, for the records of an evaluation: the gap, and the backup's options with
        the ones that tell its plans apart (its horizon, safety gap, seeding and crowd model)."""
        backup = self.backup
        planner = {
            **self.planner_options,
            "horizon": backup.horizon,
            "safety": backup.safety,
            "reseed_every": backup.reseed_every,
            "predict_crowds": backup.predict_crowds,
        }
        return {"kind": "dovs", "check": "plan", "gap": self.gap, "planner": planner}

    def new_memory(self) -> Memory:
        """Return the memory of an episode's start (the backup planner's)."""
        return self.backup.new_memory()

    def filter(
        self, observation: Observation, action: NDArray[Any], memory: Memory | None = None
    ) -> tuple[NDArray[np.float32], Intervention, Memory]:
        """Return the action to send for one observation and the policy's ``action``, what the shield did, and the
        memory for the next period (``memory`` is not changed; None: an episode's start).

        The action is returned unchanged (the same values, as float32) where the check passes it, or where it is
        the backup's own (no intervention, though the check failed). The
        intervention's ``free`` says whether the command sent has a plan that keeps clear (the check's, or the
        backup's own where it fell back on none), and its ``time_to_collision`` is NaN: this shield holds no
        velocity.

        Raises:
            ValueError: a malformed observation or action, or one with a non-finite value (`checked`).
        """
        observation = checked(observation)
        action = checked_action("PlanShield", action)
        command = self.robot.action_to_command(action)
        passed = self.check.clear_after(observation, memory, command)
        if passed is not None:
            return action, Intervention(False, 0.0, True, math.nan, command, command), passed
        plan, planned = self.backup.plan(observation, memory)
        shielded = self.robot.command_to_action(*plan.command)
        if np.array_equal(shielded, action):  # the policy's action is the backup's own: nothing to replace
            return action, Intervention(False, 0.0, plan.fallback is None, math.nan, command, command), planned
        sent = self.robot.action_to_command(shielded)
        distance = math.hypot((sent[0] - command[0]) / self.robot.v_max, (sent[1] - command[1]) / self.robot.w_max)
        intervention = Intervention(True, distance, plan.fallback is None, math.nan, command, sent)
        return shielded, intervention, planned
