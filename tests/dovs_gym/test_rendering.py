"""Tests of the pygame renderer and the matplotlib episode pictures, headless."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from dovs_gym.rendering import COLLISION_COLOR, ROBOT_COLOR, Frame, Renderer, world_to_pixels

pytest.importorskip("pygame")

SIZE = (300, 240)
BOUNDS = (-4.0, 4.0, -4.0, 4.0)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def headless(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")


def square(cx: float, cy: float, half: float) -> NDArray[np.float64]:
    """Return the counter-clockwise corners [m] of an axis-aligned square."""
    return np.array([[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half], [cx - half, cy + half]])


def make_frame(
    robot_xy: tuple[float, float] = (-2.0, -1.0),
    collision: bool = False,
    time: float = 2.5,
    shift: float = 0.0,
) -> Frame:
    """Return a frame with one static and two moving obstacles, all ``shift`` [m] to the right."""
    obstacles = [
        square(1.0 + shift, 2.0, 0.4),
        square(2.5 + shift, -1.0, 0.3),
        square(-1.0 + shift, 2.5, 0.5),
    ]
    velocities = np.array([[0.0, 0.0], [-0.5, 0.2], [0.3, -0.6]])
    path = np.array([[-3.5, -3.0], [-3.0, -2.0], [-2.5, -1.5]])
    return Frame(
        time=time,
        robot_pose=(*robot_xy, 0.5),
        robot_radius=0.3,
        goal=(3.0, 3.0),
        goal_radius=0.3,
        obstacles=obstacles,
        obstacle_velocities=velocities,
        path=path,
        bounds=BOUNDS,
        collision=collision,
    )


def render(frame: Frame) -> NDArray[np.uint8]:
    image = Renderer("rgb_array", size=SIZE).render(frame)
    assert image is not None
    return image


def to_px(points: ArrayLike) -> NDArray[np.float64]:
    """Return the pixel coordinates [px] of world points [m] in the test's pictures."""
    return world_to_pixels(points, BOUNDS, SIZE)


def pixel(image: NDArray[np.uint8], xy: tuple[float, float], offset: tuple[float, float] = (0.0, 0.0)) -> tuple:
    """Return the colour of the pixel at the world point ``xy + offset`` [m]."""
    col, row = np.rint(to_px(np.add(xy, offset))).astype(int)
    return tuple(int(c) for c in image[row, col])


def test_rgb_array_is_a_picture() -> None:
    image = render(make_frame())
    assert image.shape == (SIZE[1], SIZE[0], 3)
    assert image.dtype == np.uint8
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # shapes, anti-aliased edges, text


def test_robot_is_drawn_where_it_is_and_moves_with_it() -> None:
    a, b = (-2.0, -1.0), (0.5, -2.5)
    image_a, image_b = render(make_frame(robot_xy=a)), render(make_frame(robot_xy=b))
    behind = (-0.15, 0.0)  # a point in the disc away from the heading line [m]
    assert pixel(image_a, a, behind) == ROBOT_COLOR
    assert pixel(image_b, b, behind) == ROBOT_COLOR
    assert pixel(image_a, b, behind) != ROBOT_COLOR
    assert pixel(image_b, a, behind) != ROBOT_COLOR
    # Nothing else changed: every differing pixel lies within the robot's disc (and 2 px of edge) at a or b.
    rows, cols = np.nonzero(np.any(image_a != image_b, axis=-1))
    changed = np.column_stack([cols, rows])
    radius_px = 0.3 * (to_px((1.0, 0.0))[0] - to_px((0.0, 0.0))[0])
    near = [np.hypot(*(changed - to_px(p)).T) <= radius_px + 2.0 for p in (a, b)]
    assert len(changed) > 0
    assert np.all(near[0] | near[1])


def test_collision_is_red() -> None:
    def red_pixels(image: NDArray[np.uint8]) -> int:
        return int(np.sum(np.all(image == COLLISION_COLOR, axis=-1)))

    assert red_pixels(render(make_frame())) == 0
    assert red_pixels(render(make_frame(collision=True))) > 100


def test_obstacles_move_in_the_picture() -> None:
    centre = (1.0, 2.0)  # of the static square, which the shift moves off this point
    assert pixel(render(make_frame()), centre) != pixel(render(make_frame(shift=1.5)), centre)


def test_rendering_is_deterministic() -> None:
    renderer = Renderer("rgb_array", size=SIZE)
    first, second = renderer.render(make_frame()), renderer.render(make_frame())
    assert first is not None and second is not None
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, render(make_frame()))


def test_time_is_written() -> None:
    early, late = render(make_frame(time=1.0)), render(make_frame(time=37.2))
    differs = np.any(early != late, axis=-1)
    assert differs.any()
    rows, cols = np.nonzero(differs)
    assert rows.max() < SIZE[1] // 4 and cols.max() < SIZE[0] // 2  # only in the top-left corner


def test_human_mode_shows_a_window() -> None:
    import pygame

    renderer = Renderer("human", size=SIZE, fps=1000)
    try:
        assert renderer.render(make_frame()) is None
        window = pygame.display.get_surface()
        assert window is not None and window.get_size() == SIZE
        shown = pygame.surfarray.pixels3d(window).transpose(1, 0, 2)  # (H, W, 3), as rgb_array gives it
        np.testing.assert_array_equal(shown, render(make_frame()))
    finally:
        renderer.close()


def test_closing_one_window_leaves_the_others_showing() -> None:
    import pygame

    first, second = Renderer("human", size=SIZE, fps=1000), Renderer("human", size=SIZE, fps=1000)
    first.close()
    try:
        assert pygame.display.get_init()
        assert second.render(make_frame()) is None
    finally:
        second.close()
    assert not pygame.display.get_init()


def test_a_window_left_open_by_a_collected_renderer_does_not_keep_the_display() -> None:
    import gc

    import pygame

    forgotten, kept = Renderer("human", size=SIZE, fps=1000), Renderer("human", size=SIZE, fps=1000)
    del forgotten  # never closed
    gc.collect()
    kept.close()
    assert not pygame.display.get_init()


def test_an_obstacle_that_stops_keeps_its_colour() -> None:
    from dataclasses import replace

    from dovs_gym.rendering import MOVING_OBSTACLE_COLORS, STATIC_OBSTACLE_COLOR

    stopped = replace(make_frame(), obstacle_velocities=np.zeros((3, 2)))
    centre = (2.5, -1.0)  # of obstacle 1, which moves in make_frame's frame
    assert pixel(render(stopped), centre) == STATIC_OBSTACLE_COLOR  # standing, and nothing says it moves
    flagged = replace(stopped, static=np.array([True, False, False]))
    assert pixel(render(flagged), centre) == MOVING_OBSTACLE_COLORS[1]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"render_mode": "ansi"}, "render_mode"), ({"render_mode": "rgb_array", "size": (0, 10)}, "size")],
)
def test_bad_renderer_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Renderer(**kwargs)


def test_bad_frame_is_refused() -> None:
    with pytest.raises(ValueError, match="obstacle_velocities"):
        Frame(
            0.0,
            (0, 0, 0),
            0.3,
            (1, 1),
            0.3,
            [square(0, 0, 1)],
            np.zeros((2, 2)),
            np.zeros((0, 2)),
            (0, 1, 0, 1),
            False,
        )
    with pytest.raises(ValueError, match="bounds"):
        Frame(0.0, (0, 0, 0), 0.3, (1, 1), 0.3, [], np.zeros((0, 2)), np.zeros((0, 2)), (1, 0, 0, 1), False)


def assert_png_picture(path: Path) -> None:
    """Assert that ``path`` is a PNG that matplotlib reads back as a non-uniform image."""
    import matplotlib.image

    assert path.read_bytes()[:8] == PNG_SIGNATURE
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert np.ptp(image[..., :3]) > 0.5


def test_plot_episode_writes_a_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from dovs_gym.plotting import plot_episode

    frames = [
        make_frame(robot_xy=(-3.0 + 0.2 * k, -2.0 + 0.1 * k), time=0.25 * k, shift=0.05 * k, collision=k == 19)
        for k in range(20)
    ]
    out = tmp_path / "episode.png"
    plot_episode(frames, out, title="test")
    assert_png_picture(out)
    with pytest.raises(ValueError, match="at least one frame"):
        plot_episode([], tmp_path / "empty.png")


def test_plot_velocity_profiles_writes_a_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from dovs_gym.plotting import plot_velocity_profiles

    times = np.arange(50) * 0.1
    out = tmp_path / "velocity.png"
    plot_velocity_profiles(times, np.minimum(0.35 * times, 0.7), np.sin(times), out, title="test")
    assert_png_picture(out)
    with pytest.raises(ValueError, match="1-D"):
        plot_velocity_profiles(times, times[:-1], times, tmp_path / "bad.png")


def test_importing_needs_neither_pygame_nor_matplotlib() -> None:
    code = "import sys, dovs_gym.plotting; print('pygame' in sys.modules, 'matplotlib' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["False", "False"]
