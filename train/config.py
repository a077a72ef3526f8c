"""Hyperparameters (rl-baselines3-zoo's YAML format, keyed by scenario) and the config.yml written beside a model.

``train/hyperparams/ALGO.yml`` maps a key to a section: the algorithm's own constructor arguments plus the zoo's
keys (`ZOO_KEYS`). The section for a run is ``SCENARIO-OBS`` if the file has it (``crossing-dovs``), else
``default-OBS`` (the observation's defaults, ``default-dovs``: a scenario's own section is the raw observation's),
else ``SCENARIO``, else ``default``. As in the zoo, ``learning_rate`` and ``clip_range`` may be ``lin_X`` (a linear
decay from X to 0), and ``policy_kwargs`` a mapping whose ``activation_fn`` names a torch activation.
"""

from __future__ import annotations

import importlib.metadata
import inspect
import platform
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from dovs_gym.evaluation import write_atomically

__all__ = [
    "ALGOS",
    "CHECKPOINT",
    "HYPERPARAMS_DIR",
    "ZOO_KEYS",
    "algorithm",
    "algorithm_kwargs",
    "companion",
    "load_hyperparams",
    "package_versions",
    "read_config",
    "write_config",
]

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}
"""The algorithms ``python -m train --algo`` knows."""


class _ExecutedActions(OffPolicyAlgorithm):
    """Off-policy learning behind the shield: the replay buffer stores the action the env executed (the shield's,
    ``info["shield"]["action"]`` of `planners.shield.ShieldWrapper`), not the one the policy sampled, as post-posed
    shielding does; on the steps the shield let pass they are the same."""

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        executed = [info.get("shield", {}).get("action") for info in infos]
        if all(action is not None for action in executed):
            buffer_action = self.policy.scale_action(np.stack(executed))
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)


class ShieldedSAC(_ExecutedActions, SAC):
    """SAC whose replay buffer holds the shield's executed actions."""


class ShieldedTD3(_ExecutedActions, TD3):
    """TD3 whose replay buffer holds the shield's executed actions."""


def algorithm(algo: str, shielded: bool = False) -> type[BaseAlgorithm]:
    """Return the algorithm class of ``algo``; ``shielded``, the off-policy ones that store executed actions (PPO
    learns from its own actions, the shield being part of the env it sees)."""
    check_algo(algo)
    storing_executed: dict[str, type[BaseAlgorithm]] = {"sac": ShieldedSAC, "td3": ShieldedTD3}
    return storing_executed.get(algo, ALGOS[algo]) if shielded else ALGOS[algo]


HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"

ZOO_KEYS = frozenset(
    {
        "n_envs",  # environments stepped together [-]
        "n_timesteps",  # total env steps [-]
        "policy",  # the policy class's name (default: MultiInputPolicy on raw, MlpPolicy on dovs)
        "normalize",  # VecNormalize: true, false, or a mapping of its arguments
        "policy_kwargs",  # a mapping; activation_fn by name
        "env_kwargs",  # more arguments of the env (reward_weights, obstacle_speed, ...)
        "observation_kwargs",  # parameters of the observation type (the DOVS grid's horizon, n_v, n_w, margin)
        "noise_type",  # off-policy exploration noise: normal or ornstein-uhlenbeck
        "noise_std",  # its standard deviation, in action units [-]
        "frame_stack",  # frames of the (flat) observation stacked side by side, oldest first (VecFrameStack) [-]
        "pretrain",  # behaviour cloning of a planner before RL: {policy, episodes, epochs, seed, ...} (train.imitation)
    }
)
"""The keys of a section besides the algorithm's own arguments."""

_MANAGED = frozenset({"self", "policy", "env", "seed", "verbose", "tensorboard_log", "device", "_init_setup_model"})
_ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")


def algorithm_kwargs_allowed(algo: str) -> frozenset[str]:
    """Return the keys a section of ``algo`` may hold: the constructor's arguments and `ZOO_KEYS`."""
    parameters = inspect.signature(ALGOS[algo].__init__).parameters
    return frozenset(parameters) - _MANAGED | ZOO_KEYS


def check_algo(algo: str) -> None:
    """Raise ValueError unless ``algo`` is one of `ALGOS`."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; known: {', '.join(ALGOS)}")


def load_hyperparams(algo: str, scenario: str, obs: str, path: str | Path | None = None) -> tuple[str, dict[str, Any]]:
    """Return the key and the section of the hyperparameter file of ``algo`` for ``scenario`` and ``obs``.

    Raises:
        ValueError: an unknown algorithm, a file without a matching section, or a section with an unknown key.
    """
    check_algo(algo)
    file = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    with open(file) as f:
        sections = yaml.safe_load(f) or {}
    if not isinstance(sections, dict):
        raise ValueError(f"{file}: expected a mapping of keys to sections, got {type(sections).__name__}")
    keys = (f"{scenario}-{obs}", f"default-{obs}", scenario, "default")
    key = next((key for key in keys if key in sections), None)
    if key is None:
        raise ValueError(f"{file} has no section {', '.join(keys)}; it has {sorted(sections)}")
    section = dict(sections[key] or {})
    unknown = sorted(set(section) - algorithm_kwargs_allowed(algo))
    if unknown:
        allowed = ", ".join(sorted(algorithm_kwargs_allowed(algo)))
        raise ValueError(f"{file} [{key}]: unknown hyperparameters {unknown} for {algo}; allowed: {allowed}")
    return key, section


def algorithm_kwargs(section: Mapping[str, Any], action_dim: int) -> dict[str, Any]:
    """Return the constructor arguments of a section: its algorithm keys, with schedules, activations and noise."""
    kwargs = {key: value for key, value in section.items() if key not in ZOO_KEYS}
    for key in ("learning_rate", "clip_range"):
        if isinstance(kwargs.get(key), str):
            kwargs[key] = _schedule(key, kwargs[key])
    if "policy_kwargs" in section:
        kwargs["policy_kwargs"] = _policy_kwargs(section["policy_kwargs"])
    if "noise_type" in section:
        std = float(section.get("noise_std", 0.1)) * np.ones(action_dim)
        noises = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if section["noise_type"] not in noises:
            raise ValueError(f"noise_type must be one of {sorted(noises)}, got {section['noise_type']!r}")
        kwargs["action_noise"] = noises[section["noise_type"]](np.zeros(action_dim), std)
    return kwargs


def _schedule(key: str, value: str) -> Callable[[float], float]:
    kind, _, number = value.partition("_")
    if kind != "lin":
        raise ValueError(f"{key}: a schedule is 'lin_X' (linear from X to 0), got {value!r}")
    start = float(number)

    def linear(progress_remaining: float) -> float:
        return progress_remaining * start

    return linear


def _policy_kwargs(value: Any) -> dict[str, Any]:
    import torch

    if not isinstance(value, Mapping):
        raise ValueError(f"policy_kwargs must be a mapping, got {value!r}")
    kwargs = dict(value)
    name = kwargs.get("activation_fn")
    if name is not None:
        if name not in _ACTIVATIONS:
            raise ValueError(f"policy_kwargs.activation_fn must be one of {_ACTIVATIONS}, got {name!r}")
        classes = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "gelu": "GELU"}
        kwargs["activation_fn"] = getattr(torch.nn, classes.get(name, "SiLU"))
    return kwargs


def package_versions() -> dict[str, str]:
    """Return the versions of Python and of the packages a run depends on."""
    versions = {"python": platform.python_version()}
    for package in ("dovs-gym", "stable-baselines3", "torch", "gymnasium", "numpy", "scipy", "pymunk"):
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


CHECKPOINT = re.compile(r"model_(\d+)_steps")
"""The stem of a run's checkpoint (``checkpoints/model_N_steps.zip``, SB3's `CheckpointCallback` named ``model``)."""


def companion(model_path: str | Path, name: str) -> Path:
    """Return the file ``name`` (``config.yml``, ``vecnormalize.pkl``, ``replay_buffer.pkl``) that belongs to a model
    file.

    ``DIR/model.zip`` has ``DIR/config.yml``; a checkpoint of its run, ``DIR/checkpoints/model_N_steps.zip``, has the
    run's ``DIR/config.yml`` and the checkpoint's own ``DIR/checkpoints/model_vecnormalize_N_steps.pkl`` (SB3's
    names); any other ``DIR/NAME.zip`` (a shipped agent) has ``DIR/NAME.config.yml``.
    """
    path = Path(model_path)
    if path.stem == "model":
        return path.with_name(name)
    checkpoint = CHECKPOINT.fullmatch(path.stem)
    if checkpoint is not None and path.parent.name == "checkpoints":
        if name == "config.yml":
            return path.parent.parent / name
        stem, _, suffix = name.rpartition(".")
        return path.with_name(f"model_{stem}_{checkpoint.group(1)}_steps.{suffix}")
    return path.with_name(f"{path.stem}.{name}")


def write_config(path: str | Path, config: Mapping[str, Any]) -> None:
    """Write a run's config as YAML, keys in their given order, whole or not at all (resume, `load_agent` and ship
    read it)."""
    text = yaml.dump(dict(config), Dumper=_NoAliases, sort_keys=False, default_flow_style=None, width=120)
    write_atomically(path, lambda f: f.write(text))


class _NoAliases(yaml.SafeDumper):
    """A YAML dumper that writes shared values out in full (a config is read by people, not only by YAML)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def read_config(model_path: str | Path) -> dict[str, Any]:
    """Return the config.yml beside a model file.

    Raises:
        ValueError: no config beside the model, or one that is not a run's config.
    """
    path = companion(model_path, "config.yml")
    if not path.is_file():
        raise ValueError(f"no config beside the model {model_path}: expected {path} (written by python -m train)")
    with open(path) as f:
        config = yaml.safe_load(f)
    missing = [key for key in ("algo", "env_id", "env_kwargs", "observation") if key not in (config or {})]
    if missing:
        raise ValueError(f"{path} is not a training run's config: it lacks {missing}")
    return dict(config)
