"""Learning curves from evaluations.csv: one run's, and several runs' side by side."""

from __future__ import annotations

from pathlib import Path

import pytest

from train.curves import plot_learning_curves, read_evaluations


def test_several_runs_are_drawn_side_by_side(tmp_path: Path) -> None:
    runs = {}
    for name, rates in (("shielded", "1.0,0.0"), ("plain", "0.5,0.4")):
        path = tmp_path / f"{name}.csv"
        path.write_text(f"timesteps,success_rate,collision_rate\n1000,{rates}\n2000,{rates}\n")
        runs[name] = path
    plot_learning_curves(runs, tmp_path / "curves.png", "two runs")
    assert (tmp_path / "curves.png").stat().st_size > 10_000
    assert read_evaluations(runs["plain"])["collision_rate"] == [0.4, 0.4]
    (tmp_path / "empty.csv").write_text("timesteps,success_rate\n")
    with pytest.raises(ValueError, match="no evaluations"):
        plot_learning_curves({"empty": tmp_path / "empty.csv"}, tmp_path / "x.png")
