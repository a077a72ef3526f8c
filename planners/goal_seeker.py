"""GoalSeeker: drives at the goal and ignores every obstacle, the floor of any comparison."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dovs_gym.robot import DifferentialDriveRobot
from planners.base import Observation, Planner, check_number

__all__ = ["GoalSeeker"]


class GoalSeeker(Planner):
    """Turns toward the goal and drives at it as fast as the heading error allows.

    Args:
        robot: the robot's specification.
        dt: the control period [s].
        heading_gain: angular velocity commanded per radian of heading error [1/s].
    """

    def __init__(self, robot: DifferentialDriveRobot, dt: float, heading_gain: float = 2.0) -> None:
        super().__init__(robot, dt)
        self.heading_gain = check_number("GoalSeeker", "heading_gain", heading_gain, minimum=0.0)

    def act(self, observation: Observation) -> NDArray[np.float32]:
        """Return the action that turns toward the goal, slowing while the goal is off to the side."""
        gx, gy = (float(c) for c in observation["goal"])
        error = math.atan2(gy, gx)
        w = self.heading_gain * error
        v = self.robot.v_max * max(0.0, math.cos(error))
        return self.robot.command_to_action(v, w)
