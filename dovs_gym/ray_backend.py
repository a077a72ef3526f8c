"""Episodes on Ray: chunks of seeds as Ray tasks, on a local instance or on a cluster (the ``ray`` extra:
``pip install -c constraints.txt -e ".[ray]"``, the Ray that the constraints pin on every node).

Each task runs `dovs_gym.evaluation.run_seeds` on a chunk of seeds, in a Ray worker process that builds the env and
the policy once and keeps them for the later chunks of the same work. Episodes are pure functions of their seeds,
so the records are the ones ``--jobs`` gives, decision times aside. A task whose worker dies is run again by Ray
(`MAX_RETRIES`); the records are keyed by seed, so a seed that finishes twice counts once.

Where Ray runs: ``address`` (or the environment's ``RAY_ADDRESS``) joins that cluster; without either, a local
instance starts with every core of this machine, no dashboard, a small object store (`OBJECT_STORE_BYTES`) and
its session files, logs included, under `TEMP_DIR` (``TEMP_DIR/session_latest/logs``): a short path, since Ray's
socket paths must stay under 107 bytes.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from dovs_gym.evaluation import EpisodeRecord, Work, policy_names, run_seeds
from dovs_gym.scenarios import SCENARIOS

__all__ = [
    "CHUNKS_PER_CPU",
    "MAX_RETRIES",
    "OBJECT_STORE_BYTES",
    "TEMP_DIR",
    "anchored",
    "init_ray",
    "ray_records",
    "require_ray",
]

TEMP_DIR = "/tmp/dovs_gym_ray"
"""Where a local Ray instance keeps its session files and logs."""

OBJECT_STORE_BYTES = 128 * 1024**2
"""The object store of a local instance [bytes]: the tasks pass only seeds and records."""

MAX_RETRIES = 3
"""How often a task whose worker died is run again."""

CHUNKS_PER_CPU = 4
"""Chunks of seeds per CPU of the cluster: enough to balance the load, few enough to keep the overhead small."""


def require_ray() -> Any:
    """Return the ray module, or exit with the one line that names the extra (and the pinned Ray: every node of a
    cluster runs the same)."""
    try:
        import ray
    except ImportError as error:
        raise SystemExit(
            "dovs-gym: --backend ray needs Ray: pip install -c constraints.txt -e '.[ray]' in the checkout "
            "(constraints.txt pins the Ray every node runs), or pip install 'dovs-gym[ray]'"
        ) from error
    return ray


def init_ray(address: str | None = None) -> Any:
    """Connect to Ray (once per process: a process already connected stays with its cluster) and return the ray
    module: to ``address``, else to ``RAY_ADDRESS``, else to a new local instance (see the module's docstring)."""
    ray = require_ray()
    if ray.is_initialized():
        return ray
    address = address or os.environ.get("RAY_ADDRESS")
    if address:
        ray.init(address=address, logging_level="WARNING", log_to_driver=False)
    else:
        ray.init(
            num_cpus=os.cpu_count(),
            include_dashboard=False,
            object_store_memory=OBJECT_STORE_BYTES,
            _temp_dir=TEMP_DIR,
            logging_level="WARNING",
            log_to_driver=False,
        )
    return ray


def anchored(work: Work) -> Work:
    """Return the work with the paths of its saved policy and its scene file made absolute: a worker on another node
    starts in a folder of its own, and finds a file only at the same absolute path (``docs/scaleout.md``; symbolic
    links are kept, since a node may have the link and not the target). A policy's or a scenario family's name stays
    a name."""
    policy, env_kwargs = work.policy, work.env_kwargs
    if isinstance(policy, str) and policy not in policy_names() and Path(policy).is_file():
        policy = str(Path(policy).absolute())
    scenario = env_kwargs.get("scenario")
    if isinstance(scenario, str) and scenario not in SCENARIOS and Path(scenario).is_file():
        env_kwargs = {**env_kwargs, "scenario": str(Path(scenario).absolute())}
    return dataclasses.replace(work, policy=policy, env_kwargs=env_kwargs)


def ray_records(work: Work, seeds: list[int], address: str | None = None) -> Iterator[EpisodeRecord]:
    """Yield the records of the episodes ``seeds`` of ``work`` as Ray's tasks finish them (in any order)."""
    ray = init_ray(address)
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    size = max(1, math.ceil(len(seeds) / (CHUNKS_PER_CPU * cpus)))
    task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(run_seeds)
    shared = ray.put(anchored(work))
    pending = [task.remote(shared, seeds[i : i + size]) for i in range(0, len(seeds), size)]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for records in ray.get(done):
                yield from records
    finally:  # a failure, or an interruption here: the tasks left stop on the cluster too
        for task_ref in pending:
            ray.cancel(task_ref)
