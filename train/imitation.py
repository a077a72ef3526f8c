"""Behaviour cloning of a planner before reinforcement learning, as CrowdNav pretrains its agents on ORCA's motion.

The hyperparameter key ``pretrain`` (a mapping) asks for it::

    pretrain: {policy: dovs, episodes: 100, epochs: 20, seed: 3000000, dagger_rounds: 8, dagger_episodes: 40}

The teacher (any policy of the harness, `dovs_gym.evaluation.make_policy`: ``dovs`` by default) drives
``episodes`` episodes of the run's env, seeded ``seed, seed + 1, ...`` (far from the seeds of the evaluations and of
the tables), behind the run's shield if it has one; each period's learning observation, the teacher's own action
and the discounted return from there on are kept (`demonstrate`). Then `pretrain` fits, for ``epochs`` passes
over them, the policy's mean action to the teacher's (PPO: the Gaussian's mean, its spread left as it is, so that
exploration starts where it would have; SAC and TD3: the actor's deterministic action) and, for PPO, its value to
the returns, so that the first updates do not undo the cloning with a critic that knows nothing.

A clone drifts: its small errors take it to states the teacher never showed it, where its errors grow (it drove
crossing-12 behind the shield in 32 s, with 13 % timeouts, where the DOVS planner takes 16 s). DAgger (Ross, Gordon
and Bagnell, AISTATS 2011) mends that: ``dagger_rounds`` times, the learner drives ``dagger_episodes`` episodes
itself (deterministically, behind the run's shield if it has one, on the seeds after the demonstrations'), the
teacher labels every state it reaches with its own action, and the policy is fitted again, ``dagger_epochs``
passes, to all the labels so far (`imitate`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy

from dovs_gym import ENV_ID
from dovs_gym.evaluation import make_policy
from train.callbacks import available_cores, torch_threads

__all__ = ["PRETRAIN_DEFAULTS", "Demonstrations", "demonstrate", "imitate", "pretrain", "pretrain_settings"]

PRETRAIN_DEFAULTS: dict[str, Any] = {
    "policy": "dovs",
    "episodes": 100,
    "epochs": 20,
    "seed": 3_000_000,
    "batch_size": 256,
    "learning_rate": 1e-3,
    "dagger_rounds": 0,
    "dagger_episodes": 40,
    "dagger_epochs": 10,
}
"""The ``pretrain`` mapping's keys and defaults."""

_COUNTS = ("episodes", "epochs", "batch_size", "dagger_episodes", "dagger_epochs")


def pretrain_settings(value: Any) -> dict[str, Any]:
    """Return the ``pretrain`` hyperparameter with its defaults filled in.

    Raises:
        ValueError: not a mapping, or an unknown key, a count that is not a positive integer (a bool is none), a
            learning rate that is not a positive number, a seed that is not an integer >= 0, or a teacher that is not
            a policy's name: before any demonstration is driven.
    """
    if not isinstance(value, Mapping):
        raise ValueError(f"pretrain must be a mapping of {sorted(PRETRAIN_DEFAULTS)}, got {value!r}")
    unknown = sorted(set(value) - set(PRETRAIN_DEFAULTS))
    if unknown:
        raise ValueError(f"pretrain: unknown keys {unknown}; known: {sorted(PRETRAIN_DEFAULTS)}")
    settings = {**PRETRAIN_DEFAULTS, **dict(value)}
    for key, least in (*((k, 1) for k in _COUNTS), ("dagger_rounds", 0), ("seed", 0)):
        if isinstance(settings[key], bool) or not isinstance(settings[key], int) or settings[key] < least:
            raise ValueError(f"pretrain.{key} must be an integer >= {least}, got {settings[key]!r}")
    rate = settings["learning_rate"]
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not math.isfinite(rate) or rate <= 0:
        raise ValueError(f"pretrain.learning_rate must be a number > 0, got {rate!r}")
    if not isinstance(settings["policy"], str):
        raise ValueError(f"pretrain.policy must be a policy's name, got {settings['policy']!r}")
    return settings


@dataclass(frozen=True)
class Demonstrations:
    """What the teacher did: per period, the learner's observation, the teacher's action and the return.

    Attributes:
        observations: the learning observations, stacked (a flat array, or a dict of arrays for the raw Dict).
        actions: (n, 2) the teacher's actions in [-1, 1] [-].
        returns: (n,) the discounted sum of the rewards from each period on [-].
        successes: the episodes the teacher finished at the goal.
    """

    observations: Any
    actions: NDArray[np.float32]
    returns: NDArray[np.float32]
    successes: int


def demonstrate(
    env_kwargs: Mapping[str, Any],
    observation: Any,
    settings: Mapping[str, Any],
    gamma: float,
    wrap: Any = None,
    frame_stack: int = 1,
) -> Demonstrations:
    """Return the demonstrations of ``settings["policy"]`` on the env of ``env_kwargs``, seen through the learning
    ``observation`` type (``frame_stack`` frames of it side by side, as the run's `VecFrameStack` stacks them),
    returns discounted by ``gamma``; ``wrap`` (env -> env) puts the env behind the run's shield."""
    seeds = range(settings["seed"], settings["seed"] + settings["episodes"])
    return _drive(env_kwargs, observation, settings["policy"], seeds, gamma, wrap, frame_stack)[0]


def imitate(
    model: BaseAlgorithm,
    env_kwargs: Mapping[str, Any],
    observation: Any,
    settings: Mapping[str, Any],
    wrap: Any = None,
    frame_stack: int = 1,
) -> dict[str, Any]:
    """Clone the teacher into ``model`` (`demonstrate`, `pretrain`), then run the DAgger rounds of ``settings``
    (see the module's docstring), the model seeing ``frame_stack`` frames at once; return the cloning's losses and
    teacher's success rate, and each round's learner success rate and mean time to the goal [s] (``dagger``), and
    the wall time it all took [s]."""
    began = time.perf_counter()
    gamma = float(model.gamma)  # type: ignore[attr-defined]
    demonstrations = demonstrate(env_kwargs, observation, settings, gamma, wrap, frame_stack)
    report: dict[str, Any] = pretrain(model, demonstrations, settings)
    refit = {**settings, "epochs": settings["dagger_epochs"]}
    first = settings["seed"] + settings["episodes"]
    rounds = []
    for k in range(settings["dagger_rounds"]):
        seeds = range(first + k * settings["dagger_episodes"], first + (k + 1) * settings["dagger_episodes"])
        labelled, times = _drive(
            env_kwargs, observation, settings["policy"], seeds, gamma, wrap, frame_stack, learner=model
        )
        demonstrations = _joined(demonstrations, labelled)
        losses = pretrain(model, demonstrations, refit)
        rounds.append(
            {
                "learner_success_rate": labelled.successes / len(seeds),
                "learner_time_to_goal": float(np.mean(times)) if times else math.nan,
                "labels": len(demonstrations.actions),
                "action_loss": losses["action_loss"],
            }
        )
    if rounds:
        report["dagger"] = rounds
    report["wall_time_s"] = round(time.perf_counter() - began, 1)
    return report


def _drive(
    env_kwargs: Mapping[str, Any],
    observation: Any,
    teacher_name: str,
    seeds: range,
    gamma: float,
    wrap: Any,
    frame_stack: int,
    learner: BaseAlgorithm | None = None,
) -> tuple[Demonstrations, list[float]]:
    """Return the teacher's actions at every period of the episodes ``seeds``, driven by the teacher itself or, given
    a ``learner``, by the learner's deterministic actions; and the times [s] of the episodes that reached the goal.
    The learner sees the last ``frame_stack`` observations side by side, oldest first, zeros before an episode's
    first (as `VecFrameStack` stacks them)."""
    env: gym.Env[Any, Any] = gym.make(ENV_ID, **env_kwargs)
    env = wrap(env) if wrap is not None else env
    teacher = make_policy(teacher_name, env)
    seen, actions, returns, successes, times = [], [], [], 0, []
    for seed in seeds:
        raw, _ = env.reset(seed=seed)
        rewards, start, memory, frames = [], True, observation.new_memory(), None
        while True:
            action, _ = teacher.predict(raw, episode_start=np.array([start]), deterministic=True)
            features, memory = observation.observe_step(raw, memory)
            if frame_stack > 1:
                frames = np.zeros(frame_stack * features.size, features.dtype) if frames is None else frames
                frames = np.concatenate([frames[features.size :], features])
                features = frames
            seen.append(features)
            actions.append(np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0))
            if learner is not None:
                action, _ = learner.predict(seen[-1], deterministic=True)
            raw, reward, terminated, truncated, info = env.step(action)
            rewards.append(float(reward))
            start = False
            if terminated or truncated:
                break
        successes += bool(info["is_success"])
        if info["is_success"]:
            times.append(float(info["time"]))
        total, episode = 0.0, []
        for reward in reversed(rewards):
            total = reward + gamma * total
            episode.append(total)
        returns += episode[::-1]
    env.close()
    stacked = (
        {key: np.stack([s[key] for s in seen]) for key in seen[0]} if isinstance(seen[0], Mapping) else np.stack(seen)
    )
    return Demonstrations(stacked, np.stack(actions), np.asarray(returns, dtype=np.float32), successes), times


def _joined(first: Demonstrations, second: Demonstrations) -> Demonstrations:
    """Return the labels of both (the first's teacher successes kept: they count the teacher's own episodes)."""
    if isinstance(first.observations, Mapping):
        observations: Any = {
            key: np.concatenate([first.observations[key], second.observations[key]]) for key in first.observations
        }
    else:
        observations = np.concatenate([first.observations, second.observations])
    return Demonstrations(
        observations,
        np.concatenate([first.actions, second.actions]),
        np.concatenate([first.returns, second.returns]),
        first.successes,
    )


def pretrain(model: BaseAlgorithm, demonstrations: Demonstrations, settings: Mapping[str, Any]) -> dict[str, float]:
    """Fit the model's policy to the demonstrations (see the module's docstring), torch on every core (no env runs
    meanwhile); return the last epoch's mean losses (``action``, and ``value`` for PPO) and the teacher's success
    rate."""
    with torch_threads(available_cores()):
        return _fit(model, demonstrations, settings)


def _fit(model: BaseAlgorithm, demonstrations: Demonstrations, settings: Mapping[str, Any]) -> dict[str, float]:
    """`pretrain` on torch's threads as they are."""
    policy: Any = model.policy
    ppo = isinstance(policy, ActorCriticPolicy)
    actor: Any = policy if ppo else model.actor  # type: ignore[attr-defined]
    parameters = [p for name, p in actor.named_parameters() if name != "log_std"]
    optimiser = torch.optim.Adam(parameters, lr=float(settings["learning_rate"]))
    n = len(demonstrations.actions)
    generator = np.random.default_rng(int(settings["seed"]))
    if ppo:  # the value starts at the mean return, and learns the rest
        with torch.no_grad():
            policy.value_net.bias.fill_(float(np.mean(demonstrations.returns)))
    policy.set_training_mode(True)
    losses: dict[str, float] = {}
    for _ in range(int(settings["epochs"])):
        totals = {"action": 0.0, "value": 0.0}
        for batch in np.array_split(generator.permutation(n), max(1, n // int(settings["batch_size"]))):
            observations, _ = policy.obs_to_tensor(_take(demonstrations.observations, batch))
            target = torch.as_tensor(demonstrations.actions[batch], device=policy.device)
            if ppo:
                mean = policy.get_distribution(observations).distribution.mean
                value = policy.predict_values(observations).flatten()
                returns = torch.as_tensor(demonstrations.returns[batch], device=policy.device)
                action_loss = torch.nn.functional.mse_loss(mean, target)
                value_loss = torch.nn.functional.mse_loss(value, returns)
                loss = action_loss + value_loss
                totals["value"] += float(value_loss.detach()) * len(batch)
            else:
                action_loss = torch.nn.functional.mse_loss(_deterministic(model, observations), target)
                loss = action_loss
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            totals["action"] += float(action_loss.detach()) * len(batch)
        losses = {key: value / n for key, value in totals.items() if ppo or key == "action"}
    policy.set_training_mode(False)
    if not ppo and hasattr(model, "actor_target"):  # TD3's target actor starts from the cloned one
        model.actor_target.load_state_dict(model.actor.state_dict())  # type: ignore[attr-defined]
    teacher = demonstrations.successes / int(settings["episodes"])
    return {**{f"{key}_loss": value for key, value in losses.items()}, "teacher_success_rate": teacher}


def _deterministic(model: BaseAlgorithm, observations: Any) -> torch.Tensor:
    """Return the off-policy actor's deterministic actions (SAC: the squashed mean; TD3: its action)."""
    actor: Any = model.actor  # type: ignore[attr-defined]
    return actor(observations, deterministic=True) if isinstance(model, SAC) else actor(observations)


def _take(observations: Any, index: NDArray[np.intp]) -> Any:
    """Return the rows ``index`` of stacked observations (an array, or a dict of arrays)."""
    if isinstance(observations, Mapping):
        return {key: value[index] for key, value in observations.items()}
    return observations[index]
