"""Tests of the agents shipped in train/agents/: each loads from its own config and plays through the harness."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import dovs_gym
from dovs_gym.evaluation import evaluate
from train.agent import load_agent
from train.config import companion, read_config

AGENTS = sorted((Path(__file__).resolve().parents[2] / "train" / "agents").glob("*.zip"))


def test_the_project_ships_a_raw_and_a_dovs_agent() -> None:
    kinds = {read_config(path)["observation"]["type"] for path in AGENTS}
    assert {"raw", "dovs"} <= kinds


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_plain_sb3_model_of_the_raw_observation_is_evaluated_without_a_config(tmp_path: Path, algo: str) -> None:
    from train.config import ALGOS

    env = gym.make(dovs_gym.ENV_ID, n_obstacles=3)
    options = {"n_steps": 64, "batch_size": 32} if algo == "ppo" else {"buffer_size": 100}
    model = ALGOS[algo]("MultiInputPolicy", env, seed=0, **options)
    model.save(tmp_path / "mine.zip")
    agent = load_agent(tmp_path / "mine.zip", env)  # the algorithm read from the saved policy
    assert type(agent.model) is ALGOS[algo]
    observation, _ = env.reset(seed=0)
    expected, _ = model.predict(observation, deterministic=True)
    assert np.array_equal(agent.predict(observation)[0], expected)
    result = evaluate(str(tmp_path / "mine.zip"), n_obstacles=3, episodes=1, seed=0)
    assert result.metrics["success_rate"] + result.metrics["collision_rate"] + result.metrics["timeout_rate"] == 1.0
    with pytest.raises(ValueError, match="raw observation"):  # another number of obstacle slots
        load_agent(tmp_path / "mine.zip", gym.make(dovs_gym.ENV_ID, n_obstacles=6))
    with pytest.raises(ValueError, match="does not load as a"):
        load_agent(tmp_path / "mine.zip", env, algo="td3")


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
    # It plays its shipped evaluation's first episodes again, step for step (one trained behind the shield behind
    # it, with the shield's defaults, as it was evaluated).
    shipped = json.loads(path.with_suffix(".eval.json").read_text())
    assert (shipped.get("shield") is not None) == bool(config.get("shield"))
    result = evaluate(
        str(path),
        scenario=shipped["scenario"],
        n_obstacles=shipped["n_obstacles"],
        episodes=2,
        seed=shipped["seed"],
        env_kwargs=shipped["env_kwargs"],
        shield=None if shipped.get("shield") is None else {},
    )
    played = [(record.outcome, record.steps) for record in result.records]
    assert played == [(record["outcome"], record["steps"]) for record in shipped["records"][:2]]


@pytest.mark.slow
def test_the_dovs_agent_reaches_85_percent_success_with_at_most_10_percent_collisions() -> None:
    path = Path(__file__).resolve().parents[2] / "train" / "agents" / "ppo_dovs.zip"
    metrics = evaluate(str(path), scenario="crossing", n_obstacles=6, episodes=100, seed=0, jobs=2).metrics
    assert metrics["success_rate"] >= 0.85 and metrics["collision_rate"] <= 0.10, metrics
