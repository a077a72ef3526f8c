"""The training callbacks: the harness's success, collision and timeout rates during training, to TensorBoard, and
torch's threads for the updates."""

from __future__ import annotations

import csv
import os
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import BaseCallback

from dovs_gym.evaluation import evaluate, write_atomically
from train.agent import Agent

__all__ = ["EVALUATION_FIELDS", "HarnessEvalCallback", "UpdateThreads", "available_cores", "torch_threads"]

EVALUATION_FIELDS = ("timesteps", "success_rate", "collision_rate", "timeout_rate", "time_to_goal")
"""The columns of ``evaluations.csv``."""


class HarnessEvalCallback(BaseCallback):
    """Every ``every`` env steps, scores the current policy with `dovs_gym.evaluation.evaluate`.

    The same episodes (seeds ``seed .. seed + episodes - 1``) each time, so the curve shows the policy, not the
    draw. Logs ``eval/success_rate``, ``eval/collision_rate``, ``eval/timeout_rate`` and ``eval/time_to_goal``
    and appends a row to ``csv_path`` (`EVALUATION_FIELDS`). Also scores the final policy at the end of training (not
    after an interrupt: Ctrl-C stops the run at once).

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
        self._drop_later_rows()

    def _drop_later_rows(self) -> None:
        """Drop the csv's rows of steps past the model's: a run resumed from a checkpoint older than its last
        evaluation (after a crash) trains those steps again, and evaluates them anew. A row of the model's own step
        count stands for it (a resume with no steps left to train does not score it again)."""
        if not self.csv_path.is_file():
            return
        with open(self.csv_path, newline="") as f:
            header, *rows = list(csv.reader(f))
        kept = [row for row in rows if int(row[0]) <= self.num_timesteps]
        if kept and int(kept[-1][0]) == self.num_timesteps:
            self._last = self.num_timesteps
        if len(kept) < len(rows):
            write_atomically(self.csv_path, lambda f: csv.writer(f).writerows([header, *kept]))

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


def available_cores() -> int:
    """Return the number of CPU cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@contextmanager
def torch_threads(threads: int) -> Iterator[None]:
    """Run the block with torch on ``threads`` threads, and give back the number it had."""
    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)


class UpdateThreads(BaseCallback):
    """Runs torch on ``collect`` threads while the algorithm collects its rollouts and on ``update`` while it updates.

    While a rollout is collected the envs need the cores (the workers of a subprocess vector env, or the one
    process), and the networks' inference on a batch of a few observations gains nothing from more threads; while
    the algorithm updates, the envs wait, so its gradient steps can have every core. PPO's update on the DOVS grid
    takes 0.61-0.80 s with 2 threads against 0.86-1.01 s with 1 (one 2,048-step update of
    `benchmarks/training.py`'s PPO, timed alone, 2 cores). The threads are ``collect`` again when training ends.

    Args:
        collect: torch's threads while rollouts are collected [-].
        update: torch's threads while the algorithm updates [-]; None: every core this process may use.
    """

    def __init__(self, collect: int = 1, update: int | None = None) -> None:
        super().__init__()
        self.collect = collect
        self.update = available_cores() if update is None else update
        for name in ("collect", "update"):
            if getattr(self, name) < 1:
                raise ValueError(f"UpdateThreads.{name} must be >= 1, got {getattr(self, name)}")

    def _on_rollout_start(self) -> None:
        torch.set_num_threads(self.collect)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        torch.set_num_threads(self.update)

    def _on_training_end(self) -> None:
        torch.set_num_threads(self.collect)
