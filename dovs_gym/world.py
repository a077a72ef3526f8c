"""The pymunk world of one episode: the robot's body, the obstacles' bodies, substeps and exact contact.

Linear obstacles are kinematic bodies at constant velocity, static ones are shapes on the space's static body;
the other motion models (`dovs_gym.motion`: unicycle, waypoints, crowd) are kinematic bodies at rest that their
`MotionDriver` places at its exact pose before every substep (one bulk write through `pymunk.batch`). pymunk
never makes two obstacles collide, so obstacles pass through each other. The robot is a dynamic body that
follows the tracked command exactly: its pose comes from `dovs_gym.robot.poses_along`, and each substep its
velocity is set to the chord to the next exact pose, so pymunk carries it there.

Contact is exact. The robot's pymunk shape is a disc grown by a margin that covers the most the robot and any
obstacle can approach each other within one substep. pymunk's contact listener only records which obstacles
are within that margin (it never pushes anything); for those, `World.step` checks the robot's exact path
against the obstacle's exact motion on short chords (`dovs_gym.geometry.first_contact_fraction`), in the frame
of the obstacle's body, so that a turning shape is followed as it turns; the chords also break where a waypoint
obstacle turns a corner. So no fast obstacle tunnels through the robot between substeps, and no contact is
reported without one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch
from numpy.typing import NDArray

from dovs_gym.crowd import CrowdDriver, OrcaSettings
from dovs_gym.geometry import (
    PolygonEdges,
    first_contact_fraction,
    pad_polygons,
    point_turned_polygon_distances,
    rotate,
    turned_polygons,
)
from dovs_gym.motion import CrowdMotion, MotionDriver, UnicycleDriver, UnicycleMotion, WaypointDriver, WaypointMotion
from dovs_gym.robot import DifferentialDriveRobot, Pose, State, WheelSegment, poses_along
from dovs_gym.scenarios import MAX_VERTICES, Obstacle, Scene

__all__ = ["OBSTACLE", "ROBOT", "StepEvents", "World"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

# The bulk write of velocities: columns vx, vy [m/s] and angular velocity [rad/s], in pymunk.batch's layout.
_VELOCITIES = pymunk.batch.BodyFields.VELOCITY | pymunk.batch.BodyFields.ANGULAR_VELOCITY

ROBOT = 1
"""pymunk collision type of the robot's shape."""
OBSTACLE = 2
"""pymunk collision type of every obstacle shape."""

_CHORDS_PER_SUBSTEP = 8
"""Chords of the robot's path per substep in the exact contact check: their sagitta is at most
v * w * (substep / 8)^2 / 8, about 10 micrometres at 0.7 m/s, 3.1 rad/s and 0.05 s substeps."""

_SAGITTA = 1e-4
"""[m] Where a substep's chords would stray farther than this from the robot's path in the frame of an obstacle
(a long substep: ``dt / substeps`` of 0.2 s or more, or an obstacle turning fast), each is cut into as many as
bring them within it: a chord cuts inside the arc it spans, toward what it turns about, by up to this."""


@dataclass(frozen=True)
class StepEvents:
    """What happened during one control period.

    Attributes:
        collision: the robot touched an obstacle.
        reached_goal: the robot's centre came within the goal radius.
        elapsed: simulated time of the period [s]: shorter than dt when it ended early.
    """

    collision: bool
    reached_goal: bool
    elapsed: float


class World:
    """The simulated world of one episode.

    Args:
        scene: start, goal and obstacles.
        robot: the robot's specification.
        dt: control period [s].
        substeps: physics substeps per control period.
        goal_radius: the goal is reached when the robot's centre comes this close [m].
    """

    def __init__(
        self,
        scene: Scene,
        robot: DifferentialDriveRobot,
        dt: float,
        substeps: int,
        goal_radius: float,
    ) -> None:
        self.robot = robot
        self.scene = scene
        self.dt = dt
        self.substeps = substeps
        self.goal_radius = goal_radius
        self.time = 0.0
        x, y, theta = scene.start
        self.state: State = (x, y, theta, 0.0, 0.0)
        self.collided = False
        self.reached_goal = False
        self._near: set[int] = set()

        moving = [o for o in scene.obstacles if not o.is_static]
        static = [o for o in scene.obstacles if o.is_static]
        self.obstacles = moving + static
        """Moving obstacles first, in body order, then static ones."""
        self.n_moving = len(moving)
        self.local_vertices = pad_polygons([o.vertices for o in self.obstacles], MAX_VERTICES)
        """(N, MAX_VERTICES, 2) each obstacle's vertices around its reference point, as at t = 0 [m]."""
        self._local_edges = PolygonEdges.of(self.local_vertices)
        self.velocities = np.array([o.velocity for o in self.obstacles]).reshape(-1, 2)
        """(N, 2) each obstacle's velocity now [m/s]."""
        self.turn_rates = np.zeros(len(self.obstacles))
        """(N,) how fast each obstacle's velocity turns now [rad/s]."""
        self.angles = np.zeros(len(self.obstacles))
        """(N,) how far each obstacle's shape has turned since t = 0 [rad]."""
        self._static_positions = np.array([o.position for o in static]).reshape(-1, 2)
        self.drivers = _drivers(self.obstacles, scene, robot, dt)
        """The motion drivers of the obstacles that are neither linear nor static."""
        self._driven = {int(index): (d, k) for d in self.drivers for k, index in enumerate(d.indices)}
        self._any_linear = any(o.is_linear for o in self.obstacles)
        self._read_drivers()

        substep = dt / substeps
        max_obstacle_speed = float(np.hypot(self.velocities[:, 0], self.velocities[:, 1]).max(initial=0.0))
        max_obstacle_speed = max([max_obstacle_speed, *(d.speed_bound() for d in self.drivers)])
        margin = (robot.v_max + max_obstacle_speed) * substep + 1e-3
        self.space = pymunk.Space()
        self._bodies: list[pymunk.Body] = []
        for index, obstacle in enumerate(self.obstacles):
            if obstacle.is_static:
                shape = pymunk.Poly(self.space.static_body, (obstacle.vertices + obstacle.position).tolist())
                self.space.add(shape)
            else:
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                body.position = tuple(self._start_position(index))
                if obstacle.is_linear:
                    body.velocity = tuple(obstacle.velocity)
                shape = pymunk.Poly(body, obstacle.vertices.tolist())
                self.space.add(body, shape)
                self._bodies.append(body)
            shape.collision_type = OBSTACLE
            shape.obstacle_index = index
        self._robot_body = pymunk.Body(1.0, math.inf)
        self._robot_body.position = (x, y)
        robot_shape = pymunk.Circle(self._robot_body, robot.radius + margin)
        robot_shape.collision_type = ROBOT
        self.space.add(self._robot_body, robot_shape)
        self.space.on_collision(ROBOT, OBSTACLE, begin=self._begin_near, separate=self._end_near)
        # Every body pymunk lists, in order: the moving obstacles, the robot and, where it holds shapes, the static
        # body; columns vx, vy, angular velocity. The drivers' bulk writes of velocities come from here.
        self._body_velocities = np.zeros((len(self._bodies) + 1 + bool(static), 3))
        self._body_velocities[: self.n_moving, :2] = self.velocities[: self.n_moving]
        self._make_buffers()
        self._unsteady = any(not driver.steady for driver in self.drivers)
        """Some driver changes velocities within a period: every substep then writes every body's velocity."""
        if self.drivers and not self._unsteady:
            self._write_steady_velocities()

    def _start_position(self, index: int) -> NDArray[np.float64]:
        """Return obstacle ``index``'s reference point at t = 0 as its driver has it (a waypoint obstacle starts on
        its route's first point, whatever its ``position`` says), else its ``position``."""
        if index in self._driven:
            driver, k = self._driven[index]
            return driver.positions[k]
        return self.obstacles[index].position

    def _make_buffers(self) -> None:
        """Make the native buffers of the bulk reads and of the drivers' bulk writes (which wraps
        `_body_velocities`)."""
        self._buffer = pymunk.batch.Buffer()
        self._write_buffer = pymunk.batch.Buffer()
        self._write_buffer.set_float_buf(self._body_velocities)

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        del state["_buffer"], state["_write_buffer"]  # native buffers: rebuilt on unpickling
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._make_buffers()

    # --- pymunk's contact listener: it only records which obstacles are near ------------------------------------

    def _begin_near(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        arbiter.process_collision = False
        self._near.add(arbiter.shapes[1].obstacle_index)

    def _end_near(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self._near.discard(arbiter.shapes[1].obstacle_index)

    # --- stepping -----------------------------------------------------------------------------------------------

    def step(self, v_cmd: float, w_cmd: float) -> StepEvents:
        """Advance one control period tracking the command (v_cmd [m/s], w_cmd [rad/s]); return what happened.

        The period ends early, at the end of a substep, when the robot touches an obstacle or reaches the goal.
        """
        h = self.dt / self.substeps
        segments, end_velocities = self.robot.track(self.state[3], self.state[4], v_cmd, w_cmd, self.dt)
        start = self.state
        poses = poses_along(start, segments, [h * (k + 1) for k in range(self.substeps)])
        body = self._robot_body
        previous = start[:3]
        goal_x, goal_y = self.scene.goal
        # v changes monotonically within a period (each wheel ramps toward an admissible target).
        speed_bound = max(start[3], end_velocities[0])
        for k, pose in enumerate(poses):
            chord = ((pose[0] - previous[0]) / h, (pose[1] - previous[1]) / h)
            if self._unsteady:
                self._drive(h, chord)
            else:
                body.velocity = chord
                for driver in self.drivers:
                    driver.advance(h)
            self.space.step(h)
            if self._near and self._touches(start, segments, h * k, h, (previous, pose), speed_bound):
                self.collided = True
            elif _distance_to_chord((goal_x, goal_y), previous, pose) <= self.goal_radius:
                self.reached_goal = True  # at the substep's end: its path passed the goal (a long one may go through)
            previous = pose
            if self.collided or self.reached_goal:
                break
        elapsed = h * (k + 1)
        self.time += elapsed
        ended_early = k + 1 < self.substeps
        velocities = self._velocities_at(start, segments, elapsed) if ended_early else end_velocities
        self.state = (*poses[k], *velocities)
        for driver in self.drivers:
            driver.end_period(self.state)
        self._read_drivers()
        if self.drivers and not self._unsteady:
            self._write_steady_velocities()
        return StepEvents(self.collided, self.reached_goal, elapsed)

    def _drive(self, h: float, robot_velocity: tuple[float, float]) -> None:
        """Advance every driver over a substep of ``h`` [s] and give every pymunk body, in one bulk write, the
        velocity that carries it over the substep: the robot ``robot_velocity`` [m/s], each driven obstacle the
        chord to its new exact pose, the linear ones their own."""
        bodies = self._body_velocities
        bodies[self.n_moving, 0], bodies[self.n_moving, 1] = robot_velocity
        for driver in self.drivers:
            driver.drive(h, bodies)
        pymunk.batch.set_space_bodies(self.space, _VELOCITIES, self._write_buffer)

    def _write_steady_velocities(self) -> None:
        """Give the bodies of steady drivers their velocities for the next period, in one bulk write (the robot's
        row is rewritten before the next substep)."""
        bodies = self._body_velocities
        for driver in self.drivers:
            bodies[driver.indices, :2] = driver.velocities
        pymunk.batch.set_space_bodies(self.space, _VELOCITIES, self._write_buffer)

    def _read_drivers(self) -> None:
        """Copy the drivers' velocities, turn rates and angles into the world's arrays."""
        for driver in self.drivers:
            self.velocities[driver.indices] = driver.velocities
            self.turn_rates[driver.indices] = driver.turn_rates
            self.angles[driver.indices] = driver.angles

    @staticmethod
    def _velocities_at(start: State, segments: list[WheelSegment], t: float) -> tuple[float, float]:
        """Return (v, w) at time ``t`` [s] along ``segments`` from ``start``."""
        v, w = start[3], start[4]
        for segment in segments:
            span = min(segment.duration, t)
            v, w, t = v + segment.dv * span, w + segment.dw * span, t - span
            if t <= 0.0:
                break
        return max(v, 0.0), w

    def _touches(
        self,
        start: State,
        segments: list[WheelSegment],
        t0: float,
        h: float,
        ends: tuple[Pose, Pose],
        speed_bound: float,
    ) -> bool:
        """Return whether the robot touches a near obstacle during the substep [t0, t0 + h].

        Args:
            start: the robot's state at the start of the period; ``segments`` its tracking stretches.
            t0: the substep's start, from the start of the period [s]; ``h`` its length [s].
            ends: the robot's exact poses at t0 and t0 + h.
            speed_bound: the robot's largest speed over the period [m/s].
        """
        near = np.array(sorted(self._near))
        velocities = self.velocities[near]
        local = self.local_vertices[near]
        edges = (self._local_edges.vectors[near], self._local_edges.inverse_length_sq[near])
        end_positions = self.obstacle_positions()[near]  # at t0 + h, the end of this substep
        start_positions = end_positions - h * velocities
        point_speeds = np.hypot(velocities[:, 0], velocities[:, 1])
        driven = self._driven_rows(near)
        start_angles, end_angles = np.zeros(len(near)), np.zeros(len(near))
        for row, (driver, k) in driven.items():
            start_positions[row], start_angles[row], end_positions[row], end_angles[row] = driver.ends(k)
            point_speeds[row] = driver.point_speeds()[k]
        gaps = [
            point_turned_polygon_distances(np.array(pose[:2]), positions, angles, local, *edges) - self.robot.radius
            for pose, positions, angles in zip(
                ends, (start_positions, end_positions), (start_angles, end_angles), strict=True
            )
        ]
        if np.any(gaps[1] <= 0.0):
            return True
        # The gap shrinks at most as fast as the robot and the obstacle's points approach each other: where the
        # gaps at both ends add up to more than that closing over the substep, no contact fits in between.
        closing = (speed_bound + point_speeds) * h
        suspects = np.flatnonzero(gaps[0] + gaps[1] <= closing)
        if not suspects.size:
            return False
        chords = _chord_times(h, _robot_sagitta(ends))
        for i in map(int, suspects):
            if i in driven:
                if self._touches_driven(start, segments, t0, chords, *driven[i], local[i], closing[i]):
                    return True
                continue
            chord_times = t0 + chords
            path = np.array(poses_along(start, segments, list(chord_times)))[:, :2]
            # In the frame of the obstacle at t0, where it stands still and the robot's chords move.
            relative = path - (chord_times - t0)[:, None] * velocities[i]
            polygon = local[i] + start_positions[i]
            if np.isfinite(first_contact_fraction(relative[:-1], relative[1:], polygon, self.robot.radius)).any():
                return True
        return False

    def _touches_driven(
        self,
        start: State,
        segments: list[WheelSegment],
        t0: float,
        chords: FloatArray,
        driver: MotionDriver,
        k: int,
        local: FloatArray,
        closing: float,
    ) -> bool:
        """Return whether the robot touches obstacle ``k`` of ``driver`` within the substep from ``t0`` [s]:
        the robot's chords in the frame of the obstacle's body, which moves and turns with it, broken where its
        motion kinks, and cut finer where the body turns so far over a chord that the robot (within the shape's
        radius, its own and the substep's ``closing`` [m] of the point the body turns about) strays more than
        `_SAGITTA` from its chord in that frame."""
        kinks = driver.kinks(k)
        times = np.union1d(chords, kinks) if kinks.size else chords
        positions, angles = driver.trace(k, times)
        reach = float(driver.radii[k]) + self.robot.radius + closing
        turn = float(np.abs(np.diff(angles)).max(initial=0.0))
        pieces = math.ceil(turn / math.sqrt(8.0 * _SAGITTA / reach))
        if pieces > 1:
            finer = np.linspace(0.0, chords[-1], pieces * (len(chords) - 1) + 1)
            times = np.union1d(finer, kinks) if kinks.size else finer
            positions, angles = driver.trace(k, times)
        path = np.array(poses_along(start, segments, list(t0 + times)))[:, :2]
        relative = rotate(path - positions, -angles)
        return bool(np.isfinite(first_contact_fraction(relative[:-1], relative[1:], local, self.robot.radius)).any())

    def _driven_rows(self, near: IntArray) -> dict[int, tuple[MotionDriver, int]]:
        """Return, for each row of ``near`` (world indices) that a driver moves, the driver and its own index."""
        return {row: self._driven[index] for row, index in enumerate(near.tolist()) if index in self._driven}

    # --- reading the world ------------------------------------------------------------------------------------

    def obstacle_positions(self) -> NDArray[np.float64]:
        """Return (N, 2) every obstacle's reference point now [m]: linear ones read from pymunk in bulk, driven
        ones from their drivers (pymunk carries those only to within rounding of their exact poses).

        With static obstacles only, the array is the world's own: do not modify it."""
        if not self._bodies:
            return self._static_positions
        positions = np.empty((len(self.obstacles), 2))
        if self._any_linear:
            self._buffer.clear()
            pymunk.batch.get_space_bodies(self.space, pymunk.batch.BodyFields.POSITION, self._buffer)
            # Bodies come in the order they were added: the moving obstacles, then the robot.
            positions[: self.n_moving] = np.frombuffer(self._buffer.float_buf(), dtype=np.float64).reshape(-1, 2)[
                : self.n_moving
            ]
        positions[self.n_moving :] = self._static_positions
        for driver in self.drivers:
            positions[driver.indices] = driver.positions
        return positions

    def obstacle_shapes(self) -> NDArray[np.float64]:
        """Return (N, MAX_VERTICES, 2) every obstacle's vertices around its reference point now, turned as its
        body has turned [m] (the world's own `local_vertices` where no obstacle turns: do not modify it)."""
        if not self.angles.any():
            return self.local_vertices
        return turned_polygons(self.local_vertices, self.angles)

    def obstacle_distances(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return (N,) the distance [m] from the robot's centre to each obstacle (0 inside), given their
        reference points ``positions`` (N, 2) [m] (`obstacle_positions`)."""
        edges = self._local_edges
        robot = np.array(self.state[:2])
        return point_turned_polygon_distances(
            robot, positions, self.angles, self.local_vertices, edges.vectors, edges.inverse_length_sq
        )

    def obstacle_goals(self) -> NDArray[np.float64]:
        """Return (N, 2) each crowd agent's current goal [m], NaN for the other obstacles."""
        goals = np.full((len(self.obstacles), 2), np.nan)
        for driver in self.drivers:
            if isinstance(driver, CrowdDriver):
                goals[driver.indices] = driver.current_goals
        return goals

    def obstacle_polygons(self) -> NDArray[np.float64]:
        """Return (N, MAX_VERTICES, 2) every obstacle's vertices now, world frame [m]."""
        return self.obstacle_shapes() + self.obstacle_positions()[:, None, :]


def _drivers(obstacles: list[Obstacle], scene: Scene, robot: DifferentialDriveRobot, dt: float) -> list[MotionDriver]:
    """Return a driver per motion model of the obstacles that are neither linear nor static."""
    radii = np.array([np.hypot(o.vertices[:, 0], o.vertices[:, 1]).max() for o in obstacles])
    positions = np.array([o.position for o in obstacles]).reshape(-1, 2)

    def of(kind: type) -> list[int]:
        return [i for i, o in enumerate(obstacles) if isinstance(o.model, kind)]

    drivers: list[MotionDriver] = []
    if unicycles := of(UnicycleMotion):
        motions = [obstacles[i].model for i in unicycles]
        drivers.append(UnicycleDriver(unicycles, positions[unicycles], radii[unicycles], motions, scene.arena))  # type: ignore[arg-type]
    if waypoints := of(WaypointMotion):
        motions = [obstacles[i].model for i in waypoints]
        drivers.append(WaypointDriver(waypoints, positions[waypoints], radii[waypoints], motions))  # type: ignore[arg-type]
    if agents := of(CrowdMotion):
        settings = scene.crowd or OrcaSettings()
        statics = [o.vertices + o.position for o in obstacles if o.is_static]
        seen = (robot.radius, scene.start[:2]) if settings.robot_visible else None
        motions = [obstacles[i].model for i in agents]
        drivers.append(CrowdDriver(agents, positions[agents], radii[agents], motions, settings, dt, statics, seen))  # type: ignore[arg-type]
    return drivers


def _robot_sagitta(ends: tuple[Pose, Pose]) -> float:
    """Return how far [m] the robot's path strays from a `_CHORDS_PER_SUBSTEP`-th chord of the substep between the
    poses ``ends``: the chord's length times its turn over 8, the path an arc over so short a stretch."""
    (x0, y0, theta0), (x1, y1, theta1) = ends[0][:3], ends[1][:3]
    return math.hypot(x1 - x0, y1 - y0) * abs(theta1 - theta0) / (8.0 * _CHORDS_PER_SUBSTEP**2)


def _chord_times(h: float, sagitta: float) -> FloatArray:
    """Return the times [s] within a substep of length ``h`` that end the robot's chords: `_CHORDS_PER_SUBSTEP`
    of them, or as many times more as bring a chord's ``sagitta`` [m] within `_SAGITTA` (it falls with the
    square of their number)."""
    count = _CHORDS_PER_SUBSTEP * max(1, math.ceil(math.sqrt(sagitta / _SAGITTA)))
    return h * np.arange(count + 1) / count


def _distance_to_chord(point: tuple[float, float], a: Pose, b: Pose) -> float:
    """Return the distance [m] from ``point`` to the segment between the positions of poses ``a`` and ``b``."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    px, py = point[0] - a[0], point[1] - a[1]
    length_sq = dx * dx + dy * dy
    along = min(max((px * dx + py * dy) / length_sq, 0.0), 1.0) if length_sq > 0.0 else 0.0
    return math.hypot(px - along * dx, py - along * dy)
