"""VelocityObstaclePlanner: velocity obstacles (Fiorini and Shiller, 1998) for moving polygons, on a unicycle.

The velocity obstacle of obstacle ``n`` within the horizon ``tau`` is the set of the robot's velocity vectors
``V`` (holonomic, in the plane) that bring it into contact within ``tau`` if both hold their velocities: the
truncated cone of the relative velocities ``V - u_n`` that point into the polygon grown by the robot's radius,
apex at ``u_n``. Membership is tested exactly: ``V`` is in the VO iff the segment from the robot's centre to
``(V - u_n) tau``, in the obstacle's frame, enters the grown polygon (`dovs_gym.geometry.first_contact_fraction`).

Each decision: the candidate velocity vectors (speeds x headings, `velocity_candidates`) → their first contact
times with every obstacle (`contact_times`) → the one outside every VO closest to the preferred velocity, toward
the goal at ``v_max`` (`choose_velocity`) → the unicycle's (v, w) that heads there, within the dynamic window
(`to_unicycle`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dovs_gym.geometry import first_contact_fraction, point_polygon_distance
from dovs_gym.robot import DifferentialDriveRobot
from planners.base import Observation, Planner, check_count, check_number
from planners.rollout import ObstacleSet

__all__ = ["VelocityObstaclePlanner", "choose_velocity", "contact_times", "to_unicycle", "velocity_candidates"]

_GAP_STEP = 1e-6  # [m] how far each relative motion is followed to tell whether it widens the gap it starts with

FloatArray = NDArray[np.float64]


def velocity_candidates(v_max: float, n_speeds: int, n_headings: int) -> FloatArray:
    """Return the ``(K, 2)`` candidate velocity vectors [m/s] in the robot frame: rest, and ``n_speeds`` speeds
    up to ``v_max`` [m/s] in each of ``n_headings`` headings evenly around the circle (one straight ahead)."""
    speeds = np.linspace(v_max / n_speeds, v_max, n_speeds)
    headings = np.angle(np.exp(2j * math.pi * np.arange(n_headings) / n_headings))
    vectors = speeds[:, None, None] * np.stack([np.cos(headings), np.sin(headings)], axis=-1)[None]
    return np.concatenate([np.zeros((1, 2)), vectors.reshape(-1, 2)])


def contact_times(velocities: FloatArray, obstacles: ObstacleSet, radius: float, tau: float) -> FloatArray:
    """Return, for each velocity vector ``(K, 2)`` [m/s], the first time [s] within ``tau`` [s] at which a robot
    disc of ``radius`` [m] holding it touches an obstacle holding its own, inf if never (outside every VO).

    An obstacle is only tested exactly for the velocities whose relative segment ``[0, (V - u_n) tau]`` comes
    within its bounding circle grown by ``radius``; the others cannot touch it.
    """
    times = np.full(len(velocities), np.inf)
    if not len(obstacles):
        return times
    # The relative segments' ends (K, N) per coordinate, and each one's closest approach to each obstacle's
    # bounding circle; components rather than einsum: several times faster on these small arrays.
    end_x = (velocities[:, 0, None] - obstacles.velocities[:, 0]) * tau
    end_y = (velocities[:, 1, None] - obstacles.velocities[:, 1]) * tau
    centre_x, centre_y = obstacles.centres[:, 0], obstacles.centres[:, 1]
    length_sq = end_x * end_x + end_y * end_y
    along = np.divide(end_x * centre_x + end_y * centre_y, length_sq, out=np.zeros_like(length_sq), where=length_sq > 0)
    np.clip(along, 0.0, 1.0, out=along)
    off_x, off_y = along * end_x - centre_x, along * end_y - centre_y
    reach = obstacles.radii + radius
    near = off_x * off_x + off_y * off_y <= reach * reach
    for n in np.nonzero(near.any(axis=0))[0]:
        k = np.nonzero(near[:, n])[0]
        ends = np.stack([end_x[k, n], end_y[k, n]], axis=-1)
        polygon = obstacles.polygons[n]
        fraction = first_contact_fraction(np.zeros_like(ends), ends, polygon, radius)
        gap = float(point_polygon_distance(np.zeros((1, 2)), polygon)[0])
        if 0.0 < gap <= radius:
            # Already within the grown polygon (inside the margin, clear of the obstacle itself): the velocities
            # that take the gap wider leave it for good (it is convex) and meet nothing; the others meet it now.
            step = _GAP_STEP / np.maximum(np.hypot(ends[:, 0], ends[:, 1]), _GAP_STEP)
            wider = point_polygon_distance(step[:, None] * ends, polygon) >= gap
            fraction = np.where(wider, np.inf, fraction)
        times[k] = np.minimum(times[k], fraction * tau)
    return times


def choose_velocity(velocities: FloatArray, times: FloatArray, preferred: FloatArray, tau: float) -> int:
    """Return the index of the velocity outside every VO (``times`` inf) closest to ``preferred`` [m/s]; when
    every one is inside some VO, of the one that minimises the distance to ``preferred`` plus the penalty
    ``v_scale * tau / time`` of an early contact (the reciprocal-VO compromise, ``v_scale`` the largest
    candidate speed)."""
    distance = np.linalg.norm(velocities - preferred, axis=-1)
    free = np.isinf(times)
    if free.any():
        return int(np.argmin(np.where(free, distance, np.inf)))
    v_scale = float(np.linalg.norm(velocities, axis=-1).max())
    return int(np.argmin(distance + v_scale * tau / np.maximum(times, 1e-9)))


def to_unicycle(
    robot: DifferentialDriveRobot,
    target: FloatArray,
    velocity: tuple[float, float],
    dt: float,
    heading_gain: float,
) -> tuple[float, float]:
    """Return the command (v [m/s], w [rad/s]) that drives the unicycle toward the velocity vector ``target``.

    The robot turns toward the target's heading ``phi`` at ``w = heading_gain * phi`` and drives its speed's
    component along its own heading, ``|target| cos(phi)`` (none while facing more than 90 degrees away). The
    command is clipped to the dynamic window of one period ``dt`` [s] from ``velocity`` and made admissible.
    """
    speed = float(np.hypot(*target))
    phi = math.atan2(float(target[1]), float(target[0])) if speed > 0.0 else 0.0
    v_cmd = speed * max(math.cos(phi), 0.0)
    w_cmd = heading_gain * phi
    v0, w0 = velocity
    v_cmd = min(max(v_cmd, v0 - robot.a_v * dt), v0 + robot.a_v * dt)
    w_cmd = min(max(w_cmd, w0 - robot.a_w * dt), w0 + robot.a_w * dt)
    return robot.admissible(v_cmd, w_cmd)


class VelocityObstaclePlanner(Planner):
    """Velocity obstacles: the velocity outside every obstacle's VO closest to the one toward the goal.

    Args:
        robot: the robot's specification.
        dt: the control period [s].
        tau: the VOs' time horizon: contacts later than this do not count [s].
        n_speeds: candidate speeds per heading (rest is always a candidate) [-].
        n_headings: candidate headings around the circle [-].
        margin: the obstacles are grown by the robot's radius plus this, the allowance for the unicycle not
            taking a velocity vector at once [m].
        heading_gain: angular velocity commanded per radian between the robot's heading and the chosen
            velocity's [1/s].
    """

    def __init__(
        self,
        robot: DifferentialDriveRobot,
        dt: float,
        tau: float = 5.0,
        n_speeds: int = 6,
        n_headings: int = 36,
        margin: float = 0.15,
        heading_gain: float = 2.0,
    ) -> None:
        super().__init__(robot, dt)
        for name, value in (("tau", tau), ("heading_gain", heading_gain)):
            check_number("VelocityObstaclePlanner", name, value, minimum=0.0)
        for name, count in (("n_speeds", n_speeds), ("n_headings", n_headings)):
            check_count("VelocityObstaclePlanner", name, count, minimum=1)
        check_number("VelocityObstaclePlanner", "margin", margin, minimum=0.0, inclusive=True)
        self.tau = tau
        self.margin = margin
        self.heading_gain = heading_gain
        self.candidates = velocity_candidates(robot.v_max, n_speeds, n_headings)

    def act(self, observation: Observation) -> NDArray[np.float32]:
        """Return the action toward the velocity outside every VO closest to the preferred one."""
        robot = self.robot
        radius = robot.radius + self.margin
        velocity = np.asarray(observation["velocity"], dtype=np.float64)
        goal = np.asarray(observation["goal"], dtype=np.float64)
        distance = float(np.hypot(*goal))
        preferred = goal * (robot.v_max / distance) if distance > 0.0 else np.zeros(2)
        obstacles = ObstacleSet.from_observation(observation).reachable(radius, robot.v_max, self.tau)
        times = contact_times(self.candidates, obstacles, radius, self.tau)
        target = self.candidates[choose_velocity(self.candidates, times, preferred, self.tau)]
        v, w = to_unicycle(robot, target, (float(velocity[0]), float(velocity[1])), self.dt, self.heading_gain)
        return robot.command_to_action(v, w)
