"""ORCAPlanner: optimal reciprocal collision avoidance (van den Berg et al., 2011) from RVO2, on a unicycle.

The robot is driven the way the crowd-navigation benchmarks drive one with ORCA (CrowdNav's ``ORCA`` policy):
every decision builds an RVO2 simulator in the robot frame with the robot as an agent at the origin, holding its
current velocity and preferring the velocity toward the goal at ``v_max``, and every observed obstacle as an agent
that keeps its observed velocity. One ORCA step gives the robot's new holonomic velocity, which is turned into the
unicycle's (v, w) within the dynamic window (`planners.velocity_obstacle.to_unicycle`).

Obstacles: a moving polygon becomes an agent of the disc that covers it (its bounding circle about its vertices'
mean: RVO2's agents are discs, and its polygonal obstacles cannot move); a static polygon (zero velocity) is one of
RVO2's polygonal obstacles, exactly. ORCA assumes every agent takes half of the avoidance; the obstacles here take
none (they are not driven by this ORCA), which is how those benchmarks use it too, and why ``margin`` helps.

RVO2 is PyPI ``pyrvo`` (the ``crowd`` extra).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dovs_gym.crowd import OrcaSettings, add_agent, add_polygons, distinct_vertices, new_simulator, require_pyrvo
from dovs_gym.robot import DifferentialDriveRobot
from planners.base import Observation, Planner, check_number
from planners.rollout import ObstacleSet
from planners.velocity_obstacle import to_unicycle

__all__ = ["ORCAPlanner"]

FloatArray = NDArray[np.float64]


class ORCAPlanner(Planner):
    """ORCA through RVO2: the robot's reciprocal-avoidance velocity toward the goal, driven as a unicycle.

    Args:
        robot: the robot's specification.
        dt: the control period, ORCA's time step [s].
        time_horizon: how far ahead the robot avoids the obstacles that move [s] (CrowdNav: 5).
        time_horizon_obst: how far ahead it avoids the static ones [s] (CrowdNav: 5).
        neighbor_dist: how far it looks for obstacles [m] (CrowdNav: 10).
        max_neighbors: how many of the nearest it takes into account (CrowdNav: 10).
        margin: the robot's disc is grown by this for ORCA, the allowance for the unicycle not taking the
            holonomic velocity at once [m].
        heading_gain: angular velocity commanded per radian between the robot's heading and ORCA's velocity
            [1/s].
    """

    def __init__(
        self,
        robot: DifferentialDriveRobot,
        dt: float,
        time_horizon: float = 5.0,
        time_horizon_obst: float = 5.0,
        neighbor_dist: float = 10.0,
        max_neighbors: int = 10,
        margin: float = 0.1,
        heading_gain: float = 2.0,
    ) -> None:
        super().__init__(robot, dt)
        require_pyrvo("the ORCA planner")  # fails here, with the extra to install, not at the first decision
        owner = "ORCAPlanner"
        for name, value in (("time_horizon", time_horizon), ("time_horizon_obst", time_horizon_obst)):
            check_number(owner, name, value, minimum=0.0)
        check_number(owner, "neighbor_dist", neighbor_dist, minimum=0.0)
        check_number(owner, "heading_gain", heading_gain, minimum=0.0)
        check_number(owner, "margin", margin, minimum=0.0, inclusive=True)
        if isinstance(max_neighbors, bool) or not isinstance(max_neighbors, int) or max_neighbors < 1:
            raise ValueError(f"{owner} max_neighbors must be an integer >= 1, got {max_neighbors!r}")
        self.settings = OrcaSettings(neighbor_dist, max_neighbors, time_horizon, time_horizon_obst)
        self.margin = margin
        self.heading_gain = heading_gain

    def act(self, observation: Observation) -> NDArray[np.float32]:
        """Return the action toward ORCA's velocity for the robot."""
        robot = self.robot
        velocity = np.asarray(observation["velocity"], dtype=np.float64)
        v, w = float(velocity[0]), float(velocity[1])
        goal = np.asarray(observation["goal"], dtype=np.float64)
        target = self.orca_velocity(ObstacleSet.from_observation(observation), goal, v)
        v_cmd, w_cmd = to_unicycle(robot, target, (v, w), self.dt, self.heading_gain)
        return robot.command_to_action(v_cmd, w_cmd)

    def orca_velocity(self, obstacles: ObstacleSet, goal: FloatArray, speed: float) -> FloatArray:
        """Return the robot's new velocity vector (2,) [m/s] in the robot frame after one ORCA step, the robot at
        the origin moving at ``speed`` [m/s] along +x, toward ``goal`` (2,) [m]."""
        robot = self.robot
        sim = new_simulator(self.settings, self.dt)
        me = add_agent(sim, self.settings, (0.0, 0.0), robot.radius + self.margin, robot.v_max, (speed, 0.0))
        distance = math.hypot(float(goal[0]), float(goal[1]))
        # Toward the goal at v_max, slowing onto it rather than overshoot it within a period.
        preferred_speed = min(robot.v_max, distance / self.dt)
        preferred = goal * (preferred_speed / distance) if distance > 1e-9 else np.zeros(2)
        sim.set_agent_pref_velocity(me, (float(preferred[0]), float(preferred[1])))
        moving, static = obstacles.moving_and_static
        for centre, radius, own in zip(moving.centres, moving.radii, moving.velocities, strict=True):
            agent = add_agent(sim, self.settings, centre, radius, float(np.hypot(*own)), own)
            sim.set_agent_pref_velocity(agent, (float(own[0]), float(own[1])))
        add_polygons(sim, [distinct_vertices(polygon) for polygon in static.polygons])
        sim.do_step()
        new = sim.get_agent_velocity(me)
        return np.array([new.x, new.y])
