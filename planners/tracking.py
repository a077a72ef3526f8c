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
period that the turn does not explain: zero for lines and steady arcs, large for crowd agents that avoid each other
and the robot), which sets the margin the planner keeps to it (`planners.rollout.prediction_spread`).

For a crowd simulation of the obstacles that react (`planners.crowd_prediction`), the tracker also marks as
reactive each obstacle whose velocity error has passed the steady error within the last few periods, and, with
``preferences``, estimates each reactive one's preferred velocity: the velocity that, put into ORCA with where the
obstacles are and how they moved last period, gives the velocity observed (`crowd_prediction.preferred_velocities`),
at its top speed or at a walking pace. It then stays reactive for as long as that crowd model predicts its velocity
(from last period's estimate) about as well as its arc does, or better: a crowd agent does, a disc that only turns back
at a wall does not. An obstacle that does not react is taken to prefer its velocity, and one that stands (at its
goal, say) to stay.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from dovs_gym.geometry import polygon_centroids, rotate, to_frame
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
            within the last ``reactive_memory`` periods (or, with ``preferences``, it has since been reactive), and,
            with ``preferences``, the crowd model predicts its velocity about as well as its arc does or better (the
            root mean squares of their velocity errors over the last ``history`` periods, within the steady
            error).
        centroids: (N, 2) its polygon's centroid now [m] (`polygon_centroids`), and ``last_centroids`` its centroid
            at the last observation, in this frame (NaN for a new track): how it moved over the period
            (`box_velocities`).
    """

    turn_rates: FloatArray
    velocity_errors: FloatArray
    preferred_velocities: FloatArray
    reactive: NDArray[np.bool_]
    departures: FloatArray
    centroids: FloatArray
    last_centroids: FloatArray


@dataclass(slots=True)
class _Track:
    """One obstacle's recent history, in the current robot frame.

    Attributes:
        centre: its polygon's centroid [m] (`polygon_centroids`); ``velocity`` its velocity [m/s]. Moved into the
            next period's frame (`ObstacleTracker._moved`), both are predicted one period on, and ``seen`` is the
            centroid as it was observed.
        headings: its velocity's headings [rad] at the periods it moved, unwrapped, oldest first, and ``times``
            their times [s] (the current period's time 0, the earlier ones negative).
        turn_rate: the estimate [rad/s].
        errors: the unexplained velocity changes of its last periods [m/s], oldest first.
        last_velocity: the velocity it had at the last observation, in the current frame [m/s] (None: a new track).
        top_speed: the highest speed its track has seen [m/s] (0 once it stands).
        orientation: the direction of its polygon's first vertex from its centre [rad].
        u_turn: for one that stopped and turns on the spot, ``(heading, speed, turn_rate, turned)``: the heading it
            came on [rad], its speed [m/s] and turn rate [rad/s] then, and how far it has turned since [rad].
        preferred: its estimated preferred velocity [m/s] (`Estimates.preferred_velocities`).
        unsteady: the periods since its velocity error last passed the steady error (None: never).
        model_errors: the crowd model's velocity errors of its last periods [m/s], oldest first
            (`crowd_prediction.Preferences.expected`).
        reactive: whether it is taken to react to others (`Estimates.reactive`).
    """

    centre: FloatArray
    velocity: FloatArray
    seen: FloatArray | None = None
    headings: list[float] = field(default_factory=list)
    times: list[float] = field(default_factory=list)
    turn_rate: float = 0.0
    errors: list[float] = field(default_factory=list)
    last_velocity: FloatArray | None = None
    top_speed: float = 0.0
    orientation: float = 0.0
    u_turn: tuple[float, float, float, float] | None = None
    preferred: FloatArray = field(default_factory=lambda: np.zeros(2))
    unsteady: int | None = None
    model_errors: list[float] = field(default_factory=list)
    reactive: bool = False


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
        self.preferences = preferences
        self._tracks: list[_Track] = []

    def reset(self) -> None:
        """Forget every track (a new episode)."""
        self._tracks = []

    def update(self, observation: Observation, ego_motion: tuple[float, float, float] | None) -> Estimates:
        """Return the estimates of each obstacle slot of ``observation`` (0 for masked slots), after pairing its
        obstacles with the tracks moved by ``ego_motion`` (the robot's (dx, dy, dtheta) over the last period in the
        last period's frame; None: the first observation, or a jump, which starts afresh)."""
        real = np.flatnonzero(np.asarray(observation["obstacle_mask"]) > 0.5)
        polygons = np.asarray(observation["obstacles"], dtype=np.float64)[real]
        velocities = np.asarray(observation["obstacle_velocities"], dtype=np.float64)[real]
        centres = polygon_centroids(polygons)
        speeds = np.hypot(velocities[:, 0], velocities[:, 1]).tolist()
        previous = self._moved(ego_motion) if ego_motion is not None else []
        pairs = self._pairs(previous, centres)
        self._tracks = []
        slots = len(np.asarray(observation["obstacle_mask"]))
        estimates = Estimates(
            np.zeros(slots),
            np.zeros(slots),
            np.zeros((slots, 2)),
            np.zeros(slots, dtype=bool),
            np.full((slots, 4), np.nan),
            np.zeros((slots, 2)),
            np.full((slots, 2), np.nan),
        )
        for j, (centre, velocity, speed) in enumerate(zip(centres, velocities, speeds, strict=True)):
            track = _Track(centre, velocity)
            old = previous[pairs[j]] if j in pairs else None
            estimates.centroids[real[j]] = centre
            if old is not None:
                estimates.last_centroids[real[j]] = old.seen
                track.headings, track.times = old.headings, [t - self.dt for t in old.times]
                # The change of velocity the old estimate did not foresee (``old.velocity`` is its prediction).
                track.errors = [*old.errors, float(np.hypot(*(velocity - old.velocity)))][-self.history :]
                track.last_velocity, track.preferred = old.last_velocity, old.preferred
            self._observe(track, speed)
            error = _rms(track.errors)
            track.top_speed = 0.0 if speed < self.min_speed else max(speed, old.top_speed if old else 0.0)
            track.orientation = math.atan2(polygons[j, 0, 1] - centre[1], polygons[j, 0, 0] - centre[0])
            # How far its polygon turned over the period (for one that stands: turning on the spot).
            turn = abs(math.remainder(track.orientation - old.orientation, 2.0 * math.pi)) if old else 0.0
            track.u_turn = self._u_turn(speed, turn, old)
            if track.u_turn is not None:
                estimates.departures[real[j]] = self._departure(track.u_turn, turn)
            track.unsteady = 0 if error > self.steady_error else (None if old is None else _later(old.unsteady))
            estimates.velocity_errors[real[j]] = error if error >= self.min_velocity_error else 0.0
            estimates.turn_rates[real[j]] = track.turn_rate if error <= self.steady_error else 0.0
            track.model_errors = old.model_errors if old is not None else []
            # Unexplained by its arc of late, or last period explained by the crowd model as well.
            track.reactive = (track.unsteady is not None and track.unsteady < self.reactive_memory) or (
                self.preferences and old is not None and old.reactive
            )
            self._tracks.append(track)
        if self.preferences:
            self._prefer(polygons)
        for k, track in zip(real.tolist(), self._tracks, strict=True):
            estimates.preferred_velocities[k] = track.preferred
            estimates.reactive[k] = track.reactive
        return estimates

    def _u_turn(self, speed: float, turn: float, old: _Track | None) -> tuple[float, float, float, float] | None:
        """Return a track's U-turn (`_Track.u_turn`), from its speed now, its polygon's turn over the period [rad]
        and its old track (in this frame)."""
        if old is None or speed >= self.min_speed:
            return None
        if old.u_turn is not None:
            heading, was, rate, turned = old.u_turn
            return heading, was, rate, turned + turn
        old_speed = float(np.hypot(*old.velocity))
        if turn <= _SPIN or old_speed < self.min_speed:
            return None
        return math.atan2(old.velocity[1], old.velocity[0]), old_speed, old.turn_rate, turn

    def _departure(self, u_turn: tuple[float, float, float, float], turn: float) -> FloatArray:
        """Return when and how a turning-back obstacle drives off: (time [s], heading [rad], speed [m/s], turn rate
        [rad/s]), once it has turned back by pi at the rate it turns now (``turn`` [rad] in the last period)."""
        heading, speed, rate, turned = u_turn
        spin = turn / self.dt
        left = max(math.pi - turned, 0.0)
        return np.array([left / spin if spin > 0.0 else math.inf, heading + math.pi, speed, rate])

    def _prefer(self, polygons: FloatArray) -> None:
        """Estimate the preferred velocities of the reactive tracks that move and were seen last period, from their
        last estimates, and keep reactive those that the crowd model explains about as well as their arcs or better
        (their velocity errors, within the steady error); set the others' to their velocities (zero for those that
        stand)."""
        tracks = self._tracks
        estimated = np.array([t.reactive and t.last_velocity is not None and t.top_speed > 0.0 for t in tracks])
        for track, estimate in zip(tracks, estimated, strict=True):
            if not estimate:
                track.preferred = track.velocity if track.top_speed > 0.0 else np.zeros(2)
                track.reactive, track.model_errors = False, []
        if not estimated.any():
            return
        centres = np.array([t.centre for t in tracks])
        preferences = preferred_velocities(
            centres,
            np.linalg.norm(polygons - centres[:, None, :], axis=-1).max(axis=1),
            np.array([t.velocity if t.last_velocity is None else t.last_velocity for t in tracks]),
            np.array([t.velocity for t in tracks]),
            np.array([t.top_speed for t in tracks]),
            np.array([t.preferred for t in tracks]),
            estimated,
            self.dt,
        )
        for k in np.flatnonzero(estimated).tolist():
            track = tracks[k]
            miss = float(np.hypot(*(track.velocity - preferences.expected[k])))
            track.model_errors = [*track.model_errors, miss][-self.history :]
            track.preferred = preferences.velocities[k]
            track.reactive = _rms(track.model_errors) <= _rms(track.errors) + self.steady_error

    def _moved(self, ego_motion: tuple[float, float, float]) -> list[_Track]:
        """Return the tracks in this period's frame, each predicted one period on along its arc."""
        if not self._tracks:
            return []
        dx, dy, dtheta = ego_motion
        centres = np.array([track.centre for track in self._tracks])
        velocities = np.array([track.velocity for track in self._tracks])
        turn = np.array([track.turn_rate for track in self._tracks]) * self.dt
        # Each centre's displacement over the period: the chord of its arc (a line at zero turn rate).
        straight = np.abs(turn) < 1e-9
        chord = np.where(straight, 1.0, np.sin(0.5 * turn) / np.where(straight, 1.0, 0.5 * turn))
        ahead = centres + (chord * self.dt)[:, None] * rotate(velocities, 0.5 * turn)
        seen = to_frame(centres, (dx, dy), dtheta)
        centres = to_frame(ahead, (dx, dy), dtheta)
        # The velocities turned on for a period: what the tracks expect now; and as they were, in this frame.
        predicted = to_frame(rotate(velocities, turn), (0.0, 0.0), dtheta)
        observed = to_frame(velocities, (0.0, 0.0), dtheta)
        preferred = to_frame(np.array([track.preferred for track in self._tracks]), (0.0, 0.0), dtheta)
        return [
            _Track(
                centre,
                velocity,
                was,
                [h - dtheta for h in track.headings],
                track.times,
                track.turn_rate,
                track.errors,
                last,
                track.top_speed,
                track.orientation - dtheta,
                None if track.u_turn is None else (track.u_turn[0] - dtheta, *track.u_turn[1:]),
                prefer,
                track.unsteady,
                track.model_errors,
                track.reactive,
            )
            for track, centre, was, velocity, last, prefer in zip(
                self._tracks, centres, seen, predicted, observed, preferred, strict=True
            )
        ]

    def _pairs(self, tracks: list[_Track], centres: FloatArray) -> dict[int, int]:
        """Return the track paired with each obstacle (by index), least total distance within the gate."""
        if not tracks or not len(centres):
            return {}
        predicted = np.array([t.centre for t in tracks])
        distance = np.linalg.norm(centres[:, None, :] - predicted[None, :, :], axis=-1)
        rows, cols = linear_sum_assignment(np.where(distance <= self.gate, distance, 1e6))
        return {int(j): int(k) for j, k in zip(rows, cols, strict=True) if distance[j, k] <= self.gate}

    def _observe(self, track: _Track, speed: float) -> None:
        """Add the track's current heading (if it moves at ``speed`` [m/s]) and fit its turn rate over the last
        ``history`` ones."""
        if speed < self.min_speed:
            track.headings, track.times, track.turn_rate = [], [], 0.0
            return
        heading = math.atan2(track.velocity[1], track.velocity[0])
        if track.headings:
            heading = track.headings[-1] + math.remainder(heading - track.headings[-1], 2.0 * math.pi)
        track.headings = [*track.headings, heading][-self.history :]
        track.times = [*track.times, 0.0][-self.history :]
        if len(track.headings) < 2:
            track.turn_rate = 0.0
            return
        rate = _slope(track.times, track.headings)
        track.turn_rate = rate if abs(rate) >= self.min_turn_rate else 0.0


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


def _rms(values: list[float]) -> float:
    """Return the root mean square of the values (0 for none)."""
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else 0.0


def _later(periods: int | None) -> int | None:
    """Return a count of periods one period on (None stays None)."""
    return None if periods is None else periods + 1


def _slope(x: list[float], y: list[float]) -> float:
    """Return the least-squares slope of y against x (at least two distinct x)."""
    n = len(x)
    mean_x, mean_y = sum(x) / n, sum(y) / n
    spread = moment = 0.0
    for a, b in zip(x, y, strict=True):
        spread += (a - mean_x) * (a - mean_x)
        moment += (a - mean_x) * (b - mean_y)
    return moment / spread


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
