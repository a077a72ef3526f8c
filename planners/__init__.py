"""The planners: the robocentric DOVS planner and the classic baselines, all with the stable-baselines3
``predict`` signature and seeing only the observation."""

from planners.base import Planner
from planners.goal_seeker import GoalSeeker

__all__ = ["GoalSeeker", "Planner"]
