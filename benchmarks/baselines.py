"""Time per decision and outcomes of the baseline planners (GoalSeeker, DWA, velocity obstacles) on crossing.

The timing replays the observations each planner meets on its own episodes of crossing at 5, 12 and 25 obstacles
and times every decision a few times, keeping the best, as timeit does (other load on the machine only ever slows a
decision down). The outcomes are the harness's (`dovs_gym.evaluation`) on seeds seed, seed + 1, ... of crossing
with 6 obstacles.

    python benchmarks/baselines.py [--episodes 100] [--seed 0] [--timing-episodes 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import numpy as np

import dovs_gym
from dovs_gym.evaluation import evaluate
from planners import DWAPlanner, GoalSeeker, Planner, VelocityObstaclePlanner
from planners.base import Observation

PLANNERS: dict[str, type[Planner]] = {"goal": GoalSeeker, "dwa": DWAPlanner, "vo": VelocityObstaclePlanner}


def observations_of(env: gym.Env[Any, Any], planner: Planner, seed: int) -> list[Observation]:
    """Return the observations the planner decided on in the seeded episode."""
    observation, _ = env.reset(seed=seed)
    seen = []
    terminated = truncated = False
    while not (terminated or truncated):
        seen.append(observation)
        observation, _, terminated, truncated, _ = env.step(planner.act(observation))
    return seen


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
            observations = [obs for seed in seeds for obs in observations_of(env, planner, seed)]
            ms = decision_ms(planner, observations, args.repeats)
            cells.append(f"{np.median(ms):6.2f} / {np.percentile(ms, 95):6.2f}")
        print(f"{n_obstacles:>9} " + " ".join(f"{cell:>15}" for cell in cells))

    seeds = range(args.seed, args.seed + args.episodes)
    print(f"\ncrossing, 6 obstacles, {args.episodes} episodes, seeds {seeds.start}..{seeds.stop - 1} (the harness)")
    print(f"{'planner':>8} {'success':>8} {'collision':>9} {'timeout':>8} {'time [s]':>9} {'min gap [m]':>11}")
    for name in PLANNERS:
        m = evaluate(name, scenario="crossing", n_obstacles=6, episodes=args.episodes, seed=args.seed).metrics
        time_to_goal = f"{m['time_to_goal']:9.1f}" if np.isfinite(m["time_to_goal"]) else f"{'-':>9}"
        print(
            f"{name:>8} {m['success_rate']:8.2f} {m['collision_rate']:9.2f} {m['timeout_rate']:8.2f}"
            f" {time_to_goal} {m['min_clearance']:11.2f}"
        )


if __name__ == "__main__":
    main()
