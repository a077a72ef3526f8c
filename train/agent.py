"""Trained agents as policies of the harness: the SB3 predict signature on the env's raw observation.

`load_agent` rebuilds an agent from a model file and the config.yml beside it: the algorithm, the observation
type that turns the env's raw observation into the policy's input, and the observation normalisation. A model
saved without that config (trained with stable-baselines3 on the env directly) is read as one of the raw
observation.
"""

from __future__ import annotations

import json
import pickle
import zipfile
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
from stable_baselines3.common.vec_env.stacked_observations import StackedObservations

from planners.base import episode_starts, unbatched
from train.config import ALGOS, companion, read_config
from train.observations import make_observation

__all__ = ["Agent", "algo_of_policy", "load_agent", "same_space", "saved_files", "stacked_space"]


class Agent:
    """A trained model seen as a planner: it takes the env's raw observation, one or a batch.

    Args:
        model: the stable-baselines3 model.
        observation: the observation type the model learnt from (`train.observations.make_observation`).
        normalizer: the VecNormalize whose observation statistics the model learnt with, or None. Only its
            statistics are read (it is never stepped), so a live one from training may be given.
        frame_stack: the frames of the (flat) observation the model sees at once, as SB3's ``VecFrameStack``
            stacks them in training: oldest first, zeros before an episode's first frame. Each env of a batch
            keeps its own frames, by its index, restarted by ``episode_start``, and so its observation type's
            memory (a tracked grid's obstacle tracks: `train.observations.DOVSGridObservation.observe_step`).
        robot, dt: the robot and control period of the env it drives (None where unknown), for those who wrap
            it, such as the DOVS shield.
    """

    def __init__(
        self,
        model: BaseAlgorithm,
        observation: Any,
        normalizer: VecNormalize | None = None,
        frame_stack: int = 1,
        robot: Any = None,
        dt: float | None = None,
    ) -> None:
        if isinstance(frame_stack, bool) or not isinstance(frame_stack, int) or frame_stack < 1:
            raise ValueError(f"frame_stack must be an integer >= 1, got {frame_stack!r}")
        self.model = model
        self.observation = observation
        self.normalizer = normalizer
        self.frame_stack = frame_stack
        self.robot = robot
        self.dt = dt
        self._frames: NDArray[np.float32] | None = None
        self._memories: dict[int, Any] = {}

    def predict(
        self,
        observation: Mapping[str, NDArray[np.float32]],
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """Return the action for one raw observation, or a batch of actions for a batch of them."""
        batch = np.ndim(observation["velocity"]) == 2
        singles = unbatched(observation, len(observation["velocity"])) if batch else [observation]
        starts = episode_starts(episode_start, len(singles))
        observed = []
        for i, single in enumerate(singles):
            memory = self.observation.new_memory() if starts[i] or i not in self._memories else self._memories[i]
            features_i, self._memories[i] = self.observation.observe_step(single, memory)
            observed.append(features_i)
        features = _stack(observed)
        if self.frame_stack > 1:
            features = self._stacked(features, starts)
        if self.normalizer is not None:
            features = self.normalizer.normalize_obs(features)
        with torch.no_grad():
            actions, state = self.model.predict(features, state, episode_start, deterministic)
        actions = np.asarray(actions, dtype=np.float32)
        return (actions if batch else actions[0]), state

    def _stacked(self, features: NDArray[np.float32], starts: NDArray[np.bool_]) -> NDArray[np.float32]:
        """Return the batch's features (batch, n) with the earlier frames before them (batch, frame_stack * n), the
        frames of the envs whose episode ``starts`` (batch,) zeroed first."""
        if features.ndim != 2:
            raise ValueError("frame_stack stacks flat observations (the DOVS grid), not the raw Dict")
        batch, size = features.shape
        if self._frames is None or self._frames.shape[0] != batch:
            self._frames = np.zeros((batch, self.frame_stack * size), dtype=features.dtype)
        self._frames[starts] = 0.0
        self._frames = np.roll(self._frames, -size, axis=1)
        self._frames[:, -size:] = features
        return self._frames.copy()


def _stack(items: list[Any]) -> Any:
    if isinstance(items[0], Mapping):
        return {key: np.stack([item[key] for item in items]) for key in items[0]}
    return np.stack(items)


def load_agent(path: str | Path, env: gym.Env[Any, Any], **options: Any) -> Agent:
    """Return the agent saved at ``path`` (a ``.zip``) for ``env``, rebuilt from the config.yml beside it
    (`python -m train`'s); a model without one is a plain stable-baselines3 model of the env's raw observation
    (`_plain_agent`), normalised by the VecNormalize statistics beside it if there are any.

    Args:
        options: for a plain model only, ``algo``: ``ppo``, ``sac`` or ``td3`` (default: the one whose policy the
            file saved; A2C's actor-critic policy loads as PPO's).

    Raises:
        ValueError: options given to a model with a config (it holds them), an unknown algorithm, or a model whose
            policy expects another observation than the config's observation type gives on this env (another
            type, or a raw observation of another number of obstacle slots).
    """
    path = Path(path)
    if not companion(path, "config.yml").is_file():
        return _plain_agent(path, env, **options)
    if options:
        raise ValueError(f"{path}: a saved agent takes no options (its config.yml holds them), got {sorted(options)}")
    torch.set_num_threads(1)
    config = read_config(path)
    algo = config["algo"]
    if algo not in ALGOS:
        raise ValueError(f"{path}: its config names the unknown algorithm {algo!r}; known: {', '.join(ALGOS)}")
    kind = config["observation"]["type"]
    unwrapped: Any = env.unwrapped
    observation = make_observation(kind, unwrapped.robot, config["observation"].get("params"), unwrapped.dt)
    model = ALGOS[algo].load(path, device="cpu")
    frame_stack = config.get("hyperparams", {}).get("frame_stack", 1)
    expected = stacked_space(observation.space(env.observation_space), frame_stack)
    if not same_space(model.observation_space, expected):
        raise ValueError(
            f"{path}: the model's policy expects observations {model.observation_space}, but its config's "
            f"observation type {kind!r} gives {expected} on this env: the model and its config do not match "
            "(or the env has another number of obstacle slots than the model was trained on)"
        )
    stats = companion(path, "vecnormalize.pkl")
    if config.get("normalize") and not stats.is_file():
        raise ValueError(f"{path}: its config says the observations were normalised, but {stats} is missing")
    normalizer = _normalizer(stats) if config.get("normalize") else None
    return Agent(model, observation, normalizer, frame_stack, unwrapped.robot, unwrapped.dt)


def saved_files(model_path: str | Path) -> list[Path]:
    """Return the files that loading the agent saved at ``model_path`` reads (`load_agent`): the model,
    and its config and VecNormalize statistics where they exist (the harness's fingerprint of a saved agent)."""
    path = Path(model_path)
    return [path, *(file for name in ("config.yml", "vecnormalize.pkl") if (file := companion(path, name)).is_file())]


def _plain_agent(path: Path, env: gym.Env[Any, Any], algo: str | None = None) -> Agent:
    """Return the agent of a stable-baselines3 model saved without `python -m train`'s config: one trained on the
    env's raw observation (``gym.make(ENV_ID, ...)`` as it is, or behind VecNormalize, whose statistics it then
    finds beside it, `companion`'s ``vecnormalize.pkl``), of the algorithm ``algo`` or the one its policy names."""
    if not path.is_file():
        raise ValueError(f"no saved model at {path}")
    try:
        with zipfile.ZipFile(path) as archive:
            saved = json.loads(archive.read("data"))["policy_class"].get("__module__", "")
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as error:
        raise ValueError(f"{path} is not a stable-baselines3 model: {error}") from None
    algo = algo if algo is not None else algo_of_policy(saved)
    if algo not in ALGOS:
        raise ValueError(f"{path}: unknown algorithm {algo!r}; known: {', '.join(ALGOS)}")
    torch.set_num_threads(1)
    try:
        model = ALGOS[algo].load(path, device="cpu")
    except Exception as error:  # SB3 fails in many ways on another algorithm's file
        raise ValueError(f"{path} does not load as a {algo.upper()} model ({error}): give algo") from None
    unwrapped: Any = env.unwrapped
    observation = make_observation("raw", unwrapped.robot, None, unwrapped.dt)
    if not same_space(model.observation_space, env.observation_space):
        raise ValueError(
            f"{path}: without a config.yml beside it a model must take the env's raw observation "
            f"{env.observation_space}; its policy expects {model.observation_space} (a model of python -m train "
            "needs the config.yml the run wrote beside it)"
        )
    stats = companion(path, "vecnormalize.pkl")
    return Agent(model, observation, _normalizer(stats) if stats.is_file() else None, 1, unwrapped.robot, unwrapped.dt)


def algo_of_policy(module: str) -> str:
    """Return the algorithm (`train.config.ALGOS`' name) of a saved policy class's module: SAC's or TD3's where it is
    theirs, else PPO (A2C's actor-critic policy loads as PPO's)."""
    return next((name for name in ("sac", "td3") if f".{name}." in module), "ppo")


def _normalizer(stats: Path) -> VecNormalize:
    """Return the VecNormalize saved at ``stats``, its statistics frozen (only read: it is never stepped)."""
    with open(stats, "rb") as f:
        normalizer: VecNormalize = pickle.load(f)
    normalizer.training = False
    return normalizer


def stacked_space(space: spaces.Space[Any], frame_stack: int) -> spaces.Space[Any]:
    """Return the space of ``frame_stack`` frames of a flat Box ``space`` side by side, as VecFrameStack gives it (the
    space itself for 1)."""
    if frame_stack == 1:
        return space
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        raise ValueError(f"frame_stack stacks flat Box observations (the DOVS grid), got {space}")
    return StackedObservations(1, frame_stack, space).stacked_observation_space


def same_space(a: spaces.Space[Any], b: spaces.Space[Any]) -> bool:
    """Return whether two observation spaces take the same observations: the same Dict keys, Box shapes and
    bounds."""
    if isinstance(a, spaces.Dict) and isinstance(b, spaces.Dict):
        return a.spaces.keys() == b.spaces.keys() and all(same_space(a[key], b[key]) for key in a.spaces)
    if isinstance(a, spaces.Box) and isinstance(b, spaces.Box):
        return a.shape == b.shape and np.allclose(a.low, b.low) and np.allclose(a.high, b.high)
    return False
