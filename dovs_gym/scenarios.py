"""A registry of seeded scenario generators: where the robot starts, where its goal is, and the obstacles.

Every scenario is a function of the env's random generator and a `ScenarioConfig`, so that an episode is a pure
function of the seed. The world frame has the robot starting at the origin facing +x, the goal on the +x axis.
Every drawn scene is checked: no obstacle touches the robot at the start, none covers the goal, no two obstacles
overlap at t = 0 (later they pass through each other), and no mover reaches the resting robot within
``start_grace``. The paper's two scenes are fixed and keep these rules by construction.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dovs_gym.crowd import OrcaSettings
from dovs_gym.geometry import point_polygon_distance, polygons_overlap
from dovs_gym.motion import (
    CrowdMotion,
    LinearMotion,
    MotionSpec,
    StaticMotion,
    UnicycleDriver,
    UnicycleMotion,
    WaypointMotion,
    arc_displacement,
)

__all__ = [
    "DEFAULT_GOAL_DISTANCE",
    "MOTIONS",
    "SCENARIOS",
    "Obstacle",
    "ScenarioConfig",
    "ScenarioFamily",
    "Scene",
    "disc",
    "generate_scene",
    "register",
    "require_goal_beyond_start",
    "require_goals_beyond_starts",
    "start_goal_distance",
    "straight_run_time",
]

FloatArray = NDArray[np.float64]

MAX_VERTICES = 8
"""The most vertices an obstacle polygon has."""

SPEED_LIMIT = 5.0
"""The fastest an obstacle may move [m/s] (bounds the observation of their velocities)."""

TURN_RATE_LIMIT = 10.0
"""The fastest an obstacle's velocity may turn [rad/s] (bounds the observation of turn rates)."""


@dataclass(frozen=True)
class Obstacle:
    """A convex polygonal obstacle and its motion (`dovs_gym.motion`).

    Attributes:
        vertices: ``(V, 2)`` counter-clockwise vertices around the obstacle's reference point [m].
        position: ``(2,)`` the reference point at t = 0, world frame [m].
        velocity: ``(2,)`` the velocity over the ground at t = 0 [m/s]; with no ``motion``, held for ever.
        motion: how it moves; None is `LinearMotion` at ``velocity`` (static where that is zero).
    """

    vertices: FloatArray
    position: FloatArray
    velocity: FloatArray
    motion: MotionSpec | None = None

    @classmethod
    def moving(cls, vertices: FloatArray, position: FloatArray, motion: MotionSpec) -> Obstacle:
        """Return an obstacle of ``motion``, its initial velocity derived from it (and its position, for
        waypoints, the first waypoint)."""
        velocity = np.zeros(2)
        if isinstance(motion, LinearMotion):
            velocity = np.array(motion.velocity, dtype=np.float64)
        elif isinstance(motion, UnicycleMotion):
            velocity = motion.speed * _unit(motion.heading)
        elif isinstance(motion, WaypointMotion):
            position = np.array(motion.points[0], dtype=np.float64)
            offset = np.subtract(motion.points[1], motion.points[0])
            length = math.hypot(*offset)
            velocity = offset * (motion.speed / length) if length > 0.0 else velocity
        return cls(np.asarray(vertices, dtype=np.float64), np.asarray(position, dtype=np.float64), velocity, motion)

    @property
    def model(self) -> MotionSpec:
        """The obstacle's motion, with None resolved to `LinearMotion` or `StaticMotion`."""
        if self.motion is not None:
            return self.motion
        if not np.any(self.velocity):
            return StaticMotion()
        return LinearMotion((float(self.velocity[0]), float(self.velocity[1])))

    @property
    def is_static(self) -> bool:
        """Whether the obstacle never moves."""
        return isinstance(self.model, StaticMotion)

    @property
    def is_linear(self) -> bool:
        """Whether the obstacle moves at constant velocity (a pymunk body that pymunk moves alone)."""
        return isinstance(self.model, LinearMotion)

    def positions_at(self, times: FloatArray) -> FloatArray:
        """Return (T, 2) the reference point at ``times`` [s], predicted without reaction or walls: the arc of a
        unicycle, the line of a linear mover, straight at the first goal for a crowd agent, the first waypoint
        segment for waypoints (for the scene rules of generated families)."""
        t = np.asarray(times, dtype=np.float64)
        motion = self.model
        if isinstance(motion, UnicycleMotion):
            speed = np.full_like(t, motion.speed)
            rate = np.full_like(t, motion.turn_rate)
            shift: FloatArray = arc_displacement(speed, np.full_like(t, motion.heading), rate, t)
            return self.position + shift
        if isinstance(motion, CrowdMotion):
            offset = np.subtract(motion.goals[0], self.position)
            distance = math.hypot(*offset)
            along = np.minimum(motion.preferred_speed * t, distance)
            return self.position + along[:, None] * (offset / max(distance, 1e-12))
        return self.position + t[:, None] * self.velocity

    def polygon_at(self, time: float) -> FloatArray:
        """Return the world-frame vertices at ``time`` [s] (see `positions_at`; a unicycle's shape turned)."""
        if self.is_static or self.is_linear:
            return self.vertices + self.position + time * self.velocity
        position = self.positions_at(np.array([time]))[0]
        motion = self.model
        if isinstance(motion, UnicycleMotion):
            return self.vertices @ _rotation(motion.turn_rate * time) + position
        return self.vertices + position


@dataclass(frozen=True)
class Scene:
    """One episode's start: the robot's pose, the goal and the obstacles.

    Attributes:
        start: the robot's (x [m], y [m], theta [rad]) at rest.
        goal: the goal's (x, y) [m].
        obstacles: moving and static obstacles.
        arena: (x_min, y_min, x_max, y_max) [m] where bouncing unicycle obstacles turn back, or None.
        time_limit: the episode's time limit [s], or None for the env's.
        crowd: RVO2's settings for the crowd agents, or None for the defaults (CrowdNav's).
    """

    start: tuple[float, float, float]
    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...]
    arena: tuple[float, float, float, float] | None = None
    time_limit: float | None = None
    crowd: OrcaSettings | None = None


DEFAULT_GOAL_DISTANCE = 8.0
"""The start-goal distance of the families that take ``goal_distance`` [m], when none is given."""


@dataclass(frozen=True)
class ScenarioConfig:
    """The parameters every scenario generator reads.

    Attributes:
        n_moving: number of moving obstacles.
        n_static: number of static obstacles.
        speed_range: (lo, hi) range the moving obstacles' speeds are drawn from [m/s].
        goal_distance: distance from start to goal [m].
        size_range: (lo, hi) range of the obstacles' widths across [m].
        vertex_range: (lo, hi) inclusive range of the obstacles' vertex counts.
        robot_radius: the robot's radius [m].
        robot_speed: the robot's top speed v_max [m/s], for timing crossings.
        robot_accel: the robot's linear acceleration a_v [m/s^2], for timing crossings.
        start_clearance: least gap between an obstacle and the robot at the start [m].
        start_grace: no moving obstacle comes within ``start_clearance`` of the resting robot this soon [s].
        goal_clearance: least gap between a static obstacle and the robot's disc at the goal [m].
        motion: the moving obstacles' motion model: ``"linear"``, ``"unicycle"`` or ``"crowd"``.
        turn_rate_range: (lo, hi) range of a unicycle obstacle's turn rate magnitude [rad/s]; its sign is random.
        time_limit: the episode's time limit [s] (a crowd agent made of a line mover heads this far along it).
    """

    n_moving: int = 6
    n_static: int = 0
    speed_range: tuple[float, float] = (0.14, 0.84)
    goal_distance: float = DEFAULT_GOAL_DISTANCE
    size_range: tuple[float, float] = (0.3, 1.2)
    vertex_range: tuple[int, int] = (3, MAX_VERTICES)
    robot_radius: float = 0.3
    robot_speed: float = 0.7
    robot_accel: float = 0.3
    start_clearance: float = 0.5
    start_grace: float = 2.0
    goal_clearance: float = 0.3
    motion: str = "linear"
    turn_rate_range: tuple[float, float] = (0.0, 0.52)
    time_limit: float = 50.0


def start_goal_distance(scene: Scene) -> float:
    """Return the distance [m] from the scene's start to its goal."""
    return math.hypot(scene.goal[0] - scene.start[0], scene.goal[1] - scene.start[1])


def require_goal_beyond_start(distance: float, goal_radius: float) -> None:
    """Raise ValueError where the goal is ``distance`` [m] from the start, within ``goal_radius`` [m] of it: the
    episode would end at the first step, whatever the robot did."""
    if distance <= goal_radius:
        raise ValueError(
            f"the goal is {distance:.3g} m from the start, within goal_radius ({goal_radius:g} m): the episode would "
            "end at once"
        )


def require_goals_beyond_starts(scenes: Sequence[Scene], goal_radius: float, name: str) -> None:
    """`require_goal_beyond_start` of every scene of a suite, the error naming the suite (``name``) and the scene."""
    for k, scene in enumerate(scenes):
        try:
            require_goal_beyond_start(start_goal_distance(scene), goal_radius)
        except ValueError as error:
            raise ValueError(f"{name}: scene {k + 1} of {len(scenes)}: {error}") from None


def straight_run_time(distance: float, speed: float, accel: float) -> float:
    """Return the time [s] a robot starting at rest needs to cover ``distance`` [m] at full acceleration and speed."""
    ramp = speed * speed / (2.0 * accel)
    if distance <= ramp:
        return math.sqrt(2.0 * distance / accel)
    return speed / accel + (distance - ramp) / speed


# --- building blocks --------------------------------------------------------------------------------------------


def random_polygon(rng: np.random.Generator, config: ScenarioConfig) -> FloatArray:
    """Return a random convex polygon around the origin, counter-clockwise, as wide as ``config.size_range``.

    Its vertices lie on an ellipse (a random affine image of a circle, so the polygon is convex) at sorted random
    angles, no gap wider than 0.9 pi so that the origin lies well inside.
    """
    lo, hi = config.vertex_range
    k = int(rng.integers(lo, hi + 1))
    while True:
        angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, k))
        gaps = np.diff(np.append(angles, angles[0] + 2.0 * math.pi))
        if gaps.max() < 0.9 * math.pi and gaps.min() > 0.2:
            break
    width = rng.uniform(*config.size_range)
    aspect = rng.uniform(0.6, 1.0)
    tilt = rng.uniform(0.0, 2.0 * math.pi)
    c, s = math.cos(tilt), math.sin(tilt)
    circle = 0.5 * width * np.stack([np.cos(angles), aspect * np.sin(angles)], axis=1)
    return circle @ np.array([[c, s], [-s, c]])


def _speed(rng: np.random.Generator, config: ScenarioConfig) -> float:
    return float(rng.uniform(*config.speed_range))


def _unit(angle: float) -> FloatArray:
    return np.array([math.cos(angle), math.sin(angle)])


def _turn_rate(rng: np.random.Generator, config: ScenarioConfig) -> float:
    """Return a turn rate [rad/s] of magnitude drawn from ``config.turn_rate_range`` and a random sign."""
    magnitude = rng.uniform(*config.turn_rate_range)
    return float(magnitude if rng.random() < 0.5 else -magnitude)


def _timed_to_meet(
    rng: np.random.Generator, config: ScenarioConfig, heading: float, along: float, lateral: float = 0.0
) -> Obstacle:
    """Return an obstacle heading ``heading`` [rad] that reaches the start-goal line's point ``along`` [m]
    (shifted ``lateral`` [m] across) when a robot driving straight at the goal at full speed does, give or take
    a quarter second. A unicycle obstacle is timed along its own arc, reaching the point with that heading."""
    vertices = random_polygon(rng, config)
    speed = _speed(rng, config)
    meet_time = straight_run_time(along, config.robot_speed, config.robot_accel) + rng.uniform(-0.25, 0.25)
    velocity = speed * _unit(heading)
    meeting_point = np.array([along, lateral])
    if config.motion != "unicycle":
        return Obstacle(vertices, meeting_point - meet_time * velocity, velocity)
    turn_rate = _turn_rate(rng, config)
    start_heading = heading - turn_rate * meet_time
    travelled = arc_displacement(np.array(speed), np.array(start_heading), np.array(turn_rate), np.array(meet_time))
    # The shape is given at the start heading: turned back from the heading it meets the line with.
    vertices = vertices @ _rotation(-turn_rate * meet_time)
    motion = UnicycleMotion(float(speed), float(start_heading), turn_rate)
    return Obstacle.moving(vertices, meeting_point - travelled, motion)


def _rotation(angle: float) -> FloatArray:
    """Return the matrix that turns row vectors counter-clockwise by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, s], [-s, c]])


def _in_motion(rng: np.random.Generator, config: ScenarioConfig, obstacle: Obstacle) -> Obstacle:
    """Return a line mover given ``config.motion``: as it is (linear), turning at a drawn rate from the same
    start (unicycle), or an ORCA agent heading along its line as far as it would drive in the time limit."""
    if obstacle.is_static or not obstacle.is_linear or config.motion == "linear":
        return obstacle
    speed = float(np.hypot(*obstacle.velocity))
    if config.motion == "unicycle":
        heading = math.atan2(obstacle.velocity[1], obstacle.velocity[0])
        return Obstacle.moving(
            obstacle.vertices, obstacle.position, UnicycleMotion(speed, heading, _turn_rate(rng, config))
        )
    goal = obstacle.position + config.time_limit * obstacle.velocity
    return Obstacle.moving(
        obstacle.vertices, obstacle.position, CrowdMotion(((float(goal[0]), float(goal[1])),), speed)
    )


def _crossing_obstacle(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
    along = rng.uniform(1.5, config.goal_distance - 0.5)
    side = rng.choice([-1.0, 1.0])
    heading = side * rng.uniform(math.radians(40.0), math.radians(140.0))
    return _timed_to_meet(rng, config, heading, along)


def _head_on_obstacle(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
    along = rng.uniform(2.0, config.goal_distance - 0.5)
    heading = math.pi + rng.uniform(-math.radians(15.0), math.radians(15.0))
    return _timed_to_meet(rng, config, heading, along, lateral=rng.uniform(-0.4, 0.4))


def _overtaking_obstacle(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
    lo, hi = config.speed_range
    speed = rng.uniform(lo, max(lo, min(hi, 0.6 * config.robot_speed)))
    heading = rng.uniform(-math.radians(10.0), math.radians(10.0))
    position = np.array([rng.uniform(1.5, 0.6 * config.goal_distance), rng.uniform(-0.6, 0.6)])
    return Obstacle(random_polygon(rng, config), position, speed * _unit(heading))


def _random_mover(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
    half_width = 0.5 * config.goal_distance
    position = np.array([rng.uniform(-1.0, config.goal_distance + 1.0), rng.uniform(-half_width, half_width)])
    heading = rng.uniform(-math.pi, math.pi)
    return Obstacle(random_polygon(rng, config), position, _speed(rng, config) * _unit(heading))


def _static_obstacle(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
    position = np.array([rng.uniform(1.0, config.goal_distance - 1.0), rng.uniform(-2.5, 2.5)])
    return Obstacle(random_polygon(rng, config), position, np.zeros(2))


ObstacleSampler = Callable[[np.random.Generator, ScenarioConfig], Obstacle]


def _place(
    rng: np.random.Generator,
    config: ScenarioConfig,
    start: tuple[float, float, float],
    goal: tuple[float, float],
    samplers: list[ObstacleSampler],
    placed: list[Obstacle] | None = None,
    attempts: int = 2000,
    arena: tuple[float, float, float, float] | None = None,
) -> tuple[Obstacle, ...]:
    """Return obstacles drawn from each sampler in turn, redrawing any that breaks the scene's rules."""
    placed = list(placed or [])
    robot = np.array(start[:2])
    goal_point = np.array(goal)
    for sampler in samplers:
        for _ in range(attempts):
            candidate = _in_motion(rng, config, sampler(rng, config))
            if _fits(candidate, placed, robot, goal_point, config, arena):
                placed.append(candidate)
                break
        else:
            raise RuntimeError(
                f"could not place {len(samplers)} obstacles without overlap after {attempts} draws each: "
                "ask for fewer obstacles (or, where the family takes one, a longer goal_distance)"
            )
    return tuple(placed)


def _fits(
    candidate: Obstacle,
    placed: list[Obstacle],
    robot: FloatArray,
    goal: FloatArray,
    config: ScenarioConfig,
    arena: tuple[float, float, float, float] | None = None,
) -> bool:
    """Return whether a new obstacle keeps the scene's rules at t = 0 (a bouncing one turning back at ``arena``)."""
    polygon = candidate.polygon_at(0.0)
    if point_polygon_distance(robot, polygon) < config.robot_radius + config.start_clearance:
        return False
    # Nor may a mover reach the resting robot before it could get away: no collision is inevitable at the start.
    if not candidate.is_static:
        early = np.linspace(0.0, config.start_grace, 9)
        if candidate.is_linear:
            polygons = candidate.vertices + candidate.position + early[:, None, None] * candidate.velocity
        elif isinstance(candidate.motion, UnicycleMotion) and candidate.motion.bounce:
            polygons = _bouncing_polygons(candidate, early, arena)
        else:
            polygons = np.array([candidate.polygon_at(t) for t in early])
        if point_polygon_distance(robot, polygons).min() < config.robot_radius + config.start_clearance:
            return False
    goal_gap = config.robot_radius + (config.goal_clearance if candidate.is_static else 0.0)
    if point_polygon_distance(goal, polygon) <= goal_gap:
        return False
    return not any(polygons_overlap(polygon, other.polygon_at(0.0), gap=0.05) for other in placed)


def _bouncing_polygons(
    obstacle: Obstacle, times: FloatArray, arena: tuple[float, float, float, float] | None
) -> FloatArray:
    """Return (T, V, 2) a bouncing unicycle obstacle's polygons at ``times`` (every 0.25 s from 0) [s], driven
    by the simulator's own driver in substeps of 0.05 s."""
    assert isinstance(obstacle.motion, UnicycleMotion)
    radius = np.hypot(obstacle.vertices[:, 0], obstacle.vertices[:, 1]).max()
    driver = UnicycleDriver([0], obstacle.position[None], np.array([radius]), [obstacle.motion], arena)
    polygons = []
    for t in times:
        while driver.time < t - 1e-9:
            driver.advance(0.05)
        polygons.append(obstacle.vertices @ _rotation(float(driver.angles[0])) + driver.positions[0])
    return np.array(polygons)


# --- the scenarios ----------------------------------------------------------------------------------------------


def _line_scene(
    samplers_for_moving: ObstacleSampler,
) -> Callable[[np.random.Generator, ScenarioConfig], Scene]:
    """Return a scenario: the start-goal line with a static field and movers drawn by one sampler."""

    def generate(rng: np.random.Generator, config: ScenarioConfig) -> Scene:
        start = (0.0, 0.0, 0.0)
        goal = (config.goal_distance, 0.0)
        statics = _place(rng, config, start, goal, [_static_obstacle] * config.n_static)
        obstacles = _place(rng, config, start, goal, [samplers_for_moving] * config.n_moving, list(statics))
        return Scene(start, goal, obstacles)

    return generate


def _paper_scene(obstacles: list[tuple[float, float, float, float, float]]) -> Callable[..., Scene]:
    """Return a fixed scene of the paper's experiments from (x, y, heading [deg], speed, width) per obstacle."""

    def generate(rng: np.random.Generator, config: ScenarioConfig) -> Scene:
        del rng  # fixed scenes: the seed changes nothing
        shapes = [
            np.array([[0.5, -0.3], [0.5, 0.3], [-0.5, 0.3], [-0.5, -0.3]]),
            np.array([[0.4, 0.0], [0.12, 0.38], [-0.32, 0.24], [-0.32, -0.24], [0.12, -0.38]]),
        ]
        built = []
        for i, (x, y, heading, speed, width) in enumerate(obstacles):
            vertices = shapes[i % 2] * width
            built.append(Obstacle(vertices, np.array([x, y]), speed * _unit(math.radians(heading))))
        return Scene((0.0, 0.0, 0.0), (config.goal_distance, 0.0), tuple(built))

    return generate


# The paper's Fig. 4: the robot lets O4, which crosses its path early, pass first, then speeds up to pass before
# O2, O3 and O5. Fig. 5: the same five with directions and speeds lightly changed, so that it passes before all.
PAPER_1 = [
    (1.5, 4.0, -60.0, 0.30, 1.0),  # O1: crosses far ahead of the robot's start, early
    (5.0, -6.0, 95.0, 0.55, 0.8),  # O2
    (6.43, 7.25, -85.0, 0.50, 1.0),  # O3
    (2.6, -2.6, 90.0, 0.60, 1.0),  # O4: reaches the path at ~2.5 m while the robot would be there
    (8.73, -8.37, 105.0, 0.60, 0.8),  # O5
]
PAPER_2 = [
    (1.5, 4.0, -55.0, 0.32, 1.0),
    (5.0, -6.3, 98.0, 0.52, 0.8),
    (6.6, 6.8, -82.0, 0.48, 1.0),
    (2.2, -4.4, 88.0, 0.55, 1.0),  # O4: now arrives after the robot has passed
    (8.6, -7.9, 102.0, 0.58, 0.8),
]

ScenarioGenerator = Callable[[np.random.Generator, ScenarioConfig], Scene]


# --- the DOVS group's arcs, CrowdNav's circle crossing, a crowd among static polygons ---------------------------

ARCS_ROOM = (-4.0, -4.0, 4.0, 4.0)
"""The `arcs` room [m]: its walls are not obstacles; obstacles turn back 0.5 m inside them."""
ARCS_DISC_RADIUS = 0.2
"""The radius of the `arcs` discs [m]."""
HUMAN_RADIUS = 0.3
"""The radius of a crowd agent of `circle_crossing` and `crowd` (CrowdNav's humans) [m]."""


def disc(radius: float, n_vertices: int = MAX_VERTICES) -> FloatArray:
    """Return the regular polygon of ``n_vertices`` that contains the circle of ``radius`` [m] about the origin
    (its edges tangent to the circle), counter-clockwise, the first vertex at angle pi / n."""
    angles = (np.arange(n_vertices) + 0.5) * (2.0 * math.pi / n_vertices)
    return radius / math.cos(math.pi / n_vertices) * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def _inset(box: tuple[float, float, float, float], margin: float) -> tuple[float, float, float, float]:
    x_min, y_min, x_max, y_max = box
    return x_min + margin, y_min + margin, x_max - margin, y_max - margin


def _arcs(rng: np.random.Generator, config: ScenarioConfig) -> Scene:
    """The DOVS group's test: discs turning at drawn rates in an 8 x 8 m room, turning back at its walls; the
    robot and its goal anywhere in the inner 6 x 6 m, at least 4 m apart, the robot facing +x."""
    arena = _inset(ARCS_ROOM, 0.5)
    inner = _inset(ARCS_ROOM, 1.0)
    while True:
        start_xy = rng.uniform(inner[:2], inner[2:])
        goal_xy = rng.uniform(inner[:2], inner[2:])
        if math.dist(start_xy, goal_xy) >= 4.0:
            break
    start = (float(start_xy[0]), float(start_xy[1]), 0.0)
    goal = (float(goal_xy[0]), float(goal_xy[1]))
    shape = disc(ARCS_DISC_RADIUS)

    def sample(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
        position = rng.uniform(arena[:2], arena[2:])
        heading = float(rng.uniform(-math.pi, math.pi))
        motion = UnicycleMotion(_speed(rng, config), heading, _turn_rate(rng, config), bounce=True)
        return Obstacle.moving(shape, position, motion)

    obstacles = _place(rng, config, start, goal, [sample] * config.n_moving, arena=arena)
    return Scene(start, goal, obstacles, arena=arena, time_limit=config.time_limit)


CIRCLE_RADIUS = 4.0
"""The radius of CrowdNav's circle crossing [m]."""
_DISCOMFORT = 0.2  # [m] CrowdNav's discomfort distance, kept between agents' starts and goals


def _circle_crossing(rng: np.random.Generator, config: ScenarioConfig) -> Scene:
    """CrowdNav's test: humans on a circle of 4 m (each point moved by up to 0.5 m in x and y) heading for the
    antipodal point, slowing onto it over their last metre, and stop there; the robot crosses the circle's diameter
    from (0, -4) to (0, 4)."""
    start, goal = (0.0, -CIRCLE_RADIUS, 0.5 * math.pi), (0.0, CIRCLE_RADIUS)
    shape = disc(HUMAN_RADIUS)
    # CrowdNav's own rule: a human starts no nearer to another agent's (the robot's or a human's) start or goal
    # than their radii and its discomfort distance, 0.2 m.
    taken: list[tuple[tuple[float, ...], float]] = [(start[:2], config.robot_radius), (goal, config.robot_radius)]

    def sample(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
        angle = rng.uniform(0.0, 2.0 * math.pi)
        noise = rng.uniform(-0.5, 0.5, 2)
        position = CIRCLE_RADIUS * _unit(angle) + noise
        motion = CrowdMotion(((float(-position[0]), float(-position[1])),), _speed(rng, config))
        return Obstacle.moving(shape, position, motion)

    humans: list[Obstacle] = []
    robot, goal_point = np.array(start[:2]), np.array(goal)
    for _ in range(config.n_moving):
        for _attempt in range(2000):
            candidate = sample(rng, config)
            # The cheap rule first: neither test draws from rng, so the order changes no scene.
            if all(
                math.dist(candidate.position, point) >= HUMAN_RADIUS + radius + _DISCOMFORT for point, radius in taken
            ) and _fits(candidate, [], robot, goal_point, config):
                humans.append(candidate)
                taken += [(tuple(candidate.position), HUMAN_RADIUS), (_first_goal(candidate), HUMAN_RADIUS)]
                break
        else:
            raise RuntimeError(f"could not place {config.n_moving} humans on the circle: ask for fewer")
    # CrowdNav's humans slow onto their goals over their last metre (a preferred velocity of the offset to the
    # goal, capped at 1 m/s).
    return Scene(start, goal, tuple(humans), time_limit=config.time_limit, crowd=OrcaSettings(arrival_time=1.0))


def _first_goal(obstacle: Obstacle) -> tuple[float, float]:
    assert isinstance(obstacle.motion, CrowdMotion)
    return obstacle.motion.goals[0]


_CROWD_GOALS = 16  # goals drawn per agent; after the last it stops


def _crowd(rng: np.random.Generator, config: ScenarioConfig) -> Scene:
    """ORCA agents crossing a room toward random goals, each taking its next goal on arrival, among static
    polygons; the robot drives the room's length from (0, 0) to (goal_distance, 0)."""
    d = config.goal_distance
    room = (-1.0, -0.5 * d, d + 1.0, 0.5 * d)
    start, goal = (0.0, 0.0, 0.0), (d, 0.0)
    shape = disc(HUMAN_RADIUS)

    statics = _place(rng, config, start, goal, [_static_obstacle] * config.n_static)
    walls = [o.polygon_at(0.0) for o in statics]

    def reachable_goal(rng: np.random.Generator) -> tuple[float, float]:
        # ORCA keeps an agent's disc off the static polygons: a goal nearer one than the disc would never be reached.
        while True:
            x, y = rng.uniform(room[:2], room[2:])
            if all(point_polygon_distance(np.array([x, y]), wall) > HUMAN_RADIUS + 0.1 for wall in walls):
                return float(x), float(y)

    def sample(rng: np.random.Generator, config: ScenarioConfig) -> Obstacle:
        position = rng.uniform(room[:2], room[2:])
        goals = tuple(reachable_goal(rng) for _ in range(_CROWD_GOALS))
        return Obstacle.moving(shape, position, CrowdMotion(goals, _speed(rng, config)))

    obstacles = _place(rng, config, start, goal, [sample] * config.n_moving, list(statics))
    return Scene(start, goal, obstacles, time_limit=config.time_limit)


# --- the registry -------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScenarioFamily:
    """A registered family of seeded scenes.

    Attributes:
        name: the name ``scenario=`` takes.
        generate: the scene of a random generator and a `ScenarioConfig`.
        n_moving: the default number of moving obstacles; ``n_static`` of static ones.
        speed_range: the default (lo, hi) speeds of its movers [m/s].
        motions: the obstacle motions it can be asked for; the first is its default.
        time_limit: the default time limit of its episodes [s].
        fixed: its scene is fixed: counts and speeds cannot be changed.
        takes_static: it can hold static obstacles (``n_static``).
        description: one line for listings.
        takes_goal_distance: its goal is ``goal_distance`` ahead (else it places its own: ``goal_distance`` is
            refused), and its default time limit grows with a longer one.
    """

    name: str
    generate: ScenarioGenerator
    n_moving: int
    n_static: int = 0
    speed_range: tuple[float, float] = (0.14, 0.84)
    motions: tuple[str, ...] = ("linear", "unicycle", "crowd")
    time_limit: float = 50.0
    fixed: bool = False
    takes_static: bool = True
    description: str = ""
    takes_goal_distance: bool = True


SCENARIOS: dict[str, ScenarioFamily] = {}
"""Every registered family by name (`register`)."""


def register(
    name: str,
    generate: ScenarioGenerator,
    *,
    n_moving: int,
    n_static: int = 0,
    speed_range: tuple[float, float] = (0.14, 0.84),
    motions: tuple[str, ...] = ("linear", "unicycle", "crowd"),
    time_limit: float = 50.0,
    fixed: bool = False,
    takes_static: bool = True,
    description: str = "",
    takes_goal_distance: bool = True,
) -> ScenarioFamily:
    """Add a family of scenes that ``gym.make(..., scenario=name)`` then draws from; return it.

    ``generate(rng, config)`` must draw everything from ``rng`` (so that an episode is a function of its seed)
    and read the counts, speeds, motion and time limit from ``config`` (a `ScenarioConfig`). The env's
    observation space bounds what its scenes may hold: obstacles at most `SPEED_LIMIT` fast and
    ``dovs_gym.env.MAX_OBSTACLE_WIDTH`` wide (a wider or faster one is observed outside the space; a scene file
    takes any width up to `dovs_gym.scenes.MAX_SHAPE_WIDTH`).

    Raises:
        ValueError: the name is taken, or a motion is unknown.
    """
    if name in SCENARIOS:
        raise ValueError(f"scenario {name!r} is already registered")
    unknown = set(motions) - set(MOTIONS)
    if not motions or unknown:
        raise ValueError(f"motions must be a non-empty subset of {MOTIONS}, got {motions}")
    family = ScenarioFamily(
        name,
        generate,
        n_moving,
        n_static,
        speed_range,
        motions,
        time_limit,
        fixed,
        takes_static,
        description,
        takes_goal_distance,
    )
    SCENARIOS[name] = family
    return family


MOTIONS = ("linear", "unicycle", "crowd")
"""The obstacle motions the env's ``obstacle_motion`` takes."""

_LINE = "the start-goal line (8 m)"
register("crossing", _line_scene(_crossing_obstacle), n_moving=6, description=f"movers timed to cross {_LINE}")
register(
    "head_on", _line_scene(_head_on_obstacle), n_moving=4, description=f"movers timed to meet the robot on {_LINE}"
)
register("overtaking", _line_scene(_overtaking_obstacle), n_moving=3, description="slow movers ahead, the same way")
register("random", _line_scene(_random_mover), n_moving=10, description="movers anywhere, any heading")
register("static", _line_scene(_random_mover), n_moving=0, n_static=8, description="a field of static polygons")
register("mixed", _line_scene(_crossing_obstacle), n_moving=4, n_static=4, description="a static field, crossed")
for _name, _layout, _figure in (("paper_1", PAPER_1, 4), ("paper_2", PAPER_2, 5)):
    register(
        _name,
        _paper_scene(_layout),
        n_moving=5,
        motions=("linear",),
        fixed=True,
        description=f"the paper's Fig. {_figure}",
        takes_goal_distance=False,
    )
register(
    "arcs",
    _arcs,
    n_moving=6,
    speed_range=(0.2, 1.2),
    motions=("unicycle",),
    time_limit=60.0,
    takes_static=False,
    description="the DOVS group's test: turning discs in an 8 x 8 m room",
    takes_goal_distance=False,
)
register(
    "circle_crossing",
    _circle_crossing,
    n_moving=5,
    speed_range=(1.0, 1.0),
    motions=("crowd",),
    time_limit=25.0,
    takes_static=False,
    description="CrowdNav's test: ORCA humans crossing a 4 m circle",
    takes_goal_distance=False,
)
register(
    "crowd",
    _crowd,
    n_moving=10,
    n_static=3,
    speed_range=(0.5, 1.2),
    motions=("crowd",),
    description="ORCA agents toward random goals among static polygons",
)


def generate_scene(name: str, rng: np.random.Generator, config: ScenarioConfig) -> Scene:
    """Return the scene of scenario ``name`` drawn from ``rng``."""
    return SCENARIOS[name].generate(rng, config)
