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

__all__ = [
    "OBSERVATION_TYPES",
    "DOVSGridObservation",
    "LearningObservation",
    "ObservationType",
    "RawObservation",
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
    """

    robot: DifferentialDriveRobot
    horizon: float = 3.0
    n_v: int = 20
    n_w: int = 40
    margin: float = 0.03
    encoding: str = "binary"

    name = "dovs"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.horizon) and self.horizon > 0.0):
            raise ValueError(f"DOVS observation: horizon must be a finite number > 0 [s], got {self.horizon!r}")
        if not (math.isfinite(self.margin) and self.margin > 0.0):
            raise ValueError(f"DOVS observation: margin must be a finite number > 0 [m], got {self.margin!r}")
        if self.encoding not in GRID_ENCODINGS:
            raise ValueError(f"DOVS observation: encoding must be one of {GRID_ENCODINGS}, got {self.encoding!r}")
        for name in ("n_v", "n_w"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"DOVS observation: {name} must be an integer >= 1, got {value!r}")

    def params(self) -> dict[str, Any]:
        """Return the grid's parameters (the robot comes from the env)."""
        params = asdict(self)
        del params["robot"]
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


def make_observation(name: str, robot: DifferentialDriveRobot, params: Mapping[str, Any] | None = None) -> Any:
    """Return the observation type ``name`` (`OBSERVATION_TYPES`) with ``params`` for ``robot``.

    Raises:
        ValueError: an unknown name, or parameters the type does not take.
    """
    params = dict(params or {})
    if name == "raw":
        if params:
            raise ValueError(f"the raw observation takes no parameters, got {sorted(params)}")
        return RawObservation()
    if name == "dovs":
        known = {"horizon", "n_v", "n_w", "margin", "encoding"}
        unknown = sorted(set(params) - known)
        if unknown:
            raise ValueError(f"unknown DOVS observation parameters {unknown}; known: {sorted(known)}")
        return DOVSGridObservation(robot, **params)
    raise ValueError(f"unknown observation type {name!r}; known: {', '.join(OBSERVATION_TYPES)}")


class LearningObservation(gym.ObservationWrapper[Any, Any, Any]):
    """Wraps the env so that it returns an observation type's transform of its raw observation.

    Args:
        env: the dovs_gym env (any wrapper of it).
        name: the observation type (`OBSERVATION_TYPES`).
        params: its parameters.
    """

    def __init__(self, env: gym.Env[Any, Any], name: str, params: Mapping[str, Any] | None = None) -> None:
        super().__init__(env)
        self.kind = make_observation(name, env.unwrapped.robot, params)  # type: ignore[attr-defined]
        self.observation_space = self.kind.space(env.observation_space)

    def observation(self, observation: Any) -> Any:
        """Return the transformed observation."""
        return self.kind.observe(observation)
