"""The clearance the sampling planners share: rolled-out positions against moving polygons, and the times to check.

Everything is in the robot frame of the observation (origin at the robot's centre, x forward) and assumes, as the
observation does, that each obstacle keeps its observed velocity: obstacle ``n`` at time ``t`` is its polygon
moved by ``u_n t``. A robot position ``p`` at time ``t`` is then compared with the polygon as it is now at
``p - u_n t``, which is how every function here moves obstacles without copying their polygons. The rollouts
themselves and the dynamic window they start from are in `planners.velocity_space`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from dovs_gym.geometry import PolygonEdges, point_polygon_distance
from planners.base import Observation

__all__ = [
    "MAX_MARGIN",
    "GapQuery",
    "ObstacleSet",
    "PredictedPaths",
    "clearance_times",
    "first_contact_time",
    "prediction_spread",
    "rollout_gaps",
    "rollout_gaps_and_gradients",
    "turning_pivots",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ObstacleSet:
    """The real (unmasked) obstacles of one observation, with what the distance queries reuse.

    Attributes:
        polygons: ``(N, V, 2)`` counter-clockwise polygons, now, in the robot frame [m].
        velocities: ``(N, 2)`` their velocities over the ground, in the robot frame's axes [m/s].
        edges: the polygons' edges (`PolygonEdges`).
        centres: ``(N, 2)`` the centres of their bounding circles (their bounding boxes' centres) [m].
        radii: ``(N,)`` the radii of their bounding circles about ``centres`` [m].
        turn_rates: ``(N,)`` how fast each one's velocity turns [rad/s] (0: a straight line), positive to the left.
        pivots: ``(N, 2)`` the centres of the circles the turning ones run on [m]: each is predicted to turn rigidly
            about its pivot, ``velocities`` being its ``centres``' (unused where the turn rate is 0).
        spread: ``(N,)`` how fast each one's predicted place grows uncertain [m / s^1.5]: the gaps to it at time t
            are taken ``spread t^1.5`` smaller (at most `MAX_MARGIN`), the error of a velocity that changes by a
            random walk (`prediction_spread`); 0 for a prediction held exact.
        paths: ``(N, S, 2)`` where ``on_path``, the predicted displacement [m] of each one's centre at the times
            ``k path_step`` (k = 0 .. S - 1; row 0 is zero): it moves rigidly along it, linearly between the
            samples and on at its last segment's velocity after them (`PredictedPaths`), instead of along its line
            or arc.
        path_step: the paths' sample spacing [s].
        on_path: ``(N,)`` which obstacles follow their path.
        until: ``(N,)`` the time [s] up to which each one is there: inf for the obstacles seen; for the hypothesis
            that an obstacle stops where it is (`with_stopped`), how long it is kept to.
    """

    polygons: FloatArray
    velocities: FloatArray
    edges: PolygonEdges
    centres: FloatArray
    radii: FloatArray
    turn_rates: FloatArray
    pivots: FloatArray
    spread: FloatArray
    paths: FloatArray
    path_step: float
    on_path: NDArray[np.bool_]
    until: FloatArray

    @classmethod
    def from_observation(cls, observation: Observation, spread: FloatArray | None = None) -> ObstacleSet:
        """Return the obstacles of an observation whose mask is set (none for an all-masked one), turning at the
        observation's ``obstacle_turn_rates`` where it has them, their predictions spreading at ``spread`` (one
        per slot; None: none)."""
        real = np.asarray(observation["obstacle_mask"]) > 0.5
        polygons = np.asarray(observation["obstacles"], dtype=np.float64)[real]
        velocities = np.asarray(observation["obstacle_velocities"], dtype=np.float64)[real]
        if "obstacle_turn_rates" in observation:
            turn_rates = np.asarray(observation["obstacle_turn_rates"], dtype=np.float64)[real]
        else:
            turn_rates = np.zeros(len(polygons))
        # The bounding box's centre, not the vertices' mean: padding repeats a vertex, which would pull a mean off.
        centres = 0.5 * (polygons.min(axis=1) + polygons.max(axis=1))
        radii = np.linalg.norm(polygons - centres[:, None, :], axis=-1).max(axis=1, initial=0.0)
        pivots = turning_pivots(centres, velocities, turn_rates)
        spread = np.zeros(len(polygons)) if spread is None else np.asarray(spread, dtype=np.float64)[real]
        paths = PredictedPaths.none(len(polygons))
        return cls(
            polygons,
            velocities,
            PolygonEdges.of(polygons),
            centres,
            radii,
            turn_rates,
            pivots,
            spread,
            paths.displacements,
            paths.step,
            paths.on_path,
            np.full(len(polygons), np.inf),
        )

    def along(self, paths: PredictedPaths) -> ObstacleSet:
        """Return these obstacles, those that ``paths`` holds for (its rows one per obstacle) moving along their
        paths."""
        return replace(self, paths=paths.displacements, path_step=paths.step, on_path=paths.on_path)

    def __len__(self) -> int:
        return len(self.polygons)

    def without_margins(self) -> ObstacleSet:
        """Return these obstacles with their predictions held exact (zero ``spread``), without the hypotheses of
        `with_stopped`."""
        seen = self.subset(np.isinf(self.until)) if np.isfinite(self.until).any() else self
        return replace(seen, spread=np.zeros_like(seen.spread))

    def subset(self, keep: NDArray[np.bool_]) -> ObstacleSet:
        """Return the obstacles where ``keep`` (an ``(N,)`` mask) is set."""
        edges = PolygonEdges(self.edges.vectors[keep], self.edges.inverse_length_sq[keep])
        return ObstacleSet(
            self.polygons[keep],
            self.velocities[keep],
            edges,
            self.centres[keep],
            self.radii[keep],
            self.turn_rates[keep],
            self.pivots[keep],
            self.spread[keep],
            self.paths[keep],
            self.path_step,
            self.on_path[keep],
            self.until[keep],
        )

    def with_stopped(self, stopping: NDArray[np.bool_], until: float) -> ObstacleSet:
        """Return these obstacles and, for each where ``stopping`` (an ``(N,)`` mask) is set, the hypothesis that
        it stops where it is now: a copy of it standing still, kept to up to ``until`` [s]."""
        stopped = self.subset(stopping)
        n = len(stopped)
        return ObstacleSet(
            np.concatenate([self.polygons, stopped.polygons]),
            np.concatenate([self.velocities, np.zeros((n, 2))]),
            PolygonEdges(
                np.concatenate([self.edges.vectors, stopped.edges.vectors]),
                np.concatenate([self.edges.inverse_length_sq, stopped.edges.inverse_length_sq]),
            ),
            np.concatenate([self.centres, stopped.centres]),
            np.concatenate([self.radii, stopped.radii]),
            np.concatenate([self.turn_rates, np.zeros(n)]),
            np.concatenate([self.pivots, np.zeros((n, 2))]),
            np.concatenate([self.spread, np.zeros(n)]),
            np.concatenate([self.paths, np.zeros((n, *self.paths.shape[1:]))]),
            self.path_step,
            np.concatenate([self.on_path, np.zeros(n, dtype=bool)]),
            np.concatenate([self.until, np.full(n, until)]),
        )

    @property
    def unmodelled(self) -> NDArray[np.bool_]:
        """``(N,)`` the obstacles that the DOVS (each obstacle of the observation on its line or arc) does not
        hold: those on a path, and the hypotheses of `with_stopped`."""
        return self.on_path | np.isfinite(self.until)

    @cached_property
    def moving_and_static(self) -> tuple[ObstacleSet, ObstacleSet]:
        """The moving obstacles and the static ones (zero velocity, there for good), split once for every query that
        treats them apart. The hypotheses of `with_stopped` stand still only until their time: they are checked
        with the moving ones, within the horizon, not all along a plan as the static ones are."""
        still = ~np.any(self.velocities, axis=-1) & ~(self.on_path & np.any(self.paths, axis=(1, 2)))
        static = still & np.isinf(self.until)
        return self.subset(~static), self.subset(static)

    def reachable(self, radius: float, speed: float, horizon: float) -> ObstacleSet:
        """Return the obstacles that a disc of ``radius`` [m], starting at the origin and moving no faster than
        ``speed`` [m/s], could touch within ``horizon`` [s]: those whose gap now is at most
        ``radius + (speed + |u_n|) horizon`` (for one on a path, its farthest displacement within the horizon for
        ``|u_n| horizon``; for a hypothesis of `with_stopped`, within its time rather than the horizon), plus, for
        one that turns, how far its points turn about its centre, ``min(|w_n| r_n horizon, 2 r_n)`` (r_n its
        bounding circle's radius). The others cannot matter to any rollout of that length."""
        gaps = point_polygon_distance(np.zeros(2), self.polygons, self.edges)
        reach = radius + (speed + np.linalg.norm(self.velocities, axis=-1)) * np.minimum(self.until, horizon)
        if self.on_path.any():
            travel = np.linalg.norm(self.paths, axis=-1).max(axis=1, initial=0.0)
            beyond = max(horizon - self.path_step * (self.paths.shape[1] - 1), 0.0)
            last = np.linalg.norm(self.paths[:, -1] - self.paths[:, -2], axis=-1) / self.path_step
            reach = np.where(self.on_path, radius + speed * horizon + travel + last * beyond, reach)
        reach += np.minimum(self.spread * horizon**1.5, MAX_MARGIN)
        reach += np.minimum(np.abs(self.turn_rates) * self.radii * horizon, 2.0 * self.radii)
        return self.subset(gaps <= reach)


def turning_pivots(centres: FloatArray, velocities: FloatArray, turn_rates: FloatArray) -> FloatArray:
    """Return the pivots ``(N, 2)`` [m] of obstacles whose ``centres`` ``(N, 2)`` [m] move at ``velocities`` [m/s]
    turning at ``turn_rates`` ``(N,)`` [rad/s]: the centres of the circles they run on, ``c + n |u| / w`` (n the
    unit left normal of u), 0 where the turn rate is 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        left = np.stack([-velocities[:, 1], velocities[:, 0]], axis=1) / turn_rates[:, None]
    return np.where((turn_rates != 0.0)[:, None], centres + left, 0.0)


class PredictedPaths(NamedTuple):
    """Where a motion model (a crowd simulation, say) predicts obstacles go, for `ObstacleSet.along`.

    Attributes:
        displacements: ``(N, S, 2)`` each obstacle's centre's displacement [m] from now at the times ``k step``
            (k = 0 .. S - 1, S >= 2; sample 0 is zero), in the robot frame.
        step: the samples' spacing [s].
        on_path: ``(N,)`` the obstacles the paths hold for (the others move along their lines or arcs).
    """

    displacements: FloatArray
    step: float
    on_path: NDArray[np.bool_]

    @classmethod
    def none(cls, n: int) -> PredictedPaths:
        """Return paths that hold for none of ``n`` obstacles."""
        return cls(np.zeros((n, 2, 2)), 1.0, np.zeros(n, dtype=bool))

    @staticmethod
    def sample_times(step: float, horizon: float) -> FloatArray:
        """Return the times [s] of the samples of paths ``step`` [s] apart that cover ``horizon`` [s], from 0."""
        return step * np.arange(max(math.ceil(horizon / step - 1e-9), 1) + 1, dtype=np.float64)

    def overridden(self, other: PredictedPaths) -> PredictedPaths:
        """Return these paths with ``other``'s where it holds (both sampled alike where both hold somewhere)."""
        if not other.on_path.any():
            return self
        if not self.on_path.any():
            return other
        displacements = np.where(other.on_path[:, None, None], other.displacements, self.displacements)
        return PredictedPaths(displacements, self.step, self.on_path | other.on_path)


MAX_MARGIN = 0.5
"""The largest margin [m] an obstacle's uncertain prediction adds to the gaps kept to it (`ObstacleSet.spread`)."""


def prediction_spread(velocity_error: FloatArray, dt: float) -> FloatArray:
    """Return the spread [m / s^1.5] of predictions whose velocity errs by ``velocity_error`` [m/s] a period of
    ``dt`` [s] (the velocity's one-period change that the prediction does not explain, its standard deviation).

    Velocity errors ``e`` that arrive independently every period add up to a position error at time t of
    ``sum_k (t - k dt) e_k``, of standard deviation ``e sqrt(t^3 / (3 dt))`` (to leading order in dt / t): the
    spread is ``e / sqrt(3 dt)``, so that the margin ``spread t^1.5`` is one standard deviation.
    """
    return np.asarray(velocity_error, dtype=np.float64) / math.sqrt(3.0 * dt)


@lru_cache(maxsize=1024)
def clearance_times(until: float, horizon: float, period: float = 0.1, beyond: float = 0.5) -> FloatArray:
    """Return the times [s] at which a plan's clearance is checked, up to ``until``: every ``period`` within the
    ``horizon``, every ``beyond`` after it. Only static obstacles are checked past the horizon, and that part of the
    plan is checked every ``period`` again once it comes within the horizon.

    The array is read-only and shared: a planner asks for the same times many times a period."""
    near = np.arange(period, min(until, horizon) + 1e-9, period)
    far = np.arange(horizon + beyond, until + 1e-9, beyond) if until > horizon else np.zeros(0)
    times = np.concatenate([near, far])
    times.setflags(write=False)
    return times


def rollout_gaps(
    points: FloatArray, times: FloatArray, obstacles: ObstacleSet, radius: float, cap: float
) -> FloatArray:
    """Return the robot's gap [m] to the nearest obstacle at each rolled-out position, capped at ``cap``.

    The gap of a position ``p`` at time ``t`` to obstacle ``n`` is the distance from ``p`` to the polygon at its
    predicted place, ``point_polygon_distance(p - u_n t, polygon_n)`` (for a turning one, ``p`` turned back about
    its pivot by its turn ``w_n t``), less the robot's ``radius``; it is
    negative (down to ``-radius``) where the robot's disc overlaps the obstacle. Only the obstacles whose bounding
    circle comes within ``cap`` of a position are measured exactly; the others are at least ``cap`` away.

    Args:
        points: ``(..., T, 2)`` the robot's positions at ``times`` [m].
        times: ``(T,)`` the times of the positions [s].
        obstacles: the obstacles, now.
        radius: the robot's radius [m].
        cap: the largest gap that matters [m], > 0.
    """
    return _gaps(points, times, obstacles, radius, cap, with_gradient=False)[0]


def rollout_gaps_and_gradients(
    points: FloatArray, times: FloatArray, obstacles: ObstacleSet, radius: float, cap: float
) -> tuple[FloatArray, FloatArray]:
    """Return the gaps of `rollout_gaps` and their gradients with respect to the positions, ``(..., T, 2)``: the
    unit vector from the nearest obstacle's nearest point, zero where the gap is capped or the disc's centre is
    inside an obstacle."""
    gaps, gradients = _gaps(points, times, obstacles, radius, cap, with_gradient=True)
    assert gradients is not None
    return gaps, gradients


class GapQuery:
    """`rollout_gaps_and_gradients` of one obstacle set at fixed times, for many rollouts: the compiled loop's
    arguments gathered once (an optimiser asks at every iterate)."""

    def __init__(self, obstacles: ObstacleSet, times: FloatArray, radius: float, cap: float) -> None:
        self.arguments = (
            np.ascontiguousarray(times, dtype=np.float64),
            obstacles.velocities,
            obstacles.turn_rates,
            obstacles.pivots,
            obstacles.spread,
            obstacles.paths,
            obstacles.path_step,
            obstacles.on_path,
            obstacles.until,
            obstacles.centres,
            obstacles.radii + radius + cap,
            obstacles.polygons,
            obstacles.edges.vectors,
            obstacles.edges.inverse_length_sq,
            radius,
            cap,
        )

    def gaps(self, points: FloatArray, with_gradient: bool) -> tuple[FloatArray, FloatArray]:
        """Return the gaps (M, T) [m] of the positions ``points`` (M, T, 2) [m] at the query's times and,
        ``with_gradient``, their gradients (M, T, 2) (else an empty array)."""
        gaps = np.empty(points.shape[:2])
        gradients = np.empty(points.shape if with_gradient else (0, 0, 2))
        _gap_kernel(points, *self.arguments, with_gradient, gaps, gradients)
        return gaps, gradients


def _gaps(
    points: FloatArray, times: FloatArray, obstacles: ObstacleSet, radius: float, cap: float, with_gradient: bool
) -> tuple[FloatArray, FloatArray | None]:
    """Return the gaps of `rollout_gaps` and, ``with_gradient``, their gradients (`rollout_gaps_and_gradients`)."""
    if points.shape[-2:] != (len(times), 2):
        raise ValueError(f"points must be (..., {len(times)}, 2) for {len(times)} times, got {points.shape}")
    flat = np.ascontiguousarray(points, dtype=np.float64).reshape(math.prod(points.shape[:-2]), len(times), 2)
    gaps, gradients = GapQuery(obstacles, times, radius, cap).gaps(flat, with_gradient)
    return gaps.reshape(points.shape[:-1]), gradients.reshape(points.shape) if with_gradient else None


@numba.njit(cache=True)
def _gap_kernel(
    points: FloatArray,
    times: FloatArray,
    velocities: FloatArray,
    turn_rates: FloatArray,
    pivots: FloatArray,
    spread: FloatArray,
    paths: FloatArray,
    path_step: float,
    on_path: NDArray[np.bool_],
    until: FloatArray,
    centres: FloatArray,
    reach: FloatArray,
    polygons: FloatArray,
    edges: FloatArray,
    inverse_length_sq: FloatArray,
    radius: float,
    cap: float,
    with_gradient: bool,
    gaps: FloatArray,
    gradients: FloatArray,
) -> None:
    """Fill ``gaps`` (M, T) and, ``with_gradient``, ``gradients`` (M, T, 2) for the positions ``points`` (M, T, 2) at
    ``times`` (T,).

    Each position is compared with every obstacle's polygon as it is now, at the position less the obstacle's
    motion ``u_n t`` (or turned back about its pivot by ``w_n t``, or less its displacement along its path,
    interpolated; none after its ``until`` [s]), its gap less the obstacle's margin
    ``min(spread_n t^1.5, MAX_MARGIN)``; only the obstacles whose bounding circle (``centres``, grown to ``reach``
    [m] and the margin) holds it are measured exactly (`point_polygon_distance`'s arithmetic, edge
    by edge). The gradient is the unit vector from the nearest obstacle's nearest point (turned with it), zero where
    the gap is capped or the centre is inside.
    """
    for m in range(points.shape[0]):
        for k in range(points.shape[1]):
            best, unit_x, unit_y = cap, 0.0, 0.0
            for n in range(polygons.shape[0]):
                if times[k] > until[n]:
                    continue
                cos_turn, sin_turn = 1.0, 0.0
                if on_path[n]:
                    # Linear between the samples, on along the last segment after them.
                    j = min(int(times[k] / path_step), paths.shape[1] - 2)
                    f = times[k] / path_step - j
                    moved_x = points[m, k, 0] - (paths[n, j, 0] + f * (paths[n, j + 1, 0] - paths[n, j, 0]))
                    moved_y = points[m, k, 1] - (paths[n, j, 1] + f * (paths[n, j + 1, 1] - paths[n, j, 1]))
                elif turn_rates[n] == 0.0:
                    moved_x = points[m, k, 0] - times[k] * velocities[n, 0]
                    moved_y = points[m, k, 1] - times[k] * velocities[n, 1]
                else:
                    cos_turn, sin_turn = math.cos(turn_rates[n] * times[k]), math.sin(turn_rates[n] * times[k])
                    rx, ry = points[m, k, 0] - pivots[n, 0], points[m, k, 1] - pivots[n, 1]
                    moved_x = pivots[n, 0] + cos_turn * rx + sin_turn * ry
                    moved_y = pivots[n, 1] - sin_turn * rx + cos_turn * ry
                margin = 0.0
                if spread[n] > 0.0:
                    margin = min(spread[n] * times[k] * math.sqrt(times[k]), MAX_MARGIN)
                off_x, off_y = moved_x - centres[n, 0], moved_y - centres[n, 1]
                if not off_x * off_x + off_y * off_y < (reach[n] + margin) * (reach[n] + margin):
                    continue
                nearest_sq, near_x, near_y, inside = math.inf, 0.0, 0.0, True
                for v in range(polygons.shape[1]):
                    ex, ey = edges[n, v, 0], edges[n, v, 1]
                    rx, ry = moved_x - polygons[n, v, 0], moved_y - polygons[n, v, 1]
                    along = min(max((rx * ex + ry * ey) * inverse_length_sq[n, v], 0.0), 1.0)
                    ox, oy = rx - along * ex, ry - along * ey
                    squared = ox * ox + oy * oy
                    if squared < nearest_sq:
                        nearest_sq, near_x, near_y = squared, ox, oy
                    inside = inside and ex * ry >= ey * rx
                distance = 0.0 if inside else math.sqrt(nearest_sq)
                gap = min(distance - radius - margin, cap)
                if gap < best:
                    best = gap
                    if with_gradient:
                        unit_x, unit_y = (near_x / distance, near_y / distance) if distance > 0.0 else (0.0, 0.0)
                        if turn_rates[n] != 0.0 and not on_path[n]:  # from the obstacle's frame now to its place at t
                            unit_x, unit_y = (
                                cos_turn * unit_x - sin_turn * unit_y,
                                sin_turn * unit_x + cos_turn * unit_y,
                            )
            gaps[m, k] = best
            if with_gradient:
                gradients[m, k, 0], gradients[m, k, 1] = (unit_x, unit_y) if best < cap else (0.0, 0.0)


def first_contact_time(gaps: FloatArray, times: FloatArray, margin: float = 0.0) -> FloatArray:
    """Return, for each rollout of ``gaps`` ``(..., T)`` [m], the first of ``times`` [s] at which its gap is at
    most ``margin`` [m], inf where it stays clear."""
    touching = gaps <= margin
    first = np.argmax(touching, axis=-1)
    return np.where(touching.any(axis=-1), times[first], np.inf)
