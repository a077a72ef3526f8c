"""Sweeps of training runs: the file, trials as normal runs, the table, resuming, and a real Ray Tune sweep."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from train.__main__ import main
from train.sweep import load_sweep, run_sweep

TINY = """
crossing:
  n_envs: 1
  n_steps: 64
  batch_size: 32
  n_epochs: 1
  policy_kwargs: {net_arch: [16]}
"""


def sweep_file(tmp_path: Path, timesteps: int, **grid: list[object]) -> Path:
    hyperparams = tmp_path / "ppo.yml"
    hyperparams.write_text(TINY)
    spec = {
        "name": "tiny",
        "out": str(tmp_path / "sweep"),
        "base": {"algo": "ppo", "n_obstacles": 3, "timesteps": timesteps, "hyperparams": str(hyperparams)}
        | {"eval_every": 0, "checkpoint_every": 0, "vec_env": "dummy"},
        "grid": grid,
        "validation": {"episodes": 2, "seed": 2_000_000},
    }
    path = tmp_path / "tiny.yml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def test_a_local_sweep_runs_normal_trials_and_resumes(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, 128, seed=[0, 1], learning_rate=[0.001, 0.0003])
    main(["sweep", "--config", str(path)])
    sweep = load_sweep(path)
    assert len(sweep.trials) == 4 and sweep.trials[1] == {**sweep.trials[0], "learning_rate": 0.0003}
    for index in range(4):
        folder = sweep.folder(index)
        assert (folder / "model.zip").is_file() and (folder / "tb").is_dir()
        config = yaml.safe_load((folder / "config.yml").read_text())
        assert config["status"] == "done" and config["seed"] == sweep.trials[index]["seed"]
        assert config["hyperparams"]["learning_rate"] == sweep.trials[index]["learning_rate"]
        assert json.loads((folder / "validation.json").read_text())["validation"] == {"episodes": 2, "seed": 2_000_000}
    table = (sweep.out / "trials.md").read_text()
    assert table.count("\n| 00") == 4 and "Groups" in table
    assert "| 0.001 | 2 |" in table and "| 0.0003 | 2 |" in table  # the groups pool the seeds
    validated = [(sweep.folder(i) / "validation.json").stat().st_mtime_ns for i in range(4)]
    run_sweep(sweep)  # read back: nothing trains or validates again
    assert [(sweep.folder(i) / "validation.json").stat().st_mtime_ns for i in range(4)] == validated


def test_a_sweep_continues_interrupted_trials_and_retrains_changed_ones(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, 128, seed=[0, 1])
    sweep = load_sweep(path)
    run_sweep(sweep)
    # Trial 0 as an interruption leaves it: saved as it stood, not validated.
    config_file = sweep.folder(0) / "config.yml"
    config = yaml.safe_load(config_file.read_text())
    config_file.write_text(yaml.safe_dump({**config, "status": "interrupted"}))
    (sweep.folder(0) / "validation.json").unlink()
    trained = (sweep.folder(0) / "model.zip").stat().st_mtime_ns
    run_sweep(sweep)
    assert yaml.safe_load(config_file.read_text())["status"] == "done"
    assert (sweep.folder(0) / "validation.json").is_file()
    assert (sweep.folder(0) / "model.zip").stat().st_mtime_ns != trained  # continued: saved again
    # The file changes trial 1's seed: its folder holds another trial, which trains afresh.
    changed = load_sweep(sweep_file(tmp_path, 128, seed=[0, 5]))
    run_sweep(changed)
    assert yaml.safe_load((changed.folder(1) / "config.yml").read_text())["seed"] == 5
    assert json.loads((changed.folder(1) / "validation.json").read_text())["trial"]["seed"] == 5
    # An edit of the hyperparameter file changes what every trial trains: each trains afresh.
    (tmp_path / "ppo.yml").write_text(TINY.replace("n_epochs: 1", "n_epochs: 2"))
    edited = load_sweep(sweep_file(tmp_path, 128, seed=[0, 5]))
    (tmp_path / "ppo.yml").write_text(TINY.replace("n_epochs: 1", "n_epochs: 2"))  # sweep_file wrote it anew
    run_sweep(edited)
    for index in range(2):
        assert yaml.safe_load((edited.folder(index) / "config.yml").read_text())["hyperparams"]["n_epochs"] == 2


def test_a_trial_from_a_trained_agent_trains_afresh_when_the_agents_file_changes(tmp_path: Path) -> None:
    (tmp_path / "agents").mkdir()
    agents = load_sweep(sweep_file(tmp_path / "agents", 64, seed=[0, 1]))
    run_sweep(agents)
    agent = tmp_path / "agent.zip"
    for name, suffix in (("model.zip", ".zip"), ("config.yml", ".config.yml")):
        shutil.copy(agents.folder(0) / name, agent.with_name(f"agent{suffix}"))
    path = sweep_file(tmp_path, 64, seed=[2])
    spec = yaml.safe_load(path.read_text())
    path.write_text(yaml.safe_dump({**spec, "base": {**spec["base"], "trained_agent": str(agent)}}))
    sweep = load_sweep(path)
    run_sweep(sweep)
    first = yaml.safe_load((sweep.folder(0) / "config.yml").read_text())["trained_agent"]["sha256"]
    shutil.copy(agents.folder(1) / "model.zip", agent)  # another agent by the same path
    run_sweep(sweep)
    second = yaml.safe_load((sweep.folder(0) / "config.yml").read_text())["trained_agent"]["sha256"]
    assert first != second
    assert yaml.safe_load((sweep.folder(0) / "trial.yml").read_text())["trained_agent_sha256"] == second


def test_a_trials_env_arguments_merge_into_the_base_and_the_file_at_every_depth(tmp_path: Path) -> None:
    hyperparams = tmp_path / "ppo.yml"
    hyperparams.write_text(TINY + "  env_kwargs: {reward_weights: {time: -0.3}, goal_distance: 6.0}\n")
    base = {"algo": "ppo", "hyperparams": str(hyperparams), "env_kwargs": {"obstacle_speed": [0.2, 0.4]}}
    spec = {"base": base, "grid": {"env_kwargs": [{"reward_weights": {"goal": 20.0}}]}}
    (tmp_path / "merge.yml").write_text(yaml.safe_dump(spec))
    (trial,) = load_sweep(tmp_path / "merge.yml").trials
    assert trial["env_kwargs"] == {"obstacle_speed": [0.2, 0.4], "reward_weights": {"goal": 20.0}}
    from train.sweep import _section

    assert _section(trial)["env_kwargs"] == {
        "reward_weights": {"time": -0.3, "goal": 20.0},
        "goal_distance": 6.0,
        "obstacle_speed": [0.2, 0.4],
    }


def test_a_bad_sweep_file_fails_before_any_trial(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match=r"grid\.seed must be a non-empty list"):
        main(["sweep", "--config", str(sweep_file(tmp_path, 64, seed=3))])  # type: ignore[arg-type]
    with pytest.raises(SystemExit, match=r"unknown keys \['learning_rat'\]"):
        main(["sweep", "--config", str(sweep_file(tmp_path, 64, learning_rat=[0.1]))])
    with pytest.raises(SystemExit, match="give --backend ray too"):
        main(["sweep", "--config", str(sweep_file(tmp_path, 64, seed=[0])), "--address", "127.0.0.1:1"])
    assert not (tmp_path / "sweep").exists()  # no trial ran


@pytest.mark.xdist_group("ray")
def test_a_sweep_runs_through_ray_tune(tmp_path: Path) -> None:
    pytest.importorskip("ray.tune")
    import ray

    from dovs_gym.ray_backend import OBJECT_STORE_BYTES, TEMP_DIR

    path = sweep_file(tmp_path, 2048, seed=[0, 1])
    ray.init(num_cpus=2, include_dashboard=False, object_store_memory=OBJECT_STORE_BYTES, _temp_dir=TEMP_DIR)
    try:
        results = run_sweep(load_sweep(path), backend="ray")
    finally:
        ray.shutdown()
    sweep = load_sweep(path)
    assert [r["trained_timesteps"] for r in results] == [2048.0, 2048.0]
    assert all(0.0 <= r["success_rate"] <= 1.0 for r in results)
    assert [p.name.startswith("tiny-") for p in (sweep.out / "tune").iterdir()] == [True]  # Tune's, for a rerun
    assert (sweep.out / "trials.md").read_text().count("\n| 00") == 2
