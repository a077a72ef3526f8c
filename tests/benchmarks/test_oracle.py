"""The full-knowledge oracle (`benchmarks/oracle.py`): its plans replay in the env, its free-space time is the
time-optimal one, and its proof that no plan avoids contact holds only where none does."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.scenarios import Obstacle, Scene
from tests.scene_envs import scene_env

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def oracle() -> ModuleType:
    spec = importlib.util.spec_from_file_location("oracle", ROOT / "benchmarks" / "oracle.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["oracle"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def episode(scene: Scene) -> DynamicObstaclesEnv:
    env = scene_env(scene)
    env.reset(seed=0)
    return env


def replayed(oracle: ModuleType, env: DynamicObstaclesEnv, plan: object) -> object:
    """Return the plan's replay in the env from the episode's own scene."""
    assert plan is not None and env.world is not None
    return oracle.follow(env, 0, "search", plan, {"scene": env.world.scene})


def space_time(oracle: ModuleType, env: DynamicObstaclesEnv) -> tuple[object, object]:
    assert env.world is not None
    future = oracle.futures(env, env.max_episode_steps + 1)
    return future, oracle.SpaceTime.of(future, env.world.scene, env.robot, env.dt, env.goal_radius)


def wall(speed: float) -> Obstacle:
    """A 3 m wide wall 1.5 m ahead of the robot, coming at it at ``speed`` [m/s]."""
    shape = np.array([[-0.25, -1.5], [0.25, -1.5], [0.25, 1.5], [-0.25, 1.5]])
    return Obstacle(shape, np.array([2.0, 0.0]), np.array([-speed, 0.0]))


def test_in_free_space_the_plan_is_the_time_optimal_one(oracle: ModuleType) -> None:
    env = episode(Scene((0.0, 0.0, 0.0), (3.0, 0.0), (), time_limit=10.0))
    future, space = space_time(oracle, env)
    plan = oracle.search(env, future, space, 20, env.max_episode_steps, straight=True)
    found = replayed(oracle, env, plan)
    assert found is not None
    robot = env.robot
    # From rest: v_max reached after v_max / a_v, which loses half that time against a start at v_max.
    optimal = (3.0 - env.goal_radius) / robot.v_max + robot.v_max / (2.0 * robot.a_v)
    assert optimal - 1e-9 <= found.time <= optimal + 0.1  # the env ends an episode at a substep's end (0.05 s)


def test_a_plan_found_round_an_obstacle_replays_without_contact(oracle: ModuleType) -> None:
    env = episode(Scene((0.0, 0.0, 0.0), (6.0, 0.0), (wall(0.1),), time_limit=30.0))
    future, space = space_time(oracle, env)
    plan = oracle.search(env, future, space, 40, env.max_episode_steps, straight=True)
    found = replayed(oracle, env, plan)
    assert found is not None and found.time < 30.0
    assert not oracle.doomed(space, env.robot)


def test_a_wall_faster_than_the_robot_is_proved_unavoidable(oracle: ModuleType) -> None:
    # At 3 m/s the wall comes within reach in 0.5 s: too soon to get round it, and faster than any flight.
    scene = Scene((0.0, 0.0, 0.0), (6.0, 0.0), (wall(3.0),), time_limit=10.0)
    env = episode(scene)
    _, space = space_time(oracle, env)
    assert oracle.doomed(space, env.robot)
    # And so it is: standing, fleeing straight and turning away at full rate all meet the wall.
    robot = env.robot
    for v, w in [(0.0, 0.0), (0.0, robot.w_max), (robot.v_max, 0.0), (0.5 * robot.v_max, robot.w_max)]:
        env.reset(seed=0, options={"scene": scene})
        for _ in range(env.max_episode_steps):
            *_, terminated, truncated, info = env.step(robot.command_to_action(v, w))
            if terminated or truncated:
                break
        assert info["collision"], (v, w)
