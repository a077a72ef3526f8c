"""The predict adaptor every planner shares: the stable-baselines3 signature over one or a batch of observations."""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numba
import numpy as np
from numpy.typing import NDArray

from dovs_gym.robot import DifferentialDriveRobot, is_finite_real

__all__ = [
    "OBSERVATION_KEYS",
    "OPTIONAL_KEYS",
    "Observation",
    "Planner",
    "batch_size",
    "check_number",
    "checked",
    "convex_hull",
    "convex_polygons",
    "episode_starts",
    "unbatched",
]

Observation = dict[str, NDArray[np.float32]]

OBSERVATION_KEYS = ("velocity", "goal", "obstacles", "obstacle_velocities", "obstacle_mask")
"""The keys of the env's observation."""

OPTIONAL_KEYS = ("obstacle_turn_rates",)
"""The keys an observation may have besides `OBSERVATION_KEYS` (with ``observe_turn_rates``)."""

_RANKS = {
    "velocity": 1,
    "goal": 1,
    "obstacles": 3,
    "obstacle_velocities": 2,
    "obstacle_mask": 1,
    "obstacle_turn_rates": 1,
}
_SLIVER = 1e-4  # [m] the half-width of the polygon a point-like or segment-like obstacle becomes


class Planner(ABC):
    """A policy that plans from the observation alone, with the stable-baselines3 ``predict`` signature.

    Args:
        robot: the robot's specification (its limits).
        dt: the control period [s].
    """

    def __init__(self, robot: DifferentialDriveRobot, dt: float) -> None:
        self.robot = robot
        self.dt = check_number(type(self).__name__, "dt", dt, minimum=0.0)

    @classmethod
    def from_env(cls, env: gym.Env[Any, Any], **kwargs: Any) -> Planner:
        """Return the planner for the robot and control period of ``env`` (any wrapper of the dovs_gym env)."""
        unwrapped = env.unwrapped
        return cls(robot=unwrapped.robot, dt=unwrapped.dt, **kwargs)  # type: ignore[attr-defined]

    @abstractmethod
    def act(self, observation: Observation) -> NDArray[np.float32]:
        """Return the action in [-1, 1]^2 for one observation."""

    def predict(
        self,
        observation: Observation,
        state: tuple[NDArray[Any], ...] | None = None,
        episode_start: NDArray[np.bool_] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], tuple[NDArray[Any], ...] | None]:
        """Return the action for one observation, or a batch of actions for a batch of observations.

        The signature is stable-baselines3's, so that ``evaluate_policy(planner, env)`` works; the planners are
        deterministic and keep no recurrent state (``state`` is passed through).
        """
        batched = batch_size(observation)
        if batched is None:
            return self.act(checked(observation)), state
        actions = [self.act(checked(single)) for single in unbatched(observation, batched)]
        return np.stack(actions).astype(np.float32), state


def check_number(owner: str, name: str, value: float, *, minimum: float, inclusive: bool = False) -> float:
    """Return ``value`` as a float if it is finite and above ``minimum`` (or equal, with ``inclusive``).

    Raises:
        ValueError: naming ``owner``'s argument ``name`` and what is allowed.
    """
    bound = ">=" if inclusive else ">"
    if not (is_finite_real(value) and (value >= minimum if inclusive else value > minimum)):
        raise ValueError(f"{owner} {name} must be a finite number {bound} {minimum:g}, got {value!r}")
    return float(value)


def check_count(owner: str, name: str, value: int, *, minimum: int) -> int:
    """Return ``value`` if it is an integer (not a bool) of at least ``minimum``.

    Raises:
        ValueError: naming ``owner``'s argument ``name`` and what is allowed.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{owner} {name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def unbatched(observation: Mapping[str, NDArray[np.float32]], batch: int) -> list[Observation]:
    """Return the single observations of a batch of ``batch`` envs' observations, in the batch's order."""
    return [{key: value[i] for key, value in observation.items()} for i in range(batch)]


def episode_starts(episode_start: Any, envs: int) -> NDArray[np.bool_]:
    """Return which of ``envs`` envs start an episode, from SB3's ``predict`` argument ``episode_start`` (one flag
    per env, or None: none starts)."""
    starts = np.zeros(envs, dtype=bool)
    if episode_start is not None:
        starts |= np.asarray(episode_start, dtype=bool).reshape(-1)[:envs]
    return starts


def batch_size(observation: Observation) -> int | None:
    """Return the batch size of a batched observation, None for a single one; raise ValueError if malformed."""
    if not isinstance(observation, dict):
        raise ValueError(f"observation must be a dict with keys {OBSERVATION_KEYS}, got {type(observation).__name__}")
    _require_keys(observation)
    extra = {np.ndim(observation[key]) - rank for key, rank in _RANKS.items() if key in observation}
    if extra == {0}:
        return None
    if extra == {1}:
        return len(observation["velocity"])
    shapes = {key: np.shape(observation[key]) for key in OBSERVATION_KEYS}
    raise ValueError(f"observation arrays have inconsistent shapes: {shapes}")


def _require_keys(observation: Observation) -> None:
    """Raise ValueError naming the keys of `OBSERVATION_KEYS` that ``observation`` lacks, if any."""
    missing = [key for key in OBSERVATION_KEYS if key not in observation]
    if missing:
        raise ValueError(f"observation lacks the keys {missing}")


def checked(observation: Observation) -> Observation:
    """Return one observation as the planners read it, or raise ValueError: every array of its shape, the
    velocity, goal and mask finite, and the real slots' polygons, velocities and turn rates finite (what masked
    slots hold is ignored). Each real polygon is made counter-clockwise and convex: its convex hull, a point or a
    segment becoming a sliver polygon round it (`convex_polygons`)."""
    _require_keys(observation)
    shapes = {key: np.shape(observation[key]) for key in (*OBSERVATION_KEYS, *OPTIONAL_KEYS) if key in observation}
    n = shapes["obstacle_mask"][0] if len(shapes["obstacle_mask"]) == 1 else -1
    wanted = {"velocity": (2,), "goal": (2,), "obstacle_velocities": (n, 2), "obstacle_mask": (n,)}
    wanted |= {"obstacle_turn_rates": (n,)} if "obstacle_turn_rates" in shapes else {}
    slots = shapes["obstacles"]
    if (
        any(shapes[key] != shape for key, shape in wanted.items())
        or len(slots) != 3
        or slots[0] != n
        or slots[2] != 2
        or (n and slots[1] < 1)
    ):
        raise ValueError(f"observation arrays have wrong shapes: {shapes}")
    for key in ("velocity", "goal", "obstacle_mask"):
        if not np.all(np.isfinite(observation[key])):
            raise ValueError(f"observation[{key!r}] holds a non-finite value: {np.asarray(observation[key]).tolist()}")
    real = np.asarray(observation["obstacle_mask"]) > 0.5
    for key in ("obstacles", "obstacle_velocities", *OPTIONAL_KEYS):
        if key in observation and not np.all(np.isfinite(np.asarray(observation[key])[real])):
            raise ValueError(f"observation[{key!r}] holds a non-finite value in a real slot")
    if not real.any():
        return observation
    polygons = np.asarray(observation["obstacles"], dtype=np.float64)
    hulls = convex_polygons(polygons[real])
    obstacles = np.repeat(polygons[:, -1:], hulls.shape[1], axis=1)
    obstacles[:, : polygons.shape[1]] = polygons
    obstacles[real] = hulls
    return {**observation, "obstacles": obstacles.astype(np.float32)}


def convex_polygons(polygons: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the polygons (N, V, 2) [m] counter-clockwise and convex, each padded with its last vertex to at least
    4 vertices: a convex one as it is; any other its convex hull; one whose hull has no area (a point, a segment)
    the sliver polygon ``_SLIVER`` wide round that segment."""
    if polygons.shape[1] < 4:
        polygons = np.concatenate([polygons, np.repeat(polygons[:, -1:], 4 - polygons.shape[1], axis=1)], axis=1)
    out = polygons.copy()
    for i in np.flatnonzero(~_convex_ccw(polygons)):
        hull = convex_hull(polygons[i])
        if len(hull) < 3 or _area(hull) <= _SLIVER * _SLIVER:
            hull = _sliver(hull)
        out[i, : len(hull)] = hull
        out[i, len(hull) :] = hull[-1]
    return out


@numba.njit(cache=True)
def _convex_ccw(polygons: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Return which polygons (N, V, 2) are convex, counter-clockwise and of positive area, padding aside: every
    turn from an edge to the next non-empty one is to the left (or none), and they add up to one whole turn."""
    n, v = polygons.shape[:2]
    convex = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        edges = np.empty((v, 2))
        for j in range(v):
            edges[j] = polygons[i, (j + 1) % v] - polygons[i, j]
        real = np.array([math.hypot(edges[j, 0], edges[j, 1]) > 1e-12 for j in range(v)])
        left, total = True, 0.0
        for j in range(v):
            if not real[j]:
                continue
            after = 0  # the next non-empty edge after this one, cyclically
            for k in range(j + 1, j + 1 + v):
                if real[k % v]:
                    after = k % v
                    break
            cross = edges[j, 0] * edges[after, 1] - edges[j, 1] * edges[after, 0]
            dot = edges[j, 0] * edges[after, 0] + edges[j, 1] * edges[after, 1]
            left = left and cross >= -1e-9 * (edges[j, 0] * edges[j, 0] + edges[j, 1] * edges[j, 1])
            total += math.atan2(cross, dot)
        convex[i] = left and abs(total - 2.0 * np.pi) < 1e-6 and real.sum() >= 3
    return convex


def convex_hull(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the convex hull of the points (V, 2), counter-clockwise, without repeats (Andrew's monotone chain)."""
    unique = np.unique(points, axis=0)
    if len(unique) < 3:
        return unique

    def chain(ordered: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        kept: list[NDArray[np.float64]] = []
        for point in ordered:
            while len(kept) >= 2 and _cross(kept[-1] - kept[-2], point - kept[-2]) <= 0.0:
                kept.pop()
            kept.append(point)
        return kept

    lower, upper = chain(unique), chain(unique[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _area(polygon: NDArray[np.float64]) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _sliver(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the counter-clockwise rectangle ``_SLIVER`` wide round the segment between the two points farthest
    apart (a point: a square ``2 _SLIVER`` across)."""
    gaps = np.linalg.norm(points[:, None] - points[None], axis=-1)
    a, b = np.unravel_index(int(np.argmax(gaps)), gaps.shape)
    start, end = points[a], points[b]
    length = float(np.hypot(*(end - start)))
    along = (end - start) / length if length > 0.0 else np.array([1.0, 0.0])
    across = np.array([-along[1], along[0]]) * _SLIVER
    back, ahead = start - along * _SLIVER, end + along * _SLIVER
    return np.array([back - across, ahead - across, ahead + across, back + across])
