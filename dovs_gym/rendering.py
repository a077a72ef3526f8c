"""Drawing one picture of the world with pygame: the data a picture shows (`Frame`) and the `Renderer`.

The renderer knows nothing of the simulator: the environment fills a `Frame` (world frame, SI units) and
hands it over. pygame is imported only when a `Renderer` is made, so the simulator runs without it.
"""

from __future__ import annotations

import itertools
import math
import os
import sys
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np
from gymnasium.error import DependencyNotInstalled
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    import pygame

__all__ = [
    "COLLISION_COLOR",
    "GOAL_COLOR",
    "MOVING_OBSTACLE_COLORS",
    "ROBOT_COLOR",
    "STATIC_OBSTACLE_COLOR",
    "Frame",
    "Renderer",
    "world_to_pixels",
]

RGB = tuple[int, int, int]

ROBOT_COLOR: Final[RGB] = (31, 119, 180)
COLLISION_COLOR: Final[RGB] = (214, 39, 40)
GOAL_COLOR: Final[RGB] = (44, 160, 44)
STATIC_OBSTACLE_COLOR: Final[RGB] = (90, 90, 90)
# Moving obstacle i gets colour i modulo this cycle, which leaves out red, blue and green: those mark
# the collision, the robot and the goal.
MOVING_OBSTACLE_COLORS: Final[tuple[RGB, ...]] = (
    (255, 127, 14),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (23, 190, 207),
)
_BACKGROUND: Final[RGB] = (250, 250, 247)
_GRID: Final[RGB] = (222, 222, 218)
_BORDER: Final[RGB] = (160, 160, 155)
_PATH: Final[RGB] = (70, 130, 200)
_TEXT: Final[RGB] = (40, 40, 40)
_MARGIN: Final = 0.03  # fraction of the picture's smaller side left free around the bounds
_ARROW_HEAD: Final = 9.0  # length of an arrow's head [px]
_RENDER_MODES: Final = ("human", "rgb_array")
_showing: weakref.WeakSet[Renderer] = weakref.WeakSet()
"""The renderers that show in pygame's one display window (it is shut when the last of them closes; one collected
without closing drops out)."""


@dataclass(frozen=True)
class Frame:
    """What one picture of the world shows, in the world frame.

    Attributes:
        time: time since reset [s].
        robot_pose: the robot's x [m], y [m] and heading theta [rad].
        robot_radius: radius of the robot's disc [m].
        goal: the goal's position [m].
        goal_radius: the goal counts as reached within this distance of it [m].
        obstacles: each obstacle's (V_i, 2) polygon vertices, counter-clockwise [m]; obstacle i must be the
            same body in every frame of an episode, so that it keeps its colour.
        obstacle_velocities: (N, 2) each obstacle's velocity [m/s] (zero rows stand now).
        path: (K, 2) the robot's positions so far [m].
        bounds: x_min, x_max, y_min, y_max of the view [m].
        collision: whether the robot touches an obstacle (it is drawn red).
        obstacle_turn_rates: (N,) how fast each obstacle's velocity turns [rad/s] (its predicted path is drawn
            as an arc), or None for straight lines.
        obstacle_goals: (N, 2) each crowd agent's current goal [m], NaN rows for the other obstacles, or None.
        arena: (x_min, y_min, x_max, y_max) where bouncing obstacles turn back [m], or None.
        static: (N,) whether each obstacle is a static one of the scene (drawn grey), or None: those that stand
            now (zero velocity and turn rate). Given, an obstacle that stops for a while keeps its colour.
    """

    time: float
    robot_pose: tuple[float, float, float]
    robot_radius: float
    goal: tuple[float, float]
    goal_radius: float
    obstacles: Sequence[NDArray[np.float64]]
    obstacle_velocities: NDArray[np.float64]
    path: NDArray[np.float64]
    bounds: tuple[float, float, float, float]
    collision: bool
    obstacle_turn_rates: NDArray[np.float64] | None = None
    obstacle_goals: NDArray[np.float64] | None = None
    arena: tuple[float, float, float, float] | None = None
    static: NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        x_min, x_max, y_min, y_max = self.bounds
        if not (x_max > x_min and y_max > y_min):
            raise ValueError(f"Frame.bounds must be (x_min, x_max, y_min, y_max) with min < max, got {self.bounds}")
        if not self.robot_radius > 0.0 or not self.goal_radius >= 0.0:
            raise ValueError(
                f"Frame needs robot_radius > 0 and goal_radius >= 0 [m], got {self.robot_radius} and {self.goal_radius}"
            )
        if np.shape(self.obstacle_velocities) != (len(self.obstacles), 2):
            raise ValueError(
                f"Frame.obstacle_velocities must have shape ({len(self.obstacles)}, 2), a row per obstacle, "
                f"got {np.shape(self.obstacle_velocities)}"
            )

    @property
    def moving(self) -> NDArray[np.bool_]:
        """Return (N,) whether each obstacle is drawn as a moving one: not static in the scene (`static`), or
        where that is not given, moving now (a non-zero velocity, or turning on the spot)."""
        if self.static is not None:
            return ~np.asarray(self.static, dtype=bool)
        moving = np.any(np.asarray(self.obstacle_velocities) != 0.0, axis=1)
        if self.obstacle_turn_rates is not None:
            moving |= np.asarray(self.obstacle_turn_rates) != 0.0
        return moving

    def predicted_path(self, i: int, horizon: float = 1.0, n_points: int = 16) -> NDArray[np.float64]:
        """Return (n_points, 2) where obstacle ``i``'s centre (its vertices' mean) would be over the next
        ``horizon`` [s] at its velocity and turn rate now: an arc of a turning obstacle, else a line [m]."""
        from dovs_gym.motion import arc_displacement

        centre = np.mean(np.asarray(self.obstacles[i], dtype=np.float64), axis=0)
        vx, vy = np.asarray(self.obstacle_velocities[i], dtype=np.float64)
        rate = 0.0 if self.obstacle_turn_rates is None else float(self.obstacle_turn_rates[i])
        t = np.linspace(0.0, horizon, n_points)
        speed, heading = np.full_like(t, math.hypot(vx, vy)), np.full_like(t, math.atan2(vy, vx))
        shift: NDArray[np.float64] = arc_displacement(speed, heading, np.full_like(t, rate), t)
        return centre + shift

    def goal_of(self, i: int) -> NDArray[np.float64] | None:
        """Return crowd agent ``i``'s current goal [m], or None for an obstacle without one."""
        if self.obstacle_goals is None or not np.all(np.isfinite(self.obstacle_goals[i])):
            return None
        return np.asarray(self.obstacle_goals[i], dtype=np.float64)


@dataclass(frozen=True)
class _View:
    """The map from the world [m] onto a picture [px]: the bounds centred, the aspect ratio kept."""

    scale: float  # [px/m]
    centre: tuple[float, float]  # the world point at the picture's centre [m]
    size: tuple[int, int]  # width, height [px]

    @classmethod
    def fit(cls, bounds: tuple[float, float, float, float], size: tuple[int, int]) -> _View:
        x_min, x_max, y_min, y_max = bounds
        width, height = size
        scale = min(width / (x_max - x_min), height / (y_max - y_min)) * (1.0 - 2.0 * _MARGIN)
        return cls(scale, (0.5 * (x_min + x_max), 0.5 * (y_min + y_max)), size)

    def to_pixels(self, points: ArrayLike) -> NDArray[np.float64]:
        """Return the pixel coordinates (x right, y down) [px] of world points (..., 2) [m]."""
        p = np.asarray(points, dtype=np.float64)
        x = 0.5 * self.size[0] + (p[..., 0] - self.centre[0]) * self.scale
        y = 0.5 * self.size[1] - (p[..., 1] - self.centre[1]) * self.scale
        return np.stack([x, y], axis=-1)

    def visible(self) -> tuple[float, float, float, float]:
        """Return the x_min, x_max, y_min, y_max [m] of the whole picture, margins included."""
        half_w = 0.5 * self.size[0] / self.scale
        half_h = 0.5 * self.size[1] / self.scale
        cx, cy = self.centre
        return cx - half_w, cx + half_w, cy - half_h, cy + half_h


def world_to_pixels(
    points: ArrayLike, bounds: tuple[float, float, float, float], size: tuple[int, int]
) -> NDArray[np.float64]:
    """Return the pixel coordinates (x right, y down) [px] at which a `Renderer` draws world points [m].

    Args:
        points: (..., 2) world points [m].
        bounds: the frame's x_min, x_max, y_min, y_max [m].
        size: the picture's width and height [px].
    """
    return _View.fit(bounds, size).to_pixels(points)


class Renderer:
    """Draws `Frame`s into a window ("human") or into arrays ("rgb_array").

    Args:
        render_mode: "human" opens a window and shows each frame at ``fps``; "rgb_array" returns each frame as
            an (H, W, 3) uint8 array and needs no display.
        size: width and height of the picture [px]; the world keeps its aspect ratio inside it.
        fps: frames a second shown in "human" mode [1/s].
    """

    def __init__(self, render_mode: str, size: tuple[int, int] = (600, 600), fps: int = 5) -> None:
        if render_mode not in _RENDER_MODES:
            raise ValueError(f"render_mode must be one of {_RENDER_MODES}, got {render_mode!r}")
        if len(size) != 2 or min(size) <= 0:
            raise ValueError(f"size must be (width, height) in pixels, both > 0, got {size}")
        if fps <= 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        try:
            import pygame
        except ImportError as e:
            raise DependencyNotInstalled('pygame is not installed, run `pip install "dovs-gym[render]"`') from e
        if render_mode == "rgb_array" and _no_display():
            # Nothing here opens a window, but pygame code sharing the process may; keep it from failing.
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        self.render_mode = render_mode
        self.size = (int(size[0]), int(size[1]))
        self.fps = fps
        self._canvas = pygame.Surface(self.size)
        self._font = _load_font(max(14, min(self.size) // 25))
        self._window: pygame.Surface | None = None
        self._clock: pygame.time.Clock | None = None
        if render_mode == "human":
            pygame.display.init()
            pygame.display.set_caption("dovs-gym")
            self._window = pygame.display.set_mode(self.size)
            self._clock = pygame.time.Clock()
            _showing.add(self)

    def render(self, frame: Frame) -> NDArray[np.uint8] | None:
        """Return the frame as an (H, W, 3) uint8 array ("rgb_array"), or show it, return None ("human")."""
        import pygame

        self._draw(frame)
        if self._window is None or self._clock is None:
            # Row-major RGB bytes are already (H, W, 3); the copy makes the array writable.
            pixels = np.frombuffer(pygame.image.tobytes(self._canvas, "RGB"), dtype=np.uint8)
            return pixels.reshape(self.size[1], self.size[0], 3).copy()
        self._window.blit(self._canvas, (0, 0))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(self.fps)
        return None

    def close(self) -> None:
        """Close the window, if one is open (pygame's one display, shut once no other renderer shows in it)."""
        import pygame

        if self._window is not None:
            _showing.discard(self)
            if not _showing:
                pygame.display.quit()
            self._window = None
            self._clock = None

    def _draw(self, frame: Frame) -> None:
        """Draw the frame onto the canvas, back to front."""
        surface = self._canvas
        view = _View.fit(frame.bounds, self.size)
        surface.fill(_BACKGROUND)
        _draw_grid(surface, view, frame.bounds)
        _draw_arena(surface, view, frame.arena)
        _draw_path(surface, view, frame.path)
        _draw_obstacles(surface, view, frame)
        _draw_goal(surface, view, frame)
        _draw_robot(surface, view, frame)
        if self._font is not None:
            text = self._font.render(f"t = {frame.time:.1f} s", True, _TEXT)
            surface.blit(text, (8, 6))


def _no_display() -> bool:
    """Return whether this is a Linux machine with neither an X11 nor a Wayland display."""
    return sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _load_font(size: int) -> pygame.font.Font | None:
    """Return pygame's default font at ``size`` [px], or None where pygame was built without fonts."""
    import pygame

    try:
        pygame.font.init()
        return pygame.font.Font(None, size)
    except (ImportError, NotImplementedError, pygame.error):
        return None


def _ints(points: NDArray[np.float64]) -> list[tuple[int, int]]:
    """Return pixel points [px] rounded to the integers pygame.gfxdraw takes."""
    return [(round(x), round(y)) for x, y in points]


def _polygon(surface: pygame.Surface, points: NDArray[np.float64], color: RGB) -> None:
    """Fill a polygon of pixel points [px] with an anti-aliased edge."""
    from pygame import gfxdraw

    corners = _ints(points)
    gfxdraw.filled_polygon(surface, corners, color)
    gfxdraw.aapolygon(surface, corners, color)


def _disc(surface: pygame.Surface, centre: NDArray[np.float64], radius: float, color: RGB) -> None:
    """Fill a disc of ``radius`` [px] with an anti-aliased edge."""
    from pygame import gfxdraw

    x, y, r = round(centre[0]), round(centre[1]), max(1, round(radius))
    gfxdraw.filled_circle(surface, x, y, r, color)
    gfxdraw.aacircle(surface, x, y, r, color)


def _thick_line(
    surface: pygame.Surface, start: NDArray[np.float64], end: NDArray[np.float64], width: float, color: RGB
) -> None:
    """Draw an anti-aliased segment ``width`` [px] wide, as the thin rectangle around it."""
    direction = end - start
    length = float(np.hypot(*direction))
    if length < 1e-9:
        return
    normal = np.array([-direction[1], direction[0]]) * (0.5 * width / length)
    _polygon(surface, np.array([start + normal, end + normal, end - normal, start - normal]), color)


def _arrow(surface: pygame.Surface, start: NDArray[np.float64], end: NDArray[np.float64], color: RGB) -> None:
    """Draw an arrow from ``start`` to ``end`` [px], its head inside the segment."""
    direction = end - start
    length = float(np.hypot(*direction))
    if length < 1.0:
        return
    unit = direction / length
    head = min(_ARROW_HEAD, 0.6 * length)
    base = end - unit * head
    normal = np.array([-unit[1], unit[0]]) * (0.45 * head)
    _thick_line(surface, start, base, 2.5, color)
    _polygon(surface, np.array([end, base + normal, base - normal]), color)


def _draw_grid(surface: pygame.Surface, view: _View, bounds: tuple[float, float, float, float]) -> None:
    """Draw lines every metre over the whole picture and a border around the bounds."""
    import pygame

    x_lo, x_hi, y_lo, y_hi = view.visible()
    width, height = view.size
    for x in range(math.ceil(x_lo), math.floor(x_hi) + 1):
        px = round(view.to_pixels((x, 0.0))[0])
        pygame.draw.line(surface, _GRID, (px, 0), (px, height))
    for y in range(math.ceil(y_lo), math.floor(y_hi) + 1):
        py = round(view.to_pixels((0.0, y))[1])
        pygame.draw.line(surface, _GRID, (0, py), (width, py))
    x_min, x_max, y_min, y_max = bounds
    corners = view.to_pixels([(x_min, y_min), (x_max, y_min), (x_max, y_max), (x_min, y_max)])
    pygame.draw.lines(surface, _BORDER, True, _ints(corners))


def _draw_goal(surface: pygame.Surface, view: _View, frame: Frame) -> None:
    """Draw the goal as a translucent disc of goal_radius with a cross at its centre."""
    from pygame import gfxdraw

    centre = view.to_pixels(frame.goal)
    radius = max(4, round(frame.goal_radius * view.scale))
    x, y = round(centre[0]), round(centre[1])
    gfxdraw.filled_circle(surface, x, y, radius, (*GOAL_COLOR, 50))
    gfxdraw.aacircle(surface, x, y, radius, GOAL_COLOR)
    arm = 0.5 * radius
    for dx, dy in ((arm, arm), (arm, -arm)):
        offset = np.array([dx, dy])
        _thick_line(surface, centre - offset, centre + offset, 2.0, GOAL_COLOR)


def _draw_path(surface: pygame.Surface, view: _View, path: NDArray[np.float64]) -> None:
    """Draw the robot's positions so far as an anti-aliased polyline."""
    import pygame

    if len(path) >= 2:
        pygame.draw.aalines(surface, _PATH, False, view.to_pixels(path).tolist())


def _draw_obstacles(surface: pygame.Surface, view: _View, frame: Frame) -> None:
    """Draw static obstacles grey and moving ones coloured, each with an arrow along its predicted path over 1 s
    (an arc for a turning one), and a crowd agent's goal as a cross joined to it by a thin line."""
    colors = [
        MOVING_OBSTACLE_COLORS[i % len(MOVING_OBSTACLE_COLORS)] if moving else STATIC_OBSTACLE_COLOR
        for i, moving in enumerate(frame.moving)
    ]
    for vertices, color in zip(frame.obstacles, colors, strict=True):
        _polygon(surface, view.to_pixels(vertices), color)
    # Arrows after all polygons, so that an overlapping obstacle cannot hide one.
    for i, (vertices, velocity, moving, color) in enumerate(
        zip(frame.obstacles, frame.obstacle_velocities, frame.moving, colors, strict=True)
    ):
        if not moving:
            continue
        centre = np.mean(np.asarray(vertices, dtype=np.float64), axis=0)
        goal = frame.goal_of(i)
        if goal is not None:
            _draw_agent_goal(surface, view.to_pixels(centre), view.to_pixels(goal), color)
        if frame.obstacle_turn_rates is None or frame.obstacle_turn_rates[i] == 0.0:
            _arrow(surface, view.to_pixels(centre), view.to_pixels(centre + velocity * 1.0), _darker(color))
        else:
            path = view.to_pixels(frame.predicted_path(i))
            for start, end in itertools.pairwise(path[:-2]):
                _thick_line(surface, start, end, 2.5, _darker(color))
            _arrow(surface, path[-3], path[-1], _darker(color))


def _draw_agent_goal(
    surface: pygame.Surface, centre: NDArray[np.float64], goal: NDArray[np.float64], color: RGB
) -> None:
    """Draw a crowd agent's goal [px] as a cross in its colour, joined to its centre by a thin line."""
    import pygame

    pygame.draw.aaline(surface, color, centre.tolist(), goal.tolist())
    for dx, dy in ((5.0, 5.0), (5.0, -5.0)):
        offset = np.array([dx, dy])
        _thick_line(surface, goal - offset, goal + offset, 2.0, _darker(color))


def _draw_arena(surface: pygame.Surface, view: _View, arena: tuple[float, float, float, float] | None) -> None:
    """Draw the arena's edge, where bouncing obstacles turn back, as a thin dark outline."""
    import pygame

    if arena is None:
        return
    x_min, y_min, x_max, y_max = arena
    corners = view.to_pixels([(x_min, y_min), (x_max, y_min), (x_max, y_max), (x_min, y_max)])
    pygame.draw.lines(surface, _TEXT, True, _ints(corners), 1)


def _draw_robot(surface: pygame.Surface, view: _View, frame: Frame) -> None:
    """Draw the robot's disc, red on collision, with a white line from its centre along its heading."""
    x, y, theta = frame.robot_pose
    centre = view.to_pixels((x, y))
    radius = frame.robot_radius * view.scale
    color = COLLISION_COLOR if frame.collision else ROBOT_COLOR
    _disc(surface, centre, radius, color)
    tip = view.to_pixels((x + frame.robot_radius * math.cos(theta), y + frame.robot_radius * math.sin(theta)))
    _thick_line(surface, centre, tip, max(2.0, 0.15 * radius), (255, 255, 255))


def _darker(color: RGB) -> RGB:
    """Return the colour at 60 % of its brightness."""
    r, g, b = color
    return round(0.6 * r), round(0.6 * g), round(0.6 * b)
