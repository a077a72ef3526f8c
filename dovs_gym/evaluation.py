"""The evaluation harness: seeded episodes of any policy, their records and the metrics every table reports.

A policy is anything with the stable-baselines3 ``predict(observation, state, episode_start, deterministic)``
signature that takes the env's raw observation: the planners, and trained agents loaded with their observation
wrappers. Episode ``i`` of an evaluation seeded ``K`` is ``reset(seed=K + i)``, so the outcomes are a function of
the seeds alone, whatever the number of worker processes; only the measured decision times vary.

The harness names no policy: `make_policy` finds them through entry points, so any installed package can add one.

- ``dovs_gym.policies``: a policy by name, ``NAME = "module:factory"``, the factory called as
  ``factory(env, **options)``. This project declares ``dovs``, ``dwa``, ``vo``, ``orca`` and ``goal``.
- ``dovs_gym.policy_files``: a policy saved to a file, by the file's suffix (``zip = "module:loader"``), the
  loader called as ``loader(path, env, **options)``. This project declares ``zip``, stable-baselines3 agents.
"""

from __future__ import annotations

import ast
import csv
import hashlib
import importlib
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from importlib.metadata import EntryPoint, entry_points
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

import dovs_gym
from dovs_gym import ENV_ID
from dovs_gym.scenarios import SCENARIOS

__all__ = [
    "BACKENDS",
    "DISCOMFORT_DISTANCE",
    "POLICY_FILES_GROUP",
    "POLICY_GROUP",
    "EpisodeRecord",
    "Evaluation",
    "Policy",
    "RecordLog",
    "Work",
    "evaluate",
    "make_policy",
    "policy_names",
    "run_episode",
    "run_seeds",
    "scene_fingerprint",
    "shipped_agents",
    "source_commit",
    "source_fingerprint",
    "summarize",
    "write_atomically",
]

POLICY_GROUP = "dovs_gym.policies"
"""The entry-point group of the policies `make_policy` knows by name: factories ``(env, **options) -> policy``."""

POLICY_FILES_GROUP = "dovs_gym.policy_files"
"""The entry-point group of the loaders of saved policies, by file suffix: ``(path, env, **options) -> policy``."""

_PROJECT_PACKAGES = ("dovs_gym", "planners", "train")  # whose imports a result's fingerprint follows
# The simulator's files that no result reads: the pictures, the command line, the suites' runner (a cell's run is
# its scenario, obstacles and env arguments, which its JSON records) and the Ray backend (the same records).
_NOT_RESULTS = frozenset({"plotting.py", "rendering.py", "cli.py", "benchmark.py", "ray_backend.py"})


DISCOMFORT_DISTANCE = 0.2
"""The gap below which a step counts as discomfort [m], CrowdNav's ``discomfort_dist``."""


class Policy(Protocol):
    """What the harness evaluates: the stable-baselines3 predict signature on the env's raw observation."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]: ...


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode's outcome.

    Attributes:
        seed: the episode's reset seed.
        outcome: ``"success"``, ``"collision"`` or ``"timeout"``.
        time: the episode's duration [s].
        path_length: the distance the robot drove [m].
        min_clearance: the smallest gap between the robot and any obstacle [m], 0 on contact.
        steps: the number of decisions.
        discomfort_steps: the steps that ended with the robot closer than `DISCOMFORT_DISTANCE` to an obstacle.
        decision_ms_mean: the policy's mean time per decision [ms].
        decision_ms_max: the policy's longest decision [ms].
        decision_ms: every decision's time [ms] (kept for the aggregate percentiles, not written to files).
        shield_steps: the decisions whose action a safety shield replaced (0 without one).
    """

    seed: int
    outcome: str
    time: float
    path_length: float
    min_clearance: float
    steps: int
    discomfort_steps: int
    decision_ms_mean: float
    decision_ms_max: float
    decision_ms: tuple[float, ...] = field(default=(), repr=False)
    shield_steps: int = 0

    def row(self) -> dict[str, Any]:
        """Return the record as a flat dict, without the per-decision times."""
        data = asdict(self)
        del data["decision_ms"]
        return data


def run_episode(policy: Policy, env: gym.Env[Any, Any], seed: int) -> EpisodeRecord:
    """Return the record of one episode of ``policy`` on ``env`` reset with ``seed``.

    The policy's own time per decision is measured around ``predict`` alone, apart from the simulation. A policy
    that counts its ``interventions`` (a shielded one, `planners.shield.DOVSShield`) has this episode's recorded.
    """
    interventions = getattr(policy, "interventions", None)
    observation, info = env.reset(seed=seed)
    decisions: list[float] = []
    path_length = 0.0
    min_clearance = info["clearance"]
    discomfort_steps = 0
    x, y = info["robot_pose"][:2]
    state = None  # a recurrent policy's memory, handed back to it as SB3's evaluate_policy does
    while True:
        start = time.perf_counter()
        action, state = policy.predict(observation, state, episode_start=np.array([not decisions]), deterministic=True)
        decisions.append(1e3 * (time.perf_counter() - start))
        observation, _, terminated, truncated, info = env.step(action)
        x_new, y_new = info["robot_pose"][:2]
        path_length += math.hypot(x_new - x, y_new - y)
        x, y = x_new, y_new
        min_clearance = min(min_clearance, info["clearance"])
        discomfort_steps += int(info["clearance"] < DISCOMFORT_DISTANCE)
        if terminated or truncated:
            break
    if info["collision"]:
        outcome, min_clearance = "collision", 0.0
    else:
        outcome = "success" if info["is_success"] else "timeout"
    return EpisodeRecord(
        seed=seed,
        outcome=outcome,
        time=float(info["time"]),
        path_length=path_length,
        min_clearance=max(float(min_clearance), 0.0),
        steps=len(decisions),
        discomfort_steps=discomfort_steps,
        decision_ms_mean=float(np.mean(decisions)),
        decision_ms_max=float(np.max(decisions)),
        shield_steps=0 if interventions is None else int(policy.interventions) - int(interventions),  # type: ignore[attr-defined]
        decision_ms=tuple(decisions),
    )


def summarize(records: list[EpisodeRecord], shielded: bool = False) -> dict[str, float]:
    """Return the contract's metrics of a set of episodes (and, ``shielded``, ``shield_rate``).

    ``time_to_goal`` and ``path_length`` are means over the successful episodes (NaN if none succeeded),
    ``min_clearance`` the mean over episodes of each one's smallest gap [m], ``discomfort_frequency`` the share of
    all steps that ended closer than `DISCOMFORT_DISTANCE` to an obstacle (CrowdNav's "frequency of being in
    danger"), the decision times the median and 95th percentile over every decision of every episode [ms], and
    ``shield_rate`` the share of all decisions whose action the shield replaced.
    """
    if not records:
        raise ValueError("no episodes to summarize")
    n = len(records)
    successes = [r for r in records if r.outcome == "success"]
    decisions = np.concatenate([np.asarray(r.decision_ms) for r in records])
    steps = sum(r.steps for r in records)
    metrics = {
        "success_rate": len(successes) / n,
        "collision_rate": sum(r.outcome == "collision" for r in records) / n,
        "timeout_rate": sum(r.outcome == "timeout" for r in records) / n,
        "time_to_goal": float(np.mean([r.time for r in successes])) if successes else math.nan,
        "path_length": float(np.mean([r.path_length for r in successes])) if successes else math.nan,
        "min_clearance": float(np.mean([r.min_clearance for r in records])),
        "discomfort_frequency": sum(r.discomfort_steps for r in records) / steps,
        "decision_ms_median": float(np.median(decisions)),
        "decision_ms_p95": float(np.percentile(decisions, 95)),
    }
    if shielded:
        metrics["shield_rate"] = sum(r.shield_steps for r in records) / steps
    return metrics


@dataclass(frozen=True)
class Evaluation:
    """The result of an evaluation: what was run, each episode's record, and the metrics.

    Attributes:
        policy: the policy's name or path (a policy object: its class's name).
        scenario: the scenario: a family's name, a scene file's path, or a scene mapping.
        n_obstacles: the moving obstacles of each episode.
        episodes: how many episodes.
        seed: the first episode's seed.
        env_kwargs: the env's other arguments (besides ``scenario`` and ``n_obstacles``).
        policy_kwargs: the options given to the policy's factory.
        records: each episode's record, in seed order.
        shield: the settings of the DOVS safety shield the policy ran behind (`planners.shield.Shield.settings`),
            None for none.
        version: the version of dovs_gym that ran it.
        commit: the git commit of the source that ran it, None where it is not a git checkout.
        source: the fingerprint of the code that ran it (`source_fingerprint`).
        scene: where ``scenario`` is a scene file, the fingerprint of its contents (`scene_fingerprint`); else None.
    """

    policy: str
    scenario: str | Mapping[str, Any]
    n_obstacles: int
    episodes: int
    seed: int
    env_kwargs: dict[str, Any]
    policy_kwargs: dict[str, Any]
    records: list[EpisodeRecord]
    shield: dict[str, Any] | None = None
    version: str = dovs_gym.__version__
    commit: str | None = None
    source: str | None = None
    scene: str | None = None

    @property
    def metrics(self) -> dict[str, float]:
        """The contract's metrics over the records (`summarize`), with ``shield_rate`` behind a shield."""
        return summarize(self.records, shielded=self.shield is not None)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON document of the contract, with the per-episode records."""
        return {
            "policy": self.policy,
            "scenario": self.scenario,
            "n_obstacles": self.n_obstacles,
            "episodes": self.episodes,
            "seed": self.seed,
            "env_kwargs": self.env_kwargs,
            "policy_kwargs": self.policy_kwargs,
            "shield": self.shield,
            "version": self.version,
            "commit": self.commit,
            "source": self.source,
            "scene": self.scene,
            # JSON has no NaN or inf: a metric without data (no success to time, no obstacle to clear) is null.
            "metrics": {name: value if math.isfinite(value) else None for name, value in self.metrics.items()},
            "records": [
                {
                    key: None if isinstance(value, float) and not math.isfinite(value) else value
                    for key, value in row.items()
                }
                for row in (record.row() for record in self.records)
            ],
        }

    def write_json(self, path: str | os.PathLike[str]) -> None:
        """Write the evaluation as JSON, atomically (a reader never sees a half-written file)."""
        write_atomically(path, lambda f: json.dump(self.to_dict(), f, indent=2, allow_nan=False))

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """Write one row per episode as CSV, atomically."""

        def write(f: Any) -> None:
            writer = csv.DictWriter(f, fieldnames=list(self.records[0].row()))
            writer.writeheader()
            writer.writerows(record.row() for record in self.records)

        write_atomically(path, write)

    def table(self) -> str:
        """Return the metrics as a small aligned text table."""
        obstacles, episodes = _count(self.n_obstacles, "obstacle"), _count(self.episodes, "episode")
        lines = [f"{self.policy} on {self.scenario} with {obstacles}, {episodes}"]
        for name, value in self.metrics.items():
            lines.append(f"  {name:20s} {value:10.4g}")
        return "\n".join(lines)


def _count(n: int, noun: str) -> str:
    """Return ``n`` and the noun, plural but for one."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def write_atomically(path: str | os.PathLike[str], write: Callable[[Any], None]) -> None:
    """Write the file ``path`` whole or not at all: ``write`` writes the text into an open file beside it, which then
    replaces it (a crash, or an error in ``write``, leaves the file as it was). The folder is made where missing."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=target.parent, suffix=".tmp", delete=False, newline="") as f:
        try:
            write(f)
        except BaseException:
            f.close()
            os.unlink(f.name)
            raise
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(f.name, 0o666 & ~umask)  # a temporary file is private; the file it becomes is not
    os.replace(f.name, target)


# --- policies ---------------------------------------------------------------------------------------------------


def policy_names() -> list[str]:
    """Return the names of the policies installed in the ``dovs_gym.policies`` entry-point group, sorted."""
    return sorted(_entry_points(POLICY_GROUP))


def shipped_agents() -> dict[str, Path]:
    """Return the files of the trained agents that the installed ``train`` package ships, ``train/agents/NAME.zip``
    by NAME, sorted (none where it is not installed), found without importing it (which imports stable-baselines3).
    `make_policy` takes such a file's path (as a string): loading it needs the ``rl`` extra."""
    spec = importlib.util.find_spec("train")
    locations = spec.submodule_search_locations if spec is not None else None
    agents = (path for location in locations or () for path in sorted(Path(location, "agents").glob("*.zip")))
    return {path.stem: path for path in agents}


def make_policy(policy: str, env: gym.Env[Any, Any], **kwargs: Any) -> Policy:
    """Return the policy ``policy`` for ``env``, built with the options ``kwargs``.

    ``policy`` is a name of the ``dovs_gym.policies`` entry-point group (`policy_names`), whose factory is called
    as ``factory(env, **kwargs)``, or the path of a saved policy whose suffix names a loader of the
    ``dovs_gym.policy_files`` group (``.zip``: a trained stable-baselines3 agent), called as
    ``loader(path, env, **kwargs)``.

    Raises:
        ValueError: an unknown name (the message lists the installed ones), or a path that does not exist or
            whose suffix no loader reads.
    """
    factories = _entry_points(POLICY_GROUP)
    if policy in factories:
        return factories[policy].load()(env, **kwargs)
    loaders = _entry_points(POLICY_FILES_GROUP)
    path = Path(policy)
    loader = loaders.get(path.suffix.removeprefix("."))
    if not path.suffix or loader is None:
        names = ", ".join(sorted(factories)) or "none installed"
        suffixes = ", ".join(f".{suffix}" for suffix in sorted(loaders)) or "none installed"
        raise ValueError(
            f"unknown policy {policy!r}: give one of the policies {names} (entry points {POLICY_GROUP!r}), "
            f"or the path of a saved policy ({suffixes})"
        )
    if not path.is_file():
        raise ValueError(f"no saved policy at {policy!r}: the file does not exist")
    return loader.load()(path, env, **kwargs)


def _entry_points(group: str) -> dict[str, EntryPoint]:
    """Return the installed entry points of ``group`` by name."""
    return {entry.name: entry for entry in entry_points(group=group)}


def source_fingerprint(
    policy: str | None = None, shielded: bool = False, module: str | None = None, shield: str = "planners.shield"
) -> str:
    """Return a SHA-256 (16 hex digits) of the code that makes a result of ``policy``: every Python file of the
    simulator but those that make no result (`_NOT_RESULTS`: the pictures, the command line, the suites' runner,
    the Ray backend), the files of the policy's own module and of the modules it imports, transitively, from its own
    top-level package and from the project's (`_PROJECT_PACKAGES`: a saved agent's loader in ``train`` imports the
    DOVS grid of ``planners``) (for a named policy, its entry point's module; for a saved one, its loader's module
    and the file itself; for a policy object, its class's ``module``), and ``shielded``, the files of the DOVS
    shield's module ``shield`` (`planners.shield.shield_module`) and its imports, so that a change to one planner
    leaves the other planners' results standing.
    Other packages (numpy, pymunk, ...) are not read: their versions are the environment's, not the source's."""
    digest = hashlib.sha256()
    simulator = Path(__file__).resolve().parent
    files = set(simulator.rglob("*.py"))
    if policy is not None and policy in _entry_points(POLICY_GROUP):
        module = _entry_points(POLICY_GROUP)[policy].module
    elif policy is not None and Path(policy).is_file():
        loader = _entry_points(POLICY_FILES_GROUP).get(Path(policy).suffix.lstrip("."))
        module = None if loader is None else loader.module
        for path in _saved_files(Path(policy), module):
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    if module == "__main__":
        files |= _script_files()
    elif module is not None:
        files |= _imported_files(module, {*_PROJECT_PACKAGES, module.partition(".")[0]})
    if shielded:
        files |= _imported_files(shield, set(_PROJECT_PACKAGES))
    # Left out after the imports are followed: the shield's reach the simulator's pictures through dovs_gym.env.
    files = {path for path in files if not (path.parent == simulator and path.name in _NOT_RESULTS)}
    for path in sorted(files, key=_project_name):
        digest.update(_project_name(path).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def scene_fingerprint(scenario: str | os.PathLike[str] | Mapping[str, Any]) -> str | None:
    """Return a SHA-256 (16 hex digits) of a scene file's contents, None for a family's name or a scene mapping
    (which the run's ``env_kwargs`` hold): a run on an edited scene file is another run."""
    if isinstance(scenario, Mapping) or scenario in SCENARIOS or not Path(scenario).is_file():
        return None
    return hashlib.sha256(Path(scenario).read_bytes()).hexdigest()[:16]


def _saved_files(path: Path, module: str | None) -> list[Path]:
    """Return the files that loading the policy saved at ``path`` reads: those its loader's module names with
    ``saved_files(path)`` (a trained agent's config and normalisation beside its model), else the file alone."""
    files = None if module is None else getattr(importlib.import_module(module), "saved_files", None)
    return [path] if files is None else list(files(path))


def _script_files() -> set[Path]:
    """Return the script that runs as ``__main__`` (a policy class defined in it), none for a notebook or a shell,
    which have no file (their classes are fingerprinted by the simulator's code alone)."""
    script = getattr(sys.modules.get("__main__"), "__file__", None)
    return {Path(script).resolve()} if script is not None and Path(script).is_file() else set()


def _project_name(path: Path) -> str:
    """Return a source file's name from its top-level package's folder on (``planners/dovs/model.py``)."""
    package = path.parent
    while (package.parent / "__init__.py").is_file():
        package = package.parent
    return str(path.relative_to(package.parent))


def _imported_files(module: str, packages: set[str]) -> set[Path]:
    """Return the source files of ``module`` and of every module it imports, transitively, that belong to one of
    the top-level ``packages`` (read from their import statements, relative ones too, without importing anything),
    with the ``__init__`` files of the packages they are in (which importing them runs; what those import is not
    followed: a package's ``__init__`` gathers its modules, and each result's own imports name what it uses)."""
    folders = {top: _package_folder(top) for top in packages}
    found: set[Path] = set()  # read, their imports followed
    enclosing: set[Path] = set()  # the packages' __init__ files, not followed
    pending = [module]
    while pending:
        name = pending.pop()
        path = _module_file(name, folders)
        if path is None or path in found:
            continue
        found.add(path)
        parts = name.split(".")
        enclosing |= {p for i in range(1, len(parts)) if (p := _module_file(".".join(parts[:i]), folders))}
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                pending += [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and (base := _imported_module(node, package)):
                pending += [base] + [f"{base}.{alias.name}" for alias in node.names]
    return found | enclosing


def _imported_module(node: ast.ImportFrom, package: str) -> str | None:
    """Return the absolute name of the module a ``from ... import`` in ``package`` imports from (None: a relative
    import beyond the top-level package)."""
    if node.level == 0:
        return node.module
    try:
        return importlib.util.resolve_name("." * node.level + (node.module or ""), package)
    except (ImportError, ValueError):
        return None


def _package_folder(top: str) -> Path | None:
    """Return the folder of the top-level package ``top`` (None for a plain module or no such package)."""
    try:
        spec = importlib.util.find_spec(top)
    except (ImportError, ValueError):  # __main__ (a script's or a notebook's), or a module without a spec
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def _module_file(name: str, folders: Mapping[str, Path | None]) -> Path | None:
    """Return the file of module ``name`` if it is a module of one of the packages in ``folders`` (by top-level
    name; a name that is not a module, or a module of another package: None)."""
    top, *rest = name.split(".")
    folder = folders.get(top)
    if folder is None:
        return None
    candidate = folder.joinpath(*rest)
    for path in (candidate.with_suffix(".py"), candidate / "__init__.py"):
        if rest and path.is_file():
            return path.resolve()
    return (folder / "__init__.py").resolve() if not rest else None


def source_commit() -> str | None:
    """Return the git commit (``HEAD``) of the checkout dovs_gym runs from, None where its code is not tracked by one
    (not a git checkout, or an install inside another repository: a virtual environment in a project's folder)."""
    package = Path(__file__).resolve().parent

    def git(*arguments: str) -> str | None:
        try:
            result = subprocess.run(
                ["git", *arguments], cwd=package, capture_output=True, text=True, timeout=10, check=False
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return result.stdout.strip() if result.returncode == 0 else None

    if git("ls-files", "--error-unmatch", Path(__file__).name) is None:
        return None
    return git("rev-parse", "HEAD") or None


# --- running many episodes ----------------------------------------------------------------------------------------

_ENV_ARGUMENTS = ("scenario", "n_obstacles")  # evaluate's own arguments, not env_kwargs'

BACKENDS = ("local", "ray")
"""Where `evaluate` runs episodes: ``local`` (this process, or ``jobs`` processes of this machine) or ``ray``."""


@dataclass(frozen=True)
class Work:
    """What a worker needs to run episodes: the policy (a name, a saved policy's path, or a policy object), the
    env's arguments (``scenario`` and ``n_obstacles`` among them), the policy factory's options and the shield's
    (None: no shield), and the evaluation it belongs to (``call``: a worker's env and policy serve the chunks of
    one evaluation, never a later one, whose saved policy may have changed on disk)."""

    policy: str | Policy
    env_kwargs: dict[str, Any]
    policy_kwargs: dict[str, Any]
    shield: dict[str, Any] | None
    call: str = field(default_factory=lambda: uuid.uuid4().hex)


_worker: tuple[Work, Policy, gym.Env[Any, Any]] | None = None


def run_seeds(work: Work, seeds: list[int]) -> list[EpisodeRecord]:
    """Return the records of the episodes ``seeds`` of ``work``, run in this process: the unit of work that the
    backends send out. The process builds the env and the policy at its first chunk of a work and keeps them for
    the work's later chunks."""
    global _worker
    if _worker is None or _worker[0] != work:
        env = gym.make(ENV_ID, **work.env_kwargs)
        policy = work.policy
        made = make_policy(policy, env, **work.policy_kwargs) if isinstance(policy, str) else policy
        _worker = (work, made if work.shield is None else _shielded(made, env, work.shield), env)
    _, policy, env = _worker
    return [run_episode(policy, env, seed) for seed in seeds]


def shield_module(options: Mapping[str, Any] | None) -> str:
    """Return the module of the shield that ``options`` make (`planners.shield.shield_module`; None: the velocity
    shield's), whose code a shielded result rests on (`source_fingerprint`)."""
    if options is None:
        return "planners.shield"
    from planners.shield import shield_module as module_of

    return module_of(options)


def _shielded(policy: Policy, env: gym.Env[Any, Any], options: Mapping[str, Any]) -> Policy:
    """Return ``policy`` behind the DOVS shield for ``env``, with the shield's ``options``."""
    from planners.shield import DOVSShield

    return DOVSShield.from_env(policy, env, **options)


class RecordLog:
    """The records of a run written one by one as they finish, so that an interrupted run resumes from them.

    A JSON-lines file: its first line says what the run is (its policy, env, options, shield and code), each other
    line is one episode's record, decision times included.

    Args:
        path: the file.
        run: what the run is (JSON-able); records are read back only from a file of the same run.
    """

    def __init__(self, path: str | os.PathLike[str], run: Mapping[str, Any]) -> None:
        self.path = Path(path)
        self.run = json.loads(json.dumps(dict(run)))

    def read(self, other_run: str = "error") -> dict[int, EpisodeRecord]:
        """Return the records already in the file by seed ({} if there is none). A last line cut short (the run was
        killed while writing it) is left out.

        Args:
            other_run: what to do with a file of another run's records: ``"error"``, or ``"ignore"`` them.

        Raises:
            ValueError: the file holds another run's records (with ``"error"``).
        """
        lines = _json_lines(self.path)
        if not lines:  # no file, or one killed before its first line: nothing to keep
            return {}
        if lines[0] != {"run": self.run}:
            if other_run == "ignore":
                return {}
            raise ValueError(f"{self.path} holds the records of another run: remove it, or run without resume")
        records = {}
        for line in lines[1:]:
            record = EpisodeRecord(**{**line, "decision_ms": tuple(line["decision_ms"])})
            records[record.seed] = record
        return records

    def start(self, records: Mapping[int, EpisodeRecord]) -> None:
        """Write the file afresh with ``records`` (those a resumed run keeps), atomically."""

        def write(f: Any) -> None:
            f.write(json.dumps({"run": self.run}) + "\n")
            for record in records.values():
                f.write(json.dumps(asdict(record)) + "\n")

        write_atomically(self.path, write)

    def append(self, record: EpisodeRecord) -> None:
        """Add one record to the file."""
        with open(self.path, "a") as f:
            f.write(json.dumps(asdict(record)) + "\n")

    @staticmethod
    def seeds(path: str | os.PathLike[str]) -> set[int]:
        """Return the seeds of the records in the file at ``path``, whatever run they are of (none if it is missing)."""
        return {line["seed"] for line in _json_lines(Path(path))[1:]}


def _json_lines(path: Path) -> list[Any]:
    """Return the values of a JSON-lines file's lines ([] if it is missing), up to a last line cut short (a run
    killed while writing it)."""
    if not path.is_file():
        return []
    lines = []
    with open(path) as f:
        for text in f:
            try:
                lines.append(json.loads(text))
            except json.JSONDecodeError:
                break
    return lines


def evaluate(
    policy: str | os.PathLike[str] | Policy,
    *,
    scenario: str | os.PathLike[str] | Mapping[str, Any] = "crossing",
    n_obstacles: int | None = None,
    episodes: int = 100,
    seed: int = 0,
    jobs: int = 1,
    env_kwargs: Mapping[str, Any] | None = None,
    policy_kwargs: Mapping[str, Any] | None = None,
    shield: Mapping[str, Any] | None = None,
    backend: str = "local",
    address: str | None = None,
    records_file: str | os.PathLike[str] | None = None,
    resume: bool = False,
    other_run: str = "error",
    progress: bool = False,
) -> Evaluation:
    """Return the evaluation of ``policy`` on episodes seeded ``seed``, ``seed + 1``, ..., ``seed + episodes - 1``.

    Args:
        policy: a policy's name (`policy_names`), a saved policy's path (a trained agent's ``.zip``; a string or a
            path-like), or a policy object (it must pickle for ``jobs > 1`` or Ray).
        scenario: a scenario family's name, a scene file's path (a string or a path-like), or a scene mapping.
        n_obstacles: the moving obstacles (None: the scenario's default).
        episodes: how many episodes.
        seed: the first episode's seed.
        jobs: worker processes of the local backend (1 runs in this process).
        env_kwargs: more arguments of the env (``obstacle_speed``, ``n_static``, ...), not ``scenario`` or
            ``n_obstacles``.
        policy_kwargs: the options of the policy's factory (`make_policy`); none for a policy object.
        shield: run the policy behind the DOVS safety shield (`planners.shield.DOVSShield`) with these options
            (``{}``: its defaults); None: no shield. The metrics then have ``shield_rate``.
        backend: ``local`` or ``ray`` (`dovs_gym.ray_backend`: chunks of seeds as Ray tasks, on a local instance
            or the cluster at ``address``). The records are the same either way, decision times aside.
        address: the Ray cluster to join (None: ``RAY_ADDRESS``, else a local instance); ``ray`` only.
        records_file: write each episode's record here as it finishes (`RecordLog`).
        resume: keep the records already in ``records_file`` (of the same run) and run only the other seeds; for a
            named policy only (a name or a saved policy's path), whose records say which run they are.
        other_run: what resuming does with a ``records_file`` of another run (other options, other code):
            ``"error"`` (a ValueError), or ``"ignore"`` it and start afresh.
        progress: show a progress bar.
    """
    # Paths as the strings the records, the env and the loaders take.
    policy = os.fspath(policy) if isinstance(policy, os.PathLike) else policy
    scenario = os.fspath(scenario) if isinstance(scenario, os.PathLike) else scenario
    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; the backends are {', '.join(BACKENDS)}")
    if backend == "ray" and jobs != 1:
        raise ValueError("jobs are the local backend's worker processes: Ray uses the cluster's CPUs")
    if backend == "ray":
        from dovs_gym.ray_backend import require_ray

        require_ray()  # a missing Ray says so before the run starts
    if address is not None and backend != "ray":
        raise ValueError("address is the Ray cluster's: give backend='ray' too")
    if resume and records_file is None:
        raise ValueError("resume reads the records of records_file: give it too")
    if resume and not isinstance(policy, str):
        raise ValueError(
            "resume keeps the records of the same run, which a policy object's records cannot show (its settings, "
            "the policies it wraps): name the policy, or run it afresh"
        )
    for name, given in (("env_kwargs", env_kwargs), ("policy_kwargs", policy_kwargs), ("shield", shield)):
        if given is not None and not isinstance(given, Mapping):
            raise ValueError(f"{name} must be a mapping of argument names to values, got {type(given).__name__}")
    taken = sorted(set(env_kwargs or {}) & set(_ENV_ARGUMENTS))
    if taken:
        raise ValueError(f"env_kwargs must not hold {taken}: give them as evaluate's own arguments")
    options = dict(policy_kwargs or {})
    if options and not isinstance(policy, str):
        raise ValueError("policy_kwargs are options of a named policy's factory; a policy object takes none")
    kwargs = {**(env_kwargs or {}), "scenario": scenario, "n_obstacles": n_obstacles}
    probe = gym.make(ENV_ID, **kwargs)  # fails here, with the env's message, on a bad argument
    unwrapped = probe.unwrapped
    suite = unwrapped.suite  # type: ignore[attr-defined]
    # A scene file's count is its own (the largest of a suite's), not the families' default.
    n_moving = max((sum(not o.is_static for o in scene.obstacles) for scene in suite), default=0) if suite else None
    n_moving = unwrapped.config.n_moving if n_moving is None else n_moving  # type: ignore[attr-defined]
    made = make_policy(policy, probe, **options) if isinstance(policy, str) else policy
    # An unknown policy or option, or a bad shield option, fails here, before any worker starts.
    settings = None if shield is None else _shielded(made, probe, shield).shield.settings()  # type: ignore[attr-defined]
    probe.close()
    name = policy if isinstance(policy, str) else type(policy).__name__
    # Both read as the run starts, before the checkout can change under a long run.
    module = None if isinstance(policy, str) else type(policy).__module__
    shielded, shield_code = shield is not None, shield_module(shield)
    source, commit = source_fingerprint(name, shielded, module, shield_code), source_commit()
    scene = scene_fingerprint(scenario)
    work = Work(policy, kwargs, options, None if shield is None else dict(shield))
    seeds = list(range(seed, seed + episodes))
    log = None
    kept: dict[int, EpisodeRecord] = {}
    if records_file is not None:
        what = {"policy": name, "env_kwargs": kwargs, "policy_kwargs": options, "shield": settings, "source": source}
        if scene is not None:  # a scene file's run is its contents' (and the records of a family stay as they were)
            what["scene"] = scene
        log = RecordLog(records_file, what)
        kept = log.read(other_run) if resume else {}
        log.start(kept)  # every record of the same run stays, these seeds' or not
    records = {s: kept[s] for s in seeds if s in kept}
    done = len(records)
    todo = [s for s in seeds if s not in records]
    for record in _progress(_records(work, todo, jobs, backend, address), episodes, progress, done):
        if record.seed not in records:  # a seed run twice (a retried task) counts once
            records[record.seed] = record
            if log is not None:
                log.append(record)
    return Evaluation(
        name,
        scenario,
        n_moving,
        episodes,
        seed,
        dict(env_kwargs or {}),
        options,
        [records[s] for s in seeds],
        shield=settings,
        commit=commit,
        source=source,
        scene=scene,
    )


def _records(work: Work, seeds: list[int], jobs: int, backend: str, address: str | None) -> Iterator[EpisodeRecord]:
    """Yield the episodes' records as they finish (chunks of seeds in any order, but for one process)."""
    if not seeds:
        return
    if backend == "ray":
        from dovs_gym.ray_backend import ray_records

        yield from ray_records(work, seeds, address)
        return
    if jobs == 1:
        for seed in seeds:
            yield from run_seeds(work, [seed])
        return
    size = max(1, len(seeds) // (8 * jobs))
    context = get_context("spawn")  # no fork of a parent that may hold torch's threads
    with ProcessPoolExecutor(jobs, mp_context=context) as pool:
        chunks = [pool.submit(run_seeds, work, seeds[i : i + size]) for i in range(0, len(seeds), size)]
        try:
            for chunk in as_completed(chunks):
                yield from chunk.result()
        finally:
            for chunk in chunks:
                chunk.cancel()


def _progress(records: Iterator[EpisodeRecord], total: int, show: bool, done: int = 0) -> Iterator[EpisodeRecord]:
    if not show:
        yield from records
        return
    from tqdm import tqdm

    with tqdm(total=total, initial=done, unit="episode") as bar:
        for record in records:
            bar.update()
            bar.set_postfix_str(record.outcome)
            yield record
