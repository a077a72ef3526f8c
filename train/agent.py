"""Trained agents as policies of the harness: the SB3 predict signature on the env's raw observation.

`load_agent` rebuilds an agent from a model file and the config.yml beside it: the algorithm, the observation
type that turns the env's raw observation into the policy's input, and the observation normalisation.
"""

from __future__ import annotations

import pickle
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

from train.config import ALGOS, companion, read_config
from train.observations import make_observation

__all__ = ["Agent", "load_agent"]


class Agent:
    """A trained model seen as a planner: it takes the env's raw observation, one or a batch.

    Args:
        model: the stable-baselines3 model.
        observation: the observation type the model learnt from (`train.observations.make_observation`).
        normalizer: the VecNormalize whose observation statistics the model learnt with, or None. Only its
            statistics are read (it is never stepped), so a live one from training may be given.
    """

    def __init__(self, model: BaseAlgorithm, observation: Any, normalizer: VecNormalize | None = None) -> None:
        self.model = model
        self.observation = observation
        self.normalizer = normalizer

    def predict(
        self,
        observation: Mapping[str, NDArray[np.float32]],
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """Return the action for one raw observation, or a batch of actions for a batch of them."""
        batch = np.ndim(observation["velocity"]) == 2
        singles = (
            [{key: value[i] for key, value in observation.items()} for i in range(len(observation["velocity"]))]
            if batch
            else [observation]
        )
        features = _stack([self.observation.observe(single) for single in singles])
        if self.normalizer is not None:
            features = self.normalizer.normalize_obs(features)
        with torch.no_grad():
            actions, state = self.model.predict(features, state, episode_start, deterministic)
        actions = np.asarray(actions, dtype=np.float32)
        return (actions if batch else actions[0]), state


def _stack(items: list[Any]) -> Any:
    if isinstance(items[0], Mapping):
        return {key: np.stack([item[key] for item in items]) for key in items[0]}
    return np.stack(items)


def load_agent(path: str | Path, env: gym.Env[Any, Any]) -> Agent:
    """Return the agent saved at ``path`` (a ``.zip``) for ``env``, rebuilt from the config.yml beside it.

    Raises:
        ValueError: no config beside the model, an unknown algorithm in it, or a model whose policy expects
            another observation than the config's observation type gives on this env (another type, or a
            raw observation of another number of obstacle slots).
    """
    torch.set_num_threads(1)
    path = Path(path)
    config = read_config(path)
    algo = config["algo"]
    if algo not in ALGOS:
        raise ValueError(f"{path}: its config names the unknown algorithm {algo!r}; known: {', '.join(ALGOS)}")
    kind = config["observation"]["type"]
    observation = make_observation(kind, env.unwrapped.robot, config["observation"].get("params"))  # type: ignore[attr-defined]
    model = ALGOS[algo].load(path, device="cpu")
    expected = observation.space(env.observation_space)
    if not _same_space(model.observation_space, expected):
        raise ValueError(
            f"{path}: the model's policy expects observations {model.observation_space}, but its config's "
            f"observation type {kind!r} gives {expected} on this env: the model and its config do not match "
            "(or the env has another number of obstacle slots than the model was trained on)"
        )
    normalizer = None
    if config.get("normalize"):
        stats = companion(path, "vecnormalize.pkl")
        if not stats.is_file():
            raise ValueError(f"{path}: its config says the observations were normalised, but {stats} is missing")
        with open(stats, "rb") as f:
            normalizer = pickle.load(f)
        normalizer.training = False
    return Agent(model, observation, normalizer)


def _same_space(a: spaces.Space[Any], b: spaces.Space[Any]) -> bool:
    if isinstance(a, spaces.Dict) and isinstance(b, spaces.Dict):
        return a.spaces.keys() == b.spaces.keys() and all(_same_space(a[key], b[key]) for key in a.spaces)
    if isinstance(a, spaces.Box) and isinstance(b, spaces.Box):
        return a.shape == b.shape and np.allclose(a.low, b.low) and np.allclose(a.high, b.high)
    return False
