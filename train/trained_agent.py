"""Going on training a trained agent (``python -m train -i AGENT.zip``, RL Zoo's ``--trained-agent``).

`check_trained_agent` checks, before the run's folder is touched, that the agent fits the run: its algorithm, its
observation (type, parameters and space: a frame stack or grid of another size is another input), its observation
normalisation, its networks against the run's ``policy_kwargs`` and its entropy coefficient (SAC) against the run's.
`load_trained_agent` then loads it onto the run's envs with the run's hyperparameters.
"""

from __future__ import annotations

import hashlib
import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from dovs_gym.robot import DifferentialDriveRobot
from train.agent import algo_of_policy, same_space, saved_files
from train.config import algorithm_kwargs, companion, read_config
from train.observations import make_observation

__all__ = ["agent_sha256", "check_outside_run", "check_trained_agent", "load_trained_agent"]

# The policy_kwargs that only shape the networks: spelled otherwise (SB3's defaults left out or written out, net_arch
# as a list or per network), they are the same agent where they build the same networks.
_NETWORK_KWARGS = frozenset({"net_arch", "activation_fn"})


def agent_sha256(path: Path) -> str | None:
    """Return the first 16 hex digits of the SHA-256 of the model file at ``path`` (None: no file there)."""
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16] if path.is_file() else None


def check_outside_run(path: Path, out: Path, artifacts: tuple[str, ...]) -> None:
    """Check that no file of the agent at ``path`` (`train.agent.saved_files`) is among the ``artifacts`` of the run
    folder ``out``, which a new run there removes (``--force``) before it loads the agent.

    Raises:
        ValueError: one is.
    """
    for file in saved_files(path):
        for name in artifacts:
            artifact = (out / name).resolve()
            if file.resolve() == artifact or artifact in file.resolve().parents:
                raise ValueError(
                    f"trained_agent: {file} belongs to the run in {out}, which a new run there replaces: copy the "
                    "agent elsewhere, or train into another folder"
                )


def check_trained_agent(
    path: Path,
    algo: str,
    observation: Any,
    space: gym.spaces.Space[Any],
    normalize: dict[str, Any] | bool,
    section: dict[str, Any],
    robot: DifferentialDriveRobot,
    dt: float,
) -> dict[str, str]:
    """Return the config's record of the trained agent a run starts from (its path and its model's SHA-256, 16 hex
    digits) once it is checked to fit the run: ``algo``, the run's ``observation`` (`train.observations`) of the
    space ``space`` (frames stacked), its ``normalize`` (VecNormalize's arguments, or False) and the section's
    hyperparameters, for ``robot`` and control period ``dt`` [s].

    Raises:
        ValueError: no model file there; an agent of another algorithm; one that learnt from another observation
            type, other parameters of it (an older config's left-out parameters count as their defaults) or another
            observation space; one whose observations were normalised where the run's are not, or the other way
            round, or over other keys (its weights would be fed other inputs than they learnt from); ``policy_kwargs``
            that build other networks than the agent's, or ``log_std_init`` for a policy without a log standard
            deviation parameter; a fixed ``ent_coef`` for an agent that learned its own, or the other way round.
    """
    if not path.is_file():
        raise ValueError(f"trained_agent: no model file at {path}")
    data, params, _ = load_from_zip_file(path, device="cpu")
    data = data or {}
    config = read_config(path) if companion(path, "config.yml").is_file() else None
    learnt_algo = config["algo"] if config is not None else algo_of_policy(data["policy_class"].__module__)
    if learnt_algo != algo:
        raise ValueError(f"trained_agent: {path} is a {learnt_algo} agent, not {algo}")
    _check_observation(path, config, observation, robot, dt)
    if not same_space(data["observation_space"], space):
        raise ValueError(
            f"trained_agent: {path} takes observations {_shapes(data['observation_space'])}, this run gives "
            f"{_shapes(space)} (another frame_stack, grid size or number of obstacle slots)"
        )
    _check_normalisation(path, config, normalize, space)
    kwargs = algorithm_kwargs(section, data["action_space"].shape[0])
    policy_kwargs = dict(kwargs.get("policy_kwargs") or {})
    if policy_kwargs.pop("log_std_init", None) is not None and "log_std" not in (params or {}).get("policy", {}):
        raise ValueError(f"log_std_init: the policy of {path} ({data['policy_class'].__name__}) has no log std")
    _check_policy_kwargs(path, data, policy_kwargs)
    if "ent_coef" in kwargs and _learned_entropy(data.get("ent_coef")) != _learned_entropy(kwargs["ent_coef"]):
        raise ValueError(
            f"trained_agent: ent_coef {kwargs['ent_coef']!r} against the agent's {data.get('ent_coef')!r}: a learned "
            "('auto') and a fixed entropy coefficient do not load into each other"
        )
    return {"path": str(path), "sha256": str(agent_sha256(path))}


def load_trained_agent(
    path: Path,
    algo: type[BaseAlgorithm],
    section: dict[str, Any],
    normalize: dict[str, Any] | bool,
    venv: VecEnv,
    seed: int,
    out: Path,
) -> BaseAlgorithm:
    """Return the trained agent at ``path`` (checked by `check_trained_agent`) set to go on learning on ``venv``
    with the section's hyperparameters (learning rate, n_steps, epochs, ...: SB3's ``load`` with them, which keeps
    the weights), seeded ``seed``, its step count restarted (the run's ``timesteps`` are its own).

    The agent keeps its networks (the section's ``policy_kwargs`` describe them), but for ``log_std_init``, which
    restarts the loaded policy's log standard deviation (PPO's exploration noise: a fine-tuning run starts from a
    cloned policy's deterministic behaviour with less noise than it was cloned with). A fixed ``ent_coef`` (SAC's)
    is the section's; a learned one goes on from the agent's (``auto_X``'s initial X is not used). With
    ``normalize``, the agent's own VecNormalize statistics continue, updated, under the run's options and discount.
    SB3's hyperparameters that the section leaves out keep the agent's values (SB3's ``load``), not SB3's defaults;
    the discount with them.
    """
    env: VecEnv = venv
    if normalize:
        options = dict(normalize) if isinstance(normalize, dict) else {}
        stats = companion(path, "vecnormalize.pkl")
        if stats.is_file():
            loaded = VecNormalize.load(str(stats), venv)
            for key, value in options.items():  # the statistics are the agent's, the options the run's
                setattr(loaded, key, value)
            loaded.training = True  # statistics saved frozen (for evaluation) go on being updated
            env = loaded
        else:  # an agent of raw observations, in a run that normalises only its rewards (checked)
            env = VecNormalize(venv, **options)
    kwargs = algorithm_kwargs(section, venv.action_space.shape[0])  # type: ignore[index]
    policy_kwargs = dict(kwargs.pop("policy_kwargs", None) or {})
    model = algo.load(path, env=env, device="cpu", tensorboard_log=str(out / "tb"), seed=seed, **kwargs)
    model.num_timesteps = 0  # the run counts its own steps, up to its timesteps
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None and isinstance(model, OnPolicyAlgorithm | OffPolicyAlgorithm):
        normalizer.gamma = model.gamma  # the section's discount, else the agent's
    if isinstance(model, SAC) and "ent_coef" in kwargs and not _learned_entropy(kwargs["ent_coef"]):
        # SB3's load restores the agent's coefficient tensor over the one the section's value set up.
        model.ent_coef_tensor = torch.tensor(float(kwargs["ent_coef"]), device=model.device)
    log_std = policy_kwargs.get("log_std_init")
    if log_std is not None:
        parameter = model.policy.log_std
        assert isinstance(parameter, torch.nn.Parameter)  # checked: the agent's policy has a log std
        with torch.no_grad():
            parameter.fill_(float(log_std))
    return model


def _check_observation(
    path: Path, config: dict[str, Any] | None, observation: Any, robot: DifferentialDriveRobot, dt: float
) -> None:
    """Check that the agent's config (None: a plain SB3 model, of the raw observation) names the run's observation
    type and parameters, its left-out parameters read as their defaults (`make_observation`)."""
    learnt: dict[str, Any] = config["observation"] if config is not None else {"type": "raw", "params": {}}
    params = make_observation(learnt["type"], robot, learnt.get("params"), dt).params()
    if learnt["type"] != observation.name or params != observation.params():
        raise ValueError(
            f"trained_agent: {path} learnt from the observation {learnt['type']} {params}, this run's is "
            f"{observation.name} {observation.params()}"
        )


def _check_normalisation(
    path: Path, config: dict[str, Any] | None, normalize: dict[str, Any] | bool, space: gym.spaces.Space[Any]
) -> None:
    """Check that the agent's observations were normalised where the run's are, over the same keys: the agent's
    VecNormalize statistics say (where its config says it normalised, they must be there)."""
    stats = companion(path, "vecnormalize.pkl")
    normalised = bool(config.get("normalize")) if config is not None else stats.is_file()
    if normalised and not stats.is_file():
        raise ValueError(f"trained_agent: {path} was normalised, but {stats} is missing")
    learnt: tuple[bool, list[str] | None] = (False, None)
    if normalised:
        with open(stats, "rb") as f:
            saved: VecNormalize = pickle.load(f)
        learnt = (bool(saved.norm_obs), _sorted_keys(saved.norm_obs_keys) if saved.norm_obs else None)
    run: tuple[bool, list[str] | None] = (False, None)
    if normalize and (normalize if isinstance(normalize, dict) else {}).get("norm_obs", True):
        keys = normalize.get("norm_obs_keys") if isinstance(normalize, dict) else None
        all_keys = list(space.spaces) if isinstance(space, gym.spaces.Dict) else None
        run = (True, _sorted_keys(keys if keys is not None else all_keys))
    if learnt != run:
        state = f"normalised (VecNormalize, keys {learnt[1]})" if learnt[0] else "not normalised"
        mine = f"normalised (keys {run[1]})" if run[0] else "not normalised"
        raise ValueError(
            f"trained_agent: {path} learnt from observations {state}, this run's are {mine}: set normalize "
            "(norm_obs, norm_obs_keys) to match"
        )


def _sorted_keys(keys: Any) -> list[str] | None:
    return None if keys is None else sorted(str(key) for key in keys)


def _check_policy_kwargs(path: Path, data: dict[str, Any], policy_kwargs: dict[str, Any]) -> None:
    """Check that the section's ``policy_kwargs`` (but ``log_std_init``) say what the agent's do: the same values, or
    for the networks' shape (`_NETWORK_KWARGS`), values that build the same networks."""
    saved = dict(data.get("policy_kwargs") or {})
    differing = sorted(key for key, value in policy_kwargs.items() if saved.get(key) != value)
    if not differing:
        return
    if set(differing) <= _NETWORK_KWARGS and _networks(data, {**saved, **policy_kwargs}) == _networks(data, saved):
        return
    raise ValueError(f"trained_agent: policy_kwargs {differing} differ from the agent's {saved}")


def _networks(data: dict[str, Any], policy_kwargs: dict[str, Any]) -> str:
    """Return the layers of the agent's policy class built with ``policy_kwargs`` (the torch modules' text), without
    touching torch's random state."""
    with torch.random.fork_rng(devices=[]):
        policy = data["policy_class"](data["observation_space"], data["action_space"], lambda _: 0.0, **policy_kwargs)
    return str(policy)


def _shapes(space: gym.spaces.Space[Any]) -> Any:
    if isinstance(space, gym.spaces.Dict):
        return {key: _shapes(value) for key, value in space.spaces.items()}
    return getattr(space, "shape", space)


def _learned_entropy(ent_coef: Any) -> bool:
    """Return whether SAC's ``ent_coef`` is learned (``auto`` or ``auto_X``) rather than fixed."""
    return isinstance(ent_coef, str) and ent_coef.startswith("auto")
