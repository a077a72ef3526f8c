"""torch's threads in training: one while rollouts are collected, more for the updates (`train.callbacks`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback

import dovs_gym
from train.callbacks import UpdateThreads, available_cores, torch_threads


class _StepThreads(BaseCallback):
    """Records torch's threads at every env step."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: set[int] = set()

    def _on_step(self) -> bool:
        self.seen.add(torch.get_num_threads())
        return True


def _threads_seen(model: Any, timesteps: int) -> tuple[list[int], set[int], int]:
    """Return torch's threads at each of the model's updates, at its env steps and after it learned, behind
    ``UpdateThreads(collect=1, update=3)`` (5 threads before)."""
    during_update: list[int] = []
    train = model.train

    def recorded_train(*args: Any, **kwargs: Any) -> None:
        during_update.append(torch.get_num_threads())
        train(*args, **kwargs)

    model.train = recorded_train
    steps = _StepThreads()
    with torch_threads(5):
        model.learn(timesteps, callback=[UpdateThreads(collect=1, update=3), steps])
        after = torch.get_num_threads()
    return during_update, steps.seen, after


def test_updates_run_on_more_threads_than_rollouts() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=2)
    model = PPO("MultiInputPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    assert _threads_seen(model, 96) == ([3, 3, 3], {1}, 1)


def test_off_policy_gradient_steps_run_on_the_update_threads() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=2)
    model = SAC("MultiInputPolicy", env, learning_starts=8, train_freq=8, batch_size=8, seed=0, device="cpu")
    during_update, at_steps, after = _threads_seen(model, 32)
    assert during_update and set(during_update) == {3}
    assert (at_steps, after) == ({1}, 1)


def test_update_threads_default_to_every_core_and_reject_zero() -> None:
    assert UpdateThreads().update == available_cores()
    with pytest.raises(ValueError, match="collect"):
        UpdateThreads(collect=0)
    with pytest.raises(ValueError, match="update"):
        UpdateThreads(update=0)


def test_torch_threads_gives_back_the_number_it_had() -> None:
    before = torch.get_num_threads()
    with pytest.raises(RuntimeError), torch_threads(before + 1):
        assert torch.get_num_threads() == before + 1
        raise RuntimeError
    assert torch.get_num_threads() == before


def test_a_resumed_evaluation_drops_the_rows_past_its_checkpoint(tmp_path: Path) -> None:
    from train.callbacks import EVALUATION_FIELDS, HarnessEvalCallback
    from train.observations import make_observation

    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    csv_path = tmp_path / "evaluations.csv"
    rows = [[steps, 1.0, 0.0, 0.0, 15.0] for steps in (128, 256, 384)]
    csv_path.write_text("\n".join(",".join(map(str, row)) for row in [list(EVALUATION_FIELDS), *rows]) + "\n")
    callback = HarnessEvalCallback(make_observation("raw", env.unwrapped.robot), {}, 128, 1, 0, csv_path)  # type: ignore[attr-defined]
    callback.num_timesteps = 256  # the checkpoint's: the evaluation at 384 came after it
    callback._drop_later_rows()
    assert [line.split(",")[0] for line in csv_path.read_text().splitlines()] == ["timesteps", "128", "256"]
    callback._on_training_end()  # a resume with no steps left: the row at 256 stands for the model, not scored again
    assert len(csv_path.read_text().splitlines()) == 3
