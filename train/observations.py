"""The observations an agent learns from: the env's raw Dict, or the DOVS as a (v, w) grid (RL-DOVS).

An observation type turns one raw observation of the env into what the policy sees. The same function serves the
training wrapper (`LearningObservation`) and the trained agent at inference (`train.agent`), so an agent always
sees at test time exactly what it saw in training.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from dovs_gym.observation import GOAL_LIMIT
from dovs_gym.robot import DifferentialDriveRobot
from planners.dovs.model import compute_collision_model
from planners.tracking import LastPeriod, ObstacleTracker, tracked

__all__ = [
    "OBSERVATION_TYPES",
    "DOVSGridObservation",
    "LearningObservation",
    "ObservationType",
    "RawObservation",
    "TrackingMemory",
    "make_observation",
]


class ObservationType(Protocol):
    """What an observation type provides: its name, its parameters, its space and the transform itself."""

    name: str

    def params(self) -> dict[str, Any]:
        """Return the parameters that rebuild this observation type (written to config.yml)."""
        ...

    def space(self, env_space: spaces.Space[Any]) -> spaces.Space[Any]:
        """Return the space of the transformed observation, given the env's observation space."""
        ...

    def observe(self, observation: Mapping[str, NDArray[np.float32]]) -> Any:
        """Return the transform of one (not batched) raw observation."""
        ...

    def new_memory(self) -> Any:
        """Return what the type carries from one observation to the next at an episode's start (None: nothing)."""
        ...

    def observe_step(self, observation: Mapping[str, NDArray[np.float32]], memory: Any) -> tuple[Any, Any]:
        """Return the transform of one raw observation of an episode and the memory for the next (``memory``:
        the last observation's, or `new_memory`'s at the episode's start; it is not changed)."""
        ...


@dataclass(frozen=True)
class RawObservation:
    """The env's own Dict observation, unchanged (for ``MultiInputPolicy``)."""

    name = "raw"

    def params(self) -> dict[str, Any]:
        """Return no parameters: the raw observation has none."""
        return {}

    def space(self, env_space: spaces.Space[Any]) -> spaces.Space[Any]:
        """Return the env's own space."""
        return env_space

    def observe(self, observation: Mapping[str, NDArray[np.float32]]) -> Any:
        """Return the observation itself."""
        return observation

    def new_memory(self) -> None:
        """Return nothing: the raw observation carries nothing over."""
        return None

    def observe_step(self, observation: Mapping[str, NDArray[np.float32]], memory: None) -> tuple[Any, None]:
        """Return the observation itself, and nothing to carry over."""
        return observation, None


@dataclass(frozen=True)
class TrackingMemory:
    """What a tracked DOVS grid carries from one observation of an episode to the next.

    Attributes:
        tracker: the obstacles' tracks (`planners.tracking.ObstacleTracker`).
        last: the robot's velocity at the last observation, twice (as the command it ran: `observe_step`); None at
            the episode's start.
    """

    tracker: ObstacleTracker
    last: LastPeriod | None = None


@dataclass(frozen=True)
class DOVSGridObservation:
    """The DOVS rasterised on a (v, w) grid, plus the goal and the current velocity, as RL-DOVS feeds its agent.

    The flat float32 vector is, in order:

    | part | size | meaning | unit |
    |---|---|---|---|
    | grid | ``n_v * n_w`` | where holding the cell centre's (v, w) collides within ``horizon`` (row-major): 1.0 | - |
    |  |  | (``encoding="binary"``), or how soon, ``1 - t / horizon`` for a first contact at t (``"time"``); else 0 |  |
    | goal distance | 1 | distance from the robot's centre to the goal | m |
    | goal angle | 1 | bearing of the goal in the robot frame, atan2(y, x) | rad |
    | velocity | 2 | the robot's current (v, w) | m/s, rad/s |

    Cell ``(i, j)`` has centre ``v_i = (i + 1/2) v_max / n_v`` and ``w_j = (j + 1/2) 2 w_max / n_w - w_max``,
    as `planners.dovs.model.DOVS.grid`. Cells outside the admissible diamond are queried like the others (the
    policy learns that those are never reached).

    Args:
        robot: the robot's specification (its radius and velocity limits).
        horizon: contacts later than this do not count [s].
        n_v: cells along v over [0, v_max] [-].
        n_w: cells along w over [-w_max, w_max] [-].
        margin: the DOVS model's certified margin [m] (`planners.dovs.model.compute_dovs`); larger is faster and
            more conservative.
        encoding: ``"binary"`` (collides or not, RL-DOVS's grid) or ``"time"`` (how soon: the DOVS planner's
            choice between passing before and after an obstacle turns on its times, which the binary grid drops).
        track_obstacles: where the observation has no ``"obstacle_turn_rates"``, estimate them by the DOVS
            planner's tracker (`planners.tracking.ObstacleTracker`) over the episode's observations
            (`observe_step`), so that the grid predicts each obstacle on its arc, as the planner and the shield do;
            else on its line.
        dt: the env's control period [s], which the tracker needs (not a parameter of the grid: the env's).
    """

    robot: DifferentialDriveRobot
    horizon: float = 3.0
    n_v: int = 20
    n_w: int = 40
    margin: float = 0.03
    encoding: str = "binary"
    track_obstacles: bool = False
    dt: float | None = None

    name = "dovs"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.horizon) and self.horizon > 0.0):
            raise ValueError(f"DOVS observation: horizon must be a finite number > 0 [s], got {self.horizon!r}")
        if not (math.isfinite(self.margin) and self.margin > 0.0):
            raise ValueError(f"DOVS observation: margin must be a finite number > 0 [m], got {self.margin!r}")
        if self.encoding not in GRID_ENCODINGS:
            raise ValueError(f"DOVS observation: encoding must be one of {GRID_ENCODINGS}, got {self.encoding!r}")
        if not isinstance(self.track_obstacles, bool):
            raise ValueError(f"DOVS observation: track_obstacles must be true or false, got {self.track_obstacles!r}")
        if self.track_obstacles and not (self.dt is not None and math.isfinite(self.dt) and self.dt > 0.0):
            raise ValueError(f"DOVS observation: tracking needs the env's control period dt > 0 [s], got {self.dt!r}")
        for name in ("n_v", "n_w"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"DOVS observation: {name} must be an integer >= 1, got {value!r}")

    def params(self) -> dict[str, Any]:
        """Return the grid's parameters (the robot comes from the env)."""
        params = asdict(self)
        del params["robot"], params["dt"]
        return params

    def centres(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the cells' centres: v (n_v,) [m/s] and w (n_w,) [rad/s]."""
        v = (np.arange(self.n_v) + 0.5) * self.robot.v_max / self.n_v
        w = (np.arange(self.n_w) + 0.5) * 2.0 * self.robot.w_max / self.n_w - self.robot.w_max
        return v, w

    def space(self, env_space: spaces.Space[Any] | None = None) -> spaces.Box:
        """Return the Box of the flat vector, with finite bounds."""
        cells = self.n_v * self.n_w
        low = np.concatenate([np.zeros(cells), [0.0, -math.pi, 0.0, -self.robot.w_max]])
        high = np.concatenate(
            [np.ones(cells), [GOAL_LIMIT * math.sqrt(2.0), math.pi, self.robot.v_max, self.robot.w_max]]
        )
        return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def observe(self, observation: Mapping[str, NDArray[np.float32]]) -> NDArray[np.float32]:
        """Return the flat vector of one raw observation."""
        # The grid queries each cell's own circle: the DOVS's sampled rays, which serve plots, are not built.
        model = compute_collision_model(observation, self.robot, self.horizon, margin=self.margin)
        out = np.empty(self.n_v * self.n_w + 4, np.float32)
        if self.encoding == "binary":
            out[:-4] = model.collides(*self._cells)
        else:
            out[:-4] = np.maximum(1.0 - model.time_to_collision(*self._cells) / self.horizon, 0.0)
        gx, gy = (float(g) for g in observation["goal"])
        v, w = (float(x) for x in observation["velocity"])
        out[-4:] = (
            math.hypot(gx, gy),
            math.atan2(gy, gx),
            min(max(v, 0.0), self.robot.v_max),
            min(max(w, -self.robot.w_max), self.robot.w_max),
        )
        return out

    def new_memory(self) -> TrackingMemory | None:
        """Return the obstacle tracks of an episode's start (None without ``track_obstacles``)."""
        if not self.track_obstacles:
            return None
        assert self.dt is not None  # checked on construction
        return TrackingMemory(ObstacleTracker(self.dt))

    def observe_step(
        self, observation: Mapping[str, NDArray[np.float32]], memory: TrackingMemory | None
    ) -> tuple[NDArray[np.float32], TrackingMemory | None]:
        """Return the flat vector of one raw observation of an episode, the obstacles' turn rates tracked from
        ``memory`` (`new_memory`'s at the episode's start; None: not tracked), and the memory for the next.

        The robot's own motion over each period (`planners.tracking.ego_motion`) is the arc of the mean of its
        velocities at the period's two ends: the command the policy sent is not used, since a shield may have
        replaced it, so that training and inference see the same grid."""
        if memory is None:
            return self.observe(observation), None
        tracker, observation, _ = tracked(memory.tracker, dict(observation), memory.last, self.robot)
        velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
        return self.observe(observation), TrackingMemory(tracker, (velocity, velocity))

    @functools.cached_property
    def _cells(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return every cell's centre, row-major: v (n_v * n_w,) [m/s] and w [rad/s], read-only."""
        vv, ww = (np.ravel(c) for c in np.meshgrid(*self.centres(), indexing="ij"))
        vv.setflags(write=False)
        ww.setflags(write=False)
        return vv, ww


GRID_ENCODINGS = ("binary", "time")
"""What a cell of the DOVS grid observation holds (`DOVSGridObservation`)."""

OBSERVATION_TYPES = ("raw", "dovs")
"""The observation types `make_observation` knows."""


def make_observation(
    name: str, robot: DifferentialDriveRobot, params: Mapping[str, Any] | None = None, dt: float | None = None
) -> Any:
    """Return the observation type ``name`` (`OBSERVATION_TYPES`) with ``params`` for ``robot``, in an env of
    control period ``dt`` [s] (which a tracked DOVS grid needs).

    Raises:
        ValueError: an unknown name, or parameters the type does not take.
    """
    params = dict(params or {})
    if name == "raw":
        if params:
            raise ValueError(f"the raw observation takes no parameters, got {sorted(params)}")
        return RawObservation()
    if name == "dovs":
        known = {"horizon", "n_v", "n_w", "margin", "encoding", "track_obstacles"}
        unknown = sorted(set(params) - known)
        if unknown:
            raise ValueError(f"unknown DOVS observation parameters {unknown}; known: {sorted(known)}")
        return DOVSGridObservation(robot, **params, dt=dt)
    raise ValueError(f"unknown observation type {name!r}; known: {', '.join(OBSERVATION_TYPES)}")


class LearningObservation(gym.ObservationWrapper[Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Wraps the env so that it returns an observation type's transform of its raw observation, carrying the
    type's memory (a tracked grid's obstacle tracks) over the episode's observations.

    Args:
        env: the dovs_gym env (any wrapper of it).
        name: the observation type (`OBSERVATION_TYPES`).
        params: its parameters.
    """

    def __init__(self, env: gym.Env[Any, Any], name: str, params: Mapping[str, Any] | None = None) -> None:
        # Recorded in the spec, so that gym.make(wrapped.spec) makes the same wrapped env.
        gym.utils.RecordConstructorArgs.__init__(self, name=name, params=None if params is None else dict(params))
        super().__init__(env)
        unwrapped: Any = env.unwrapped
        self.kind = make_observation(name, unwrapped.robot, params, unwrapped.dt)
        self.observation_space = self.kind.space(env.observation_space)
        self._memory = self.kind.new_memory()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the observation type's memory."""
        self._memory = self.kind.new_memory()
        return super().reset(seed=seed, options=options)

    def observation(self, observation: Any) -> Any:
        """Return the transformed observation."""
        features, self._memory = self.kind.observe_step(observation, self._memory)
        return features
