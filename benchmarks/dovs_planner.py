"""Time per decision of the DOVS planner at 5, 12 and 25 obstacles, and the time spent in each step of Table I.

Decisions are timed on the observations of real crossing episodes driven by the planner itself, after one
episode that is not timed (the first calls of the compiled kernels load them). The decisions' times come from runs
of the planner as it is; each step's share from one more run of the same episodes that times the planner's own
functions (the tracker, the model, the strategy, the seeds and their clearance checks, the optimisation) with a
wrapper around each, whose own cost (a few microseconds a call, tens of calls a decision) stays out of the
decisions' times. Times are the thread's CPU time (``--clock cpu``, the default), which other load on the machine
inflates less than wall-clock time (``--clock wall``), though a busy machine still slows every decision.

The planner weighs new seeds once in ``reseed_every`` periods (3 by default: `DOVSPlanner`); ``--reseed-every 1``
times Table I as the paper has it, new seeds every period. The ``seeded`` column is the share of decisions that
built the DOVS and seeds.

The same episodes are the same decisions, so ``--repeats N`` times them N times over: a row per run, then the
median of the runs' medians and p95s, since a machine's speed can drift from one run to the next, and the steps'
shares.

    python benchmarks/dovs_planner.py [--episodes 5] [--motion unicycle] [--counts 12] [--reseed-every 1] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import dovs_gym
import planners.dovs.planner as planner_module
from planners import DOVSPlanner

STEPS: dict[str, str | tuple[str, ...]] = {
    "tracked (the obstacle tracker)": "tracked",
    "map_obj + merge_obj (compute_dovs)": "compute_dovs",
    "detect_obj": "detect_obj",
    "upper_velocities, new_goal": ("upper_velocities", "new_goal"),
    "generate_traj (seeds)": "generate_traj",
    "optimize": "optimize",
}


_WARM_UP_SEED = 10_000


CLOCKS = {"cpu": time.thread_time, "wall": time.perf_counter}
clock = CLOCKS["cpu"]


def timed(spent: dict[str, float], name: str, function: Callable[..., Any]) -> Callable[..., Any]:
    """Return ``function`` adding its run time [s] to ``spent[name]``; for a generator (the seeds), the time of
    each item it yields."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = clock()
        try:
            result = function(*args, **kwargs)
        finally:
            spent[name] += clock() - start
        return timed_items(spent, name, result) if isinstance(result, Iterator) else result

    return wrapper


def timed_items(spent: dict[str, float], name: str, items: Iterator[Any]) -> Iterator[Any]:
    """Yield the items, adding the time [s] each takes to come to ``spent[name]``."""
    while True:
        start = clock()
        try:
            item = next(items)
        except StopIteration:
            return
        finally:
            spent[name] += clock() - start
        yield item


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=5, help="episodes per obstacle count")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="cpu")
    parser.add_argument(
        "--motion",
        choices=("linear", "unicycle"),
        default="linear",
        help="the obstacles' motion: straight lines, or turning at up to 0.52 rad/s (tracked, not observed)",
    )
    parser.add_argument("--counts", type=int, nargs="+", default=[5, 12, 25], help="obstacle counts")
    parser.add_argument(
        "--reseed-every", type=int, default=None, help="the planner's reseed_every (default: the planner's own)"
    )
    parser.add_argument("--repeats", type=int, default=1, help="times to time the same episodes over")
    args = parser.parse_args()
    global clock
    clock = CLOCKS[args.clock]
    columns = " | ".join(f"{k} ms" for k in [*STEPS, "clearance checks"])
    print(f"| obstacles | decisions | seeded | median ms | p95 ms | {columns} |")
    print("|---:|---:|---:|---:|---:|" + "---:|" * (len(STEPS) + 1))
    options = {} if args.reseed_every is None else {"reseed_every": args.reseed_every}
    for n in args.counts:
        env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=n, obstacle_motion=args.motion)
        planner = DOVSPlanner.from_env(env, **options)
        assert isinstance(planner, DOVSPlanner)
        timed_decisions(env, planner, [_WARM_UP_SEED])  # numba loads its compiled code on first use: not timed
        runs = []
        for _ in range(args.repeats):
            ms, seeded = timed_decisions(env, planner, range(args.episodes))
            runs.append((np.median(ms), np.percentile(ms, 95)))
            share = f"{100 * seeded / len(ms):.0f} %"
            print(f"| {n} | {len(ms)} | {share} | {runs[-1][0]:.1f} | {runs[-1][1]:.1f} |" + " |" * (len(STEPS) + 1))
        if args.repeats > 1:
            median, p95 = np.median(runs, axis=0)
            print(f"| {n}, median of {args.repeats} runs | | | {median:.1f} | {p95:.1f} |" + " |" * (len(STEPS) + 1))
        spent = step_times(env, planner, range(args.episodes))
        shares = " | ".join(f"{1e3 * spent[k] / len(ms):.2f}" for k in [*STEPS, "clearance checks"])
        print(f"| {n}, steps (a run with the wrappers) | | | | | {shares} |")


def step_times(env: gym.Env[Any, Any], planner: DOVSPlanner, seeds: Sequence[int]) -> dict[str, float]:
    """Return the time [s] spent in each of `STEPS` (and the clearance checks) over the episodes of ``env`` reset
    with ``seeds``, timed by wrappers around the planner's functions, which are put back afterwards."""
    spent: dict[str, float] = defaultdict(float)
    originals = {name: getattr(planner_module, name) for names in STEPS.values() for name in _names(names)}
    conflict_time = DOVSPlanner._conflict_time
    try:
        for label, names in STEPS.items():
            for name in _names(names):
                setattr(planner_module, name, timed(spent, label, originals[name]))
        DOVSPlanner._conflict_time = timed(spent, "clearance checks", conflict_time)  # type: ignore[method-assign]
        timed_decisions(env, planner, seeds)
    finally:
        for name, function in originals.items():
            setattr(planner_module, name, function)
        DOVSPlanner._conflict_time = conflict_time  # type: ignore[method-assign]
    return spent


def _names(names: str | tuple[str, ...]) -> tuple[str, ...]:
    """Return a `STEPS` entry's function names."""
    return (names,) if isinstance(names, str) else names


def timed_decisions(
    env: gym.Env[Any, Any], planner: DOVSPlanner, seeds: Sequence[int]
) -> tuple[NDArray[np.float64], int]:
    """Return the time of each decision [ms] of the planner over the episodes of ``env`` reset with ``seeds``, and
    how many of the decisions built the DOVS and seeds."""
    decisions = []
    seeded = 0
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        planner.reset()
        while True:
            start = clock()
            action = planner.act(observation)
            decisions.append(clock() - start)
            seeded += planner.last_plan is not None and planner.last_plan.dovs is not None
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return 1e3 * np.array(decisions), seeded


if __name__ == "__main__":
    main()
