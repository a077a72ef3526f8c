"""Frame stacking (the ``frame_stack`` hyperparameter): an agent stacks its frames at test time exactly as SB3's
VecFrameStack did in training, and a stacked run trains, saves and reloads."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

import dovs_gym
from dovs_gym.evaluation import evaluate
from train.agent import Agent, load_agent
from train.observations import LearningObservation, make_observation
from train.run import RunSettings, train

GRID = {"horizon": 2.0, "n_v": 4, "n_w": 6}


class LastObservation(gym.Wrapper[Any, Any, Any, Any]):
    """Keeps the raw observation it last returned."""

    def reset(self, **kwargs: Any) -> Any:
        self.last, info = self.env.reset(**kwargs)
        return self.last, info

    def step(self, action: Any) -> Any:
        self.last, *rest = self.env.step(action)
        return (self.last, *rest)


def test_the_agent_stacks_frames_as_vec_frame_stack_does() -> None:
    raw = LastObservation(gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6, goal_distance=3.0))
    observation = make_observation("dovs", raw.unwrapped.robot, GRID)
    venv = VecFrameStack(DummyVecEnv([lambda: LearningObservation(raw, "dovs", GRID)]), 4)
    venv.seed(0)
    stacked = venv.reset()
    agent = Agent(model=None, observation=observation, frame_stack=4)  # type: ignore[arg-type]
    rng = np.random.default_rng(0)
    starts, episodes = np.array([True]), 0
    for _ in range(150):
        features = observation.observe(raw.last)[None]
        np.testing.assert_array_equal(agent._stacked(features, starts), stacked)
        stacked, _, starts, _ = venv.step(np.array([[1.0, rng.uniform(-0.3, 0.3)]], dtype=np.float32))
        episodes += int(starts[0])
    assert episodes >= 2  # the stacks restarted with new episodes, and still agree


def test_a_stacked_run_trains_reloads_and_evaluates(tmp_path: Path) -> None:
    hyperparams = tmp_path / "ppo.yml"
    section = {"n_envs": 2, "policy": "MlpPolicy", "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    section |= {"policy_kwargs": {"net_arch": [16]}, "observation_kwargs": GRID, "frame_stack": 3}
    hyperparams.write_text(yaml.safe_dump({"crossing-dovs": section}))
    settings = RunSettings(
        algo="ppo",
        out=tmp_path / "run",
        n_obstacles=3,
        timesteps=64,
        obs="dovs",
        vec_env="dummy",
        hyperparams=hyperparams,
        eval_every=64,
        eval_episodes=1,
        checkpoint_every=0,
        progress=False,
    )
    path = train(settings)
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=3)
    agent = load_agent(path, env)
    assert agent.frame_stack == 3 and agent.model.observation_space.shape == (3 * (4 * 6 + 4),)
    assert evaluate(agent, n_obstacles=3, episodes=1).episodes == 1
    raw = tmp_path / "raw.yml"
    raw.write_text(yaml.safe_dump({"crossing": {"n_envs": 1, "n_steps": 32, "batch_size": 32, "frame_stack": 2}}))
    with pytest.raises(ValueError, match="flat"):
        train(RunSettings(algo="ppo", out=tmp_path / "raw", timesteps=32, hyperparams=raw, progress=False))
