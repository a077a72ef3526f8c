"""The benchmark suites: every policy on the same seeded scenarios, markdown tables and plots.

    dovs-gym benchmark --episodes 500 --jobs 2 --out results                    # the standard suite
    dovs-gym benchmark --suite ladder --episodes 500 --jobs 2 --out results/ladder

The standard suite writes ``OUT/POLICY__ENTRY.json`` (the harness's document of each run), ``OUT/leaderboard.md``,
``OUT/success_vs_obstacles.png`` and ``OUT/time_to_goal.png``. The ladder (`LADDER`) runs crossing over obstacle
counts, speed ranges and motions, crowds of growing size, arcs, circle_crossing, static and mixed, and writes
``OUT/ladder.md`` (each rate with its Wilson 95 % interval, each mean time with its t interval) and
``OUT/ladder_success.png`` and ``OUT/ladder_time.png``, and ``OUT/crowdnav.md``: the circle_crossing cell beside
the figures CrowdNav's paper reports.

A run already in the folder is read back instead of run again when everything that made it is the same: the
policy, the entry's env arguments, the policy's options, the shield, the episodes, the seed, the package's version
and the source's fingerprint (a hash of the simulator's and the planners' code, and of an agent's file), so that
an interrupted benchmark resumes where it stopped and a changed planner or env never silently reuses an old row.
The tables and plots hold every such run in the folder, not only this command's.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from scipy import stats

import dovs_gym
from dovs_gym import ENV_ID
from dovs_gym.evaluation import RecordLog, evaluate, policy_names, shield_module, source_fingerprint

__all__ = [
    "CROWDNAV_REPORTED",
    "LADDER",
    "SUITE",
    "SUITES",
    "SuiteEntry",
    "crowdnav_table",
    "ladder_table",
    "leaderboard",
    "mean_interval",
    "read_suite",
    "run_suite",
    "wilson_interval",
]


@dataclass(frozen=True)
class SuiteEntry:
    """One cell of a suite.

    Attributes:
        name: the cell's name in tables and file names.
        scenario: the scenario family.
        n_obstacles: the moving obstacles (None: the family's default).
        env_kwargs: more arguments of the env.
        group: the plot panel it belongs to (its motion), for the ladder.
        label: the line it belongs to within its panel (its speed range), for the ladder.
    """

    name: str
    scenario: str
    n_obstacles: int | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    group: str = ""
    label: str = ""


SUITE = (
    SuiteEntry("crossing-6", "crossing", 6),
    SuiteEntry("crossing-12", "crossing", 12),
    SuiteEntry("head_on", "head_on"),
    SuiteEntry("static", "static"),
    SuiteEntry("mixed", "mixed"),
)
"""The standard suite: crossing with 6 and 12 obstacles, head_on, static and mixed (their default counts)."""

SLOW, FAST = (0.14, 0.84), (0.5, 1.4)
"""The ladder's speed ranges [m/s]: the paper's, and one faster than the robot (0.7 m/s)."""


def _ladder() -> tuple[SuiteEntry, ...]:
    cells = []
    for motion in ("linear", "unicycle"):
        for speeds, tag in ((SLOW, "slow"), (FAST, "fast")):
            for n in (3, 6, 12, 25):
                kwargs = {"obstacle_speed": speeds, "obstacle_motion": motion}
                label = f"U[{speeds[0]}, {speeds[1]}] m/s"
                cells.append(SuiteEntry(f"crossing-{n}-{tag}-{motion}", "crossing", n, kwargs, motion, label))
    cells += [SuiteEntry(f"crowd-{n}", "crowd", n, {}, "crowd", "ORCA agents") for n in (3, 6, 12, 25)]
    cells += [SuiteEntry(f"arcs-{n}", "arcs", n, {}, "arcs", "arcs") for n in (6, 12)]
    cells += [
        SuiteEntry("circle_crossing", "circle_crossing", None, {"robot": "crowdnav"}),
        SuiteEntry("static", "static"),
        SuiteEntry("mixed", "mixed"),
    ]
    return tuple(cells)


LADDER = _ladder()
"""The difficulty ladder: crossing over 3, 6, 12 and 25 obstacles x two speed ranges x linear and unicycle motion
(turning at up to 0.52 rad/s), crowds of 3, 6, 12 and 25 ORCA agents, arcs with 6 and 12 discs, circle_crossing
(with CrowdNav's robot), static and mixed."""

SUITES: dict[str, tuple[SuiteEntry, ...]] = {"standard": SUITE, "ladder": LADDER}
"""The suites by name."""


def _label(policy: str) -> str:
    """Return a short name of a policy for tables and file names: a planner's name or a saved policy's file stem (a
    ``.zip``, or a file of another loader of ``dovs_gym.policy_files``)."""
    return Path(policy).stem if policy.endswith(".zip") or Path(policy).is_file() else policy


def _suite(name: str) -> tuple[SuiteEntry, ...]:
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; the suites are {', '.join(SUITES)}")
    return SUITES[name]


def _key(document: Mapping[str, Any]) -> tuple[Any, ...]:
    """Return what must match for a run in the folder to stand for a new one."""
    return (
        str(document.get("scenario")),
        document["episodes"],
        document["seed"],
        json.dumps(document.get("env_kwargs", {}), sort_keys=True),
        json.dumps(document.get("policy_kwargs", {}), sort_keys=True),
        json.dumps(document.get("shield"), sort_keys=True),
        document.get("version"),
        document.get("source"),
    )


def _same_cell(document: Mapping[str, Any], wanted: tuple[Any, ...], entry: SuiteEntry) -> bool:
    """Return whether a run in the folder stands for the cell's new one: the same `_key` and, where the entry names
    them, as many moving obstacles (else the scenario's own count, which its code sets)."""
    return _key(document) == wanted and entry.n_obstacles in (None, document["n_obstacles"])


def run_suite(
    policies: Sequence[str],
    out: Path,
    episodes: int,
    seed: int,
    jobs: int,
    progress: bool = True,
    entries: Sequence[str] | None = None,
    suite: str = "standard",
    policy_kwargs: Mapping[str, Any] | None = None,
    shield: Mapping[str, Any] | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict[tuple[str, str], dict[str, Any]]:
    """Run every policy on every entry of the suite (or only those named in ``entries``), or read the run back
    from ``out`` where the same run is there; return the documents by (policy label, entry name).

    With ``shield`` (the options of the DOVS shield, ``{}`` its defaults), every policy runs behind the shield,
    labelled ``LABEL+shield`` (``LABEL+plan_shield`` for the planner's check, ``{"check": "plan"}``). The episodes
    run on ``backend`` (`dovs_gym.evaluation.evaluate`; ``jobs`` are the local backend's processes), each cell's
    records written as they finish to ``LABEL__ENTRY.records.jsonl``, from which an interrupted cell resumes."""
    cells = _suite(suite)
    names = [entry.name for entry in cells]
    unknown = sorted(set(entries or ()) - set(names))
    if unknown:
        raise ValueError(f"unknown entries {unknown}; the {suite} suite has {', '.join(names)}")
    chosen = [entry for entry in cells if entries is None or entry.name in entries]
    check = None if shield is None else shield.get("check", "velocity")
    suffix = "" if check is None else "+shield" if check == "velocity" else f"+{check}_shield"
    labels = [_label(policy) + suffix for policy in policies]
    shared = sorted({label for label in labels if labels.count(label) > 1})
    if shared:
        raise ValueError(f"policies {shared} would share their result files: give the agents' files distinct names")
    named = sorted(policy for policy in policies if policy != _label(policy) and _label(policy) in policy_names())
    if named:
        raise ValueError(
            f"saved policies {named} would write the result files of the policies of their names: rename them"
        )
    out.mkdir(parents=True, exist_ok=True)
    options = dict(policy_kwargs or {})
    documents = {}
    for policy, label in zip(policies, labels, strict=True):
        source = source_fingerprint(policy, shield is not None, shield=shield_module(shield))
        for entry in chosen:
            path = out / f"{label}__{entry.name}.json"
            wanted = _key(
                {
                    "scenario": entry.scenario,
                    "episodes": episodes,
                    "seed": seed,
                    "env_kwargs": _jsonable(entry.env_kwargs),
                    "policy_kwargs": options,
                    "shield": None if shield is None else _shield_settings(shield, entry),
                    "version": dovs_gym.__version__,
                    "source": source,
                }
            )
            document: dict[str, Any] | None = json.loads(path.read_text()) if path.is_file() else None
            if document is None or not _same_cell(document, wanted, entry):
                if progress:
                    print(f"{label} on {entry.name}")
                partial = path.with_suffix(".records.jsonl")
                result = evaluate(
                    policy,
                    scenario=entry.scenario,
                    n_obstacles=entry.n_obstacles,
                    episodes=episodes,
                    seed=seed,
                    jobs=jobs if backend == "local" else 1,
                    env_kwargs=entry.env_kwargs,
                    policy_kwargs=options,
                    shield=shield,
                    backend=backend,
                    address=address,
                    records_file=partial,
                    resume=True,
                    other_run="ignore",  # another run's records (other code): the cell starts afresh
                    progress=progress,
                )
                result.write_json(path)
                if not RecordLog.seeds(partial) - {record.seed for record in result.records}:
                    partial.unlink()  # the JSON holds them all; a log that holds other seeds' records stays
                document = result.to_dict()
            documents[(label, entry.name)] = document
    return documents


def _shield_settings(options: Mapping[str, Any], entry: SuiteEntry) -> dict[str, Any]:
    """Return the settings that the DOVS shield with ``options`` records on the entry's env (its horizon follows
    the robot)."""
    from planners.shield import make_shield

    env: Any = gym.make(ENV_ID, scenario=entry.scenario, n_obstacles=entry.n_obstacles, **entry.env_kwargs)
    return _jsonable(make_shield(env.unwrapped.robot, env.unwrapped.dt, **options).settings())


def _jsonable(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Return env arguments as they read back from JSON (tuples as lists)."""
    loaded: dict[str, Any] = json.loads(json.dumps(dict(kwargs)))
    return loaded


def read_suite(out: Path, episodes: int, seed: int, suite: str = "standard") -> dict[tuple[str, str], dict[str, Any]]:
    """Return every run document in ``out`` of an entry of the suite with ``episodes`` episodes from ``seed``, by
    (policy label, entry name): of any version of the code, but only of the entry as the suite now defines it (its
    scenario, its obstacle count where it names one, its env arguments), so that a table never shows a cell of
    another world under the entry's name."""
    entries = {entry.name: entry for entry in _suite(suite)}
    documents = {}
    for path in sorted(out.glob("*__*.json")):
        label, _, name = path.stem.rpartition("__")
        if name not in entries:
            continue
        document = json.loads(path.read_text())
        if (document["episodes"], document["seed"]) == (episodes, seed) and _of_entry(document, entries[name]):
            documents[(label, name)] = document
    return documents


def _of_entry(document: Mapping[str, Any], entry: SuiteEntry) -> bool:
    """Return whether a run document is of the entry's world: its scenario, obstacle count and env arguments."""
    return (
        str(document.get("scenario")) == entry.scenario
        and entry.n_obstacles in (None, document["n_obstacles"])
        and json.dumps(document.get("env_kwargs", {}), sort_keys=True)
        == json.dumps(_jsonable(entry.env_kwargs), sort_keys=True)
    )


# --- intervals ------------------------------------------------------------------------------------------------


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Return the Wilson score interval of a rate of ``successes`` in ``n`` trials (``(nan, nan)`` for none)."""
    if n == 0:
        return math.nan, math.nan
    z = float(stats.norm.ppf(0.5 + 0.5 * confidence))
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def mean_interval(values: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float]:
    """Return the mean of ``values`` and its Student t interval (NaN bounds for one value, which has none; NaN for
    none)."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(values))
    if n == 1:
        return mean, math.nan, math.nan
    half = float(stats.t.ppf(0.5 + 0.5 * confidence, n - 1) * np.std(values, ddof=1) / math.sqrt(n))
    return mean, mean - half, mean + half


# --- tables -------------------------------------------------------------------------------------------------


def leaderboard(
    documents: dict[tuple[str, str], dict[str, Any]], episodes: int, seed: int, suite: str = "standard"
) -> str:
    """Return the markdown leaderboard: per entry of the suite, each policy's success, collisions, timeouts, time
    to goal, clearance and decision time, best success first."""
    lines = [
        f"Each row: {episodes} episodes, seeds {seed}..{seed + episodes - 1}. Time to goal and path length are "
        "means over successes; clearance is the mean of each episode's smallest gap; decision times are the "
        "policy's own, per step.",
        "",
    ]
    for entry in _suite(suite):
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


def _rate_cell(document: Mapping[str, Any], outcome: str) -> str:
    records = document["records"]
    count = sum(r["outcome"] == outcome for r in records)
    lo, hi = wilson_interval(count, len(records))
    return f"{count / len(records):.0%} [{lo:.0%}, {hi:.0%}]"


def _time_cell(document: Mapping[str, Any]) -> str:
    times = [r["time"] for r in document["records"] if r["outcome"] == "success"]
    mean, lo, hi = mean_interval(times)
    if math.isnan(mean):
        return "-"
    return f"{mean:.1f} (n = 1)" if math.isnan(lo) else f"{mean:.1f} [{lo:.1f}, {hi:.1f}]"


def ladder_table(documents: dict[tuple[str, str], dict[str, Any]], episodes: int, seed: int) -> str:
    """Return the ladder's markdown tables: success and collision rates with their Wilson 95 % intervals, and the
    mean time to goal over successes with its t interval, a row per cell and a column per policy."""
    policies = sorted({policy for policy, _ in documents})
    cells = [entry for entry in LADDER if any(name == entry.name for _, name in documents)]
    header = "| cell | " + " | ".join(policies) + " |"
    rule = "|---|" + "---:|" * len(policies)
    lines = [
        f"Each cell: {episodes} episodes, seeds {seed}..{seed + episodes - 1}; rates with their Wilson 95 % "
        "interval, times (means over successes) with their t 95 % interval.",
        "",
    ]
    for title, cell in (
        ("Success", lambda d: _rate_cell(d, "success")),
        ("Collision", lambda d: _rate_cell(d, "collision")),
        ("Time to goal [s]", _time_cell),
    ):
        lines += [f"### {title}", "", header, rule]
        for entry in cells:
            row = [cell(documents[(p, entry.name)]) if (p, entry.name) in documents else "" for p in policies]
            lines.append(f"| {entry.name} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


CROWDNAV_REPORTED = (
    ("ORCA", 0.43, 0.57, 10.86),
    ("CADRL", 0.78, 0.22, 10.80),
    ("LSTM-RL", 0.95, 0.03, 11.82),
    ("SARL", 1.00, 0.00, 10.55),
    ("LM-SARL", 1.00, 0.00, 10.46),
)
"""CrowdNav's Table I (Chen et al., ICRA 2019, arXiv 1809.08835v2; the invisible robot among 5 ORCA humans on
circle crossing, 500 test cases): (method, success, collision, time to goal [s]). The table reports no discomfort
for this setting."""


_CROWDNAV_HEADER = "| policy | success | collision | time to goal [s] | discomfort | episodes |"
_PAPER = "(CrowdNav's paper)"


def crowdnav_table(documents: dict[tuple[str, str], dict[str, Any]], previous: str | None = None) -> str:
    """Return the markdown table of CrowdNav's protocol: each policy's ``circle_crossing`` run (success and
    collision with their Wilson 95 % intervals, time to goal over successes with its t interval, discomfort
    frequency, episodes), the rows of the ``previous`` table (the file this one replaces) whose label names no
    policy run here (rows of earlier planner versions, labelled by hand with their commits, and of policies this
    run left out), sorted by label, then the figures CrowdNav's paper reports."""
    rows: dict[str, str] = {}
    for (policy, name), document in documents.items():
        if name == "circle_crossing":
            discomfort = document["metrics"].get("discomfort_frequency")
            rows[policy] = (
                f"| {policy} | {_rate_cell(document, 'success')} | {_rate_cell(document, 'collision')} | "
                f"{_time_cell(document)} | {'-' if discomfort is None else f'{discomfort:.1%}'} | "
                f"{document['episodes']} (seeds {document['seed']}..{document['seed'] + document['episodes'] - 1}) |"
            )
    for row in _kept_rows(previous):
        rows.setdefault(_first_cell(row), row)
    lines = [
        '`circle_crossing`, 5 ORCA humans that do not see the robot, `robot="crowdnav"`. CrowdNav\'s rows are its '
        "paper's Table I (500 test cases, a holonomic robot choosing among 80 velocities every 0.25 s); discomfort "
        "is the share of steps that end closer than 0.2 m to a human.",
        "",
        _CROWDNAV_HEADER,
        "|---|---:|---:|---:|---:|---:|",
        *(rows[label] for label in sorted(rows)),
    ]
    for method, success, collision, time in CROWDNAV_REPORTED:
        lines.append(f"| {method} {_PAPER} | {success:.0%} | {collision:.0%} | {time:.2f} | - | 500 |")
    return "\n".join(lines) + "\n"


def _kept_rows(previous: str | None) -> list[str]:
    """Return the policy rows of an earlier `crowdnav_table` (none for None): its table's rows, less the header
    and CrowdNav's paper's."""
    if previous is None:
        return []
    rows = [line for line in previous.splitlines() if line.startswith("| ") and line != _CROWDNAV_HEADER]
    return [row for row in rows if not _first_cell(row).endswith(_PAPER)]


def _first_cell(row: str) -> str:
    """Return the first cell of a markdown table row."""
    return row.split("|")[1].strip()


# --- plots --------------------------------------------------------------------------------------------------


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


_PLANNERS = ("dovs", "dwa", "vo", "orca", "goal")
"""The planners' labels, drawn first in the ladder's plots."""

_PANELS = {
    "linear": "crossing, linear",
    "unicycle": "crossing, unicycle (|w| <= 0.52 rad/s)",
    "crowd": "crowd (ORCA agents)",
    "arcs": "arcs (U[0.2, 1.2] m/s, turning)",
}
"""The ladder's plot panels: the cells of each group (motion) against their obstacle count."""


def plot_ladder(documents: dict[tuple[str, str], dict[str, Any]], out: Path) -> None:
    """Write ``ladder_success.png`` (success against density, one panel per motion, a line per policy and speed
    range, with the Wilson intervals as bands) and ``ladder_time.png`` (mean time to goal against density)."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    groups = list(_PANELS)
    policies = sorted({policy for policy, _ in documents})
    # The planners first, in tab20's strong colours, then the agents: its strong ten, then their light pairs.
    palette = matplotlib.colormaps["tab20"]
    shades = [*range(0, 20, 2), *range(1, 20, 2)]
    ranked = sorted(policies, key=lambda policy: (policy not in _PLANNERS, policy))
    colors = {policy: palette(shades[i % 20]) for i, policy in enumerate(ranked)}
    for stem, ylabel, value in (
        ("ladder_success", "success rate", _success_and_band),
        ("ladder_time", "time to goal [s] (successes)", _time_and_band),
    ):
        figure = Figure(figsize=(4.2 * len(groups), 3.8), layout="constrained")
        FigureCanvasAgg(figure)
        panels = figure.subplots(1, len(groups), sharey=True, squeeze=False)[0]
        for axes, group in zip(panels, groups, strict=True):
            labels = list(dict.fromkeys(e.label for e in LADDER if e.group == group))
            for policy in policies:
                for style, label in zip(("-", "--"), labels, strict=False):
                    cells = [e for e in LADDER if e.group == group and e.label == label]
                    points = [
                        (e.n_obstacles, *value(documents[(policy, e.name)]))
                        for e in cells
                        if (policy, e.name) in documents
                    ]
                    if not points:
                        continue
                    n, y, lo, hi = (np.array(column, dtype=float) for column in zip(*points, strict=True))
                    axes.plot(n, y, style, marker="o", color=colors[policy], label=f"{policy}, {label}")
                    axes.fill_between(n, lo, hi, color=colors[policy], alpha=0.12, linewidth=0)
            axes.set(title=_PANELS[group], xlabel="moving obstacles", xticks=[3, 6, 12, 25])
            axes.grid(alpha=0.3)
        panels[0].set_ylabel(ylabel)
        if stem == "ladder_success":
            panels[0].set_ylim(-0.02, 1.02)
        # Every panel's lines: a policy's arcs or crowd cells may be the only ones it has.
        legend = {
            name: handle for axes in panels for handle, name in zip(*axes.get_legend_handles_labels(), strict=True)
        }
        handles, names = list(legend.values()), list(legend)
        figure.legend(handles, names, loc="outside lower center", ncols=min(4, max(len(names), 1)), fontsize="small")
        figure.savefig(out / f"{stem}.png", dpi=120)


def _success_and_band(document: Mapping[str, Any]) -> tuple[float, float, float]:
    records = document["records"]
    count = sum(r["outcome"] == "success" for r in records)
    return (count / len(records), *wilson_interval(count, len(records)))


def _time_and_band(document: Mapping[str, Any]) -> tuple[float, float, float]:
    return mean_interval([r["time"] for r in document["records"] if r["outcome"] == "success"])
