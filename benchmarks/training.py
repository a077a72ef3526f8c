"""Training throughput: env steps per second of PPO on crossing-6, SubprocVecEnv against DummyVecEnv.

Each rate counts a whole PPO iteration (the rollout and the update, with the ``crossing`` hyperparameters of
``train/hyperparams/ppo.yml``), after one warm-up iteration; it is the best of ``--repeats`` runs, since other load
on the machine only ever slows a run down. Run from the repository's root::

    .venv/bin/python benchmarks/training.py [--n-envs 8] [--iterations 3] [--obs raw dovs]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dovs_gym import ENV_ID
from train.config import algorithm_kwargs, load_hyperparams
from train.observations import make_observation
from train.run import make_venv


def throughput(obs: str, kind: str, n_envs: int, iterations: int) -> float:
    """Return PPO's env steps per second on crossing-6 with ``n_envs`` envs of ``kind``."""
    _, section = load_hyperparams("ppo", "crossing", obs)
    env_kwargs = {**section.get("env_kwargs", {}), "scenario": "crossing", "n_obstacles": 6}
    robot = gym.make(ENV_ID, **env_kwargs).unwrapped.robot  # type: ignore[attr-defined]
    observation = make_observation(obs, robot, section.get("observation_kwargs"))
    venv = make_venv(env_kwargs, observation, n_envs, 0, kind)
    env = VecNormalize(venv, norm_reward=False) if section.get("normalize") else venv
    policy = section.get("policy", "MultiInputPolicy")
    model = PPO(policy, env, seed=0, device="cpu", **algorithm_kwargs(section, 2))
    per_iteration = model.n_steps * n_envs
    try:
        model.learn(per_iteration)  # warm-up: worker start, first resets, torch's first calls
        start = time.perf_counter()
        model.learn(per_iteration * iterations, reset_num_timesteps=False)
        return per_iteration * iterations / (time.perf_counter() - start)
    finally:
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-envs", type=int, default=8)
    parser.add_argument("--iterations", type=int, default=3, help="PPO iterations timed per run")
    parser.add_argument("--repeats", type=int, default=2, help="runs per row (the best is printed)")
    parser.add_argument("--obs", nargs="+", default=["raw"], choices=("raw", "dovs"))
    args = parser.parse_args()
    torch.set_num_threads(1)  # as python -m train does
    print(f"PPO on crossing-6, {args.n_envs} envs, env steps per second (rollout + update, best of {args.repeats})")
    print(f"{'observation':12s} {'vec env':10s} {'steps/s':>10s}")
    for obs in args.obs:
        for kind in ("subproc", "dummy"):
            rate = max(throughput(obs, kind, args.n_envs, args.iterations) for _ in range(args.repeats))
            print(f"{obs:12s} {kind:10s} {rate:10.0f}")


if __name__ == "__main__":
    main()
