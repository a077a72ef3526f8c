"""The predict adaptor every planner shares: the stable-baselines3 signature over one or a batch of observations."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from dovs_gym.robot import DifferentialDriveRobot

__all__ = ["OBSERVATION_KEYS", "Observation", "Planner", "batch_size", "check_number"]

Observation = dict[str, NDArray[np.float32]]

OBSERVATION_KEYS = ("velocity", "goal", "obstacles", "obstacle_velocities", "obstacle_mask")
"""The keys of the env's observation."""

_RANKS = {"velocity": 1, "goal": 1, "obstacles": 3, "obstacle_velocities": 2, "obstacle_mask": 1}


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
            return self.act(observation), state
        actions = [self.act({key: observation[key][i] for key in OBSERVATION_KEYS}) for i in range(batched)]
        return np.stack(actions).astype(np.float32), state


def check_number(owner: str, name: str, value: float, *, minimum: float, inclusive: bool = False) -> float:
    """Return ``value`` as a float if it is finite and above ``minimum`` (or equal, with ``inclusive``).

    Raises:
        ValueError: naming ``owner``'s argument ``name`` and what is allowed.
    """
    bound = ">=" if inclusive else ">"
    if not (math.isfinite(value) and (value >= minimum if inclusive else value > minimum)):
        raise ValueError(f"{owner} {name} must be a finite number {bound} {minimum:g}, got {value!r}")
    return float(value)


def batch_size(observation: Observation) -> int | None:
    """Return the batch size of a batched observation, None for a single one; raise ValueError if malformed."""
    if not isinstance(observation, dict):
        raise ValueError(f"observation must be a dict with keys {OBSERVATION_KEYS}, got {type(observation).__name__}")
    missing = [key for key in OBSERVATION_KEYS if key not in observation]
    if missing:
        raise ValueError(f"observation lacks the keys {missing}")
    extra = {np.ndim(observation[key]) - rank for key, rank in _RANKS.items()}
    if extra == {0}:
        return None
    if extra == {1}:
        return len(observation["velocity"])
    shapes = {key: np.shape(observation[key]) for key in OBSERVATION_KEYS}
    raise ValueError(f"observation arrays have inconsistent shapes: {shapes}")
