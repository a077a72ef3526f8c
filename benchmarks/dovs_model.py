"""Benchmark of the DOVS model: build and query times, and its error rates against brute-force simulation.

Run from the repository's root::

    .venv/bin/python benchmarks/dovs_model.py [--scenes 40] [--velocities 400] [--seed 0]

It prints, at 5, 12, 25 and 50 obstacles on crossing-like random scenes (those of the model's tests), the median
and 95th-percentile wall times and the median CPU time of `compute_dovs`, of `DOVS.dynamic_window` (7 x 15), of
`DOVS.grid` (20 x 40) and of `DOVS.time_to_collision` on 231 velocities; then, at 12 and 25 obstacles, how often
`DOVS.collides` and the per-ray intervals call free a velocity with a contact (false free) and call colliding one
with more clearance than a threshold (false colliding), judged by brute-force simulation.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import TypeVar

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planners.dovs.model import DOVS, compute_dovs
from tests.planners.dovs.test_model import (
    HORIZON,
    ROBOT,
    admissible_velocities,
    brute_force_clearance,
    on_rays,
    random_scene,
    read_off_rays,
)

OBSTACLE_COUNTS = (5, 12, 25, 50)
T = TypeVar("T")
CLEARANCES = (0.0, 0.01, 0.02, 0.03, 0.05)  # thresholds of "clearly free" [m]


def timings(call: Callable[[T], object], items: Sequence[T]) -> tuple[float, float, float]:
    """Return the median and 95th-percentile wall time and the median CPU time [ms] of ``call`` on ``items``.

    The CPU time (of this process) is the fairer number on a machine shared with other work.
    """
    wall, cpu = [], []
    for item in items:
        start, start_cpu = time.perf_counter(), time.process_time()
        call(item)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return 1e3 * float(np.median(wall)), 1e3 * float(np.percentile(wall, 95)), 1e3 * float(np.median(cpu))


def speed_table(n_scenes: int, seed: int) -> None:
    """Print the build and query times at each obstacle count."""
    rng = np.random.default_rng(seed)
    print(f"Times [ms] over {n_scenes} scenes, horizon {HORIZON} s: wall median / wall p95 / CPU median")
    columns = ("build", "window 7x15", "grid 20x40", "ttc x231")
    print(f"{'obstacles':>9}  {'rays':>5}  " + "  ".join(f"{c:>22}" for c in columns))
    for n in OBSTACLE_COUNTS:
        scenes = [random_scene(rng, n) for _ in range(n_scenes)]
        compute_dovs(scenes[0], ROBOT, HORIZON)  # warm-up
        build = timings(lambda scene: compute_dovs(scene, ROBOT, HORIZON), scenes * 5)
        models = [compute_dovs(scene, ROBOT, HORIZON) for scene in scenes]
        v, w = admissible_velocities(rng, 231)
        window = timings(lambda model: model.dynamic_window(0.35, 0.0, dt=0.2), models * 3)
        grid = timings(lambda model: model.grid(20, 40), models)
        ttc = timings(partial(DOVS.time_to_collision, v=v, w=w), models * 3)
        rays = int(np.median([m.alpha.size for m in models]))
        cells = "  ".join(f"{a:6.2f} /{b:6.2f} /{c:6.2f}" for a, b, c in (build, window, grid, ttc))
        print(f"{n:>9}  {rays:>5}  {cells}")


def error_table(n_scenes: int, n_velocities: int, seed: int, n_obstacles: int) -> None:
    """Print the false free and false colliding rates of `DOVS.collides` and of the sampled rays."""
    rng = np.random.default_rng(seed)
    gaps, said_query, said_ray = [], [], []
    for _ in range(n_scenes):
        obs = random_scene(rng, n_obstacles)
        model = compute_dovs(obs, ROBOT, HORIZON)
        v, w = admissible_velocities(rng, n_velocities)
        gaps.append(brute_force_clearance(obs, v, w))
        said_query.append(np.asarray(model.collides(v, w)))
        # As many velocities on the sampled rays, read off the merged per-ray intervals.
        ray, v_ray, w_ray = on_rays(rng, model, n_velocities)
        gaps.append(brute_force_clearance(obs, v_ray, w_ray))
        said_ray.append(read_off_rays(model, ray, v_ray))
    gap_query, gap_ray = np.concatenate(gaps[::2]), np.concatenate(gaps[1::2])
    print(f"\nErrors at {n_obstacles} obstacles, {n_scenes} scenes x {n_velocities} velocities, against brute force:")
    for name, gap, said in (
        ("collides(v, w)", gap_query, np.concatenate(said_query)),
        ("sampled rays", gap_ray, np.concatenate(said_ray)),
    ):
        contact = gap <= 0.0
        rates = [f"false free {np.sum(~said[contact]) / max(contact.sum(), 1):.4%} of {contact.sum()}"]
        for clearance in CLEARANCES:
            clear = gap > clearance
            rate = np.sum(said[clear]) / max(clear.sum(), 1)
            rates.append(f"colliding with > {100 * clearance:.0f} cm {rate:.2%} of {clear.sum()}")
        print(f"  {name:<15} " + "; ".join(rates))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, default=40, help="random scenes per table row")
    parser.add_argument("--velocities", type=int, default=400, help="velocities per scene for the error rates")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    speed_table(args.scenes, args.seed)
    for n in (12, 25):
        error_table(args.scenes, args.velocities, args.seed + n, n)


if __name__ == "__main__":
    main()
