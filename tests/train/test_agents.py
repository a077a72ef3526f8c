"""Tests of the agents shipped in train/agents/: each loads from its own config and plays through the harness."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest

import dovs_gym
from dovs_gym.evaluation import evaluate
from train.agent import load_agent
from train.config import companion, read_config

AGENTS = sorted((Path(__file__).resolve().parents[2] / "train" / "agents").glob("*.zip"))


def test_the_project_ships_a_raw_and_a_dovs_agent() -> None:
    kinds = {read_config(path)["observation"]["type"] for path in AGENTS}
    assert {"raw", "dovs"} <= kinds


def test_a_saved_agent_takes_no_options() -> None:
    with pytest.raises(ValueError, match="takes no options"):
        evaluate(str(AGENTS[0]), episodes=1, policy_kwargs={"horizon": 3.0})


@pytest.mark.parametrize("path", AGENTS, ids=[path.stem for path in AGENTS])
def test_shipped_agent_has_its_config_and_curve_and_plays(path: Path) -> None:
    config = read_config(path)
    scenario, n_obstacles = config["env_kwargs"]["scenario"], config["env_kwargs"]["n_obstacles"]
    assert config["status"] in ("done", "interrupted", "checkpoint")
    assert config["trained_timesteps"] > 0 or config["pretrained"]  # RL steps, or an imitation alone
    assert path.with_suffix(".png").is_file() and path.with_suffix(".eval.json").is_file()
    assert companion(path, "vecnormalize.pkl").is_file() == bool(config["normalize"])
    env = gym.make(dovs_gym.ENV_ID, scenario=scenario, n_obstacles=n_obstacles)
    agent = load_agent(path, env)
    assert agent.model.num_timesteps == config["trained_timesteps"]
    # An agent trained behind the shield plays behind it.
    shield = {} if config.get("shield") else None
    result = evaluate(str(path), scenario=scenario, n_obstacles=n_obstacles, episodes=2, seed=0, shield=shield)
    assert result.metrics["success_rate"] + result.metrics["collision_rate"] + result.metrics["timeout_rate"] == 1.0


@pytest.mark.slow
def test_the_dovs_agent_reaches_85_percent_success_with_at_most_10_percent_collisions() -> None:
    path = Path(__file__).resolve().parents[2] / "train" / "agents" / "ppo_dovs.zip"
    metrics = evaluate(str(path), scenario="crossing", n_obstacles=6, episodes=100, seed=0, jobs=2).metrics
    assert metrics["success_rate"] >= 0.85 and metrics["collision_rate"] <= 0.10, metrics
