"""Pictures of whole episodes with matplotlib, as the paper's Fig. 4 draws them.

`plot_episode` draws the trajectory among the obstacles' tracks (Fig. 4a), `plot_velocity_profiles` the linear
and angular velocities against time (Fig. 4b). matplotlib is imported only when a picture is made, and only
through its object interface with the Agg canvas, so a user's chosen backend is left alone.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Final

import numpy as np
from gymnasium.error import DependencyNotInstalled
from numpy.typing import ArrayLike

from dovs_gym.rendering import (
    COLLISION_COLOR,
    GOAL_COLOR,
    MOVING_OBSTACLE_COLORS,
    ROBOT_COLOR,
    STATIC_OBSTACLE_COLOR,
    Frame,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_episode", "plot_velocity_profiles"]

_SNAPSHOT_PERIOD: Final = 1.0  # time between the faded snapshots of the robot and the obstacles [s]
_DPI: Final = 150


def plot_episode(frames: Sequence[Frame], path: str | os.PathLike[str], title: str | None = None) -> None:
    """Write one PNG of a whole episode: the robot's trajectory among the obstacles' tracks.

    The trajectory is coloured by time, with the robot's disc drawn every second; each moving obstacle is
    drawn faded every second and solid at the end, with a dotted track of its centre; static obstacles are
    grey. Start, goal (its circle of goal_radius) and the first collision, if any, are marked.

    Args:
        frames: the episode's frames in time order; obstacle i must be the same body in every frame.
        path: where to write the PNG.
        title: the figure's title, if any.
    """
    if not frames:
        raise ValueError("plot_episode needs at least one frame")
    fig = _new_figure(figsize=_episode_figsize(frames[0].bounds))
    ax = fig.add_subplot()
    snapshots = _snapshot_indices([frame.time for frame in frames])
    _plot_obstacles(ax, frames, snapshots)
    _plot_robot(ax, frames, snapshots)
    _plot_markers(ax, frames)
    x_min, x_max, y_min, y_max = frames[0].bounds
    ax.set(xlim=(x_min, x_max), ylim=(y_min, y_max), xlabel="x [m]", ylabel="y [m]", aspect="equal")
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.set_axisbelow(True)
    fig.legend(loc="outside lower center", ncols=3, fontsize="small", frameon=False)
    if title:
        ax.set_title(title)
    # The equal aspect leaves the axes narrower or shorter than their place; the tight box drops the rest.
    fig.savefig(path, dpi=_DPI, bbox_inches="tight")


def plot_velocity_profiles(
    times: ArrayLike,
    v: ArrayLike,
    w: ArrayLike,
    path: str | os.PathLike[str],
    title: str | None = None,
) -> None:
    """Write one PNG of the robot's linear and angular velocity profiles against time, on two stacked axes.

    Args:
        times: (T,) times [s].
        v: (T,) linear velocities [m/s].
        w: (T,) angular velocities [rad/s].
        path: where to write the PNG.
        title: the figure's title, if any.
    """
    t, v, w = (np.asarray(a, dtype=np.float64) for a in (times, v, w))
    if not (t.ndim == 1 and t.shape == v.shape == w.shape and t.size > 0):
        raise ValueError(f"times, v and w must be 1-D of one non-zero length, got {t.shape}, {v.shape}, {w.shape}")
    fig = _new_figure(figsize=(6.4, 4.8))
    ax_v, ax_w = fig.subplots(2, 1, sharex=True)
    ax_v.plot(t, v, color=_rgb(ROBOT_COLOR))
    ax_v.set_ylabel("v [m/s]")
    ax_w.plot(t, w, color=_rgb(MOVING_OBSTACLE_COLORS[0]))
    ax_w.axhline(0.0, color="0.6", linewidth=0.8)
    ax_w.set(xlabel="t [s]", ylabel="ω [rad/s]", xlim=(t[0], t[-1]) if t[-1] > t[0] else None)
    for ax in (ax_v, ax_w):
        ax.grid(True, color="0.9")
    if title:
        ax_v.set_title(title)
    fig.savefig(path, dpi=_DPI)


def _new_figure(figsize: tuple[float, float]) -> Figure:
    """Return a figure of ``figsize`` [in] on its own Agg canvas, laid out to fit its labels."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as e:
        raise DependencyNotInstalled('matplotlib is not installed, run `pip install "dovs-gym[plot]"`') from e
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _episode_figsize(bounds: tuple[float, float, float, float]) -> tuple[float, float]:
    """Return a figure size [in] whose axes keep the aspect ratio of the bounds, 6 in on their long side.

    Beside the axes: room for the labels, the colour bar on the right, the legend below and the title above.
    """
    x_min, x_max, y_min, y_max = bounds
    aspect = (y_max - y_min) / (x_max - x_min)
    width, height = (6.0, 6.0 * aspect) if aspect <= 1.0 else (6.0 / aspect, 6.0)
    return max(width, 3.0) + 1.6, max(height, 2.0) + 1.6


def _snapshot_indices(times: Sequence[float]) -> list[int]:
    """Return the indices of the first frame in each period of `_SNAPSHOT_PERIOD`, and of the last frame."""
    periods = np.floor(np.asarray(times, dtype=np.float64) / _SNAPSHOT_PERIOD + 1e-9)
    firsts = np.flatnonzero(np.diff(periods, prepend=-np.inf) > 0).tolist()
    return firsts if firsts[-1] == len(times) - 1 else [*firsts, len(times) - 1]


def _plot_obstacles(ax: Axes, frames: Sequence[Frame], snapshots: list[int]) -> None:
    """Draw each obstacle solid at the end, moving ones also faded at the snapshots and with their tracks."""
    from matplotlib.patches import Polygon

    last = frames[-1]
    # Only the first obstacle of each kind is labelled: one legend entry per kind. One that moved in any frame is a
    # moving one (a crowd agent that has stopped at its goal still is).
    labelled: set[str] = set()
    for i, moving in enumerate(np.logical_or.reduce([frame.moving for frame in frames])):
        kind = "moving obstacle" if moving else "static obstacle"
        label = None if kind in labelled else kind
        labelled.add(kind)
        if not moving:
            ax.add_patch(Polygon(last.obstacles[i], facecolor=_rgb(STATIC_OBSTACLE_COLOR), label=label))
            continue
        color = _rgb(MOVING_OBSTACLE_COLORS[i % len(MOVING_OBSTACLE_COLORS)])
        for k in snapshots[:-1]:
            ax.add_patch(Polygon(frames[k].obstacles[i], facecolor=color, alpha=0.15, edgecolor="none"))
        ax.add_patch(Polygon(last.obstacles[i], facecolor=color, edgecolor="black", linewidth=0.5, label=label))
        centres = np.array([np.mean(frame.obstacles[i], axis=0) for frame in frames])
        ax.plot(centres[:, 0], centres[:, 1], ":", color=color, linewidth=1.0)
        goals = np.array([g for g in (frame.goal_of(i) for frame in frames) if g is not None]).reshape(-1, 2)
        if len(goals):  # a crowd agent: each goal it headed for, the last one bold
            ax.plot(goals[:, 0], goals[:, 1], "x", color=color, markersize=5, alpha=0.5)
            ax.plot(*goals[-1], "x", color=color, markersize=8, markeredgewidth=2)
        ax.annotate(f"O{i + 1}", centres[-1], ha="center", va="center", fontsize="x-small", weight="bold")


def _plot_robot(ax: Axes, frames: Sequence[Frame], snapshots: list[int]) -> None:
    """Draw the robot's trajectory coloured by time, with its disc at the snapshots, and a time colour bar."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.patches import Circle

    times = np.array([frame.time for frame in frames])
    xy = np.array([frame.robot_pose[:2] for frame in frames])
    norm = Normalize(times[0], times[-1] if times[-1] > times[0] else times[0] + 1.0)
    segments = np.stack([xy[:-1], xy[1:]], axis=1)
    line = LineCollection(list(segments), array=0.5 * (times[:-1] + times[1:]), cmap="viridis", norm=norm, linewidth=2)
    ax.add_collection(line)
    cmap = line.get_cmap()
    for k in snapshots:
        ax.add_patch(
            Circle(xy[k], frames[k].robot_radius, facecolor="none", edgecolor=cmap(norm(times[k])), linewidth=1.0)
        )
    ax.plot([], [], color=cmap(0.5), linewidth=2, label="robot (disc every 1 s)")
    # On an inset, the colour bar is exactly as tall as the axes, whatever their aspect ratio.
    ax.figure.colorbar(line, cax=ax.inset_axes((1.03, 0.0, 0.03, 1.0)), label="t [s]")


def _plot_markers(ax: Axes, frames: Sequence[Frame]) -> None:
    """Mark the start, the goal with its circle of goal_radius, and the robot where it first collided."""
    from matplotlib.patches import Circle

    start, goal = frames[0].robot_pose[:2], frames[-1].goal
    if frames[-1].arena is not None:  # where bouncing obstacles turn back
        x_min, y_min, x_max, y_max = frames[-1].arena
        ax.plot([x_min, x_max, x_max, x_min, x_min], [y_min, y_min, y_max, y_max, y_min], "--", color="0.4", lw=0.8)
    ax.plot(*start, "o", color="black", markersize=6, label="start")
    ax.add_patch(Circle(goal, frames[-1].goal_radius, facecolor=(*_rgb(GOAL_COLOR), 0.2), edgecolor=_rgb(GOAL_COLOR)))
    ax.plot(*goal, "*", color=_rgb(GOAL_COLOR), markersize=12, label="goal")
    hit = next((frame for frame in frames if frame.collision), None)
    if hit is not None:
        ax.plot(*hit.robot_pose[:2], "X", color=_rgb(COLLISION_COLOR), markersize=12, label="collision")


def _rgb(color: tuple[int, int, int]) -> tuple[float, float, float]:
    """Return a colour of 0 to 255 integers as matplotlib's floats in [0, 1]."""
    r, g, b = color
    return r / 255.0, g / 255.0, b / 255.0
