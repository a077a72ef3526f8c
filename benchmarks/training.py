"""Training throughput: env steps per second of PPO (and SAC) on crossing, SubprocVecEnv against DummyVecEnv, with
and without the DOVS shield, and the shield's own cost per env step.

Each PPO rate counts whole iterations (the rollout and the update, with the hyperparameters of
``train/hyperparams/ppo.yml`` for the scenario and observation), after one warm-up iteration; SAC's counts its
rollouts and gradient steps (``train/hyperparams/sac.yml``) after ``learning_starts``. Each is the best of
``--repeats`` runs, since other load on the machine only ever slows a run down. Run from the repository's root::

    .venv/bin/python benchmarks/training.py [--n-envs 8] [--iterations 3] [--obs raw dovs] [--algos ppo sac]
        [--n-obstacles 6] [--shield]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.vec_env import VecNormalize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dovs_gym import ENV_ID
from planners.shield import ShieldWrapper
from train.callbacks import UpdateThreads, available_cores
from train.config import algorithm, algorithm_kwargs, load_hyperparams
from train.observations import make_observation
from train.run import make_venv

_SHIELD = {"options": {}, "penalty": 0.0}  # the shield of ``python -m train --shield``


def throughput(
    algo: str, obs: str, kind: str, n_envs: int, iterations: int, n_obstacles: int, shield: bool, threads: int | None
) -> float:
    """Return the env steps per second of ``algo`` on crossing with ``n_envs`` envs of ``kind``, torch's updates on
    ``threads`` threads (None: every core, as ``python -m train``)."""
    _, section = load_hyperparams(algo, "crossing", obs)
    env_kwargs = {**section.get("env_kwargs", {}), "scenario": "crossing", "n_obstacles": n_obstacles}
    robot = gym.make(ENV_ID, **env_kwargs).unwrapped.robot  # type: ignore[attr-defined]
    observation = make_observation(obs, robot, section.get("observation_kwargs"))
    venv = make_venv(env_kwargs, observation, n_envs, 0, kind, _SHIELD if shield else None)
    env = VecNormalize(venv, norm_reward=False) if section.get("normalize") else venv
    policy = section.get("policy", "MultiInputPolicy" if obs == "raw" else "MlpPolicy")
    model: Any = algorithm(algo, shield)(policy, env, seed=0, device="cpu", **algorithm_kwargs(section, 2))
    # PPO: whole iterations; SAC: as many env steps, after its random start (its updates begin there).
    per_iteration = n_envs * (model.n_steps if algo == "ppo" else 256)
    warm_up = per_iteration + (model.learning_starts if algo != "ppo" else 0)
    try:
        model.learn(warm_up, callback=UpdateThreads(update=threads))  # worker start, first resets, torch's first calls
        start = time.perf_counter()
        model.learn(per_iteration * iterations, callback=UpdateThreads(update=threads), reset_num_timesteps=False)
        return per_iteration * iterations / (time.perf_counter() - start)
    finally:
        env.close()


def shield_cost(n_obstacles: int, steps: int = 400) -> tuple[float, float]:
    """Return the mean time [ms] of an env step of crossing without and with `ShieldWrapper` (random actions)."""
    times = []
    for wrap in (False, True):
        env: gym.Env[Any, Any] = gym.make(ENV_ID, scenario="crossing", n_obstacles=n_obstacles)
        env = ShieldWrapper(env) if wrap else env
        rng = np.random.default_rng(0)
        env.reset(seed=0)
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            if terminated or truncated:
                env.reset()
        times.append(1e3 * (time.perf_counter() - start) / steps)
    return times[0], times[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n-envs", type=int, default=8)
    parser.add_argument("--iterations", type=int, default=3, help="PPO iterations (SAC: as many steps) per run")
    parser.add_argument("--repeats", type=int, default=2, help="runs per row (the best is printed)")
    parser.add_argument("--obs", nargs="+", default=["raw"], choices=("raw", "dovs"))
    parser.add_argument("--algos", nargs="+", default=["ppo"], choices=("ppo", "sac"))
    parser.add_argument("--n-obstacles", type=int, default=6)
    parser.add_argument("--shield", action="store_true", help="also time each row behind the DOVS shield")
    parser.add_argument(
        "--update-threads", type=int, default=None, help="torch's threads for the updates (default: every core)"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)  # as python -m train does while it collects rollouts
    threads = available_cores() if args.update_threads is None else args.update_threads
    print(
        f"crossing-{args.n_obstacles}, {args.n_envs} envs, updates on {threads} torch threads, env steps per second"
        f" (best of {args.repeats})"
    )
    print(f"{'algo':5s} {'observation':12s} {'shield':7s} {'vec env':10s} {'steps/s':>10s}")
    for algo in args.algos:
        for obs in args.obs:
            for shield in (False, True) if args.shield else (False,):
                for kind in ("subproc", "dummy"):
                    rate = max(
                        throughput(algo, obs, kind, args.n_envs, args.iterations, args.n_obstacles, shield, threads)
                        for _ in range(args.repeats)
                    )
                    print(f"{algo:5s} {obs:12s} {'yes' if shield else 'no':7s} {kind:10s} {rate:10.0f}")
    if args.shield:
        plain, shielded = shield_cost(args.n_obstacles)
        cost = shielded - plain
        print(f"env step: {plain:.2f} ms; behind ShieldWrapper: {shielded:.2f} ms (the shield: {cost:.2f} ms)")


if __name__ == "__main__":
    main()
