"""The time to the goal of an oracle that keeps to the start-goal line knowing every obstacle's future, beside a
planner's times on the same seeds: what waiting alone, done perfectly, achieves on crossing.

The oracle drives the time-optimal speed profile along the straight line from the start to the goal (0 <= v <=
v_max, |dv/dt| <= a_v, from rest), its disc never touching an obstacle moved at the obstacle's velocity. It is found
by dynamic programming over the reachable set of (position, speed) on an exact lattice: time steps dt of about
``STEP``, speed steps ``a_v dt`` (v_max among them) and positions in units of ``a_v dt^2 / 2``, on which every move
of constant acceleration -a_v, 0 or +a_v lands. Contact is checked at the lattice's times, on the line sampled every
centimetre. Crossing starts the robot at rest facing the goal, so the line needs no turn. A planner may beat the
oracle by leaving the line.

    python benchmarks/straight_line_oracle.py [--n-obstacles 12] [--episodes 200] \\
        [--results results/dovs__crossing-12.json]   (default: the DOVS planner's leaderboard run of that count)
"""

from __future__ import annotations

import argparse
import json
import math

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import dovs_gym
from dovs_gym.geometry import pad_polygons, point_polygon_distance
from dovs_gym.robot import DifferentialDriveRobot
from dovs_gym.scenarios import Scene

STEP = 0.05  # [s] the lattice's time step at most (shortened so that v_max is a whole number of speed steps)
SAMPLE = 0.01  # [m] the spacing of the line's contact samples


def oracle_time(scene: Scene, robot: DifferentialDriveRobot, goal_radius: float, limit: float = 50.0) -> float:
    """Return the least time [s] to within ``goal_radius`` of the goal along the start-goal line without contact,
    or NaN if none within ``limit`` [s]."""
    start, goal = np.asarray(scene.start[:2]), np.asarray(scene.goal)
    length = float(np.linalg.norm(goal - start))
    direction = (goal - start) / length
    speeds = math.ceil(robot.v_max / (robot.a_v * STEP)) + 1
    dt = robot.v_max / (robot.a_v * (speeds - 1))
    unit = 0.5 * robot.a_v * dt * dt  # [m] a move from speed step i to j advances (i + j) units
    cells = int((length - goal_radius) / unit) + 1  # the last cell is the goal's circle
    samples = start + np.arange(0.0, length - goal_radius + SAMPLE, SAMPLE)[:, None] * direction
    sample_of_cell = np.minimum(np.rint(np.arange(cells) * unit / SAMPLE).astype(int), len(samples) - 1)
    obstacles = scene.obstacles
    polygons = pad_polygons(
        [o.vertices + o.position for o in obstacles], max((len(o.vertices) for o in obstacles), default=1)
    )
    velocities = np.array([o.velocity for o in obstacles]).reshape(-1, 2)
    reached: NDArray[np.bool_] = np.zeros((speeds, cells), dtype=bool)
    reached[0, 0] = True
    for step in range(1, int(limit / dt) + 1):
        now = polygons + step * dt * velocities[:, None, :]
        touching = (point_polygon_distance(samples[:, None, :], now[None]) < robot.radius).any(axis=1)
        after = np.zeros_like(reached)
        for i in np.flatnonzero(reached.any(axis=1)):
            for j in (i - 1, i, i + 1):
                if not 0 <= j < speeds:
                    continue
                shift = i + j
                if shift and reached[i, cells - 1 - shift :].any():
                    return step * dt  # this move reaches the goal's circle
                after[j, shift:] |= reached[i, : cells - shift]
        reached = after & ~touching[sample_of_cell]
        if not reached.any():
            return math.nan
    return math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n-obstacles", type=int, default=12)
    parser.add_argument("--episodes", type=int, default=200, help="seeds 0, 1, ...")
    parser.add_argument(
        "--results", default=None, help="a harness JSON to compare (default: results/dovs__crossing-N.json)"
    )
    args = parser.parse_args()
    path = args.results or f"results/dovs__crossing-{args.n_obstacles}.json"
    with open(path) as f:
        run = json.load(f)
    # Its episodes must be these: crossing with as many obstacles, and any other env arguments it ran with.
    if run["scenario"] != "crossing" or run["n_obstacles"] != args.n_obstacles:
        raise SystemExit(
            f"{path} holds {run['scenario']}-{run['n_obstacles']} episodes, not crossing-{args.n_obstacles}'s"
        )
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=args.n_obstacles, **run.get("env_kwargs", {}))
    planner = {r["seed"]: r["time"] for r in run["records"] if r["outcome"] == "success"}
    oracle, theirs = [], []
    for seed in range(args.episodes):
        env.reset(seed=seed)
        scene = env.unwrapped.world.scene  # type: ignore[attr-defined]
        time = oracle_time(scene, env.unwrapped.robot, env.unwrapped.goal_radius)  # type: ignore[attr-defined]
        if seed in planner and math.isfinite(time):
            oracle.append(time)
            theirs.append(planner[seed])
    ours, other = np.array(oracle), np.array(theirs)
    # "either": the mean over seeds of the faster of the two.
    name = run["policy"]
    print(
        f"| crossing-{args.n_obstacles} seeds | oracle on the line [s] | {name} [s] | {name} faster on | either [s] |"
    )
    print("|---:|---:|---:|---:|---:|")
    print(
        f"| {len(ours)} | {ours.mean():.2f} | {other.mean():.2f} | {100 * np.mean(other < ours):.0f} % |"
        f" {np.minimum(ours, other).mean():.2f} |"
    )


if __name__ == "__main__":
    main()
