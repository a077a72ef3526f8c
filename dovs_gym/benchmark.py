"""The standard benchmark suite: every policy on the same seeded scenarios, a markdown leaderboard and plots.

    dovs-gym benchmark --episodes 500 --jobs 2 --out results

writes ``results/POLICY__ENTRY.json`` (the harness's document of each run), ``results/leaderboard.md``,
``results/success_vs_obstacles.png`` and ``results/time_to_goal.png``. Runs already in the folder (same policy,
entry, episodes and seed) are read back instead of run again, so an interrupted benchmark resumes where it stopped;
the leaderboard and plots hold every run in the folder with the same episodes and seed, not only this command's.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dovs_gym.evaluation import evaluate

__all__ = ["SUITE", "SuiteEntry", "leaderboard", "read_suite", "run_suite"]


@dataclass(frozen=True)
class SuiteEntry:
    """One scenario of the suite."""

    name: str
    scenario: str
    n_obstacles: int | None = None


SUITE = (
    SuiteEntry("crossing-6", "crossing", 6),
    SuiteEntry("crossing-12", "crossing", 12),
    SuiteEntry("head_on", "head_on"),
    SuiteEntry("static", "static"),
    SuiteEntry("mixed", "mixed"),
)
"""The standard suite: crossing with 6 and 12 obstacles, head_on, static and mixed (their default counts)."""


def _label(policy: str) -> str:
    """Return a short name of a policy for tables and file names: a planner's name or an agent's file stem."""
    return Path(policy).stem if policy.endswith(".zip") else policy


def run_suite(
    policies: Sequence[str],
    out: Path,
    episodes: int,
    seed: int,
    jobs: int,
    progress: bool = True,
    entries: Sequence[str] | None = None,
) -> dict[tuple[str, str], dict[str, Any]]:
    """Run every policy on every suite entry (or only those named in ``entries``), or read the run back from
    ``out``; return the documents by (policy label, entry name)."""
    names = [entry.name for entry in SUITE]
    unknown = sorted(set(entries or ()) - set(names))
    if unknown:
        raise ValueError(f"unknown suite entries {unknown}; the suite has {', '.join(names)}")
    chosen = [entry for entry in SUITE if entries is None or entry.name in entries]
    out.mkdir(parents=True, exist_ok=True)
    finished = read_suite(out, episodes, seed)
    documents = {}
    for policy in policies:
        label = _label(policy)
        for entry in chosen:
            document = finished.get((label, entry.name))
            if document is None:
                if progress:
                    print(f"{label} on {entry.name}")
                result = evaluate(
                    policy,
                    scenario=entry.scenario,
                    n_obstacles=entry.n_obstacles,
                    episodes=episodes,
                    seed=seed,
                    jobs=jobs,
                    progress=progress,
                )
                result.write_json(out / f"{label}__{entry.name}.json")
                document = result.to_dict()
            documents[(label, entry.name)] = document
    return documents


def read_suite(out: Path, episodes: int, seed: int) -> dict[tuple[str, str], dict[str, Any]]:
    """Return every run document in ``out`` of a suite entry with ``episodes`` episodes from ``seed``, by (policy
    label, entry name)."""
    names = {entry.name for entry in SUITE}
    documents = {}
    for path in sorted(out.glob("*__*.json")):
        label, _, name = path.stem.rpartition("__")
        if name not in names:
            continue
        document = json.loads(path.read_text())
        if (document["episodes"], document["seed"]) == (episodes, seed):
            documents[(label, name)] = document
    return documents


def leaderboard(documents: dict[tuple[str, str], dict[str, Any]], episodes: int, seed: int) -> str:
    """Return the markdown leaderboard: per suite entry, each policy's success, collisions, timeouts, time to
    goal, clearance and decision time, best success first."""
    lines = [
        f"Each row: {episodes} episodes, seeds {seed}..{seed + episodes - 1}. Time to goal and path length are "
        "means over successes; clearance is the mean of each episode's smallest gap; decision times are the "
        "policy's own, per step.",
        "",
    ]
    for entry in SUITE:
        rows = [(policy, doc["metrics"]) for (policy, name), doc in documents.items() if name == entry.name]
        if not rows:
            continue
        rows.sort(key=lambda row: -row[1]["success_rate"])
        lines += [
            f"### {entry.name}",
            "",
            "| policy | success | collision | timeout | time to goal [s] | path [m] | clearance [m] | "
            "decision median [ms] | decision p95 [ms] |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for policy, m in rows:
            lines.append(
                f"| {policy} | {m['success_rate']:.1%} | {m['collision_rate']:.1%} | {m['timeout_rate']:.1%} | "
                f"{_number(m['time_to_goal'])} | {_number(m['path_length'])} | {m['min_clearance']:.2f} | "
                f"{m['decision_ms_median']:.2f} | {m['decision_ms_p95']:.2f} |"
            )
        lines.append("")
    return "\n".join(lines)


def _number(value: float | None) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.1f}"


def plot_suite(documents: dict[tuple[str, str], dict[str, Any]], out: Path) -> None:
    """Write the success rate against the number of obstacles (crossing) and the time to goal per policy."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    policies = sorted({policy for policy, _ in documents})
    figure = Figure(figsize=(6, 4), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for policy in policies:
        counts = sorted(
            (doc["n_obstacles"], doc["metrics"]["success_rate"])
            for (p, name), doc in documents.items()
            if p == policy and name.startswith("crossing")
        )
        if counts:
            axes.plot(*zip(*counts, strict=True), marker="o", label=policy)
    axes.set(xlabel="moving obstacles (crossing)", ylabel="success rate", ylim=(-0.02, 1.02))
    axes.legend()
    figure.savefig(out / "success_vs_obstacles.png", dpi=120)

    figure = Figure(figsize=(7, 4), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    width = 0.8 / max(len(policies), 1)
    present = [e.name for e in SUITE if any(name == e.name for _, name in documents)]
    for i, policy in enumerate(policies):
        times = [documents.get((policy, name), {}).get("metrics", {}).get("time_to_goal") for name in present]
        axes.bar(
            [j + i * width for j in range(len(present))],
            [math.nan if t is None else t for t in times],
            width,
            label=policy,
        )
    axes.set_xticks([j + 0.4 - width / 2 for j in range(len(present))], present)
    axes.set(ylabel="time to goal [s] (successes)")
    axes.legend()
    figure.savefig(out / "time_to_goal.png", dpi=120)
