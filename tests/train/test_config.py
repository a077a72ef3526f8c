"""Tests of the hyperparameter files and of the config.yml companions of a model."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from train.config import (
    ALGOS,
    HYPERPARAMS_DIR,
    algorithm_kwargs,
    companion,
    load_hyperparams,
    read_config,
    write_config,
)


@pytest.mark.parametrize("algo", sorted(ALGOS))
@pytest.mark.parametrize("obs", ["raw", "dovs"])
def test_shipped_files_have_a_crossing_section_of_known_keys(algo: str, obs: str) -> None:
    key, section = load_hyperparams(algo, "crossing", obs)
    assert key == ("crossing" if obs == "raw" else "crossing-dovs")
    kwargs = algorithm_kwargs(section, action_dim=2)
    assert "n_envs" not in kwargs and "env_kwargs" not in kwargs
    assert (HYPERPARAMS_DIR / f"{algo}.yml").is_file()


def test_a_scenario_without_a_section_falls_back_to_default() -> None:
    key, _ = load_hyperparams("ppo", "head_on", "raw")
    assert key == "default"


def test_unknown_algorithm_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="unknown algorithm 'dqn'; known: ppo, sac, td3"):
        load_hyperparams("dqn", "crossing", "raw")


def test_unknown_hyperparameter_is_a_clear_error(tmp_path: Path) -> None:
    file = tmp_path / "ppo.yml"
    file.write_text("crossing:\n  n_steps: 64\n  learning_rat: 0.001\n")
    with pytest.raises(ValueError, match=r"unknown hyperparameters \['learning_rat'\] for ppo"):
        load_hyperparams("ppo", "crossing", "raw", file)


def test_schedules_and_activations_are_built() -> None:
    kwargs = algorithm_kwargs(
        {"learning_rate": "lin_1e-3", "clip_range": 0.2, "policy_kwargs": {"activation_fn": "relu"}}, 2
    )
    assert kwargs["learning_rate"](1.0) == pytest.approx(1e-3) and kwargs["learning_rate"](0.25) == pytest.approx(
        2.5e-4
    )
    assert kwargs["policy_kwargs"]["activation_fn"] is torch.nn.ReLU
    with pytest.raises(ValueError, match="lin_X"):
        algorithm_kwargs({"learning_rate": "exp_1e-3"}, 2)
    with pytest.raises(ValueError, match="activation_fn"):
        algorithm_kwargs({"policy_kwargs": {"activation_fn": "sigmoidish"}}, 2)


def test_companions_of_a_run_and_of_a_shipped_agent() -> None:
    assert companion("runs/a/model.zip", "config.yml") == Path("runs/a/config.yml")
    assert companion("train/agents/ppo_raw.zip", "config.yml") == Path("train/agents/ppo_raw.config.yml")
    assert companion("train/agents/ppo_raw.zip", "vecnormalize.pkl") == Path("train/agents/ppo_raw.vecnormalize.pkl")


def test_config_round_trips_and_a_missing_one_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no config beside the model"):
        read_config(tmp_path / "model.zip")
    shared = {"progress": 1.0}
    config = {"algo": "ppo", "env_id": "x", "env_kwargs": {"w": shared}, "observation": {"type": "raw"}, "h": shared}
    write_config(tmp_path / "config.yml", config)
    assert "&id" not in (tmp_path / "config.yml").read_text()  # shared values written out, no YAML aliases
    assert read_config(tmp_path / "model.zip") == config
    (tmp_path / "config.yml").write_text("seed: 1\n")
    with pytest.raises(ValueError, match="not a training run's config"):
        read_config(tmp_path / "model.zip")
