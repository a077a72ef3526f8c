"""The env played from scene files and mappings: suites, time limits, observation bounds, crowd visibility."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

import dovs_gym
from dovs_gym.env import DynamicObstaclesEnv

EXAMPLES = Path(__file__).parents[2] / "examples" / "scenes"
STILL = np.array([-1.0, 0.0], np.float32)


def scene(n_obstacles: int, time_limit: float | None = None, width: float = 0.4) -> dict[str, Any]:
    """A scene of ``n_obstacles`` static squares ``width`` across in a row beside the start-goal line."""
    half = 0.5 * width
    square = [[-half, -half], [half, -half], [half, half], [-half, half]]
    content: dict[str, Any] = {
        "goal": [6.0, 0.0],
        "obstacles": [
            {"shape": {"polygon": square}, "position": [1.5 + 1.5 * i, 2.0], "motion": {"type": "static"}}
            for i in range(n_obstacles)
        ],
    }
    if time_limit is not None:
        content["time_limit"] = time_limit
    return content


def test_a_suite_plays_scene_seed_mod_len_and_fits_its_largest_scene() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario={"scenes": [scene(1), scene(3), scene(2, width=3.0)]})
    assert env.observation_space["obstacles"].shape == (3, 8, 2)
    for seed, expected in ((0, 1), (1, 3), (2, 2), (4, 3), (12, 1)):
        observation, _ = env.reset(seed=seed)
        assert observation["obstacle_mask"].sum() == expected
        assert env.observation_space.contains(observation)
    # The vertex bound grew with the widest shape (3 m, wider than the families' 1.2 m).
    assert env.observation_space["obstacles"].high.max() >= 20.0 + 3.0 * np.sqrt(2)
    # Without a seed, the next scene of the suite.
    env.reset(seed=1)
    observation, _ = env.reset()
    assert observation["obstacle_mask"].sum() == 2


def test_a_goal_beyond_the_limit_is_observed_in_its_own_direction() -> None:
    from dovs_gym.observation import GOAL_LIMIT

    far = {"robot": {"start": [0.0, 0.0, 0.2]}, "goal": [300.0, 0.0], "obstacles": []}
    observation, _ = gym.make(dovs_gym.ENV_ID, scenario=far).reset(seed=0)
    assert np.hypot(*observation["goal"]) == pytest.approx(GOAL_LIMIT, rel=1e-6)
    assert np.arctan2(observation["goal"][1], observation["goal"][0]) == pytest.approx(-0.2, abs=1e-6)


def test_a_scene_files_suffix_may_be_upper_case(tmp_path: Path) -> None:
    path = tmp_path / "scene.YML"
    path.write_text(yaml.safe_dump(scene(1)))
    assert gym.make(dovs_gym.ENV_ID, scenario=str(path)).reset(seed=0)[0]["obstacle_mask"].sum() == 1


def test_a_scene_without_obstacles_plays_with_one_empty_slot() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario={"scenes": [scene(0), scene(0)]})
    observation, _ = env.reset(seed=0)
    assert observation["obstacles"].shape == (1, 8, 2) and not observation["obstacle_mask"].any()
    assert env.observation_space.contains(observation)
    _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert not (terminated or truncated) and info["clearance"] == np.inf


@pytest.mark.parametrize(("time_limit", "steps"), [(3.0, 15), (70.0, 350)])
def test_a_scenes_time_limit_ends_its_episodes_whatever_the_default(time_limit: float, steps: int) -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario=scene(1, time_limit=time_limit))
    env.reset(seed=0)
    for step in range(1, steps + 1):
        *_, terminated, truncated, info = env.step(STILL)
        assert not terminated and truncated == (step == steps)
    assert info["time"] == pytest.approx(time_limit)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.*")), ids=lambda p: p.name)
def test_every_example_scene_passes_gymnasiums_checker(path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(DynamicObstaclesEnv(scenario=str(path)), skip_render_check=True)


def test_a_bad_file_fails_at_make_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yml"
    bad.write_text("goal: [1.0, 2.0]\nobstacles:\n  - shape: {circle: 0.3}\n    position: [3, 0]\n")
    with pytest.raises(ValueError, match=r"bad\.yml.*obstacles\[0\]\.motion"):
        gym.make(dovs_gym.ENV_ID, scenario=str(bad))


def test_family_arguments_are_refused_with_a_scene() -> None:
    with pytest.raises(ValueError, match="obstacle_motion apply to scenario families"):
        DynamicObstaclesEnv(scenario=scene(1), obstacle_motion="unicycle")


@pytest.mark.parametrize(("name", "in_file"), [("crowd_corridor.yml", False), ("mixed.json", True)])
def test_robot_visible_overrides_the_scene_file(name: str, in_file: bool) -> None:
    path = str(EXAMPLES / name)
    played = {}
    for given in (None, False, True):
        env = DynamicObstaclesEnv(scenario=path, robot_visible=given)
        env.reset(seed=0)
        assert env.world is not None and env.world.scene.crowd is not None
        played[given] = env.world.scene.crowd.robot_visible
    # Left out, the file's own setting; given, the argument's.
    assert played == {None: in_file, False: False, True: True}


def test_visible_robots_are_avoided_by_the_crowd_and_invisible_ones_are_not() -> None:
    """A robot standing in a crowd is run into when the agents cannot see it, and avoided when they can."""
    hits = {}
    for visible in (False, True):
        hits[visible] = 0
        for seed in range(10):
            env = DynamicObstaclesEnv(scenario="crowd", n_obstacles=12, n_static=0, robot_visible=visible)
            env.reset(seed=seed)
            for _ in range(150):
                *_, terminated, _, info = env.step(STILL)
                if terminated:
                    break
            hits[visible] += info["collision"]
    assert hits[False] >= 6 and hits[True] == 0


def test_crowd_motion_without_rvo2_is_a_one_line_error_naming_the_extra() -> None:
    code = (
        "import sys; sys.modules['pyrvo'] = None\n"  # as if the crowd extra were not installed
        "import gymnasium as gym, dovs_gym\n"
        "gym.make('dovs_gym/DynamicObstacles-v0', scenario='crossing').reset(seed=0)\n"
        "try:\n"
        "    gym.make('dovs_gym/DynamicObstacles-v0', scenario='crowd')\n"
        "except gym.error.DependencyNotInstalled as error:\n"
        "    print(error)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    message = result.stdout.strip()
    assert "\n" not in message and "pip install 'dovs-gym[crowd]'" in message
