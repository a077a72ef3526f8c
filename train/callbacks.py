"""The evaluation callback: the harness's success, collision and timeout rates during training, to TensorBoard."""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from dovs_gym.evaluation import evaluate
from train.agent import Agent

__all__ = ["EVALUATION_FIELDS", "HarnessEvalCallback"]

EVALUATION_FIELDS = ("timesteps", "success_rate", "collision_rate", "timeout_rate", "time_to_goal")
"""The columns of ``evaluations.csv``."""


class HarnessEvalCallback(BaseCallback):
    """Every ``every`` env steps, scores the current policy with `dovs_gym.evaluation.evaluate`.

    The same episodes (seeds ``seed .. seed + episodes - 1``) each time, so the curve shows the policy, not the
    draw. Logs ``eval/success_rate``, ``eval/collision_rate``, ``eval/timeout_rate`` and ``eval/time_to_goal``
    and appends a row to ``csv_path`` (`EVALUATION_FIELDS`). Also scores the final policy at the end of training.

    Args:
        observation: the observation type the model learns from.
        env_kwargs: the env's arguments (scenario, n_obstacles, ...).
        every: env steps between evaluations [-].
        episodes: episodes per evaluation [-].
        seed: the first episode's seed.
        csv_path: the file of the evaluations' rows.
        shield: score the agent behind the DOVS shield with these options (None: none); the rows then have
            ``shield_rate`` too.
        frame_stack: the frames the model sees at once (`train.agent.Agent`).
    """

    def __init__(
        self,
        observation: Any,
        env_kwargs: Mapping[str, Any],
        every: int,
        episodes: int,
        seed: int,
        csv_path: str | Path,
        shield: Mapping[str, Any] | None = None,
        frame_stack: int = 1,
    ) -> None:
        super().__init__()
        self.observation = observation
        self.env_kwargs = dict(env_kwargs)
        self.every = every
        self.episodes = episodes
        self.seed = seed
        self.csv_path = Path(csv_path)
        self.shield = None if shield is None else dict(shield)
        self.frame_stack = frame_stack
        self.fields = EVALUATION_FIELDS + (() if shield is None else ("shield_rate",))
        self._next = 0
        self._last = -1

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.every + 1) * self.every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.every
            self.run()
        return True

    def _on_training_end(self) -> None:
        if self.num_timesteps != self._last:
            self.run()

    def run(self) -> dict[str, float]:
        """Score the current policy now; return the metrics."""
        agent = Agent(self.model, self.observation, self.model.get_vec_normalize_env(), self.frame_stack)
        kwargs = {key: value for key, value in self.env_kwargs.items() if key not in ("scenario", "n_obstacles")}
        result = evaluate(
            agent,
            scenario=self.env_kwargs.get("scenario", "crossing"),
            n_obstacles=self.env_kwargs.get("n_obstacles"),
            episodes=self.episodes,
            seed=self.seed,
            env_kwargs=kwargs,
            shield=self.shield,
        )
        metrics = result.metrics
        for name in self.fields[1:]:
            self.logger.record(f"eval/{name}", metrics[name])
        self.logger.dump(self.num_timesteps)
        new = not self.csv_path.exists()
        with open(self.csv_path, "a", newline="") as f:
            writer = csv.writer(f)
            if new:
                writer.writerow(self.fields)
            writer.writerow([self.num_timesteps, *(metrics[name] for name in self.fields[1:])])
        self._last = self.num_timesteps
        if self.verbose:
            print(f"eval at {self.num_timesteps}: {metrics['success_rate']:.0%} success")
        return metrics
