"""DWAPlanner: the dynamic window approach (Fox, Burgard and Thrun, 1997) against moving polygons.

Each decision reads top to bottom as a chain of small steps: the dynamic window of velocities reachable in one
period (`planners.velocity_space.dynamic_window`) → each rolled out as a circular arc for ``horizon`` seconds
(`arc_rollout`) → its gaps to the obstacles at their predicted positions (`rollout_gaps`) → the admissible ones
(no contact within the horizon) scored by heading, clearance and speed (`dwa_scores`) → the best (`choose`) →
unless that leaves the robot standing, stuck before an obstacle: then it turns on the spot toward free space
(`free_heading`), as PythonRobotics' DWA does when it is stuck.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dovs_gym.robot import DifferentialDriveRobot
from planners.base import Observation, Planner, check_count, check_number
from planners.rollout import ObstacleSet, first_contact_time, rollout_gaps
from planners.velocity_space import arc_rollout, dynamic_window, window_bounds

__all__ = ["DWAPlanner", "choose", "dwa_scores", "free_heading", "goal_heading_error"]

_MAX_SAMPLES = 10_000  # [-] the most samples of a rollout over the horizon (time_step at least horizon / this)

FloatArray = NDArray[np.float64]


def goal_heading_error(
    x: FloatArray, y: FloatArray, theta: FloatArray, goal: FloatArray, tolerance: float
) -> FloatArray:
    """Return, for each rollout of poses ``(C, T)``, the angle [rad] between the robot's heading at the rollout's
    end and the goal's bearing from there; 0 for a rollout that passes within ``tolerance`` [m] of the goal (it
    gets there: what it does after must not count as overshoot)."""
    error = np.angle(np.exp(1j * (np.arctan2(goal[1] - y[:, -1], goal[0] - x[:, -1]) - theta[:, -1])))
    reaches = (np.hypot(goal[0] - x, goal[1] - y) <= tolerance).any(axis=-1)
    return np.where(reaches, 0.0, error)


def dwa_scores(
    heading_error: FloatArray,
    clearance: FloatArray,
    v: FloatArray,
    v_max: float,
    clearance_cap: float,
    weights: tuple[float, float, float],
) -> FloatArray:
    """Return the DWA objective of each candidate: the weighted sum of its heading, clearance and speed, each
    normalised to [0, 1].

    Args:
        heading_error: the angle between the robot's heading and the goal's bearing (`goal_heading_error`) [rad].
        clearance: the smallest gap to an obstacle along the rollout [m].
        v: the candidate's linear velocity [m/s].
        v_max: the robot's largest linear velocity [m/s].
        clearance_cap: gaps beyond this count as this [m].
        weights: the weights of heading, clearance and speed [-].
    """
    heading = 1.0 - np.abs(heading_error) / math.pi
    free = np.clip(clearance, 0.0, clearance_cap) / clearance_cap
    return weights[0] * heading + weights[1] * free + weights[2] * v / v_max


def choose(scores: FloatArray, contact_time: FloatArray, clearance: FloatArray) -> int:
    """Return the index of the best-scoring candidate with no contact (``contact_time`` inf), or, when every
    candidate touches, of the one whose contact comes last (then the one with the most clearance)."""
    admissible = np.isinf(contact_time)
    if admissible.any():
        return int(np.argmax(np.where(admissible, scores, -np.inf)))
    latest = contact_time == contact_time.max()
    return int(np.argmax(np.where(latest, clearance, -np.inf)))


def free_heading(
    obstacles: ObstacleSet, goal: FloatArray, radius: float, speed: float, times: FloatArray, margin: float
) -> float:
    """Return the heading [rad], in (-pi, pi] from the robot's, of the free direction nearest the goal's bearing.

    Each of 36 headings is rolled out as a straight run at ``speed`` [m/s] over ``times`` [s] (as if the robot had
    turned there first); a heading is free when the run keeps more than ``margin`` [m] from every obstacle at its
    predicted place. Without a free heading, the one whose run touches last.
    """
    headings = np.angle(np.exp(1j * np.linspace(0.0, 2.0 * math.pi, 36, endpoint=False)))
    directions = np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    points = speed * times[None, :, None] * directions[:, None, :]
    gaps = rollout_gaps(points, times, obstacles, radius, 1.0)
    contact_time = first_contact_time(gaps, times, margin)
    bearing = math.atan2(float(goal[1]), float(goal[0]))
    off_goal = np.abs(np.angle(np.exp(1j * (headings - bearing))))
    candidates = np.isinf(contact_time) if np.isinf(contact_time).any() else contact_time == contact_time.max()
    return float(headings[np.argmin(np.where(candidates, off_goal, np.inf))])


class DWAPlanner(Planner):
    """The dynamic window approach: the best velocity reachable in one period whose arc stays clear.

    Each velocity (v, w) of the dynamic window is held for ``horizon`` seconds, sampled every ``time_step``, and
    checked against every obstacle moved along its observed velocity. Admissibility:

    * a moving obstacle: the arc must stay more than ``margin`` from it over the whole horizon, since a moving
      obstacle does not stop when the robot does;
    * a static one, with ``braking`` (Fox et al.'s test): the arc may reach it if the robot could still stop
      before it, the distance driven to the contact exceeding the braking distance v^2 / (2 a_v), a period's
      reaction v dt and ``brake_margin``. Without ``braking``, as for moving ones: every arc that would touch a
      static obstacle within the horizon is out, and the robot creeps through a static field.

    The admissible ones are scored by the heading toward the goal at the arc's end (`goal_heading_error`), the
    arc's clearance (capped) and the speed. When none is admissible the robot takes the velocity whose contact
    comes last: braking would leave it in the way of an obstacle that keeps coming.

    Recovery: where the robot is all but standing (slower than ``stuck_speed``), the best admissible velocity
    brings it no closer to the goal than ``min_progress`` over the horizon, and a straight run at the goal would
    touch a static obstacle, it is held facing a trap that waiting will not open. It then turns on the spot toward
    the free direction nearest the goal (`free_heading`), and drives off along it once facing it; where only
    moving obstacles block the way, it waits for them, as before.

    The defaults were tuned on validation seeds 10000-10059 of static, mixed, crossing-6 and head_on (not the
    leaderboard's 0-499): ``braking`` with ``brake_margin`` 0.3 m, ``time_step`` 0.1 s, ``clearance_weight`` 0.2,
    ``speed_weight`` 1.0 and recovery at ``stuck_speed`` 0.05 m/s took static from 0 % to 92 % success and mixed
    from 22 % to 98 %, crossing-6 from 100 % to 97 % (3 % timeouts, no collision) and head_on from 83 % to 95 %.

    Args:
        robot: the robot's specification.
        dt: the control period [s].
        horizon: how long each candidate is rolled out [s].
        time_step: the spacing of the rollout's samples [s].
        n_v: candidates across the window's linear velocities [-].
        n_w: candidates across the window's angular velocities [-].
        heading_weight: the weight of the heading term (1 facing the goal, 0 facing away) [-].
        clearance_weight: the weight of the clearance term (the gap over ``clearance_cap``) [-].
        speed_weight: the weight of the speed term (v / v_max) [-].
        clearance_cap: gaps beyond this are all equally good [m].
        margin: gaps at or below this count as contact: the sampling's and the prediction's allowance [m].
        goal_tolerance: an arc that passes this close to the goal reaches it, whatever its heading after [m].
        stuck_speed: below this the robot is standing, for the recovery rule [m/s]; 0 turns recovery off.
        min_progress: a velocity that brings the robot this much closer to the goal over the horizon makes
            progress, for the recovery rule [m].
        braking: admit arcs toward a static obstacle that the robot could still brake before (Fox et al.).
        brake_margin: the distance kept beyond the braking distance to a static obstacle [m].
    """

    def __init__(
        self,
        robot: DifferentialDriveRobot,
        dt: float,
        horizon: float = 3.0,
        time_step: float = 0.1,
        n_v: int = 7,
        n_w: int = 13,
        heading_weight: float = 1.0,
        clearance_weight: float = 0.2,
        speed_weight: float = 1.0,
        clearance_cap: float = 1.0,
        margin: float = 0.05,
        goal_tolerance: float = 0.3,
        stuck_speed: float = 0.05,
        min_progress: float = 0.1,
        braking: bool = True,
        brake_margin: float = 0.3,
    ) -> None:
        super().__init__(robot, dt)
        for name, value in (
            ("horizon", horizon),
            ("time_step", time_step),
            ("clearance_cap", clearance_cap),
            ("goal_tolerance", goal_tolerance),
        ):
            check_number("DWAPlanner", name, value, minimum=0.0)
        for name, count in (("n_v", n_v), ("n_w", n_w)):
            check_count("DWAPlanner", name, count, minimum=2)
        if horizon / time_step > _MAX_SAMPLES:
            raise ValueError(f"DWAPlanner time_step must be at least horizon / {_MAX_SAMPLES}, got {time_step!r}")
        weights = (heading_weight, clearance_weight, speed_weight)
        for name, value in zip(("heading_weight", "clearance_weight", "speed_weight"), weights, strict=True):
            check_number("DWAPlanner", name, value, minimum=0.0, inclusive=True)
        check_number("DWAPlanner", "margin", margin, minimum=0.0, inclusive=True)
        check_number("DWAPlanner", "stuck_speed", stuck_speed, minimum=0.0, inclusive=True)
        check_number("DWAPlanner", "min_progress", min_progress, minimum=0.0, inclusive=True)
        check_number("DWAPlanner", "brake_margin", brake_margin, minimum=0.0, inclusive=True)
        self.stuck_speed = stuck_speed
        self.min_progress = min_progress
        self.braking = braking
        self.brake_margin = brake_margin
        self.horizon = horizon
        self.n_v = n_v
        self.n_w = n_w
        self.weights = weights
        self.clearance_cap = clearance_cap
        self.margin = margin
        self.goal_tolerance = goal_tolerance
        self.time_step = time_step
        samples = math.ceil(horizon / time_step - 1e-9)
        self.times: FloatArray = np.linspace(horizon / samples, horizon, samples)

    def act(self, observation: Observation) -> NDArray[np.float32]:
        """Return the action of the best admissible velocity of the dynamic window."""
        robot = self.robot
        velocity = np.asarray(observation["velocity"], dtype=np.float64)
        goal = np.asarray(observation["goal"], dtype=np.float64)
        obstacles = ObstacleSet.from_observation(observation).reachable(
            robot.radius + self.clearance_cap, robot.v_max, self.horizon
        )
        v, w = dynamic_window(robot, (float(velocity[0]), float(velocity[1])), self.dt, self.n_v, self.n_w)
        x, y, theta = arc_rollout(v, w, self.times)
        contact_time, clearance = self._contacts(np.stack([x, y], axis=-1), v, obstacles)
        heading_error = goal_heading_error(x, y, theta, goal, self.goal_tolerance)
        scores = dwa_scores(heading_error, clearance, v, robot.v_max, self.clearance_cap, self.weights)
        best = choose(scores, contact_time, clearance)
        distance = float(np.hypot(*goal))
        progress = distance - math.hypot(goal[0] - x[best, -1], goal[1] - y[best, -1])
        stuck = float(velocity[0]) < self.stuck_speed and progress < self.min_progress
        if stuck and np.isinf(contact_time[best]) and distance > self.goal_tolerance:
            _, static = obstacles.moving_and_static
            if self._blocked(static, goal):
                return self._turn_toward_free_space(static, goal, (float(velocity[0]), float(velocity[1])))
        return robot.command_to_action(float(v[best]), float(w[best]))

    def _contacts(self, points: FloatArray, v: FloatArray, obstacles: ObstacleSet) -> tuple[FloatArray, FloatArray]:
        """Return each rollout's contact time [s] as admissibility counts it (inf: admissible) and its clearance
        [m]: any contact with a moving obstacle within the horizon; with a static one, with ``braking``, only a
        contact too near to brake before it (Fox et al.'s test): the distance driven to it, v t, under the braking
        distance v^2 / (2 a_v) plus a period's reaction v dt and ``brake_margin``."""
        if not self.braking:
            gaps = rollout_gaps(points, self.times, obstacles, self.robot.radius, self.clearance_cap)
            return first_contact_time(gaps, self.times, self.margin), gaps.min(axis=-1)
        moving, static = obstacles.moving_and_static
        radius, cap = self.robot.radius, self.clearance_cap
        gaps_moving = rollout_gaps(points, self.times, moving, radius, cap)
        contact = first_contact_time(gaps_moving, self.times, self.margin)
        gaps_static = rollout_gaps(points, self.times, static, radius, cap)
        contact_static = first_contact_time(gaps_static, self.times, self.margin)
        stopping = v * v / (2.0 * self.robot.a_v) + v * self.dt + self.brake_margin
        # The distance driven to the contact (none: inf; the horizon caps the time so that v = 0 gives 0, not NaN).
        reached = np.where(np.isfinite(contact_static), v * np.minimum(contact_static, self.horizon), np.inf)
        contact = np.where(reached <= stopping, np.minimum(contact, contact_static), contact)
        return contact, np.minimum(gaps_moving, gaps_static).min(axis=-1)

    def _blocked(self, static: ObstacleSet, goal: FloatArray) -> bool:
        """Return whether a straight run toward the goal at v_max touches a static obstacle within the horizon:
        a trap that waiting will not open (moving obstacles pass by themselves)."""
        if not len(static):
            return False
        bearing = math.atan2(float(goal[1]), float(goal[0]))
        run = self.robot.v_max * self.times[:, None] * np.array([math.cos(bearing), math.sin(bearing)])
        gaps = rollout_gaps(run[None], self.times, static, self.robot.radius, 1.0)
        return bool(np.isfinite(first_contact_time(gaps, self.times, self.margin)[0]))

    def _turn_toward_free_space(
        self, static: ObstacleSet, goal: FloatArray, velocity: tuple[float, float]
    ) -> NDArray[np.float32]:
        """Return the action that takes the standing robot out of a static trap: it turns on the spot toward the
        free direction nearest the goal (`free_heading`, at 2 rad/s per radian within the window), and drives off
        along it, as fast as the window allows, once facing it (within 10 degrees)."""
        robot = self.robot
        heading = free_heading(static, goal, robot.radius, robot.v_max, self.times, self.margin)
        _, v_hi, w_lo, w_hi = window_bounds(robot, velocity, self.dt)
        if abs(heading) <= math.radians(10.0):
            return robot.command_to_action(v_hi, min(max(0.0, w_lo), w_hi))
        return robot.command_to_action(0.0, min(max(2.0 * heading, w_lo), w_hi))
