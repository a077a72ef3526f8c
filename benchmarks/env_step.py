"""Steps per second of the env against a bare pymunk world, at 5, 10, 20 and 50 obstacles, and per motion model.

The bare world holds the command (it sets the robot's velocity along its heading each substep and lets pymunk
integrate, with no wheel limits and no exact contact), runs the same substeps and builds the same observation:
the floor that any pymunk-backed env of this kind stands on. Only the step calls are timed (resets are not), in the
process's CPU time by default (``--clock cpu``: other load on the machine does not inflate it) or in wall-clock time
(``--clock wall``); each rate is the best of a few runs, as timeit does.

The second table times the same crossing scenes with every motion model (``obstacle_motion``): linear, unicycle
(turn rates up to 0.52 rad/s) and an ORCA crowd, each relative to linear at the same obstacle count; the three take
turns over the repeats, and each keeps its best run.

    python benchmarks/env_step.py [--steps 20000] [--scenario crossing] [--clock cpu|wall] [--motions-only]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import dovs_gym
from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.world import StepEvents, World

CLOCKS: dict[str, Callable[[], float]] = {"cpu": time.process_time, "wall": time.perf_counter}
clock = CLOCKS["cpu"]
EPISODE_STEPS = 250  # the default time limit (50 s): every timed episode restarts at this length at most
MOTIONS = ("linear", "unicycle", "crowd")


class BareWorld(World):
    """A pymunk world that only holds the command: the baseline of the benchmark."""

    def step(self, v_cmd: float, w_cmd: float) -> StepEvents:
        h = self.dt / self.substeps
        theta = self.state[2]
        body = self._robot_body
        for _ in range(self.substeps):
            body.velocity = (v_cmd * math.cos(theta), v_cmd * math.sin(theta))
            self.space.step(h)
            theta += w_cmd * h
        x, y = body.position
        self.state = (x, y, theta, v_cmd, w_cmd)
        return StepEvents(False, False, self.dt)


def time_env(env: gym.Env, actions: np.ndarray, episode_steps: int = EPISODE_STEPS) -> float:
    """Return the env's steps per second over ``actions``, resetting (untimed) at each episode's end and after
    ``episode_steps`` steps (the registered time limit, which ``gym.make`` applies and the bare env does not)."""
    env.reset(seed=0)
    elapsed = 0.0
    episode = steps = 0
    for action in actions:
        start = clock()
        _, _, terminated, truncated, _ = env.step(action)
        elapsed += clock() - start
        steps += 1
        if terminated or truncated or steps == episode_steps:
            episode += 1
            steps = 0
            env.reset(seed=episode)
    return len(actions) / elapsed


def time_bare(env: DynamicObstaclesEnv, actions: np.ndarray, episode_steps: int = EPISODE_STEPS) -> float:
    """Return the bare world's steps per second (step and observation) on the env's scenes."""
    env.reset(seed=0)
    elapsed = 0.0
    world = None
    for i, action in enumerate(actions):
        if i % episode_steps == 0:
            env.reset(seed=i // episode_steps)
            assert env.world is not None
            world = BareWorld(env.world.scene, env.robot, env.dt, env.substeps, env.goal_radius)
        assert world is not None
        v, w = env.robot.action_to_command(action)
        start = clock()
        world.step(v, w)
        env.observer.observe(world)
        elapsed += clock() - start
    return len(actions) / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps timed per configuration")
    parser.add_argument("--scenario", default="crossing")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs per configuration")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="cpu")
    parser.add_argument("--motions-only", action="store_true", help="only the table of motion models")
    args = parser.parse_args()
    global clock
    clock = CLOCKS[args.clock]
    rng = np.random.default_rng(0)
    # Random actions held for a few steps: the wheels spend most of the time accelerating.
    actions = np.repeat(rng.uniform(-1.0, 1.0, (args.steps // 4 + 1, 2)), 4, axis=0)[: args.steps]
    actions = actions.astype(np.float32)
    if not args.motions_only:
        print_bare_table(args, actions)
        print()
    print_motion_table(args, actions)


def print_bare_table(args: argparse.Namespace, actions: np.ndarray) -> None:
    """Print the env's steps per second against the bare pymunk world's."""
    print("| obstacles | env steps/s | env steps/s through gym.make | bare pymunk world steps/s | env cost / bare |")
    print("|---:|---:|---:|---:|---:|")
    for n in (5, 10, 20, 50):
        raw = DynamicObstaclesEnv(scenario=args.scenario, n_obstacles=n)
        made = gym.make(dovs_gym.ENV_ID, scenario=args.scenario, n_obstacles=n)
        env_rate = max(time_env(raw, actions) for _ in range(args.repeats))
        made_rate = max(time_env(made, actions) for _ in range(args.repeats))
        bare_rate = max(time_bare(raw, actions) for _ in range(args.repeats))
        print(f"| {n} | {env_rate:,.0f} | {made_rate:,.0f} | {bare_rate:,.0f} | {bare_rate / env_rate:.2f} |")


def print_motion_table(args: argparse.Namespace, actions: np.ndarray) -> None:
    """Print the time per step of every motion model, and its cost relative to linear motion."""
    header = " | ".join(f"{m} [us/step]" for m in MOTIONS)
    ratios = " | ".join(f"{m} / linear" for m in MOTIONS[1:])
    print(f"| obstacles | {header} | {ratios} |")
    print("|---:|" + "---:|" * (2 * len(MOTIONS) - 1))
    for n in (5, 10, 20):
        envs = [DynamicObstaclesEnv(scenario=args.scenario, n_obstacles=n, obstacle_motion=m) for m in MOTIONS]
        for env in envs:
            time_env(env, actions[:100])  # compiles and warms up
        # The motions take turns, run after run, so that a slow spell of the machine does not fall on one alone.
        rates = [0.0] * len(envs)
        for _ in range(args.repeats):
            rates = [max(rate, time_env(env, actions)) for rate, env in zip(rates, envs, strict=True)]
        costs = [1e6 / rate for rate in rates]
        times = " | ".join(f"{c:.0f}" for c in costs)
        relative = " | ".join(f"{c / costs[0]:.2f}" for c in costs[1:])
        print(f"| {n} | {times} | {relative} |")


if __name__ == "__main__":
    main()
