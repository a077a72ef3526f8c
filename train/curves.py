"""The learning curve: the harness's success (and collision) rate against env steps, from ``evaluations.csv``; and
an imitation's, the learner's success and time to the goal over its DAgger rounds."""

from __future__ import annotations

import csv
from pathlib import Path

__all__ = ["plot_imitation_curve", "plot_learning_curve", "plot_learning_curves", "read_evaluations"]


def read_evaluations(csv_path: str | Path) -> dict[str, list[float]]:
    """Return the columns of an ``evaluations.csv`` written by `train.callbacks.HarnessEvalCallback`."""
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{csv_path} holds no evaluations")
    return {key: [float(row[key]) for row in rows] for key in rows[0]}


def plot_learning_curve(csv_path: str | Path, png_path: str | Path, title: str = "") -> None:
    """Draw success and collision rates against env steps into a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = read_evaluations(csv_path)
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=100)
    steps = columns["timesteps"]
    ax.plot(steps, columns["success_rate"], marker=".", label="success")
    ax.plot(steps, columns["collision_rate"], marker=".", label="collision", alpha=0.7)
    ax.plot(steps, columns["timeout_rate"], marker=".", label="timeout", alpha=0.5)
    ax.set_xlabel("env steps")
    ax.set_ylabel("rate (harness episodes)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="center right")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(png_path)
    plt.close(fig)


def plot_learning_curves(runs: dict[str, str | Path], png_path: str | Path, title: str = "") -> None:
    """Draw several runs' success and collision rates against env steps side by side, one colour per run (the
    label of each, its ``evaluations.csv``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (success, collision) = plt.subplots(1, 2, figsize=(9.0, 3.4), dpi=100, sharex=True)
    for label, csv_path in runs.items():
        columns = read_evaluations(csv_path)
        success.plot(columns["timesteps"], columns["success_rate"], marker=".", label=label)
        collision.plot(columns["timesteps"], columns["collision_rate"], marker=".", label=label)
    for ax, name in ((success, "success"), (collision, "collision")):
        ax.set_xlabel("env steps")
        ax.set_ylabel(f"{name} rate (harness episodes)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    success.legend(loc="lower right", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(png_path)
    plt.close(fig)


def plot_imitation_curve(rounds: list[dict[str, float]], png_path: str | Path, title: str = "") -> None:
    """Draw the learner's success rate and time to the goal [s] in the episodes it drove in each DAgger round
    (`train.imitation.imitate`'s ``dagger``), against the round, into a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (success, time) = plt.subplots(1, 2, figsize=(9.0, 3.4), dpi=100, sharex=True)
    index = list(range(1, len(rounds) + 1))
    success.plot(index, [r["learner_success_rate"] for r in rounds], marker=".")
    time.plot(index, [r["learner_time_to_goal"] for r in rounds], marker=".")
    success.set_ylabel("success rate (the round's episodes)")
    success.set_ylim(-0.02, 1.02)
    time.set_ylabel("time to goal [s]")
    for ax in (success, time):
        ax.set_xlabel("DAgger round (the learner drives, the teacher labels)")
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(png_path)
    plt.close(fig)
