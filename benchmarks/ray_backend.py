"""Episodes on Ray against ``--jobs``: the wall time of the same episodes, Ray's start-up, and its overhead per episode.

Runs ``--episodes`` episodes of a policy with the local backend's ``--jobs`` worker processes, then on a local Ray
instance with as many CPUs, checks that the records agree (decision times aside) and prints a table. Run from the
repository's root (with the ``ray`` extra)::

    .venv/bin/python benchmarks/ray_backend.py [--policy dwa] [--episodes 200] [--jobs 2] [--n-obstacles 6]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dovs_gym.evaluation import Evaluation, evaluate
from dovs_gym.ray_backend import OBJECT_STORE_BYTES, TEMP_DIR


def untimed(result: Evaluation) -> list[dict[str, object]]:
    """Return the records without their measured decision times."""
    return [{k: v for k, v in r.row().items() if not k.startswith("decision")} for r in result.records]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default="dwa")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--n-obstacles", type=int, default=6)
    args = parser.parse_args()
    import ray

    run = {"n_obstacles": args.n_obstacles, "episodes": args.episodes, "seed": 0}
    start = time.perf_counter()
    local = evaluate(args.policy, jobs=args.jobs, **run)
    local_wall = time.perf_counter() - start
    start = time.perf_counter()
    ray.init(num_cpus=args.jobs, include_dashboard=False, object_store_memory=OBJECT_STORE_BYTES, _temp_dir=TEMP_DIR)
    startup = time.perf_counter() - start
    start = time.perf_counter()
    on_ray = evaluate(args.policy, backend="ray", **run)
    ray_wall = time.perf_counter() - start
    ray.shutdown()
    same = untimed(local) == untimed(on_ray)
    overhead = 1e3 * (ray_wall - local_wall) / args.episodes
    print(f"{args.policy} on crossing-{args.n_obstacles}, {args.episodes} episodes, {args.jobs} CPUs")
    print(f"{'backend':24s} {'wall [s]':>9s} {'per episode [ms]':>17s}")
    print(f"{'local, --jobs ' + str(args.jobs):24s} {local_wall:9.1f} {1e3 * local_wall / args.episodes:17.1f}")
    print(f"{'ray (instance started)':24s} {ray_wall:9.1f} {1e3 * ray_wall / args.episodes:17.1f}")
    print(f"Ray's start-up {startup:.1f} s; its overhead per episode {overhead:+.1f} ms; records identical: {same}")


if __name__ == "__main__":
    main()
