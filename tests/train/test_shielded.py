"""Training behind the DOVS shield: the run's config and evaluations, and off-policy buffers of executed actions."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3.common.vec_env import DummyVecEnv

import dovs_gym
from planners.shield import ShieldWrapper
from train.__main__ import main
from train.agent import load_agent
from train.config import ShieldedSAC, algorithm
from train.curves import read_evaluations

SAC_TINY = """
crossing:
  n_envs: 1
  policy: MultiInputPolicy
  learning_starts: 50
  buffer_size: 500
  batch_size: 16
  train_freq: 8
  gradient_steps: 1
  policy_kwargs: {net_arch: [16, 16]}
"""


class Actions(gym.Wrapper[Any, Any, Any, Any]):
    """Records the actions sent to the env it wraps."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        self.sent: list[np.ndarray] = []

    def step(self, action: Any) -> Any:
        self.sent.append(np.array(action, dtype=np.float32))
        return self.env.step(action)


def test_off_policy_buffers_hold_the_executed_actions() -> None:
    executed = Actions(gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12))
    sampled = Actions(ShieldWrapper(executed, horizon=8.0))  # a long horizon: the random actions collide often
    model = ShieldedSAC("MultiInputPolicy", DummyVecEnv([lambda: sampled]), learning_starts=1000, seed=0, device="cpu")
    model.learn(total_timesteps=150)
    stored = model.replay_buffer.actions[:150, 0]
    # Stored as SB3 stores actions, scaled from the action space to [-1, 1] (here the same, but for rounding).
    np.testing.assert_array_equal(stored, model.policy.scale_action(np.stack(executed.sent)))
    assert np.any(np.stack(executed.sent) != np.stack(sampled.sent))  # the shield did replace some
    assert algorithm("sac", shielded=True) is ShieldedSAC and algorithm("sac").__name__ == "SAC"
    assert algorithm("ppo", shielded=True).__name__ == "PPO"  # on-policy: learns from its own actions


def test_cli_trains_behind_the_shield(tmp_path: Path) -> None:
    file = tmp_path / "sac.yml"
    file.write_text(SAC_TINY)
    out = tmp_path / "shielded"
    args = ["--algo", "sac", "--n-obstacles", "6", "--timesteps", "100", "--out", str(out), "--hyperparams", str(file)]
    main([*args, "--shield", "--shield-penalty", "0.2", "--eval-every", "100", "--eval-episodes", "1", "--no-progress"])
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["shield"]["penalty"] == 0.2 and config["shield"]["settings"]["kind"] == "dovs"
    assert "shield_rate" in read_evaluations(out / "evaluations.csv")
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    action, _ = load_agent(out / "model.zip", env).predict(env.reset(seed=0)[0])
    assert action.shape == (2,)
    with pytest.raises(SystemExit, match="--shield too"):
        main([*args, "--shield-penalty", "0.2", "--force"])


def test_the_monitor_counts_the_shields_penalty_as_the_learner_does() -> None:
    from train.observations import make_observation
    from train.run import make_venv

    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    observation = make_observation("raw", env.unwrapped.robot)  # type: ignore[attr-defined]
    shield = {"options": {}, "penalty": 1.0}
    venv = make_venv({"scenario": "crossing", "n_obstacles": 12}, observation, 1, 0, "dummy", shield)
    venv.reset()
    learned, interventions = 0.0, 0
    while True:  # full speed ahead: the shield turns it away from the crossers
        _, reward, done, infos = venv.step(np.array([[1.0, 0.0]], dtype=np.float32))
        learned += float(reward[0])
        interventions += infos[0]["shield"]["intervened"]
        if done[0]:
            break
    venv.close()
    assert interventions > 0
    assert infos[0]["episode"]["r"] == pytest.approx(learned, abs=1e-4)
