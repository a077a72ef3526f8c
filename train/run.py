"""One training run: build the vectorised env, the algorithm and the callbacks, learn, and save what rebuilds it.

A run's folder holds ``model.zip``, ``config.yml`` (everything that rebuilds the run), ``vecnormalize.pkl``
(with normalisation), ``replay_buffer.pkl`` (SAC and TD3 with ``save_replay_buffer``), ``checkpoints/``, ``tb/``
(TensorBoard), ``evaluations.csv`` and ``learning_curve.png`` (the harness's rates against env steps).
"""

from __future__ import annotations

import ast
import contextlib
import functools
import inspect
import json
import math
import os
import pickle
import shutil
import time
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecFrameStack, VecNormalize

from dovs_gym import ENV_ID
from dovs_gym.scenarios import SCENARIOS
from train.agent import stacked_space
from train.callbacks import HarnessEvalCallback, UpdateThreads, available_cores, torch_threads
from train.config import (
    algorithm,
    algorithm_kwargs,
    check_algo,
    companion,
    load_hyperparams,
    package_versions,
    read_config,
    write_config,
)
from train.curves import plot_imitation_curve, plot_learning_curve
from train.imitation import imitate, pretrain_settings
from train.observations import OBSERVATION_TYPES, LearningObservation, make_observation
from train.trained_agent import check_outside_run, check_trained_agent, load_trained_agent

__all__ = ["ARTIFACTS", "EVAL_SEED", "RunSettings", "default_vec_env", "make_venv", "train"]

ARTIFACTS = (
    "model.zip",
    "config.yml",
    "vecnormalize.pkl",
    "replay_buffer.pkl",
    "model.partial.zip",
    "vecnormalize.partial.pkl",
    "replay_buffer.partial.pkl",
    "checkpoints",
    "tb",
    "evaluations.csv",
    "learning_curve.png",
)
"""What a run writes into its folder (and what ``--force`` removes, nothing else)."""

EVAL_SEED = 1_000_000
"""The first seed of the evaluation callback's episodes: far from the seeds 0, 1, ... of the reported tables."""

_VEC_ENVS = ("auto", "subproc", "dummy")
_SUBPROC_CORES = 2  # subprocess envs only on machines with more cores than this (`default_vec_env`)
_IDENTITY = (
    "algo",
    "env_kwargs",
    "observation",
    "normalize",
    "n_envs",
    "seed",
    "hyperparams",
    "shield",
    "trained_agent",
)


@dataclass(frozen=True)
class RunSettings:
    """What ``python -m train`` was asked for.

    Args:
        algo: ``ppo``, ``sac`` or ``td3``.
        out: the run's folder.
        scenario: the env's scenario.
        n_obstacles: its moving obstacles (None: the scenario's default).
        timesteps: total env steps (None: the hyperparameter file's ``n_timesteps``); 0 with ``pretrain``: the
            imitation alone.
        n_envs: envs stepped together (None: the file's ``n_envs``, else 8).
        seed: the run's seed (the algorithm's and the envs' first resets).
        obs: the observation type, ``raw`` or ``dovs``.
        normalize: observation normalisation (VecNormalize); None: the file's ``normalize``.
        resume: continue the run in ``out`` from its latest checkpoint up to ``timesteps``.
        force: replace the run in ``out``.
        eval_every: env steps between the harness evaluations (0: none) [-].
        eval_episodes: episodes per evaluation [-].
        checkpoint_every: env steps between checkpoints [-].
        save_replay_buffer: SAC and TD3 save their replay buffer with each checkpoint and the final model, and a
            resume loads the one saved with the state it continues (several GB with the DOVS grid: off by
            default; a resume without one refills an empty buffer for ``learning_starts`` steps before it updates).
        vec_env: ``subproc``, ``dummy`` or ``auto`` (`default_vec_env`).
        hyperparams: another hyperparameter file than ``train/hyperparams/ALGO.yml``.
        shield: train behind the DOVS safety shield (`planners.shield.ShieldWrapper`, its default options); the
            evaluations run the agent behind the same shield, and off-policy algorithms store the executed action.
        shield_penalty: the reward taken at each intervention of the shield (the wrapper's ``penalty``).
        trained_agent: a trained agent's model file to go on training (RL Zoo's ``--trained-agent``): its weights
            and, with ``normalize``, its VecNormalize statistics, trained with this run's hyperparameters on this
            run's env (`train.trained_agent`); the file's ``pretrain`` is not run.
        progress: show a progress bar.
        command: the command line, for config.yml.
    """

    algo: str
    out: Path
    scenario: str = "crossing"
    n_obstacles: int | None = None
    timesteps: int | None = None
    n_envs: int | None = None
    seed: int = 0
    obs: str = "raw"
    normalize: bool | None = None
    resume: bool = False
    force: bool = False
    eval_every: int = 50_000
    eval_episodes: int = 50
    checkpoint_every: int = 100_000
    save_replay_buffer: bool = False
    vec_env: str = "auto"
    hyperparams: Path | None = None
    shield: bool = False
    shield_penalty: float = 0.0
    trained_agent: Path | None = None
    progress: bool = True
    command: str = field(default="")


def train(settings: RunSettings) -> Path:
    """Run the training of ``settings``; return the path of the saved model (``out/model.zip``).

    Torch runs on one thread, but for the updates (`train.callbacks.UpdateThreads`), and has its number of threads
    back at the end, however the run ends: the machines have 2 cores, which the env workers need more than the small
    MLP does while the rollouts are collected.

    Raises:
        ValueError: an unknown algorithm or observation type, a hyperparameter file with an unknown key, bad env
            arguments, or an output folder that holds another run (without ``resume`` or ``force``), or a
            resume with other settings than the run's.
    """
    with torch_threads(1):
        return _train(settings)


def _train(settings: RunSettings) -> Path:
    check_algo(settings.algo)
    if settings.obs not in OBSERVATION_TYPES:
        raise ValueError(f"unknown observation type {settings.obs!r}; known: {', '.join(OBSERVATION_TYPES)}")
    if settings.vec_env not in _VEC_ENVS:
        raise ValueError(f"vec_env must be one of {_VEC_ENVS}, got {settings.vec_env!r}")
    for name in ("eval_every", "eval_episodes", "checkpoint_every"):
        if getattr(settings, name) < 0:
            raise ValueError(f"{name} must be >= 0, got {getattr(settings, name)}")
    if settings.save_replay_buffer and not issubclass(algorithm(settings.algo), OffPolicyAlgorithm):
        raise ValueError(f"save_replay_buffer: {settings.algo} is on-policy and keeps no replay buffer")
    if settings.scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {settings.scenario!r}; known scenarios: {', '.join(SCENARIOS)}")
    key, section = load_hyperparams(settings.algo, settings.scenario, settings.obs, settings.hyperparams)
    n_envs = settings.n_envs if settings.n_envs is not None else _whole(section.get("n_envs", 8), "n_envs")
    timesteps = settings.timesteps
    if timesteps is None:
        timesteps = _whole(section.get("n_timesteps", 100_000), "n_timesteps")
    if n_envs < 1 or timesteps < (0 if section.get("pretrain") is not None else 1):
        raise ValueError(
            f"n_envs and timesteps must be >= 1 (timesteps >= 0 with pretrain), got {n_envs} and {timesteps}"
        )
    normalize = _normalize_kwargs(settings.normalize, section.get("normalize", False))
    frame_stack = section.get("frame_stack", 1)
    if isinstance(frame_stack, bool) or not isinstance(frame_stack, int) or frame_stack < 1:
        raise ValueError(f"frame_stack must be an integer >= 1, got {frame_stack!r}")
    env_kwargs: dict[str, Any] = {
        **dict(section.get("env_kwargs") or {}),
        "scenario": settings.scenario,
        "n_obstacles": settings.n_obstacles,
    }
    probe = gym.make(ENV_ID, **env_kwargs)  # a bad env argument fails here, with the env's message
    unwrapped: Any = probe.unwrapped
    env_kwargs["n_obstacles"] = unwrapped.config.n_moving
    observation = make_observation(settings.obs, unwrapped.robot, section.get("observation_kwargs"), unwrapped.dt)
    shield = _shield_config(settings, probe)
    space = stacked_space(observation.space(probe.observation_space), frame_stack)  # only flat observations stack
    policy = _policy_name(section, settings.obs)
    if (policy == "MultiInputPolicy") != isinstance(space, gym.spaces.Dict):
        raise ValueError(
            f"{key}: policy {policy} does not take the {settings.obs} observation ({type(space).__name__}): "
            "MultiInputPolicy takes the raw Dict, MlpPolicy the DOVS grid's Box"
        )
    trained_agent = settings.trained_agent
    cloning = _pretrain_settings(section, normalize) if trained_agent is None else None
    probe.close()
    vec_env = settings.vec_env if settings.vec_env != "auto" else default_vec_env(n_envs)
    config: dict[str, Any] = {
        "algo": settings.algo,
        "env_id": ENV_ID,
        "env_kwargs": env_kwargs,
        "observation": {"type": observation.name, "params": observation.params()},
        "normalize": normalize,
        "shield": shield,
        "trained_agent": None
        if trained_agent is None
        else check_trained_agent(
            trained_agent, settings.algo, observation, space, normalize, section, unwrapped.robot, unwrapped.dt
        ),
        "n_envs": n_envs,
        "vec_env": vec_env,
        "seed": settings.seed,
        "timesteps": timesteps,
        "hyperparams_file": str(settings.hyperparams or f"train/hyperparams/{settings.algo}.yml"),
        "hyperparams_key": key,
        "hyperparams": section,
        "eval": {"every": settings.eval_every, "episodes": settings.eval_episodes, "seed": EVAL_SEED},
        "checkpoint_every": settings.checkpoint_every,
        "versions": package_versions(),
        "command": settings.command,
    }
    out = Path(settings.out)
    if trained_agent is not None and not settings.resume:
        check_outside_run(trained_agent, out, ARTIFACTS)
    start = _prepare_folder(out, config, settings)

    venv = make_venv(env_kwargs, observation, n_envs, settings.seed, vec_env, shield)
    if frame_stack > 1:
        venv = VecFrameStack(venv, frame_stack)
    try:
        model = _make_model(settings, section, config, venv, start, out)
        if cloning is not None and start is None:
            wrap = None if shield is None else functools.partial(_shielded, shield=shield)
            config["pretrained"] = imitate(model, env_kwargs, observation, cloning, wrap, frame_stack)
        # First: the callbacks after it (the evaluation's last run at the training's end) then run on one thread.
        callbacks: list[BaseCallback] = [UpdateThreads()]
        if settings.checkpoint_every:
            save_freq = max(settings.checkpoint_every // n_envs, 1)
            callbacks.append(
                CheckpointCallback(
                    save_freq,
                    str(out / "checkpoints"),
                    "model",
                    save_replay_buffer=settings.save_replay_buffer,
                    save_vecnormalize=True,
                )
            )
        if settings.eval_every and settings.eval_episodes:
            callbacks.append(
                HarnessEvalCallback(
                    observation,
                    env_kwargs,
                    settings.eval_every,
                    settings.eval_episodes,
                    EVAL_SEED,
                    out / "evaluations.csv",
                    shield=None if shield is None else shield["options"],
                    frame_stack=frame_stack,
                )
            )
        config.update(status="running", trained_timesteps=model.num_timesteps)
        write_config(out / "config.yml", config)
        began = time.perf_counter()
        status = "done"
        try:
            model.learn(
                total_timesteps=max(timesteps - model.num_timesteps, 0),
                callback=callbacks,
                progress_bar=settings.progress,
                reset_num_timesteps=start is None,
                tb_log_name=settings.algo,
            )
        except KeyboardInterrupt:
            # Ctrl-C (SIGINT) stops the run early but keeps it: the model as it stands is saved like a finished one.
            status = "interrupted"
        wall = time.perf_counter() - began
        _save_final_state(model, out, settings.save_replay_buffer)
        config.update(
            status=status,
            trained_timesteps=model.num_timesteps,
            wall_time_s=round(wall + float(config.get("wall_time_s", 0.0)), 1),
        )
        write_config(out / "config.yml", config)
    finally:
        _close(venv)
    title = f"{settings.algo} on {settings.obs} observations, {settings.scenario}-{env_kwargs['n_obstacles']}"
    evaluations, rounds = out / "evaluations.csv", config.get("pretrained", {}).get("dagger")
    # An imitation alone draws its DAgger rounds (its one evaluation, at step 0, is no curve); RL its evaluations.
    if rounds and (not model.num_timesteps or not evaluations.is_file()):
        plot_imitation_curve(rounds, out / "learning_curve.png", f"{title}, imitation")
    elif evaluations.is_file():
        plot_learning_curve(evaluations, out / "learning_curve.png", title)
    return out / "model.zip"


def _shield_config(settings: RunSettings, env: gym.Env[Any, Any]) -> dict[str, Any] | None:
    """Return the shield's part of the config (None without one): the wrapper's options, its penalty and the
    settings they give on ``env``."""
    if not settings.shield:
        if settings.shield_penalty:
            raise ValueError("--shield-penalty is the shield's: give --shield too")
        return None
    from planners.shield import ShieldWrapper

    options: dict[str, Any] = {}
    wrapper = ShieldWrapper(env, settings.shield_penalty, **options)  # a bad penalty fails here
    return {"options": options, "penalty": wrapper.penalty, "settings": wrapper.shield.settings()}


def _pretrain_settings(section: dict[str, Any], normalize: dict[str, Any] | bool) -> dict[str, Any] | None:
    """Return the behaviour cloning's settings (`train.imitation`), None without the ``pretrain`` key."""
    if section.get("pretrain") is None:
        return None
    if normalize:
        raise ValueError("pretrain clones the teacher on the policy's own inputs: it needs normalize: false")
    return pretrain_settings(section["pretrain"])


def _normalize_kwargs(flag: bool | None, value: Any) -> dict[str, Any] | bool:
    """Return VecNormalize's arguments (a mapping) or False; the command line's flag wins over the file.

    The file's ``normalize`` is true or false, a mapping of VecNormalize's arguments, or, as rl-baselines3-zoo writes
    it, a string of such a Python mapping (``"{'norm_obs': True, 'norm_reward': False}"``)."""
    given = value
    if isinstance(value, str):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            value = given
    if not isinstance(value, bool | dict) and value is not None:
        raise ValueError(f"normalize: expected true, false or a mapping of VecNormalize's arguments, got {given!r}")
    if flag is False or (flag is None and not value):
        return False
    kwargs = dict(value) if isinstance(value, dict) else {}
    allowed = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "epsilon", "norm_obs_keys"}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ValueError(f"normalize: unknown VecNormalize arguments {unknown}; allowed: {sorted(allowed)}")
    return {"norm_obs": True, "norm_reward": False, **kwargs}


def _prepare_folder(out: Path, config: dict[str, Any], settings: RunSettings) -> Path | None:
    """Check the output folder; return the checkpoint to resume from (None: a fresh run)."""
    occupied = [name for name in ARTIFACTS if (out / name).exists()]
    if settings.resume:
        if not (out / "config.yml").is_file():
            raise ValueError(f"--resume: {out} holds no run to resume (no config.yml)")
        previous = read_config(out / "model.zip")
        different = [name for name in _IDENTITY if _identity(previous, name) != _identity(config, name)]
        if different:
            raise ValueError(f"--resume: the run in {out} has other {different} than asked; resume with its settings")
        config["wall_time_s"] = previous.get("wall_time_s", 0.0)
        if "pretrained" in previous:  # the imitation ran once, before the RL that resumes: its report stays
            config["pretrained"] = previous["pretrained"]
        return _latest_state(out, previous)
    if occupied:
        if not settings.force:
            raise ValueError(
                f"{out} holds another run ({', '.join(occupied)}): "
                "pass --resume to continue it or --force to replace it"
            )
        for name in occupied:
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return None


def _save_final_state(model: BaseAlgorithm, out: Path, replay_buffer: bool) -> None:
    """Save the run's final state in ``out``: the replay buffer (with ``replay_buffer``; else one of an earlier
    stretch, not this model's, is removed) and the VecNormalize statistics, then the model, each written whole
    before it replaces the one before (a crash leaves the last state whole, or the new model with the files of its
    own stretch)."""

    def whole(name: str, save: Callable[[str], None]) -> None:
        stem, _, suffix = name.rpartition(".")
        partial = out / f"{stem}.partial.{suffix}"
        save(str(partial))
        os.replace(partial, out / name)

    if replay_buffer:
        whole("replay_buffer.pkl", model.save_replay_buffer)  # type: ignore[attr-defined]
    else:
        (out / "replay_buffer.pkl").unlink(missing_ok=True)
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        whole("vecnormalize.pkl", normalizer.save)
    whole("model.zip", model.save)


def _close(venv: VecEnv) -> None:
    """Close the run's envs. Ctrl-C sends SIGINT to the whole process group, which stops subprocess envs' workers
    too (SB3's worker loop ends on it): their pipes are then broken, which is no error here."""
    with contextlib.suppress(EOFError, BrokenPipeError, ConnectionResetError):
        venv.close()


def _identity(config: dict[str, Any], name: str) -> Any:
    """Return what ``--resume`` compares of the config's entry ``name``: the entry, or of the trained agent, its
    file's SHA-256 (the same file given by another path is the same agent)."""
    value = config.get(name)
    return value.get("sha256") if name == "trained_agent" and isinstance(value, dict) else value


def _latest_state(out: Path, config: dict[str, Any]) -> Path:
    """Return the model file of the run's latest state: the one of the most steps among its checkpoints and its
    final model (which a resume that crashed left as the state it started from) that a crash did not cut short, for
    the run of ``config``.

    A file is whole where it reads back whole and, with normalisation, its VecNormalize statistics, which SB3's
    `CheckpointCallback` and the run's end save after the model, are there (a replay buffer cut short is refilled,
    `_restore_replay_buffer`)."""
    candidates: list[tuple[int, Path]] = []
    paths = [*(out / "checkpoints").glob("model_*_steps.zip"), out / "model.zip"]
    for path in paths:
        normalized = not config.get("normalize") or companion(path, "vecnormalize.pkl").is_file()
        steps = _saved_timesteps(path)
        if steps is not None and normalized:
            candidates.append((steps, path))
    if not candidates:
        raise ValueError(f"--resume: {out} holds neither a checkpoint nor a finished model")
    return max(candidates)[1]


def _saved_timesteps(path: Path) -> int | None:
    """Return the steps trained of the SB3 model saved at ``path`` (its ``data``'s ``num_timesteps``), None where the
    file is not there or not whole (its every member's CRC checked: a file cut short can still end inside a zip of its
    own, the torch file of the policy)."""
    try:
        with zipfile.ZipFile(path) as archive:
            if archive.testzip() is not None:
                return None
            return int(json.loads(archive.read("data"))["num_timesteps"])
    except (zipfile.BadZipFile, KeyError, EOFError, OSError, ValueError):
        return None


def _make_env(shield: dict[str, Any] | None = None, **kwargs: Any) -> gym.Env[Any, Any]:
    """Return the env, behind the shield where ``shield`` (the config's) is given: inside SB3's Monitor, so that
    the episode rewards it logs count the shield's penalty, as the learner does. Passed by reference, so that a
    worker process imports this module, and so dovs_gym, which registers the env (a worker's ``__main__`` need not
    have imported it)."""
    env = gym.make(ENV_ID, **kwargs)
    return env if shield is None else _shielded(env, shield)


def _shielded(env: gym.Env[Any, Any], shield: dict[str, Any]) -> gym.Env[Any, Any]:
    """Return the env behind the shield of the config's ``shield`` (its options and penalty)."""
    from planners.shield import ShieldWrapper

    return ShieldWrapper(env, shield["penalty"], **shield["options"])


def _learning(env: gym.Env[Any, Any], observation: tuple[str, dict[str, Any]] | None) -> gym.Env[Any, Any]:
    """Return the env giving the learning observation (``(name, params)``; None: the raw one)."""
    return env if observation is None else LearningObservation(env, *observation)


def default_vec_env(n_envs: int, cores: int | None = None) -> str:
    """Return the vector env that ``vec_env="auto"`` picks for ``n_envs`` envs on a machine of ``cores`` cores (None:
    this process's, `train.callbacks.available_cores`): ``subproc``, one process per env, where there are more than
    `_SUBPROC_CORES` cores to run them on, else ``dummy``, the envs stepped in turn in this process. On 2 cores the
    subprocesses' pipes and switches cost more than the second core gives: PPO with 8 envs on the DOVS grid, crossing-6,
    1,346 against 939 env steps/s (crossing-12 1,032 against 715). Both train the same model, bit for bit."""
    cores = available_cores() if cores is None else cores
    return "subproc" if n_envs > 1 and cores > _SUBPROC_CORES else "dummy"


def make_venv(
    env_kwargs: dict[str, Any],
    observation: Any,
    n_envs: int,
    seed: int,
    kind: str,
    shield: dict[str, Any] | None = None,
) -> VecEnv:
    """Return ``n_envs`` Monitor-wrapped envs seeded ``seed``, ``seed + 1``, ..., giving ``observation``, behind
    the shield where ``shield`` (the config's) is given.

    ``kind`` is ``subproc`` (one process each) or ``dummy`` (stepped in turn in this process).
    """
    learning = None if observation.name == "raw" else (observation.name, observation.params())
    return make_vec_env(
        functools.partial(_make_env, shield=shield),
        n_envs=n_envs,
        seed=seed,
        env_kwargs=env_kwargs,
        wrapper_class=functools.partial(_learning, observation=learning),
        vec_env_cls=SubprocVecEnv if kind == "subproc" else DummyVecEnv,
    )


def _make_model(
    settings: RunSettings, section: dict[str, Any], config: dict[str, Any], venv: VecEnv, start: Path | None, out: Path
) -> BaseAlgorithm:
    algo = algorithm(settings.algo, shielded=config["shield"] is not None)
    normalize = config["normalize"]
    if start is None and settings.trained_agent is not None:
        return load_trained_agent(settings.trained_agent, algo, section, normalize, venv, settings.seed, out)
    if start is None:
        env: VecEnv = venv
        if normalize:
            env = VecNormalize(venv, gamma=float(section.get("gamma", 0.99)), **normalize)
        policy = _policy_name(section, settings.obs)
        kwargs = algorithm_kwargs(section, venv.action_space.shape[0])  # type: ignore[index]
        return algo(policy, env, seed=settings.seed, tensorboard_log=str(out / "tb"), device="cpu", **kwargs)
    if normalize:
        venv = VecNormalize.load(str(companion(start, "vecnormalize.pkl")), venv)
    model = algo.load(start, env=venv, tensorboard_log=str(out / "tb"), device="cpu")
    # Loading seeds the model and the envs with the run's seed again: the resumed stretch draws on from other seeds
    # than the run's first episodes (SB3 saves no random state to go on from).
    model.set_random_seed(_resumed_seed(settings.seed, model.num_timesteps))
    if isinstance(model, OffPolicyAlgorithm):
        starts = algorithm_kwargs(section, venv.action_space.shape[0]).get(  # type: ignore[index]
            "learning_starts", inspect.signature(algo).parameters["learning_starts"].default
        )
        _restore_replay_buffer(model, companion(start, "replay_buffer.pkl"), int(starts))
    return model


def _whole(value: Any, name: str) -> int:
    """Return a hyperparameter file's count ``name`` as an int: a whole number, also written ``1e6`` or ``1.0e6``
    (the zoo's files say ``!!float 1e6``, since YAML 1.1 reads a bare ``1e6`` as a string).

    Raises:
        ValueError: anything else.
    """
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    try:
        number = float(value) if isinstance(value, str | float) else math.nan
    except ValueError:
        number = math.nan
    if number.is_integer():
        return int(number)
    raise ValueError(f"{name} must be a whole number (1000000, 1e6), got {value!r}")


def _resumed_seed(seed: int, timesteps: int) -> int:
    """Return the seed of a run of ``seed`` resumed after ``timesteps`` steps: drawn from both (`numpy.random.
    SeedSequence`), in [2^31, 2^32), away from every seed range the project names (the tables' 0..., the
    evaluations' and validations' 1,000,000... and 2,000,000..., the demonstrations' 3,000,000...), and from the
    run's own first episodes."""
    drawn = int(np.random.SeedSequence([seed, timesteps]).generate_state(1)[0])
    return drawn | (1 << 31)


def _policy_name(section: dict[str, Any], obs: str) -> str:
    """Return the section's policy class name (default: ``MultiInputPolicy`` on the raw Dict, else ``MlpPolicy``)."""
    return str(section.get("policy", "MultiInputPolicy" if obs == "raw" else "MlpPolicy"))


def _restore_replay_buffer(model: OffPolicyAlgorithm, path: Path, learning_starts: int) -> None:
    """Load the replay buffer saved at ``path`` with the state a run resumes from; where there is none (or a crash
    cut it short), warn, and let the model collect its ``learning_starts`` steps (the hyperparameters') again before
    it updates, as a fresh run does (SB3 would otherwise update at once from the few transitions of the emptied
    buffer)."""
    if path.is_file():
        try:
            model.load_replay_buffer(path)
            return
        except (EOFError, pickle.UnpicklingError):
            problem = f"the replay buffer at {path} is cut short"
    else:
        problem = f"no replay buffer at {path} (--save-replay-buffer)"
    warnings.warn(
        f"--resume: {problem}: {type(model).__name__} refills an empty buffer for its learning_starts of "
        f"{learning_starts} steps before it updates again",
        stacklevel=3,
    )
    model.learning_starts = learning_starts + model.num_timesteps
