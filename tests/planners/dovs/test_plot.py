"""Tests of the DOVS pictures (`plot_dovs`) and of the ``plot-dovs`` and ``paper`` commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from dovs_gym.cli import _passing_order, main
from dovs_gym.rendering import Frame
from dovs_gym.robot import DifferentialDriveRobot
from planners.dovs.model import compute_dovs
from planners.dovs.planner import DOVSPlanner
from planners.dovs.plot import plot_dovs

pytest.importorskip("matplotlib")

ROBOT = DifferentialDriveRobot()
DT = 0.2  # [s]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def observation(with_obstacles: bool = True) -> dict[str, NDArray[np.float32]]:
    """Return an observation with a square crossing the robot's path ahead from the right and a static triangle,
    padded to 4 vertices and 3 slots (the last empty); or with every slot empty."""
    square = np.array([[2.2, -2.0], [2.8, -2.0], [2.8, -1.4], [2.2, -1.4]])
    triangle = np.array([[3.0, 2.0], [3.6, 2.0], [3.3, 2.5], [3.3, 2.5]])
    obstacles = np.zeros((3, 4, 2), np.float32)
    obstacle_velocities = np.zeros((3, 2), np.float32)
    mask = np.zeros(3, np.float32)
    if with_obstacles:
        obstacles[0], obstacles[1] = square, triangle
        obstacle_velocities[0] = (0.0, 0.5)
        mask[:2] = 1.0
    return {
        "velocity": np.array([0.3, 0.1], np.float32),
        "goal": np.array([6.0, 1.0], np.float32),
        "obstacles": obstacles,
        "obstacle_velocities": obstacle_velocities,
        "obstacle_mask": mask,
    }


def assert_picture(path: Path, min_colors: int = 50) -> None:
    """Assert that ``path`` is a PNG that matplotlib reads back, not blank: many distinct colours."""
    from matplotlib.image import imread

    assert path.read_bytes()[:8] == PNG_SIGNATURE
    pixels = imread(path)
    assert pixels.ndim == 3 and min(pixels.shape[:2]) > 200
    colors = np.unique((pixels[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colors) >= min_colors, f"{path.name}: only {len(colors)} colours"


def test_plot_dovs_draws_the_model_and_the_plan(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from matplotlib.figure import Figure

    obs = observation()
    planner = DOVSPlanner(ROBOT, DT)
    planner.predict(obs)
    plan = planner.last_plan
    assert plan is not None and plan.dovs is not None and plan.trajectory is not None
    assert plan.dovs.ray.size > 0  # the moving square forbids some velocities: there is a DOV to shade
    saved: list[Figure] = []
    save = Figure.savefig
    monkeypatch.setattr(
        Figure, "savefig", lambda figure, *args, **kwargs: (saved.append(figure), save(figure, *args, **kwargs))
    )
    plot_dovs(obs, ROBOT, plan.dovs, tmp_path / "plan.png", plan, title="with a plan", dt=DT)
    assert_picture(tmp_path / "plan.png")
    # The workspace shows the plan's own trajectory, from the robot to its end.
    (figure,) = saved
    lines = {line.get_label(): line for axes in figure.axes for line in axes.get_lines()}
    drawn = lines["optimised trajectory" if plan.optimized else "seed (not optimised)"]
    x, y, *_ = plan.trajectory.evaluate(np.array([0.0, plan.trajectory.total_duration]))
    np.testing.assert_allclose(np.column_stack(drawn.get_data())[[0, -1]], np.column_stack([x, y]), atol=1e-9)


def test_plot_dovs_draws_the_model_alone(tmp_path: Path) -> None:
    obs = observation()
    plot_dovs(obs, ROBOT, compute_dovs(obs, ROBOT, 5.0), tmp_path / "model.png")
    assert_picture(tmp_path / "model.png")


def test_plot_dovs_draws_an_empty_world(tmp_path: Path) -> None:
    obs = observation(with_obstacles=False)
    dovs = compute_dovs(obs, ROBOT, 5.0)
    assert dovs.ray.size == 0
    plot_dovs(obs, ROBOT, dovs, tmp_path / "empty.png", title="no obstacles")
    assert_picture(tmp_path / "empty.png", min_colors=20)


def frame(time: float, robot_xy: tuple[float, float], velocity: tuple[float, float]) -> Frame:
    """Return a frame with one square obstacle that starts centred at (2, -2) [m] and moves at ``velocity``."""
    square = np.array([[1.8, -2.2], [2.2, -2.2], [2.2, -1.8], [1.8, -1.8]]) + time * np.asarray(velocity)
    return Frame(
        time=time,
        robot_pose=(*robot_xy, 0.0),
        robot_radius=0.3,
        goal=(5.0, 0.0),
        goal_radius=0.2,
        obstacles=[square],
        obstacle_velocities=np.array([velocity], dtype=np.float64),
        path=np.zeros((0, 2)),
        bounds=(-1.0, 6.0, -3.0, 3.0),
        collision=False,
    )


@pytest.mark.parametrize(
    ("speed", "order", "t_obstacle"),
    [(0.2, "before", 10.0), (2.0, "after", 1.0)],  # the obstacle gets to (2, 0) at 2 / speed [s]
)
def test_passing_order_compares_when_each_reaches_the_crossing(speed: float, order: str, t_obstacle: float) -> None:
    # The robot drives along y = 0 at 0.5 m/s: it crosses the obstacle's line x = 2 at t = 4 s.
    frames = [frame(t, (0.5 * t, 0.0), (0.0, speed)) for t in np.arange(0.0, 8.01, 0.5)]
    (line,) = _passing_order(frames)
    assert line.startswith(f"passed {order} it")
    assert "at t = 4.0 s" in line and f"got there at t = {t_obstacle:.1f} s" in line


def test_passing_order_says_when_the_robot_never_crosses() -> None:
    frames = [frame(t, (0.2 * t, 0.0), (0.0, 0.5)) for t in np.arange(0.0, 4.01, 0.5)]  # stops short of x = 2
    assert _passing_order(frames) == ["the robot never crossed its path"]


def test_plot_dovs_command_writes_the_picture(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "dovs.png"
    main(["plot-dovs", "--scenario", "crossing", "--seed", "3", "--n-obstacles", "3", "--step", "2", "--out", str(out)])
    assert_picture(out)
    assert str(out) in capsys.readouterr().out


def test_plot_dovs_command_rejects_a_step_past_the_episode(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="before --step"):
        main(["plot-dovs", "--scenario", "crossing", "--step", "100000", "--out", str(tmp_path / "x.png")])


def test_paper_command_writes_both_figures_and_the_passing_order(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main(["paper", "--experiment", "2", "--out", str(tmp_path)])
    for name in ("experiment_2_trajectory.png", "experiment_2_velocities.png"):
        assert_picture(tmp_path / name)
    printed = capsys.readouterr().out
    assert "experiment 2 (paper_2): success" in printed
    for i in range(1, 6):
        assert f"  O{i}: passed " in printed


def test_plot_dovs_draws_the_arcs_of_tracked_turning_obstacles(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "turning.png"
    turning = '{"obstacle_motion": "unicycle", "turn_rate": [0.3, 0.52]}'
    arguments = ["--scenario", "crossing", "--n-obstacles", "3", "--env-kwargs", turning, "--seed", "1"]
    main(["plot-dovs", *arguments, "--step", "10", "--out", str(out)])
    assert out.stat().st_size > 10_000 and "wrote" in capsys.readouterr().out
    # The planner tracked the turn rates it drew: the plan holds them.
    import gymnasium as gym

    import dovs_gym

    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=3, obstacle_motion="unicycle")
    planner = DOVSPlanner.from_env(env)
    observation, _ = env.reset(seed=1)
    for _ in range(3):
        action, _ = planner.predict(observation)
        observation, *_ = env.step(action)
    planner.predict(observation)
    assert planner.last_plan is not None and np.any(planner.last_plan.turn_rates != 0.0)
