"""The DOVS planner among a crowd that does not see the robot: how well it estimates the humans' preferred
velocities, and how often it would succeed if it knew their future.

On `circle_crossing` (CrowdNav's protocol: 5 ORCA humans, ``robot="crowdnav"``), each episode is driven twice:

1. by the planner as it is. At every decision, the tracker's estimate of each reactive human's preferred velocity
   (`planners.tracking.Estimates.preferred_velocities`, as `DOVSPlanner.plan` computes it) is set beside the true
   one, the env's crowd's (toward its goal at its preferred speed, `dovs_gym.crowd.CrowdDriver`): where the human
   walks free (its velocity within 5 cm/s of its preferred one), and where ORCA holds it off its way (a step that
   many preferred velocities give alike, so the estimate is a guess among them);
2. by the planner given, as every human's predicted path, its true future (the probe world of
   `benchmarks/oracle.py`: the humans move as they would whatever the robot does). Its success shows what a better
   prediction of the crowd could add; it is not a bound (the DOVS still takes the humans on lines, the margins that
   the tracker's velocity errors set are still kept, and seeds are saved and lost alike as the plans change).

It prints both runs' success and collisions, the seeds whose outcome differs between them, and the estimates'
errors (of the humans the tracker takes as reactive).

    python benchmarks/crowd_prediction.py [--episodes 100] [--seed 63000]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import dovs_gym
from benchmarks.oracle import Futures, futures
from dovs_gym.geometry import rotate
from planners import DOVSPlanner
from planners.base import checked
from planners.dovs.planner import Memory
from planners.rollout import ObstacleSet, PredictedPaths
from planners.tracking import Estimates, tracked

FloatArray = NDArray[np.float64]

HELD = 0.05
"""[m/s] a human whose velocity differs from its preferred one by more than this is held off its way by ORCA."""


class KnowingPlanner(DOVSPlanner):
    """The DOVS planner with every human's true future as its predicted path (its prediction hook overridden):
    ``future`` is the episode's, ``period`` the decision's and ``pose`` the robot's (x, y, theta) then."""

    future: Futures | None = None
    period: int = 0
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def _predicted_paths(
        self, observation: dict[str, FloatArray], obstacles: ObstacleSet, estimates: Estimates
    ) -> PredictedPaths:
        assert self.future is not None
        times = PredictedPaths.sample_times(self.dt, self.horizon)
        last = len(self.future.positions) - 1
        ahead = self.future.positions[np.minimum(self.period + np.arange(len(times)), last)]  # (S, M, 2), world
        world = _in_world(obstacles.centres, self.pose)
        agent = _nearest(world, ahead[0])
        displacements = rotate((ahead[:, agent] - ahead[0, agent]).transpose(1, 0, 2), -self.pose[2])
        on_path = np.hypot(*(world - ahead[0, agent]).T) < 1e-3
        assert on_path.all(), "an obstacle in view is no human of the probe world"
        return PredictedPaths(displacements, self.dt, on_path)


def _in_world(points: FloatArray, pose: tuple[float, float, float]) -> FloatArray:
    """Return robot-frame points (N, 2) [m] in the world frame, the robot at ``pose`` (x, y, theta)."""
    return rotate(points, pose[2]) + np.array(pose[:2])


def _nearest(points: FloatArray, agents: FloatArray) -> NDArray[np.intp]:
    """Return the index of the agent nearest each point."""
    return np.argmin(np.linalg.norm(points[:, None, :] - agents[None, :, :], axis=-1), axis=1)


def estimate_errors(
    env: gym.Env, memory: Memory, observation: dict[str, FloatArray], planner: DOVSPlanner
) -> list[tuple[float, bool]]:
    """Return (error [m/s], held) of each reactive human's estimated preferred velocity this decision."""
    world = env.unwrapped.world  # type: ignore[attr-defined]
    _, _, estimates = tracked(memory.tracker, checked(observation), memory.last, planner.robot)  # as `plan` does
    crowd = world.drivers[0]
    to_goal = crowd.current_goals - crowd.positions
    distance = np.hypot(*to_goal.T)
    speed = np.minimum(crowd.preferred_speeds, distance / planner.dt)
    truth = to_goal * (speed / np.maximum(distance, 1e-12))[:, None]
    pose = tuple(float(c) for c in world.state[:3])
    real = np.flatnonzero((observation["obstacle_mask"] > 0.5) & estimates.reactive)
    polygons = np.asarray(observation["obstacles"], dtype=np.float64)[real]
    centres = _in_world(0.5 * (polygons.min(axis=1) + polygons.max(axis=1)), pose)  # type: ignore[arg-type]
    agent = _nearest(centres, crowd.positions)
    found = rotate(estimates.preferred_velocities[real], pose[2])
    held = np.hypot(*(crowd.velocities[agent] - truth[agent]).T) > HELD
    return list(zip(np.hypot(*(found - truth[agent]).T).tolist(), held.tolist(), strict=True))


def episode(env: gym.Env, planner: DOVSPlanner, seed: int) -> tuple[str, list[tuple[float, bool]]]:
    """Return the outcome of one episode ("success", "collision", "timeout") and, for the planner as it is, the
    errors of its preferred-velocity estimates (`estimate_errors`)."""
    observation, _ = env.reset(seed=seed)
    unwrapped = env.unwrapped
    world = unwrapped.world  # type: ignore[attr-defined]
    knowing = isinstance(planner, KnowingPlanner)
    if knowing:
        planner.future = futures(unwrapped, unwrapped.max_episode_steps + 1)  # type: ignore[arg-type, attr-defined]
    memory, errors = planner.new_memory(), []
    for period in range(unwrapped.max_episode_steps + 1):  # type: ignore[attr-defined]
        if knowing:
            planner.period, planner.pose = period, (world.state[0], world.state[1], world.state[2])
        else:
            errors += estimate_errors(env, memory, observation, planner)
        plan, memory = planner.plan(observation, memory)
        observation, _, terminated, truncated, info = env.step(planner.robot.command_to_action(*plan.command))
        if terminated or truncated:
            break
    outcome = "success" if info.get("is_success") else "collision" if world.collided else "timeout"
    return outcome, errors


def percentiles(values: list[float]) -> str:
    """Return the median, p90 and p99 of ``values``, formatted."""
    return " / ".join(f"{np.percentile(values, q):.3f}" for q in (50, 90, 99)) if values else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=63000)
    args = parser.parse_args()
    env = gym.make(dovs_gym.ENV_ID, scenario="circle_crossing", robot="crowdnav")
    seeds = range(args.seed, args.seed + args.episodes)
    rows: dict[bool, list[str]] = {}
    errors: list[tuple[float, bool]] = []
    for knowing, planner in ((False, DOVSPlanner.from_env(env)), (True, KnowingPlanner.from_env(env))):
        outcomes = []
        for seed in seeds:
            outcome, found = episode(env, planner, seed)
            outcomes.append(outcome)
            errors += found
        rows[knowing] = outcomes
    print(f"circle_crossing, seeds {seeds.start}-{seeds.stop - 1}")
    print()
    print("| the humans' predicted paths | success | collisions |")
    print("|---|---:|---:|")
    for knowing, outcomes in rows.items():
        name = "their true future" if knowing else "the planner's crowd model"
        share = {k: 100.0 * outcomes.count(k) / len(outcomes) for k in ("success", "collision")}
        print(f"| {name} | {share['success']:.1f} % | {share['collision']:.1f} % |")
    won = {
        knowing: {seed for seed, outcome in zip(seeds, outcomes, strict=True) if outcome == "success"}
        for knowing, outcomes in rows.items()
    }
    print()
    print("seeds that succeed knowing the future only:", sorted(won[True] - won[False]))
    print("seeds that succeed with the crowd model only:", sorted(won[False] - won[True]))
    print()
    print("| reactive humans, each decision | samples | preferred velocity's error, median / p90 / p99 [m/s] |")
    print("|---|---:|---:|")
    for name, held in (("walking free", False), ("held off their way by ORCA", True)):
        chosen = [e for e, h in errors if h == held]
        print(f"| {name} | {len(chosen)} | {percentiles(chosen)} |")


if __name__ == "__main__":
    main()
