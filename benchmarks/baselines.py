"""Time per decision and outcomes of the baseline planners (GoalSeeker, DWA, velocity obstacles) on crossing.

The timing replays the observations each planner meets on its own episodes of crossing at 5, 12 and 25 obstacles
and times every decision a few times, keeping the best, as timeit does (other load on the machine only ever slows a
decision down). The outcomes are those of seeded episodes seed, seed + 1, ... of crossing with 6 obstacles.

    python benchmarks/baselines.py [--episodes 100] [--seed 0] [--timing-episodes 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import numpy as np

import dovs_gym
from planners import DWAPlanner, GoalSeeker, Planner, VelocityObstaclePlanner
from planners.base import Observation

PLANNERS: dict[str, type[Planner]] = {"goal": GoalSeeker, "dwa": DWAPlanner, "vo": VelocityObstaclePlanner}


def run_episode(env: gym.Env[Any, Any], planner: Planner, seed: int) -> tuple[list[Observation], dict[str, Any]]:
    """Return the observations the planner decided on in the seeded episode, and the last info."""
    observation, info = env.reset(seed=seed)
    seen, clearance = [], np.inf
    terminated = truncated = False
    while not (terminated or truncated):
        seen.append(observation)
        observation, _, terminated, truncated, info = env.step(planner.act(observation))
        clearance = min(clearance, info["clearance"])
    return seen, {**info, "min_clearance": clearance}


def decision_ms(planner: Planner, observations: list[Observation], repeats: int) -> np.ndarray:
    """Return the planner's time per decision [ms] on each observation, the best of ``repeats``."""
    best = np.full(len(observations), np.inf)
    for _ in range(repeats):
        for i, observation in enumerate(observations):
            start = time.perf_counter()
            planner.act(observation)
            best[i] = min(best[i], time.perf_counter() - start)
    return best * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100, help="episodes of crossing-6 for the outcomes")
    parser.add_argument("--seed", type=int, default=0, help="the first episode's seed")
    parser.add_argument("--timing-episodes", type=int, default=5, help="episodes whose decisions are timed")
    parser.add_argument("--repeats", type=int, default=3, help="timings of each decision (the best is kept)")
    args = parser.parse_args()

    print("ms per decision on crossing (best of repeats per decision), median / p95 over decisions")
    print(f"{'obstacles':>9} " + " ".join(f"{name:>15}" for name in PLANNERS))
    for n_obstacles in (5, 12, 25):
        env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=n_obstacles)
        cells = []
        for planner_class in PLANNERS.values():
            planner = planner_class.from_env(env)
            seeds = range(args.seed, args.seed + args.timing_episodes)
            observations = [obs for seed in seeds for obs in run_episode(env, planner, seed)[0]]
            ms = decision_ms(planner, observations, args.repeats)
            cells.append(f"{np.median(ms):6.2f} / {np.percentile(ms, 95):6.2f}")
        print(f"{n_obstacles:>9} " + " ".join(f"{cell:>15}" for cell in cells))

    seeds = range(args.seed, args.seed + args.episodes)
    print(f"\ncrossing, 6 obstacles, {args.episodes} episodes, seeds {seeds.start}..{seeds.stop - 1}")
    print(f"{'planner':>8} {'success':>8} {'collision':>9} {'timeout':>8} {'time [s]':>9} {'min gap [m]':>11}")
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    for name, planner_class in PLANNERS.items():
        planner = planner_class.from_env(env)
        infos = [run_episode(env, planner, seed)[1] for seed in seeds]
        success = np.array([info["is_success"] for info in infos])
        collision = np.array([info["collision"] for info in infos])
        times = [info["time"] for info, ok in zip(infos, success, strict=True) if ok]
        time_to_goal = f"{np.mean(times):9.1f}" if times else f"{'-':>9}"
        gap = np.mean([max(info["min_clearance"], 0.0) for info in infos])
        print(
            f"{name:>8} {success.mean():8.2f} {collision.mean():9.2f} {1.0 - success.mean() - collision.mean():8.2f}"
            f" {time_to_goal} {gap:11.2f}"
        )


if __name__ == "__main__":
    main()
