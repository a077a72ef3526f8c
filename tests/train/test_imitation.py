"""Behaviour cloning before RL (the ``pretrain`` hyperparameter): the policy learns the teacher's actions."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import dovs_gym
from train.agent import load_agent
from train.imitation import _drive, demonstrate, pretrain_settings
from train.observations import make_observation
from train.run import RunSettings, train

GRID = {"horizon": 2.0, "n_v": 4, "n_w": 6}
ENV = {"scenario": "crossing", "n_obstacles": 3, "goal_distance": 3.0}


def run(tmp_path: Path, algo: str, section: dict[str, object], **kwargs: object) -> Path:
    hyperparams = tmp_path / f"{algo}.yml"
    hyperparams.write_text(yaml.safe_dump({"crossing-dovs": {"policy": "MlpPolicy", **section}}))
    settings = RunSettings(
        algo=algo,
        out=tmp_path / algo,
        n_obstacles=3,
        timesteps=kwargs.pop("timesteps", 32),  # type: ignore[arg-type]
        n_envs=1,
        obs="dovs",
        vec_env="dummy",
        hyperparams=hyperparams,
        eval_every=0,
        checkpoint_every=0,
        progress=False,
        **kwargs,  # type: ignore[arg-type]
    )
    return train(settings)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_cloned_policy_drives_as_the_teacher(tmp_path: Path, algo: str) -> None:
    cloning = {"policy": "dovs", "episodes": 3, "epochs": 200, "seed": 7, "batch_size": 64}
    section = {"policy_kwargs": {"net_arch": [32]}, "observation_kwargs": GRID, "env_kwargs": {"goal_distance": 3.0}}
    section |= {"n_steps": 32, "batch_size": 32, "n_epochs": 1} if algo == "ppo" else {"learning_starts": 1000}
    path = run(tmp_path, algo, {**section, "pretrain": cloning}, timesteps=32 if algo == "ppo" else 1)
    config = yaml.safe_load(path.with_name("config.yml").read_text())
    assert config["pretrained"]["teacher_success_rate"] == 1.0  # the DOVS planner among 3 obstacles, 3 m away
    env = gym.make(dovs_gym.ENV_ID, **ENV)
    observation = make_observation("dovs", env.unwrapped.robot, GRID)
    shown = demonstrate(ENV, observation, pretrain_settings(cloning), 0.99)
    agent = load_agent(path, env)
    actions, _ = agent.model.predict(shown.observations, deterministic=True)
    # The cloned agent does what the teacher did (the RL steps after it moved it a little at most).
    assert np.mean(np.abs(actions - shown.actions)) < 0.15
    if algo == "ppo":
        assert config["pretrained"]["value_loss"] < np.var(shown.returns)
        # A resumed run's RL goes on from the imitation it began with, whose report stays in its config.
        run(tmp_path, algo, {**section, "pretrain": cloning}, timesteps=64, resume=True)
        resumed = yaml.safe_load(path.with_name("config.yml").read_text())
        assert resumed["trained_timesteps"] == 64 and resumed["pretrained"] == config["pretrained"]


def test_pretrain_is_checked(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown keys"):
        pretrain_settings({"teacher": "dovs"})
    with pytest.raises(ValueError, match="dagger_rounds"):
        pretrain_settings({"dagger_rounds": -1})
    for bad in ({"episodes": True}, {"seed": -5}, {"learning_rate": "fast"}, {"learning_rate": 0.0}, {"policy": 3}):
        with pytest.raises(ValueError, match=rf"pretrain\.{next(iter(bad))} must be"):
            pretrain_settings(bad)
    with pytest.raises(ValueError, match="normalize: false"):
        run(tmp_path, "ppo", {"normalize": True, "pretrain": {}})


def test_dagger_rounds_label_the_learners_own_states(tmp_path: Path) -> None:
    cloning = {"policy": "dovs", "episodes": 2, "epochs": 50, "seed": 7, "batch_size": 64}
    cloning |= {"dagger_rounds": 2, "dagger_episodes": 2, "dagger_epochs": 20}
    section = {"policy_kwargs": {"net_arch": [32]}, "observation_kwargs": GRID, "env_kwargs": {"goal_distance": 3.0}}
    section |= {"n_steps": 32, "batch_size": 32, "n_epochs": 1}
    path = run(tmp_path, "ppo", {**section, "pretrain": cloning}, timesteps=0)  # the imitation alone
    config = yaml.safe_load(path.with_name("config.yml").read_text())
    assert config["trained_timesteps"] == 0
    rounds = config["pretrained"]["dagger"]
    assert len(rounds) == 2
    env = gym.make(dovs_gym.ENV_ID, **ENV)
    observation = make_observation("dovs", env.unwrapped.robot, GRID)
    shown = demonstrate(ENV, observation, pretrain_settings(cloning), 0.99)
    # Each round adds the labels of the episodes the learner drove (the teacher's 2 episodes first).
    assert len(shown.actions) < rounds[0]["labels"] < rounds[1]["labels"]
    assert all(set(r) == {"learner_success_rate", "learner_time_to_goal", "labels", "action_loss"} for r in rounds)
    assert path.with_name("learning_curve.png").is_file()  # the rounds' curve, without RL's evaluations
    actions, _ = load_agent(path, env).model.predict(shown.observations, deterministic=True)
    assert np.mean(np.abs(actions - shown.actions)) < 0.15


def test_a_dagger_round_labels_the_states_the_learner_drives_to() -> None:
    env = gym.make(dovs_gym.ENV_ID, **ENV)
    robot = env.unwrapped.robot
    observation = make_observation("dovs", robot, GRID)
    stand = robot.command_to_action(0.0, 0.0)

    class Standing:
        """A learner that never moves."""

        def predict(self, observation: object, deterministic: bool = True) -> tuple[np.ndarray, None]:
            return stand, None

    labelled, times = _drive(ENV, observation, "dovs", range(7, 8), 0.99, None, 1, learner=Standing())  # type: ignore[arg-type]
    assert times == [] and labelled.successes == 0  # the learner drove, and never reached the goal
    assert np.all(labelled.observations[:, -2] == 0.0)  # every labelled state is one where the robot stands
    assert np.all(labelled.actions[:, 0] > stand[0])  # ... and the teacher, at each, drives off


def test_no_steps_without_imitation(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="timesteps"):
        run(tmp_path, "ppo", {"n_steps": 32}, timesteps=0)


def test_a_stacked_imitation_sees_its_frames_as_vec_frame_stack_stacks_them(tmp_path: Path) -> None:
    env = gym.make(dovs_gym.ENV_ID, **ENV)
    observation = make_observation("dovs", env.unwrapped.robot, GRID)
    cloning = pretrain_settings({"policy": "dovs", "episodes": 2, "seed": 7})
    stacked = demonstrate(ENV, observation, cloning, 0.99, frame_stack=3).observations
    expected = []
    for seed in (7, 8):  # each episode's stack starts from zeros
        frames = demonstrate(ENV, observation, {**cloning, "seed": seed, "episodes": 1}, 0.99).observations
        padded = np.concatenate([np.zeros((2, frames.shape[1]), frames.dtype), frames])
        expected.append(np.concatenate([padded[:-2], padded[1:-1], padded[2:]], axis=1))
    np.testing.assert_array_equal(stacked, np.concatenate(expected))
    dagger = {"policy": "dovs", "episodes": 1, "epochs": 5, "seed": 7, "dagger_rounds": 1, "dagger_episodes": 1}
    section = {"policy_kwargs": {"net_arch": [16]}, "observation_kwargs": GRID, "env_kwargs": {"goal_distance": 3.0}}
    section |= {"n_steps": 32, "batch_size": 32, "n_epochs": 1, "frame_stack": 3, "pretrain": dagger}
    path = run(tmp_path, "ppo", section, timesteps=0)
    agent = load_agent(path, env)
    assert agent.frame_stack == 3
    config = yaml.safe_load(path.with_name("config.yml").read_text())
    first = len(demonstrate(ENV, observation, {**cloning, "episodes": 1}, 0.99).observations)  # the teacher's, seed 7
    assert config["pretrained"]["dagger"][0]["labels"] > first  # ... and the learner's episode, labelled
