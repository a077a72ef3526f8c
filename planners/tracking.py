"""Obstacle tracking: the turn rates of obstacles seen only as polygons and velocities, from their recent history.

The env hands out each period's obstacles sorted by distance, without identities, in the robot's frame. The tracker
keeps a track per obstacle: it moves last period's tracks into this period's frame by the robot's own motion over
the period (its ego-motion, [m, m, rad] in the last frame), predicts where each obstacle has gone (along its arc,
at its velocity and estimated turn rate), and pairs tracks and obstacles by least total distance
(`scipy.optimize.linear_sum_assignment`), within a gate. A paired track's turn rate is the slope, over its last
few periods, of its velocity's heading (unwrapped) against time, fitted by least squares. Obstacles that appear
start a track that has no turn rate yet; tracks that find no obstacle are dropped; obstacles that stop (a turn on
the spot at a wall) have no heading, and lose their turn rate until they move again.

An obstacle that stops and turns on the spot (its polygon turns while it stands: a disc of the DOVS group's test at
a wall) is taken to be turning back: once it has turned by pi, at the rate it turns, it drives off on the arc it
came on, turned back, at the speed it had (`Estimates.departures`, `departure_paths`).

A track's place is its polygon's centroid, a point of the obstacle's body: it moves as the obstacle does however the
polygon and the robot's frame turn (the centre of a polygon's bounding box moves as either turns, which paired
crossing obstacles wrongly while the robot spun). The velocities themselves are the env's (exact, the velocity of
each obstacle's reference point; `tracked` gives a turning polygon its box centre's, `box_velocities`); the tracker
estimates only what the observation lacks: the turn rates, and how far each obstacle's velocity departs from that
prediction, its velocity error (the root mean square, over the last few periods, of the change of its velocity in a
period that the turn does not explain: zero for lines and steady arcs, from a track's first pairing on, since a
change before the track has two headings, and so a turn rate, is its turn and not counted; large for crowd agents
that avoid each other and the robot), which sets the margin the planner keeps to it
(`planners.rollout.prediction_spread`; for one that the crowd model predicts, the crowd model's own velocity error
does, taken as at least ``least_model_error``: `Estimates.prediction_errors`).

For a crowd simulation of the obstacles that react (`planners.crowd_prediction`), the tracker also marks as
reactive each obstacle whose velocity error has passed the steady error within the last few periods, and, with
``preferences``, estimates each reactive one's preferred velocity: the velocity that, put into ORCA with where the
obstacles are and how they moved last period, gives the velocity observed (`crowd_prediction.preferred_velocities`),
at its top speed or at a walking pace. It then stays reactive for as long as that crowd model predicts its velocity
(from last period's estimate) about as well as its arc does, or better: a crowd agent does, a disc that only turns back
at a wall does not. The crowd model is also tried on each obstacle that moves slower than the fastest it has been
seen, by more than ``slowed_speed``: an agent that others hold back (ORCA slowing it smoothly, for seconds, where its
way crosses theirs) moves as steadily as an arc predicts, but it will speed up again once they have passed, which
its arc does not foresee and its preferred velocity does. No obstacle of the env's lines, arcs or waypoints changes
its speed but by stopping. An obstacle that does not react is taken to prefer its velocity, and one that stands (at
its goal, say) to stay.
"""

from __future__ import annotations

import copy
import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from dovs_gym.geometry import polygon_centroids, rotate
from dovs_gym.kinematics import propagate
from dovs_gym.robot import DifferentialDriveRobot, poses_along
from planners.base import Observation, check_number
from planners.crowd_prediction import preferred_velocities
from planners.rollout import PredictedPaths, turning_pivots

__all__ = [
    "Estimates",
    "LastPeriod",
    "ObstacleTracker",
    "box_velocities",
    "departure_paths",
    "ego_motion",
    "tracked",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

LastPeriod = tuple[tuple[float, float], tuple[float, float]]
"""The robot's velocity (v [m/s], w [rad/s]) at the last observation and the command it ran then, for `ego_motion`."""


class Estimates(NamedTuple):
    """What the tracker estimates of each obstacle slot (0 for the masked ones).

    Attributes:
        turn_rates: (N,) [rad/s], positive to the left.
        velocity_errors: (N,) the root mean square of the velocity's unexplained change in a period [m/s].
        preferred_velocities: (N, 2) the velocity each one is estimated to prefer [m/s], in the robot frame (its
            velocity where it is not reactive or preferences are not estimated).
        departures: (N, 4) for one that stopped and turns back on the spot (a disc at a wall), when it will drive
            off and how: (time [s], heading [rad], speed [m/s], turn rate [rad/s]), on the arc it came on turned
            back; NaN for the others.
        reactive: (N,) whether it is taken to react to others: its velocity error has passed the steady error
            within the last ``reactive_memory`` periods (or, with ``preferences``, it has since been reactive, or it
            moves more than ``slowed_speed`` slower than the fastest it has been seen), and, with ``preferences``,
            the crowd model predicts its velocity about as well as its arc does or better (the root mean squares of
            their velocity errors over the last ``history`` periods, within the steady error).
        centroids: (N, 2) its polygon's centroid now [m] (`polygon_centroids`), and ``last_centroids`` its centroid
            at the last observation, in this frame (NaN for a new track): how it moved over the period
            (`box_velocities`).
        model_errors: (N,) for the reactive ones (with ``preferences``), the root mean square of the crowd model's
            velocity errors over the last ``history`` periods [m/s] (`crowd_prediction.Preferences.expected`), at
            least the tracker's ``least_model_error``; NaN for the others.
    """

    turn_rates: FloatArray
    velocity_errors: FloatArray
    preferred_velocities: FloatArray
    reactive: NDArray[np.bool_]
    departures: FloatArray
    centroids: FloatArray
    last_centroids: FloatArray
    model_errors: FloatArray

    def prediction_errors(self, crowds: bool) -> FloatArray:
        """Return (N,) the velocity error [m/s] of the prediction each obstacle is planned with: with ``crowds``
        (the reactive ones predicted by the crowd model, `planners.crowd_prediction`), the crowd model's error for
        those, its arc's (``velocity_errors``) for the others; else every one's arc's."""
        crowd = np.isfinite(self.model_errors) if crowds else np.zeros(len(self.model_errors), dtype=bool)
        return np.where(crowd, self.model_errors, self.velocity_errors)


class _Tracks(NamedTuple):
    """The tracks' recent histories, a row per track, in the current robot frame.

    Attributes:
        centre: (n, 2) each polygon's centroid [m] (`polygon_centroids`); ``velocity`` its velocity [m/s]. Moved
            into the next period's frame (`ObstacleTracker._moved`), both are predicted one period on, and ``seen``
            is the centroid as it was observed.
        headings: (n, H) its velocity's headings [rad] at the last periods it moved, unwrapped, and ``times`` their
            times [s] (the current period's time 0, the earlier ones negative): the last ``heading_count`` entries of
            each row, oldest first, zeros before them (a window, as ``errors`` and ``model_errors`` are: `_append`).
        turn_rate: (n,) the estimate [rad/s].
        errors: (n, H) the unexplained velocity changes of its last periods [m/s] (the last ``error_count``).
        last_velocity: (n, 2) the velocity it had at the last observation, in the current frame [m/s] (NaN: a new
            track).
        top_speed: (n,) the highest speed its track has seen [m/s] (0 once it stands).
        orientation: (n,) the direction of its polygon's first vertex from its centre [rad].
        u_turn: (n, 4) for one that stopped and turns on the spot: the heading it came on [rad], its speed [m/s] and
            turn rate [rad/s] then, and how far it has turned since [rad]; NaN for the others.
        preferred: (n, 2) its estimated preferred velocity [m/s] (`Estimates.preferred_velocities`).
        unsteady: (n,) the periods since its velocity error last passed the steady error (-1: never).
        model_errors: (n, H) the crowd model's velocity errors of its last periods [m/s] (the last
            ``model_count``; `crowd_prediction.Preferences.expected`).
        reactive: (n,) whether it is taken to react to others (`Estimates.reactive`).
        moved: (n,) whether its track has ever been seen moving (one that never has is a static obstacle to the
            crowd model, `_prefer`).
    """

    centre: FloatArray
    velocity: FloatArray
    seen: FloatArray
    headings: FloatArray
    times: FloatArray
    heading_count: IntArray
    turn_rate: FloatArray
    errors: FloatArray
    error_count: IntArray
    last_velocity: FloatArray
    top_speed: FloatArray
    orientation: FloatArray
    u_turn: FloatArray
    preferred: FloatArray
    unsteady: IntArray
    model_errors: FloatArray
    model_count: IntArray
    reactive: NDArray[np.bool_]
    moved: NDArray[np.bool_]

    @staticmethod
    def none(history: int) -> _Tracks:
        """Return no tracks, with windows of ``history`` values."""
        vectors, windows, counts = np.zeros((0, 2)), np.zeros((0, history)), np.zeros(0, dtype=np.intp)
        return _Tracks(
            vectors, vectors, vectors, windows, windows, counts, np.zeros(0), windows, counts, vectors, np.zeros(0),
            np.zeros(0), np.zeros((0, 4)), vectors, counts, windows, counts, np.zeros(0, dtype=bool),
            np.zeros(0, dtype=bool),
        )  # fmt: skip


class _Settings(NamedTuple):
    """The tracker's settings that its compiled loop reads (`ObstacleTracker`'s arguments of the same names)."""

    dt: float
    min_speed: float
    min_turn_rate: float
    steady_error: float
    min_velocity_error: float
    reactive_memory: int
    slowed_speed: float
    preferences: bool


class ObstacleTracker:
    """Estimates each observed obstacle's turn rate from its history (see the module's docstring).

    Args:
        dt: the control period [s].
        history: the periods of headings the turn rate is fitted over (>= 2).
        gate: the farthest an obstacle may be from its track's prediction and still be paired with it [m].
        min_speed: below this speed [m/s] an obstacle's heading is not read (it stands, or turns on the spot).
        min_turn_rate: estimates smaller than this [rad/s] are taken as 0, a straight line (so that the line
            model of straight movers is kept, not traded for a turning disc over rounding).
        min_velocity_error: velocity errors smaller than this [m/s] are taken as 0 (the observation's float32
            rounding, not motion).
        steady_error: an obstacle whose velocity error is larger than this [m/s] does not move as its arc
            predicts (a crowd agent swerving, say): its turn rate is reported as 0, a line, and its velocity error
            sets its margin.
        reactive_memory: an obstacle stays reactive this many periods after its velocity error last passed the
            steady error.
        slowed_speed: with ``preferences``, an obstacle moving more than this [m/s] slower than the fastest it has
            been seen (but not standing) is tried as a crowd agent held back by others: its preferred velocity is
            estimated, and it is reactive while the crowd model explains it as well as its arc does.
        least_model_error: with ``preferences``, the least velocity error [m/s] a period that the crowd model's
            predictions are taken to have (`Estimates.model_errors`, which set the margins kept to the agents it
            predicts). Over its last few periods the crowd model is most often exact, but not over the seconds
            ahead, where a preference estimated wrong or the crowd's own avoidance takes an agent elsewhere.
        preferences: estimate the reactive obstacles' preferred velocities (needs the ``crowd`` extra).
    """

    def __init__(
        self,
        dt: float,
        history: int = 3,
        gate: float = 0.4,
        min_speed: float = 0.05,
        min_turn_rate: float = 0.01,
        min_velocity_error: float = 1e-3,
        steady_error: float = 0.02,
        reactive_memory: int = 10,
        slowed_speed: float = 0.05,
        least_model_error: float = 0.02,
        preferences: bool = False,
    ) -> None:
        self.dt = check_number("ObstacleTracker", "dt", dt, minimum=0.0)
        if history < 2:
            raise ValueError(f"ObstacleTracker history must be >= 2 periods, got {history}")
        self.history = history
        self.gate = check_number("ObstacleTracker", "gate", gate, minimum=0.0)
        self.min_speed = check_number("ObstacleTracker", "min_speed", min_speed, minimum=0.0, inclusive=True)
        self.min_turn_rate = check_number(
            "ObstacleTracker", "min_turn_rate", min_turn_rate, minimum=0.0, inclusive=True
        )
        self.min_velocity_error = check_number(
            "ObstacleTracker", "min_velocity_error", min_velocity_error, minimum=0.0, inclusive=True
        )
        self.steady_error = check_number("ObstacleTracker", "steady_error", steady_error, minimum=0.0, inclusive=True)
        if reactive_memory < 1:
            raise ValueError(f"ObstacleTracker reactive_memory must be >= 1 period, got {reactive_memory}")
        self.reactive_memory = reactive_memory
        self.slowed_speed = check_number("ObstacleTracker", "slowed_speed", slowed_speed, minimum=0.0)
        self.least_model_error = check_number(
            "ObstacleTracker", "least_model_error", least_model_error, minimum=0.0, inclusive=True
        )
        self.preferences = preferences
        self._tracks = _Tracks.none(history)

    def reset(self) -> None:
        """Forget every track (a new episode)."""
        self._tracks = _Tracks.none(self.history)

    def update(self, observation: Observation, ego_motion: tuple[float, float, float] | None) -> Estimates:
        """Return the estimates of each obstacle slot of ``observation`` (0 for masked slots), after pairing its
        obstacles with the tracks moved by ``ego_motion`` (the robot's (dx, dy, dtheta) over the last period in the
        last period's frame; None: the first observation, or one after a jump the caller knows of, such as a
        teleport: the tracks start afresh)."""
        real = np.flatnonzero(np.asarray(observation["obstacle_mask"]) > 0.5)
        polygons = np.asarray(observation["obstacles"], dtype=np.float64)[real]
        velocities = np.asarray(observation["obstacle_velocities"], dtype=np.float64)[real]
        centres = polygon_centroids(polygons)
        previous = self._moved(ego_motion) if ego_motion is not None else _Tracks.none(self.history)
        old = self._pairs(previous.centre, centres)
        slots = len(np.asarray(observation["obstacle_mask"]))
        estimates = Estimates(
            np.zeros(slots),
            np.zeros(slots),
            np.zeros((slots, 2)),
            np.zeros(slots, dtype=bool),
            np.full((slots, 4), np.nan),
            np.zeros((slots, 2)),
            np.full((slots, 2), np.nan),
            np.full(slots, np.nan),
        )
        tracks, turn_rates, velocity_errors, departures, last_centroids, estimated = _continued(
            previous, old, np.ascontiguousarray(polygons[:, 0]), centres, velocities, self._settings()
        )
        model_errors = np.full(len(real), np.nan)
        if estimated.any():
            tracks, model_errors = self._prefer(tracks, polygons, estimated)
        self._tracks = tracks
        estimates.turn_rates[real] = turn_rates
        estimates.velocity_errors[real] = velocity_errors
        estimates.preferred_velocities[real] = tracks.preferred
        estimates.reactive[real] = tracks.reactive
        estimates.departures[real] = departures
        estimates.centroids[real] = centres
        estimates.last_centroids[real] = last_centroids
        model_errors = np.where(model_errors < self.min_velocity_error, 0.0, model_errors)
        estimates.model_errors[real] = np.maximum(model_errors, self.least_model_error)  # NaN kept
        return estimates

    def _settings(self) -> _Settings:
        """The settings `_continued` reads."""
        return _Settings(
            dt=self.dt,
            min_speed=self.min_speed,
            min_turn_rate=self.min_turn_rate,
            steady_error=self.steady_error,
            min_velocity_error=self.min_velocity_error,
            reactive_memory=self.reactive_memory,
            slowed_speed=self.slowed_speed,
            preferences=self.preferences,
        )

    def _prefer(
        self, tracks: _Tracks, polygons: FloatArray, estimated: NDArray[np.bool_]
    ) -> tuple[_Tracks, FloatArray]:
        """Return the tracks with the preferred velocities of the ``estimated`` ones (reactive, moving, seen last
        period) estimated from their last estimates, and those that the crowd model explains about as well as their
        arcs or better (their velocity errors, within the steady error) kept reactive (`_continued` has set the
        others' preferred velocities to their velocities, zero for those that stand); and the crowd model's velocity
        error [m/s] of each one kept reactive (NaN for the others: `Estimates.model_errors`)."""
        centres = tracks.centre
        preferences = preferred_velocities(
            centres,
            np.linalg.norm(polygons - centres[:, None, :], axis=-1).max(axis=1),
            np.where(np.isfinite(tracks.last_velocity), tracks.last_velocity, tracks.velocity),
            tracks.velocity,
            tracks.top_speed,
            tracks.preferred,
            estimated,
            self.dt,
            fixed=(~tracks.moved, polygons),  # never seen moving: a static obstacle, a polygon as in the env's crowd
        )
        model_errors, model_count = tracks.model_errors.copy(), tracks.model_count.copy()
        preferred, reactive = tracks.preferred.copy(), tracks.reactive.copy()
        errors = np.full(len(estimated), np.nan)
        for k in np.flatnonzero(estimated).tolist():
            miss = float(np.hypot(*(tracks.velocity[k] - preferences.expected[k])))
            model_count[k] = _append(model_errors[k], model_count[k], miss)
            preferred[k] = preferences.velocities[k]
            error = _rms(model_errors[k], model_count[k])
            reactive[k] = error <= _rms(tracks.errors[k], tracks.error_count[k]) + self.steady_error
            errors[k] = error if reactive[k] else np.nan
        tracks = tracks._replace(
            preferred=preferred, reactive=reactive, model_errors=model_errors, model_count=model_count
        )
        return tracks, errors

    def _moved(self, ego_motion: tuple[float, float, float]) -> _Tracks:
        """Return the tracks in this period's frame, each predicted one period on along its arc."""
        t = self._tracks
        centre, velocity, seen, headings, last_velocity, orientation, u_turn, preferred = _moved(
            t.centre, t.velocity, t.turn_rate, t.headings, t.heading_count, t.orientation, t.u_turn, t.preferred,
            self.dt, *ego_motion,
        )  # fmt: skip
        return t._replace(
            centre=centre,
            velocity=velocity,
            seen=seen,
            headings=headings,
            last_velocity=last_velocity,
            orientation=orientation,
            u_turn=u_turn,
            preferred=preferred,
        )

    def _pairs(self, predicted: FloatArray, centres: FloatArray) -> IntArray:
        """Return the track (of those ``predicted``) paired with each obstacle at ``centres``, least total distance
        within the gate (-1 where none)."""
        old = np.full(len(centres), -1, dtype=np.intp)
        if not len(predicted) or not len(centres):
            return old
        distance = np.linalg.norm(centres[:, None, :] - predicted[None, :, :], axis=-1)
        rows, cols = linear_sum_assignment(np.where(distance <= self.gate, distance, 1e6))
        near = distance[rows, cols] <= self.gate
        old[rows[near]] = cols[near]
        return old


_SPIN = 1e-3
"""[rad] a standing polygon that turns more than this in a period turns on the spot."""


def departure_paths(centres: FloatArray, departures: FloatArray, dt: float, horizon: float) -> PredictedPaths:
    """Return the paths of obstacles that turn back on the spot (`Estimates.departures`, one row per obstacle of
    ``centres`` (N, 2) [m], NaN for the others), sampled every ``dt`` [s] over ``horizon`` [s]: each stands until its
    time comes, then drives off on its arc, at its heading, speed and turn rate."""
    on_path = np.isfinite(departures[:, 0])
    if not on_path.any():
        return PredictedPaths.none(len(centres))
    times = PredictedPaths.sample_times(dt, horizon)
    go, heading, speed, rate = (np.where(on_path, departures[:, k], 0.0)[:, None] for k in range(4))
    x, y, *_ = propagate(0.0, 0.0, heading, speed, rate, 0.0, 0.0, np.maximum(times[None, :] - go, 0.0))
    return PredictedPaths(np.where(on_path[:, None, None], np.stack([x, y], axis=-1), 0.0), dt, on_path)


_TAU = 2.0 * math.pi


@numba.njit(cache=True)
def _remainder(angle: float) -> float:  # pragma: no cover - compiled
    """Return ``angle`` [rad] wrapped into [-pi, pi]: `math.remainder` by 2 pi, bit for bit (``fmod`` is exact,
    and so is the turn added or taken, the two being within a factor of 2 of each other), but for an angle an odd
    multiple of pi to the last bit, where it keeps fmod's sign rather than round half to even."""
    wrapped = np.fmod(angle, _TAU)
    if wrapped > 0.5 * _TAU:
        return wrapped - _TAU
    if wrapped < -0.5 * _TAU:
        return wrapped + _TAU
    return wrapped


@numba.njit(cache=True)
def _append(window: FloatArray, count: int, value: float) -> int:  # pragma: no cover - compiled
    """Add ``value`` to the end of a window (its last ``count`` entries are its values, oldest first, zeros
    before them), dropping its oldest where it is full; return its new count."""
    window[:-1] = window[1:].copy()
    window[-1] = value
    return min(count + 1, window.size)


@numba.njit(cache=True)
def _rms(window: FloatArray, count: int) -> float:  # pragma: no cover - compiled
    """Return the root mean square of a window's ``count`` values (0 for none), summed oldest first."""
    if count == 0:
        return 0.0
    total = 0.0
    for value in window[window.size - count :]:
        total += value * value
    return math.sqrt(total / count)


@numba.njit(cache=True)
def _slope(x: FloatArray, y: FloatArray, count: int) -> float:  # pragma: no cover - compiled
    """Return the least-squares slope of the last ``count`` (>= 2, distinct x) values of y against x."""
    first = x.size - count
    mean_x = mean_y = 0.0
    for i in range(first, x.size):
        mean_x += x[i]
        mean_y += y[i]
    mean_x, mean_y = mean_x / count, mean_y / count
    spread = moment = 0.0
    for i in range(first, x.size):
        spread += (x[i] - mean_x) * (x[i] - mean_x)
        moment += (x[i] - mean_x) * (y[i] - mean_y)
    return moment / spread


@numba.njit(cache=True)
def _moved(
    centre: FloatArray,
    velocity: FloatArray,
    turn_rate: FloatArray,
    headings: FloatArray,
    heading_count: IntArray,
    orientation: FloatArray,
    u_turn: FloatArray,
    preferred: FloatArray,
    dt: float,
    dx: float,
    dy: float,
    dtheta: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """`ObstacleTracker._moved`'s loop (`_Tracks`' fields): each track's centre predicted a period on along its arc
    (the chord of the arc, a line at zero turn rate) and its velocity turned on, both in the new frame; its centre
    as it was seen and its velocity as it was (its last velocity), its headings, orientation, U-turn heading and
    preferred velocity, in the new frame. Each number as `geometry.rotate` and `geometry.to_frame` make it."""
    n = len(centre)
    new_centre, new_velocity, seen = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    last, new_preferred = np.empty((n, 2)), np.empty((n, 2))
    new_headings, new_u_turn = headings.copy(), u_turn.copy()
    c, s = math.cos(dtheta), math.sin(dtheta)
    for i in range(n):
        turn = turn_rate[i] * dt
        chord = 1.0 if abs(turn) < 1e-9 else math.sin(0.5 * turn) / (0.5 * turn)
        vx, vy = velocity[i, 0], velocity[i, 1]
        half_c, half_s = math.cos(0.5 * turn), math.sin(0.5 * turn)
        ahead_x = centre[i, 0] + (chord * dt) * (half_c * vx - half_s * vy)
        ahead_y = centre[i, 1] + (chord * dt) * (half_s * vx + half_c * vy)
        x, y = ahead_x - dx, ahead_y - dy
        new_centre[i, 0], new_centre[i, 1] = c * x + s * y, -s * x + c * y
        x, y = centre[i, 0] - dx, centre[i, 1] - dy
        seen[i, 0], seen[i, 1] = c * x + s * y, -s * x + c * y
        turn_c, turn_s = math.cos(turn), math.sin(turn)
        x, y = turn_c * vx - turn_s * vy, turn_s * vx + turn_c * vy
        new_velocity[i, 0], new_velocity[i, 1] = c * x + s * y, -s * x + c * y
        last[i, 0], last[i, 1] = c * vx + s * vy, -s * vx + c * vy
        x, y = preferred[i, 0], preferred[i, 1]
        new_preferred[i, 0], new_preferred[i, 1] = c * x + s * y, -s * x + c * y
        for k in range(headings.shape[1] - heading_count[i], headings.shape[1]):
            new_headings[i, k] = headings[i, k] - dtheta
        new_u_turn[i, 0] = u_turn[i, 0] - dtheta
    return new_centre, new_velocity, seen, new_headings, last, orientation - dtheta, new_u_turn, new_preferred


@numba.njit(cache=True)
def _continued(
    previous: _Tracks,
    old: IntArray,
    first_vertices: FloatArray,
    centres: FloatArray,
    velocities: FloatArray,
    settings: _Settings,
) -> tuple[_Tracks, FloatArray, FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
    """`ObstacleTracker.update`'s loop: from the moved tracks ``previous`` and the track ``old`` each obstacle is
    paired with (-1: none), the new tracks of the obstacles (``first_vertices`` (m, 2) their polygons' first
    vertices, ``centres`` their centroids [m], ``velocities`` [m/s]), then each obstacle's turn rate and velocity
    error as estimated, its departure, its centroid last period (NaN for a new track), and whether the crowd model
    is to estimate its preferred velocity (with ``settings.preferences``; the others' preferred velocities are then
    their own, zero for those that stand, and they are not reactive). See the module's docstring and `_Tracks`."""
    velocity, seen, headings, times = previous.velocity, previous.seen, previous.headings, previous.times
    heading_count, turn_rate, errors, error_count = (
        previous.heading_count,
        previous.turn_rate,
        previous.errors,
        previous.error_count,
    )
    last_velocity, top_speed, orientation, u_turn = (
        previous.last_velocity,
        previous.top_speed,
        previous.orientation,
        previous.u_turn,
    )
    preferred, unsteady, model_errors, model_count, reactive, moved = (
        previous.preferred,
        previous.unsteady,
        previous.model_errors,
        previous.model_count,
        previous.reactive,
        previous.moved,
    )
    m, h = len(centres), headings.shape[1]
    n_headings, n_times, n_heading_count = np.zeros((m, h)), np.zeros((m, h)), np.zeros(m, dtype=np.intp)
    n_turn_rate, n_errors, n_error_count = np.zeros(m), np.zeros((m, h)), np.zeros(m, dtype=np.intp)
    n_last, n_top, n_orientation = np.full((m, 2), np.nan), np.zeros(m), np.zeros(m)
    n_u_turn, n_preferred, n_unsteady = np.full((m, 4), np.nan), np.zeros((m, 2)), np.full(m, -1, dtype=np.intp)
    n_model_errors, n_model_count, n_reactive = np.zeros((m, h)), np.zeros(m, dtype=np.intp), np.zeros(m, np.bool_)
    turn_estimate, velocity_error, departures = np.zeros(m), np.zeros(m), np.full((m, 4), np.nan)
    last_centroids, estimated = np.full((m, 2), np.nan), np.zeros(m, dtype=np.bool_)
    n_moved = np.zeros(m, dtype=np.bool_)
    for j in range(m):
        k = old[j]
        paired = k >= 0
        vx, vy = velocities[j, 0], velocities[j, 1]
        speed = math.hypot(vx, vy)
        n_moved[j] = speed >= settings.min_speed or (paired and moved[k])
        if paired:
            last_centroids[j] = seen[k]
            n_headings[j], n_heading_count[j] = headings[k], heading_count[k]
            for i in range(h - heading_count[k], h):
                n_times[j, i] = times[k, i] - settings.dt
            # The change of velocity the old estimate did not foresee (the moved track's velocity is its prediction).
            n_errors[j] = errors[k]
            change = math.hypot(vx - velocity[k, 0], vy - velocity[k, 1])
            if heading_count[k] >= 2 or speed < settings.min_speed:
                n_error_count[j] = _append(n_errors[j], error_count[k], change)
            else:  # its prediction had no turn rate yet: the change is its turn, not an error
                n_error_count[j] = error_count[k]
            n_last[j], n_preferred[j] = last_velocity[k], preferred[k]
            n_model_errors[j], n_model_count[j] = model_errors[k], model_count[k]
        # Its heading now (unwrapped from its last) and its turn rate; one that stands has none.
        if speed < settings.min_speed:
            n_headings[j], n_times[j], n_heading_count[j] = 0.0, 0.0, 0
        else:
            heading = math.atan2(vy, vx)
            if n_heading_count[j]:
                heading = n_headings[j, h - 1] + _remainder(heading - n_headings[j, h - 1])
            _append(n_times[j], n_heading_count[j], 0.0)
            n_heading_count[j] = _append(n_headings[j], n_heading_count[j], heading)
            if n_heading_count[j] >= 2:
                rate = _slope(n_times[j], n_headings[j], n_heading_count[j])
                n_turn_rate[j] = rate if abs(rate) >= settings.min_turn_rate else 0.0
        error = _rms(n_errors[j], n_error_count[j])
        n_top[j] = 0.0 if speed < settings.min_speed else max(speed, top_speed[k] if paired else 0.0)
        n_orientation[j] = math.atan2(first_vertices[j, 1] - centres[j, 1], first_vertices[j, 0] - centres[j, 0])
        # How far its polygon turned over the period (for one that stands: turning on the spot).
        turn = abs(_remainder(n_orientation[j] - orientation[k])) if paired else 0.0
        if paired and speed < settings.min_speed:
            if not math.isnan(u_turn[k, 0]):
                n_u_turn[j, :3], n_u_turn[j, 3] = u_turn[k, :3], u_turn[k, 3] + turn
            else:
                was = math.hypot(velocity[k, 0], velocity[k, 1])
                if turn > _SPIN and was >= settings.min_speed:
                    n_u_turn[j, 0] = math.atan2(velocity[k, 1], velocity[k, 0])
                    n_u_turn[j, 1], n_u_turn[j, 2], n_u_turn[j, 3] = was, turn_rate[k], turn
        if not math.isnan(n_u_turn[j, 0]):
            # Once it has turned back by pi at the rate it turns now, it drives off on the arc it came on.
            spin = turn / settings.dt
            left = max(math.pi - n_u_turn[j, 3], 0.0)
            departures[j, 0] = left / spin if spin > 0.0 else math.inf
            departures[j, 1], departures[j, 2], departures[j, 3] = (
                n_u_turn[j, 0] + math.pi,
                n_u_turn[j, 1],
                n_u_turn[j, 2],
            )
        if error > settings.steady_error:
            n_unsteady[j] = 0
        elif paired and unsteady[k] >= 0:
            n_unsteady[j] = unsteady[k] + 1
        velocity_error[j] = error if error >= settings.min_velocity_error else 0.0
        # Reported from the third heading on: a first change of heading, not yet counted as an error, may be a swerve.
        turn_estimate[j] = n_turn_rate[j] if error <= settings.steady_error and n_heading_count[j] >= 3 else 0.0
        # Unexplained by its arc of late, or last period explained by the crowd model as well.
        n_reactive[j] = (0 <= n_unsteady[j] < settings.reactive_memory) or (
            settings.preferences and paired and reactive[k]
        )
        if settings.preferences:
            # Reactive, or held back by others (a crowd agent slowed for them; it will speed up once they pass).
            # n_top is 0 for one that stands.
            slowed = speed < n_top[j] - settings.slowed_speed
            estimated[j] = (n_reactive[j] or slowed) and paired and n_top[j] > 0.0
            if not estimated[j]:
                n_preferred[j, 0], n_preferred[j, 1] = (vx, vy) if n_top[j] > 0.0 else (0.0, 0.0)
                n_reactive[j], n_model_errors[j], n_model_count[j] = False, 0.0, 0
    tracks = _Tracks(
        centre=centres,
        velocity=velocities,
        seen=np.full((m, 2), np.nan),
        headings=n_headings,
        times=n_times,
        heading_count=n_heading_count,
        turn_rate=n_turn_rate,
        errors=n_errors,
        error_count=n_error_count,
        last_velocity=n_last,
        top_speed=n_top,
        orientation=n_orientation,
        u_turn=n_u_turn,
        preferred=n_preferred,
        unsteady=n_unsteady,
        model_errors=n_model_errors,
        model_count=n_model_count,
        reactive=n_reactive,
        moved=n_moved,
    )
    return tracks, turn_estimate, velocity_error, departures, last_centroids, estimated


def ego_motion(
    robot: DifferentialDriveRobot,
    dt: float,
    velocity: tuple[float, float],
    command: tuple[float, float],
    now: tuple[float, float],
) -> tuple[float, float, float]:
    """Return the robot's motion (dx [m], dy [m], dtheta [rad]) over the last period, in the last period's frame,
    from its velocity then (v, w) and the command it was sent: the wheels' tracking (`track`), exact where it ends
    at the velocity observed ``now``; else (the command was not what ran) the arc of the mean of the two
    velocities."""
    segments, end = robot.track(*velocity, *command, dt)
    if abs(end[0] - now[0]) <= 1e-4 and abs(end[1] - now[1]) <= 1e-4:
        x, y, theta = poses_along((0.0, 0.0, 0.0, *velocity), segments, [dt])[0]
        return x, y, theta
    v, w = 0.5 * (velocity[0] + now[0]), 0.5 * (velocity[1] + now[1])
    theta = w * dt
    chord = dt if abs(theta) < 1e-9 else 2.0 * math.sin(0.5 * theta) / w
    return v * chord * math.cos(0.5 * theta), v * chord * math.sin(0.5 * theta), theta


def tracked(
    tracker: ObstacleTracker,
    observation: Observation,
    last: LastPeriod | None,
    robot: DifferentialDriveRobot,
) -> tuple[ObstacleTracker, Observation, Estimates]:
    """Return the tracker updated with ``observation`` (a copy: ``tracker`` is not changed), the observation with
    the estimated turn rates where it has no ``"obstacle_turn_rates"`` of its own and, for the turning obstacles,
    the velocities of their polygons' bounding-box centres (`box_velocities`), and the estimates.

    ``last`` is the robot's velocity at the last observation and the command it ran (None: the episode's first
    observation), from which the robot's own motion over the period is found (`ego_motion`).
    """
    tracker = copy.copy(tracker)  # `update` replaces the tracks, never mutates them
    velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
    moved = ego_motion(robot, tracker.dt, *last, velocity) if last is not None else None
    estimates = tracker.update(observation, moved)
    turn_rates = observation.get("obstacle_turn_rates", estimates.turn_rates.astype(np.float32))
    velocities = box_velocities(
        np.asarray(observation["obstacles"], dtype=np.float64),
        np.asarray(observation["obstacle_velocities"], dtype=np.float64),
        np.asarray(turn_rates, dtype=np.float64),
        estimates.centroids,
        estimates.last_centroids,
        tracker.dt,
    )
    observation = {**observation, "obstacle_turn_rates": turn_rates, "obstacle_velocities": velocities}
    return tracker, observation, estimates


def box_velocities(
    polygons: FloatArray,
    velocities: FloatArray,
    turn_rates: FloatArray,
    centroids: FloatArray,
    last_centroids: FloatArray,
    dt: float,
) -> NDArray[np.float32]:
    """Return the velocities (N, 2) [m/s] of the centres of the ``polygons``' (N, V, 2) bounding boxes: what the
    DOVS model and the planner's rollouts take a turning obstacle's velocity to be (they turn its polygon about
    the pivot ``c + n |u| / w`` of its box's centre c, `planners.rollout.turning_pivots`).

    The env's ``velocities`` are those of each obstacle's reference point, which the observation does not show:
    for a turning polygon, the pivot found from the box's centre and that velocity is off by the distance between
    the two points (among crossing-12's turning polygons, 3.6 cm median and up to 21 cm), and so is every place
    predicted along the turn. The pivot P is the one point that the turn leaves in place: over the last period, at
    the turn rate w, the polygon's centroid (a point of its body) went from c0 to c1 = P + R(w dt) (c0 - P), so
    ``P = (b + cot(w dt / 2) n(b)) / 2`` with ``b = c1 - R(w dt) c0`` and n(b) the vector b turned a quarter to
    the left, and the box's centre moves at ``w n(c - P)``. The env's velocity is kept where the obstacle does not
    turn (``turn_rates``) or turns on the spot (no velocity), was not seen last period (``last_centroids`` NaN), or
    where the pivot found is farther from the one the env's velocity gives than the polygon reaches from its box's
    centre (it does not turn rigidly)."""
    boxes = 0.5 * (polygons.min(axis=1) + polygons.max(axis=1))
    turn = turn_rates * dt
    moving = np.any(velocities != 0.0, axis=1)  # one that turns on the spot stays where it is
    turning = (np.abs(turn) > 1e-9) & np.isfinite(last_centroids[:, 0]) & moving
    result = velocities.astype(np.float32)
    if not turning.any():
        return result
    turn, rates, box = turn[turning], turn_rates[turning][:, None], boxes[turning]
    b = centroids[turning] - rotate(last_centroids[turning], turn)
    pivots = 0.5 * (b + (1.0 / np.tan(0.5 * turn))[:, None] * rotate(b, 0.5 * math.pi))
    from_env = turning_pivots(box, velocities[turning], turn_rates[turning])
    reach = np.linalg.norm(polygons[turning] - box[:, None, :], axis=-1).max(axis=1)
    rigid = np.linalg.norm(pivots - from_env, axis=1) <= reach
    moved = rates * rotate(box - pivots, 0.5 * math.pi)
    result[np.flatnonzero(turning)[rigid]] = moved[rigid]
    return result
