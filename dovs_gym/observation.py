"""The contract's observation: the robot's velocity, the goal and the obstacles, all in the robot frame."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from dovs_gym.robot import DifferentialDriveRobot
from dovs_gym.scenarios import MAX_VERTICES, TURN_RATE_LIMIT
from dovs_gym.world import World

__all__ = ["GOAL_LIMIT", "Observation", "ObstacleObservation"]

Observation = dict[str, NDArray[np.float32]]

GOAL_LIMIT = 100.0
"""The goal in the robot frame is observed at most this far [m]: a farther goal is observed at this distance, in its
own direction (so each coordinate stays within [-GOAL_LIMIT, GOAL_LIMIT])."""


@dataclass(frozen=True)
class ObstacleObservation:
    """Builds the Dict observation of the contract and its space.

    Args:
        robot: the robot's specification (the bounds of its velocities).
        n_slots: N_max, the number of obstacle slots.
        sensor_range: obstacles farther than this from the robot's centre are not seen [m].
        max_obstacle_width: the widest obstacle [m] (with the range, bounds the vertices' coordinates).
        max_obstacle_speed: the fastest obstacle [m/s].
        turn_rates: add the key ``obstacle_turn_rates``: (N,) how fast each obstacle's velocity turns [rad/s].
    """

    robot: DifferentialDriveRobot
    n_slots: int
    sensor_range: float
    max_obstacle_width: float
    max_obstacle_speed: float
    turn_rates: bool = False

    def space(self) -> spaces.Dict:
        """Return the observation space: a Dict of float32 Boxes with finite bounds."""
        n = self.n_slots
        reach = self.sensor_range + self.max_obstacle_width
        speed = self.max_obstacle_speed
        boxes: dict[str, spaces.Space[Any]] = {
            "velocity": spaces.Box(
                np.array([0.0, -self.robot.w_max], np.float32),
                np.array([self.robot.v_max, self.robot.w_max], np.float32),
                dtype=np.float32,
            ),
            "goal": spaces.Box(-GOAL_LIMIT, GOAL_LIMIT, (2,), np.float32),
            "obstacles": spaces.Box(-reach, reach, (n, MAX_VERTICES, 2), np.float32),
            "obstacle_velocities": spaces.Box(-speed, speed, (n, 2), np.float32),
            "obstacle_mask": spaces.Box(0.0, 1.0, (n,), np.float32),
        }
        if self.turn_rates:
            boxes["obstacle_turn_rates"] = spaces.Box(-TURN_RATE_LIMIT, TURN_RATE_LIMIT, (n,), np.float32)
        return spaces.Dict(boxes)

    def observe(self, world: World) -> tuple[Observation, float]:
        """Return the observation of the world now and the robot's clearance, its smallest gap to an obstacle [m].

        Obstacles are sorted nearest first by their exact distance to the robot; those beyond the sensor range
        and the empty slots are masked out and zero.
        """
        x, y, theta, v, w = world.state
        c, s = math.cos(theta), math.sin(theta)
        gx, gy = world.scene.goal[0] - x, world.scene.goal[1] - y
        goal = (c * gx + s * gy, -s * gx + c * gy)
        observation: Observation = {
            "velocity": np.array([v, w], np.float32),
            "goal": np.array(_within_limit(goal), np.float32),
            "obstacles": np.zeros((self.n_slots, MAX_VERTICES, 2), np.float32),
            "obstacle_velocities": np.zeros((self.n_slots, 2), np.float32),
            "obstacle_mask": np.zeros(self.n_slots, np.float32),
        }
        if self.turn_rates:
            observation["obstacle_turn_rates"] = np.zeros(self.n_slots, np.float32)
        if not world.obstacles:
            return observation, math.inf
        positions = world.obstacle_positions()
        distances = world.obstacle_distances(positions)
        order = np.argsort(distances, kind="stable")
        seen = order[distances[order] <= self.sensor_range][: self.n_slots]
        m = len(seen)
        # Row vectors times this matrix are expressed in the robot frame.
        to_robot = np.array([[c, -s], [s, c]])
        offsets = positions[seen] - (x, y)
        observation["obstacles"][:m] = (world.obstacle_shapes()[seen] + offsets[:, None, :]) @ to_robot
        observation["obstacle_velocities"][:m] = world.velocities[seen] @ to_robot
        observation["obstacle_mask"][:m] = 1.0
        if self.turn_rates:
            limit = TURN_RATE_LIMIT
            observation["obstacle_turn_rates"][:m] = np.clip(world.turn_rates[seen], -limit, limit)
        return observation, float(distances[order[0]]) - self.robot.radius


def _within_limit(goal: tuple[float, float]) -> tuple[float, float]:
    """Return the goal (x, y) [m], or where it is farther than `GOAL_LIMIT`, the point at that distance toward it."""
    distance = math.hypot(*goal)
    if distance <= GOAL_LIMIT:
        return goal
    return goal[0] * GOAL_LIMIT / distance, goal[1] * GOAL_LIMIT / distance
