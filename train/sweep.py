"""Sweeps of training runs: ``python -m train sweep --config SWEEP.yml [--backend local|ray] [--address ADDR]``.

A sweep file names the settings every trial shares, a grid of the ones that vary, and how each trained agent is
validated::

    name: ppo-shield                   # optional: the file's stem
    out: runs/sweeps/ppo-shield        # optional: runs/sweeps/NAME, beside the working directory
    base: {algo: ppo, scenario: crossing, n_obstacles: 12, timesteps: 300000, obs: dovs}
    grid: {seed: [0, 1, 2], shield: [false, true], learning_rate: [0.0003, 0.0001]}
    validation: {episodes: 100, seed: 1000000}
    resources: {cpu: 2}                # optional, Ray: the CPUs each trial holds (default: 1)

The trials are the product of the grid's lists, in the file's order. A key of ``base`` or ``grid`` is

- a setting of ``python -m train`` (`RUN_KEYS`: ``algo``, ``scenario``, ``n_obstacles``, ``timesteps``, ``n_envs``,
  ``seed``, ``obs``, ``normalize``, ``shield``, ``shield_penalty``, ``eval_every``, ...), or ``hyperparams``, the
  file whose section the trial starts from (default: ``train/hyperparams/ALGO.yml``);
- ``env_kwargs``: env arguments, merged over the section's own (``reward_weights``, ``obstacle_speed``, ...);
- anything else: a hyperparameter of the section (``learning_rate``, ``n_steps``, ``policy_kwargs``, ...), checked
  against the algorithm as a hyperparameter file is.

Each trial is a normal run (`train.run.train`) in its own folder ``OUT/trial-NNN`` (model.zip, config.yml,
TensorBoard logs), beside its ``trial.yml`` (its settings), its ``hyperparams.yml`` (its section, written out) and
its ``validation.json``: the harness's evaluation of the trained agent on the validation seeds (behind the shield
when it trained behind it). On Ray, each trial is a function trainable of `ray.tune.Tuner` that reports the
validation metrics (``success_rate`` first). At the end the sweep writes ``OUT/trials.md``: every trial, and each
group of trials that differ only by their seed with its mean rates, best first.

A sweep run again resumes: a validated trial is read back, a finished one only validated, an interrupted one
continued from its last checkpoint. A trial whose settings or section changed trains afresh, and so does one whose
``trained_agent`` file changed (``trial.yml`` records its SHA-256 beside its path).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

from dovs_gym.evaluation import evaluate, write_atomically
from train.config import algorithm_kwargs_allowed, load_hyperparams, read_config
from train.run import ARTIFACTS, RunSettings, train
from train.trained_agent import agent_sha256

__all__ = ["RUN_KEYS", "Sweep", "load_sweep", "run_sweep", "run_trial", "trials_table"]

RUN_KEYS = frozenset(f.name for f in fields(RunSettings)) - {"out", "resume", "force", "progress", "command"}
"""The keys of a sweep that are settings of a run (`train.run.RunSettings`) rather than hyperparameters."""

_VALIDATION = {"episodes": 100, "seed": 1_000_000}


@dataclass(frozen=True)
class Sweep:
    """A sweep file, read (`load_sweep`).

    Attributes:
        name: the sweep's name.
        out: its folder.
        trials: each trial's settings (base and grid merged), in order.
        grid: the keys that vary, in the file's order.
        validation: ``episodes`` and first ``seed`` of the validation episodes.
        cpus: the CPUs each trial holds on Ray.
    """

    name: str
    out: Path
    trials: tuple[dict[str, Any], ...]
    grid: tuple[str, ...]
    validation: dict[str, int]
    cpus: float

    def folder(self, index: int) -> Path:
        """Return the folder of trial ``index``."""
        return self.out / f"trial-{index:03d}"


def load_sweep(path: str | Path) -> Sweep:
    """Return the sweep of the file at ``path``.

    Raises:
        ValueError: a file that is not a mapping, unknown top-level keys, a grid entry that is not a non-empty
            list, a trial without ``algo``, or a hyperparameter its algorithm does not take.
    """
    path = Path(path)
    spec = yaml.safe_load(path.read_text()) or {}
    if not isinstance(spec, dict):
        raise ValueError(f"{path}: a sweep is a mapping (base, grid, validation), got {type(spec).__name__}")
    unknown = sorted(set(spec) - {"name", "out", "base", "grid", "validation", "resources"})
    if unknown:
        raise ValueError(f"{path}: unknown keys {unknown}; a sweep has name, out, base, grid, validation, resources")
    base, grid = dict(spec.get("base") or {}), dict(spec.get("grid") or {})
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"{path}: grid.{key} must be a non-empty list, got {values!r}")
    validation = {**_VALIDATION, **dict(spec.get("validation") or {})}
    if set(validation) != set(_VALIDATION):
        raise ValueError(f"{path}: validation has episodes and seed, got {sorted(validation)}")
    if not all(isinstance(v, int) and v >= 0 for v in validation.values()) or validation["episodes"] < 1:
        raise ValueError(f"{path}: validation needs episodes >= 1 and a seed >= 0 (integers), got {validation}")
    resources = dict(spec.get("resources") or {})
    cpus = resources.pop("cpu", 1)
    if resources or not (isinstance(cpus, int | float) and cpus > 0):
        raise ValueError(f"{path}: resources has only cpu, a number > 0, got {spec.get('resources')}")
    trials = tuple(_merged(base, dict(zip(grid, values, strict=True))) for values in itertools.product(*grid.values()))
    for trial in trials:
        for key in ("hyperparams", "trained_agent"):  # a trial on Ray runs in its own working directory
            if trial.get(key) is not None:
                trial[key] = str(Path(trial[key]).resolve())
        _section(trial)  # a bad hyperparameter fails here, before any trial runs
    name = str(spec.get("name") or path.stem)
    out = Path(spec.get("out") or Path("runs") / "sweeps" / name).resolve()
    return Sweep(name, out, trials, tuple(grid), validation, float(cpus))


def _section(trial: Mapping[str, Any]) -> dict[str, Any]:
    """Return the hyperparameter section of a trial: its file's section with the trial's hyperparameters and
    env arguments over it."""
    if "algo" not in trial:
        raise ValueError(f"a trial needs an algo (in base or grid): {dict(trial)}")
    algo, scenario, obs = trial["algo"], trial.get("scenario", "crossing"), trial.get("obs", "raw")
    _, section = load_hyperparams(algo, scenario, obs, trial.get("hyperparams"))
    unknown = sorted(set(trial) - RUN_KEYS - {"env_kwargs"} - algorithm_kwargs_allowed(algo))
    if unknown:
        raise ValueError(f"unknown keys {unknown}: neither settings of a run ({sorted(RUN_KEYS)}) nor {algo}'s")
    for key, value in trial.items():
        if key == "env_kwargs":
            section["env_kwargs"] = _merged(dict(section.get("env_kwargs") or {}), dict(value))
        elif key not in RUN_KEYS:
            section[key] = value
    return section


def _merged(under: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``over`` merged into ``under``, mappings key by key at every depth (a trial's ``env_kwargs:
    {reward_weights: {goal: 20}}`` changes that weight alone, over a base's or a file's other arguments and
    weights), anything else replaced."""
    merged = dict(under)
    for key, value in over.items():
        below = merged.get(key)
        both = isinstance(value, Mapping) and isinstance(below, Mapping)
        merged[key] = _merged(below, value) if both else value  # type: ignore[arg-type]
    return merged


def run_trial(sweep: Sweep, index: int) -> dict[str, float]:
    """Train trial ``index`` and return its validation metrics: read back where it was validated, validated where
    it finished training, continued where it was interrupted, and trained afresh where its folder holds another
    trial (the sweep file changed) or nothing to continue from.

    Raises:
        KeyboardInterrupt: the training was interrupted (the run is saved as it stands, and not validated).
    """
    trial, folder = _jsonable(sweep.trials[index]), sweep.folder(index)
    key = f"{trial.get('scenario', 'crossing')}-{trial.get('obs', 'raw')}"
    # What the trial trains: its settings and its section as the hyperparameter file now gives it.
    section = {key: _jsonable(_section(trial))}
    if trial.get("trained_agent") is not None:  # the agent's file is part of what the trial trains, not its path
        trial = {**trial, "trained_agent_sha256": agent_sha256(Path(trial["trained_agent"]))}
    validation_file = folder / "validation.json"
    if validation_file.is_file():
        document = json.loads(validation_file.read_text())
        same_run = document.get("trial") == trial and document.get("section") == section
        if same_run and document.get("validation") == sweep.validation:
            return dict(document["metrics"])
    folder.mkdir(parents=True, exist_ok=True)
    recorded, hyperparams = folder / "trial.yml", folder / "hyperparams.yml"
    same = all(
        path.is_file() and yaml.safe_load(path.read_text()) == value
        for path, value in ((recorded, trial), (hyperparams, section))
    )
    if not same:  # the folder's run is another trial's (or another section's): it goes before this one is named
        _remove_run(folder)
    status = read_config(folder / "model.zip").get("status") if (folder / "config.yml").is_file() else None
    write_atomically(recorded, lambda f: f.write(yaml.safe_dump(trial, sort_keys=False)))
    write_atomically(hyperparams, lambda f: f.write(yaml.safe_dump(section, sort_keys=False)))
    settings = {k: v for k, v in trial.items() if k in RUN_KEYS and k != "hyperparams"}
    if settings.get("trained_agent") is not None:  # a path, as RunSettings takes it (the trial holds text)
        settings["trained_agent"] = Path(settings["trained_agent"])
    if not (same and status == "done"):
        resume = same and (status == "interrupted" or any((folder / "checkpoints").glob("model_*_steps.zip")))
        run = RunSettings(
            out=folder,
            hyperparams=hyperparams,
            resume=resume,
            force=not resume,
            progress=False,
            command=f"python -m train sweep (trial {index} of {sweep.name})",
            **settings,
        )
        train(run)
    config = read_config(folder / "model.zip")
    if config.get("status") != "done":
        raise KeyboardInterrupt(f"trial {index} of {sweep.name} was interrupted: run the sweep again to continue it")
    env_kwargs = dict(config["env_kwargs"])
    result = evaluate(
        str(folder / "model.zip"),
        scenario=env_kwargs.pop("scenario"),
        n_obstacles=env_kwargs.pop("n_obstacles"),
        episodes=sweep.validation["episodes"],
        seed=sweep.validation["seed"],
        env_kwargs=env_kwargs,
        shield={} if config.get("shield") else None,
    )
    imitation = config.get("pretrained") or {}
    metrics = {
        **{k: v for k, v in result.metrics.items() if math.isfinite(v)},
        "trained_timesteps": float(config["trained_timesteps"]),
        # The RL's wall time and the imitation's before it.
        "wall_time_s": float(config.get("wall_time_s", 0.0)) + float(imitation.get("wall_time_s", 0.0)),
    }
    document = {"trial": trial, "section": section, "validation": sweep.validation, "metrics": metrics}
    write_atomically(validation_file, lambda f: json.dump(document, f, indent=2))
    return metrics


def _remove_run(folder: Path) -> None:
    """Remove what a run and its validation wrote into a trial's folder (`train.run.ARTIFACTS`), nothing else."""
    for name in (*ARTIFACTS, "validation.json"):
        path = folder / name
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()


def _jsonable(value: Any) -> Any:
    """Return ``value`` as it reads back from JSON."""
    return json.loads(json.dumps(value))


def run_sweep(sweep: Sweep, backend: str = "local", address: str | None = None) -> list[dict[str, float]]:
    """Run every trial of ``sweep`` (``local``: one after another here; ``ray``: as Ray Tune trials), write
    ``OUT/trials.md`` and return each trial's validation metrics."""
    if backend not in ("local", "ray"):
        raise ValueError(f"unknown backend {backend!r}; the backends are local, ray")
    if address is not None and backend != "ray":
        raise ValueError("--address is the Ray cluster's: give --backend ray too")
    sweep.out.mkdir(parents=True, exist_ok=True)
    if backend == "local":
        results = [run_trial(sweep, index) for index in range(len(sweep.trials))]
    else:
        results = _tune(sweep, address)
    table = trials_table(sweep, results)
    write_atomically(sweep.out / "trials.md", lambda f: f.write(table))
    return results


def _tune(sweep: Sweep, address: str | None) -> list[dict[str, float]]:
    """Run the trials as Ray Tune trials (restoring an interrupted Tune run); return their metrics in order."""
    from ray import tune

    from dovs_gym.ray_backend import init_ray

    init_ray(address)

    def trainable(config: dict[str, Any]) -> None:
        metrics = run_trial(sweep, int(config["trial"]))
        tune.report({"success_rate": metrics["success_rate"], "validation": metrics})

    resourced = tune.with_resources(trainable, {"cpu": sweep.cpus})
    # The Tune run of these very trials (a changed sweep file is another run: Tune keeps a run's trials as they were).
    sections = [_section(trial) for trial in sweep.trials]
    identity = json.dumps([sweep.trials, sections, sweep.validation], sort_keys=True, default=str)
    digest = hashlib.sha256(identity.encode()).hexdigest()[:8]
    name, storage = f"{sweep.name}-{digest}", sweep.out / "tune"
    if tune.Tuner.can_restore(storage / name):
        tuner = tune.Tuner.restore(str(storage / name), resourced, resume_errored=True)
    else:
        tuner = tune.Tuner(
            resourced,
            param_space={"trial": tune.grid_search(list(range(len(sweep.trials))))},
            tune_config=tune.TuneConfig(metric="success_rate", mode="max"),
            run_config=tune.RunConfig(name=name, storage_path=str(storage), verbose=0),
        )
    grid = tuner.fit()
    results = [grid[i] for i in range(len(grid))]
    errors = [result.error for result in results if result.error is not None]
    if errors:
        raise RuntimeError(f"{len(errors)} trials of {sweep.name} failed; the first: {errors[0]}")
    # Each trial's metrics as it reported them (through Ray: a trial's files may be on another node).
    by_trial = {int((result.config or {})["trial"]): dict((result.metrics or {})["validation"]) for result in results}
    return [by_trial[i] for i in range(len(sweep.trials))]


_COLUMNS = ("success_rate", "collision_rate", "timeout_rate", "time_to_goal", "shield_rate")


def trials_table(sweep: Sweep, results: Sequence[Mapping[str, float]]) -> str:
    """Return the markdown of every trial's validation and of each group of trials differing only by seed (their
    mean rates, best success first)."""
    varying = list(sweep.grid)
    columns = [c for c in _COLUMNS if any(c in r for r in results)]
    episodes, seed = sweep.validation["episodes"], sweep.validation["seed"]
    lines = [
        f"# Sweep {sweep.name}: {len(results)} trials, validated on {episodes} episodes from seed {seed}",
        "",
        "| trial | " + " | ".join([*varying, *columns, "env steps", "wall [s]"]) + " |",
        "|" + "---|" * (1 + len(varying)) + "---:|" * (len(columns) + 2),
    ]
    for index, (trial, result) in enumerate(zip(sweep.trials, results, strict=True)):
        cells = [str(trial.get(k)) for k in varying] + [_cell(result.get(c)) for c in columns]
        cells += [f"{result.get('trained_timesteps', 0):.0f}", f"{result.get('wall_time_s', 0):.0f}"]
        lines.append(f"| {index:03d} | " + " | ".join(cells) + " |")
    keys = [k for k in varying if k != "seed"]
    groups: dict[tuple[str, ...], list[Mapping[str, float]]] = {}
    for trial, result in zip(sweep.trials, results, strict=True):
        groups.setdefault(tuple(str(trial.get(k)) for k in keys), []).append(result)
    ranked = sorted(groups.items(), key=lambda item: -_mean(item[1], "success_rate"))
    lines += ["", "Groups (mean over their seeds), best first:", ""]
    lines.append("| " + " | ".join([*keys, "trials", *columns]) + " |")
    lines.append("|" + "---|" * len(keys) + "---:|" * (1 + len(columns)))
    for group, members in ranked:
        cells = [*group, str(len(members)), *(_cell(_mean(members, c)) for c in columns)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _mean(results: Sequence[Mapping[str, float]], key: str) -> float:
    values = [r[key] for r in results if key in r and math.isfinite(r[key])]
    return sum(values) / len(values) if values else math.nan


def _cell(value: float | None) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.3g}"
