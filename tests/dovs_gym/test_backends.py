"""Where episodes run: records written as they finish and resumed from, and what a missing Ray says (Ray itself:
test_ray_backend.py)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest

import dovs_gym
from dovs_gym.cli import main
from dovs_gym.evaluation import Evaluation, RecordLog, evaluate


def outcomes(result: Evaluation) -> list[dict[str, Any]]:
    """Return the records without the measured decision times (the only part that may differ between runs)."""
    return untimed(result.to_dict()["records"])


def untimed(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Return the records (as in the JSON) without the measured decision times."""
    return [{k: v for k, v in r.items() if not k.startswith("decision")} for r in records]


def test_a_resumed_run_keeps_the_records_written_and_runs_the_rest(tmp_path: Path) -> None:
    log = tmp_path / "run.records.jsonl"
    first = evaluate("goal", n_obstacles=6, episodes=3, seed=10, records_file=log)
    assert len(log.read_text().splitlines()) == 1 + 3
    resumed = evaluate("goal", n_obstacles=6, episodes=6, seed=10, records_file=log, resume=True)
    fresh = evaluate("goal", n_obstacles=6, episodes=6, seed=10)
    assert outcomes(resumed) == outcomes(fresh)
    # The first three were read back, not run again: their measured times are the first run's.
    assert [r.decision_ms for r in resumed.records[:3]] == [r.decision_ms for r in first.records]
    assert len(log.read_text().splitlines()) == 1 + 6
    with pytest.raises(ValueError, match="another run"):
        evaluate("goal", n_obstacles=3, episodes=6, seed=10, records_file=log, resume=True)
    other = evaluate("goal", n_obstacles=3, episodes=2, seed=10, records_file=log, resume=True, other_run="ignore")
    assert other.episodes == 2 and len(log.read_text().splitlines()) == 1 + 2  # afresh


def test_resuming_keeps_every_record_of_the_run_and_skips_a_line_cut_short(tmp_path: Path) -> None:
    log = tmp_path / "run.records.jsonl"
    evaluate("goal", n_obstacles=6, episodes=4, seed=0, records_file=log)
    with open(log, "a") as f:
        f.write('{"seed": 4, "outcome": "succ')  # killed while writing
    evaluate("goal", n_obstacles=6, episodes=2, seed=0, records_file=log, resume=True)
    seeds = [json.loads(line).get("seed") for line in log.read_text().splitlines()[1:]]
    assert seeds == [0, 1, 2, 3]  # the run's other seeds stay for a later, longer resume


def test_the_cli_resumes_beside_its_json(tmp_path: Path) -> None:
    out = tmp_path / "goal.json"
    argv = ["evaluate", "--policy", "goal", "--n-obstacles", "6", "--episodes", "4", "--quiet", "--json", str(out)]
    evaluate("goal", n_obstacles=6, episodes=2, seed=0, records_file=f"{out}.records.jsonl")
    main([*argv, "--resume"])
    document = json.loads(out.read_text())
    assert [r["seed"] for r in document["records"]] == [0, 1, 2, 3]
    assert not Path(f"{out}.records.jsonl").exists()  # the JSON holds them all
    main([*argv, "--resume"])  # nothing to resume from: a fresh run
    assert [r["seed"] for r in json.loads(out.read_text())["records"]] == [0, 1, 2, 3]
    # A file that also holds other seeds' records stays for a later run of those.
    evaluate("goal", n_obstacles=6, episodes=6, seed=0, records_file=f"{out}.records.jsonl")
    main([*argv, "--resume"])
    assert len(Path(f"{out}.records.jsonl").read_text().splitlines()) == 1 + 6
    with pytest.raises(SystemExit, match="give --json too"):
        main(["evaluate", "--policy", "goal", "--episodes", "1", "--quiet", "--resume"])
    with pytest.raises(SystemExit, match="seed must be an integer >= 0"):
        main(["evaluate", "--policy", "goal", "--episodes", "1", "--quiet", "--seed", "-1"])
    with pytest.raises(SystemExit, match="backend='ray'"):
        main([*argv, "--address", "127.0.0.1:1"])


def test_a_missing_ray_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    from dovs_gym import ray_backend

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now fails as it does where Ray is not installed
    with pytest.raises(SystemExit, match=r"pip install -c constraints.txt -e '.\[ray\]'"):
        ray_backend.init_ray()
    with pytest.raises(SystemExit, match="needs Ray"):  # before any episode, or its progress bar, starts
        evaluate("goal", episodes=1, backend="ray")


def test_a_resumed_run_on_an_edited_scene_file_is_another_run(tmp_path: Path) -> None:
    scene = tmp_path / "scene.yml"
    scene.write_text("goal: [6, 0]\nobstacles:\n  - {shape: {circle: 0.3}, position: [3, 0], motion: {type: static}}\n")
    log = tmp_path / "scene.records.jsonl"
    first = evaluate("goal", scenario=str(scene), episodes=1, seed=0, records_file=log)
    assert first.scene is not None and first.to_dict()["scene"] == first.scene
    assert evaluate("goal", scenario=str(scene), episodes=1, seed=0).scene == first.scene
    scene.write_text(scene.read_text().replace("[3, 0]", "[3, 2]"))
    with pytest.raises(ValueError, match="another run"):
        evaluate("goal", scenario=str(scene), episodes=1, seed=0, records_file=log, resume=True)
    assert evaluate("goal", n_obstacles=3, episodes=1, seed=0).scene is None  # a family: its arguments say it all


def test_a_policy_object_does_not_resume(tmp_path: Path) -> None:
    from planners import GoalSeeker

    env = gym.make(dovs_gym.ENV_ID, n_obstacles=3)
    log = tmp_path / "run.records.jsonl"
    evaluate(GoalSeeker.from_env(env), n_obstacles=3, episodes=2, seed=0, records_file=log)
    with pytest.raises(ValueError, match="a policy object's records cannot show"):
        evaluate(GoalSeeker.from_env(env, heading_gain=0.3), n_obstacles=3, episodes=2, records_file=log, resume=True)


def test_a_benchmark_cell_keeps_a_log_that_holds_other_seeds(tmp_path: Path) -> None:
    from dovs_gym.benchmark import SUITE, run_suite

    entry = next(e for e in SUITE if e.name == "head_on")
    log = tmp_path / "goal__head_on.records.jsonl"
    kwargs = {"scenario": entry.scenario, "n_obstacles": entry.n_obstacles, "env_kwargs": entry.env_kwargs}
    evaluate("goal", episodes=4, seed=0, records_file=log, **kwargs)  # a longer run of the cell, cut short
    run_suite(["goal"], tmp_path, episodes=2, seed=0, jobs=1, progress=False, entries=["head_on"])
    assert json.loads((tmp_path / "goal__head_on.json").read_text())["episodes"] == 2
    assert RecordLog.seeds(log) == {0, 1, 2, 3}  # kept for the longer run
    run_suite(["goal"], tmp_path, episodes=4, seed=0, jobs=1, progress=False, entries=["head_on"])
    assert not log.exists()  # the JSON holds them all


def test_a_failed_write_leaves_no_temporary_file(tmp_path: Path) -> None:
    from dovs_gym.evaluation import write_atomically

    def failing(f: Any) -> None:
        f.write("half")
        raise TypeError("not JSON")

    with pytest.raises(TypeError):
        write_atomically(tmp_path / "out.json", failing)
    assert list(tmp_path.iterdir()) == []
