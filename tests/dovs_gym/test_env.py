"""The env against the Gymnasium and SB3 conventions and the contract: spaces, checks, determinism, bad input."""

from __future__ import annotations

import dataclasses
import gc
import hashlib
import pickle
import subprocess
import sys
import tracemalloc
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from gymnasium.wrappers import FlattenObservation

import dovs_gym
from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.motion import LinearMotion
from dovs_gym.scenarios import SCENARIOS, Obstacle

ALL_SCENARIOS = sorted(SCENARIOS)


def drive_at_goal(observation: dict[str, np.ndarray]) -> np.ndarray:
    """A go-to-goal action: full speed, turning toward the goal."""
    gx, gy = observation["goal"]
    return np.array([1.0, np.clip(2.0 * np.arctan2(gy, gx), -1.0, 1.0)], np.float32)


def rollout_digest(seed: int, steps: int = 120) -> str:
    """Return a hash of every observation, reward, flag and info of a seeded rollout with seeded actions."""
    env = gym.make(dovs_gym.ENV_ID, scenario="mixed")
    rng = np.random.default_rng(seed)
    digest = hashlib.sha256()
    observation, info = env.reset(seed=seed)
    for _ in range(steps):
        for key in sorted(observation):
            digest.update(observation[key].tobytes())
        digest.update(np.asarray(info["robot_pose"]).tobytes())
        digest.update(repr((info["time"], info["clearance"], sorted(info["rewards"].items()))).encode())
        observation, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        digest.update(repr((reward, terminated, truncated)).encode())
        if terminated or truncated:
            observation, info = env.reset()
    return digest.hexdigest()


def test_registered_and_truncated_at_its_time_limit() -> None:
    """The env ends its episodes at the family's time limit (50 s: 250 steps of 0.2 s) itself, so that a scene's
    own limit (60 s for arcs) holds whatever max_episode_steps says; no TimeLimit wrapper by default."""
    env = gym.make(dovs_gym.ENV_ID)
    assert env.spec is not None and env.spec.max_episode_steps is None
    assert isinstance(env.unwrapped, DynamicObstaclesEnv)
    for scenario, steps in (("static", 250), ("arcs", 300)):
        env = gym.make(dovs_gym.ENV_ID, scenario=scenario, n_obstacles=0, n_static=0)
        env.reset(seed=0)
        still = np.array([-1.0, 0.0], np.float32)
        for step in range(1, steps + 1):
            _, _, terminated, truncated, info = env.step(still)
            assert not terminated and truncated == (step == steps)
        assert info["time"] == pytest.approx(0.2 * steps)
        assert env.unwrapped.max_episode_steps == steps  # type: ignore[attr-defined]


def test_gymnasium_check_env_passes_without_warnings() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(DynamicObstaclesEnv(scenario="mixed"), skip_render_check=True)


def test_sb3_check_env_passes_without_warnings_on_flattened_observation() -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(FlattenObservation(DynamicObstaclesEnv()), warn=True)


def test_contract_spaces_and_info() -> None:
    env = DynamicObstaclesEnv(n_obstacles=3, n_static=2, max_obstacles=7)
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    observation, info = env.reset(seed=1)
    assert observation["obstacles"].shape == (7, 8, 2)
    assert all(value.dtype == np.float32 for value in observation.values())
    np.testing.assert_array_equal(observation["obstacle_mask"], [1, 1, 1, 1, 1, 0, 0])
    assert not observation["obstacles"][5:].any() and not observation["obstacle_velocities"][5:].any()
    assert set(info) >= {"robot_pose", "is_success", "collision", "time", "clearance", "rewards"}
    assert info["time"] == 0.0 and info["is_success"] is False and info["collision"] is False
    _, reward, terminated, truncated, info = env.step(np.zeros(2, np.float32))
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    assert info["time"] == pytest.approx(env.dt)
    assert reward == pytest.approx(sum(info["rewards"].values()))


def test_observation_is_in_the_robot_frame_sorted_nearest_first() -> None:
    env = DynamicObstaclesEnv(scenario="mixed")
    observation, _ = env.reset(seed=4)
    for _ in range(10):
        observation, *_ = env.step(np.array([0.5, 0.7], np.float32))
    world = env.world
    assert world is not None
    x, y, theta = world.state[:3]
    c, s = np.cos(theta), np.sin(theta)
    goal = np.array([[c, s], [-s, c]]) @ (np.array(world.scene.goal) - (x, y))
    np.testing.assert_allclose(observation["goal"], goal, rtol=1e-6, atol=1e-5)
    # Each observed polygon is, rotated back, a world polygon; its velocity the world's in the robot's axes (static
    # ones zero); the slots nearest first, by the robot's distance to each polygon.
    world_polygons = world.obstacle_polygons()
    distances = world.obstacle_distances(world.obstacle_positions())
    to_robot = np.array([[c, -s], [s, c]])  # row vectors times this are in the robot frame
    matches = []
    for polygon, velocity in zip(observation["obstacles"], observation["obstacle_velocities"], strict=True):
        back = polygon.astype(np.float64) @ to_robot.T + (x, y)
        match = np.flatnonzero([np.allclose(back, p, atol=1e-4) for p in world_polygons])
        assert len(match) == 1
        np.testing.assert_allclose(velocity, world.velocities[match[0]] @ to_robot, atol=1e-6)
        matches.append(match[0])
    assert np.any(world.velocities[matches] != 0.0) and np.any(world.velocities[matches] == 0.0)
    assert np.all(np.diff(distances[matches]) >= 0.0) and len(set(np.round(distances[matches], 3))) > 1
    # Counter-clockwise in the robot frame too (a rotation keeps orientation).
    first = observation["obstacles"][0].astype(np.float64)
    area = 0.5 * np.sum(first[:, 0] * np.roll(first[:, 1], -1) - np.roll(first[:, 0], -1) * first[:, 1])
    assert area > 0


@pytest.mark.parametrize("scenario", ALL_SCENARIOS)
def test_observations_stay_in_space(scenario: str) -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario=scenario)
    observation, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        assert env.observation_space.contains(observation)
        observation, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if terminated or truncated:
            observation, _ = env.reset()


def test_same_seed_same_episode_in_process_and_across_processes() -> None:
    here = rollout_digest(7)
    assert rollout_digest(7) == here
    assert rollout_digest(8) != here
    script = "from tests.dovs_gym.test_env import rollout_digest; print(rollout_digest(7))"
    other = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert other.stdout.strip() == here


def test_reset_seed_makes_episode_a_function_of_seed() -> None:
    env = DynamicObstaclesEnv()
    first, _ = env.reset(seed=3)
    env.reset(seed=4)
    again, _ = env.reset(seed=3)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])


@pytest.mark.parametrize(
    "action",
    [np.array([np.nan, 0.0]), np.array([0.0, np.inf]), np.zeros(3), np.zeros((2, 1)), "fast", None, [10**400, 0]],
)
def test_bad_action_raises_and_leaves_env_unchanged(action: object) -> None:
    env = DynamicObstaclesEnv()
    env.reset(seed=0)
    env.step(np.array([1.0, 0.2], np.float32))
    assert env.world is not None
    before = (env.world.state, env.world.time, env.world.obstacle_positions().copy())
    with pytest.raises(ValueError, match="action"):
        env.step(action)  # type: ignore[arg-type]
    after = (env.world.state, env.world.time, env.world.obstacle_positions())
    assert before[0] == after[0] and before[1] == after[1]
    np.testing.assert_array_equal(before[2], after[2])
    env.step(np.array([1.0, 0.2], np.float32))  # still usable


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"scenario": "nowhere"}, ValueError, "crossing"),
        ({"n_obstacles": -1}, ValueError, "n_obstacles"),
        ({"n_obstacles": 2.5}, TypeError, "n_obstacles"),
        ({"n_obstacles": True}, TypeError, "n_obstacles"),
        ({"n_static": -2}, ValueError, "n_static"),
        ({"obstacle_speed": (0.8, 0.2)}, ValueError, "lo <= hi"),
        ({"obstacle_speed": (-0.1, 0.2)}, ValueError, "obstacle_speed"),
        ({"obstacle_speed": 0.5}, ValueError, "pair"),
        ({"dt": 0.0}, ValueError, "dt"),
        ({"dt": -0.2}, ValueError, "dt"),
        ({"dt": float("nan")}, ValueError, "dt"),
        ({"substeps": 0}, ValueError, "substeps"),
        ({"goal_distance": 0}, ValueError, "goal_distance"),
        ({"goal_distance": 1.0}, ValueError, "at least 2.5"),
        ({"scenario": "paper_2", "obstacle_speed": (0.1, 0.2)}, ValueError, "fixed scene"),
        pytest.param(
            {"render_mode": "ascii"},
            ValueError,
            "render_mode",
            marks=pytest.mark.filterwarnings("ignore:.*render_mode"),
        ),
        ({"reward_weights": {"speed": 1.0}}, ValueError, "progress"),
        ({"reward_weights": {"progress": "1"}}, ValueError, "finite number"),
        ({"scenario": "paper_1", "n_obstacles": 6}, ValueError, "fixed scene"),
        ({"robot": "fast"}, ValueError, "presets are dovs, crowdnav"),
        ({"robot": 3}, TypeError, "DifferentialDriveRobot"),
        ({"obstacle_motion": "zigzag"}, ValueError, "linear, unicycle, crowd"),
        ({"scenario": "arcs", "obstacle_motion": "linear"}, ValueError, "takes obstacle_motion unicycle"),
        ({"turn_rate": (0.0, 0.5)}, ValueError, "applies to obstacle_motion='unicycle'"),
        ({"obstacle_motion": "unicycle", "turn_rate": (0.5, 0.1)}, ValueError, "0 <= lo <= hi"),
        ({"scenario": "arcs", "n_static": 2}, ValueError, "no static obstacles"),
        ({"scenario": "nowhere.yml"}, ValueError, "nowhere.yml"),
        ({"scenario": "crossing.txt"}, ValueError, "known scenarios"),
        ({"robot_visible": 1}, TypeError, "robot_visible"),
        ({"robot_visible": True}, ValueError, "applies to crowd agents"),
        ({"scenario": "arcs", "robot_visible": True}, ValueError, "applies to crowd agents"),
        ({"time_limit": -1.0}, ValueError, "time_limit"),
        ({"scenario": "paper_1", "goal_distance": 14.0}, ValueError, "places its own goal"),
        ({"scenario": "circle_crossing", "goal_distance": 6.0}, ValueError, "places its own goal"),
        ({"scenario": "examples/scenes/waypoints.yml", "goal_distance": 6.0}, ValueError, "goal_distance apply"),
        ({"dt": 10**400}, ValueError, "dt must be a finite number"),
        ({"obstacle_speed": (0, 10**400)}, ValueError, "obstacle_speed"),
        ({"scenario": {"goal": [10**400, 0], "obstacles": []}}, ValueError, r"goal\[0\]: must be a finite number"),
        ({"goal_radius": 9.0}, ValueError, "within goal_radius"),
        ({"scenario": {"goal": [0.1, 0], "obstacles": []}}, ValueError, "within goal_radius"),
    ],
)
def test_bad_arguments_fail_at_make(kwargs: dict, error: type[Exception], message: str) -> None:
    with pytest.raises(error, match=message):
        gym.make(dovs_gym.ENV_ID, **kwargs)


def test_step_before_reset_is_a_clear_error() -> None:
    with pytest.raises(RuntimeError, match="reset"):
        DynamicObstaclesEnv().step(np.zeros(2, np.float32))


def test_go_to_goal_collides_in_most_crossing_episodes() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    collisions = 0
    episodes = 40
    for seed in range(episodes):
        observation, _ = env.reset(seed=seed)
        while True:
            observation, _, terminated, truncated, info = env.step(drive_at_goal(observation))
            if terminated or truncated:
                collisions += info["collision"]
                break
    assert collisions >= episodes // 2


def test_go_to_goal_reaches_goal_without_obstacles_in_about_free_space_time() -> None:
    env = gym.make(dovs_gym.ENV_ID, n_obstacles=0)
    observation, info = env.reset(seed=0)
    total = 0.0
    while True:
        observation, reward, terminated, truncated, info = env.step(drive_at_goal(observation))
        total += reward
        if terminated or truncated:
            break
    assert info["is_success"] and not info["collision"] and terminated
    # 8 m from rest at 0.3 m/s^2 up to 0.7 m/s takes 12.6 s to the goal's centre, 0.3 m less to its edge.
    assert 11.5 < info["time"] < 13.0
    assert total == pytest.approx(8.0 - 0.3 + 10.0 - 0.1 * info["time"], abs=0.06)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"scenario": "mixed"},
        {"scenario": "arcs"},
        {"scenario": "crowd", "robot_visible": True},
        {"scenario": "examples/scenes/waypoints.yml"},
    ],
)
def test_pickled_env_continues_identically(kwargs: dict[str, object]) -> None:
    env = DynamicObstaclesEnv(**kwargs, render_mode="rgb_array")  # type: ignore[arg-type]
    env.reset(seed=2)
    env.render()  # its renderer (pygame's surfaces) stays behind: the copy draws afresh
    for _ in range(5):
        env.step(np.array([0.6, -0.2], np.float32))
    twin = pickle.loads(pickle.dumps(env))
    for _ in range(60):
        a = env.step(np.array([0.9, 0.3], np.float32))
        b = twin.step(np.array([0.9, 0.3], np.float32))
        for key in a[0]:
            np.testing.assert_array_equal(a[0][key], b[0][key])
        assert a[1:4] == b[1:4]
        if a[2] or a[3]:
            break


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_envs(mode: str) -> None:
    envs = gym.make_vec(dovs_gym.ENV_ID, num_envs=4, vectorization_mode=mode)
    try:
        observations, _ = envs.reset(seed=11)
        assert observations["obstacles"].shape == (4, 6, 8, 2)
        # Seeds 11..14: four different scenes.
        assert len({observations["obstacles"][i].tobytes() for i in range(4)}) == 4
        for _ in range(30):
            observations, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
        assert rewards.shape == (4,) and terminated.dtype == bool and truncated.dtype == bool
        assert "is_success" in infos
    finally:
        envs.close()


def test_rgb_array_render_is_a_frame_that_is_not_blank(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gym.make(dovs_gym.ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.array([1.0, 0.0], np.float32))
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20
    env.close()


@pytest.mark.parametrize("scenario", ["crossing", "circle_crossing", "arcs"])
def test_the_picture_shows_every_obstacle_whichever_way_the_robot_drives(scenario: str) -> None:
    # circle_crossing's robot drives up the y axis; its humans stand on a 4 m circle around it.
    env = gym.make(dovs_gym.ENV_ID, scenario=scenario)
    env.reset(seed=0)
    frame = env.unwrapped.frame()
    x_min, x_max, y_min, y_max = frame.bounds
    for polygon in frame.obstacles:
        assert x_min <= polygon[:, 0].min() and polygon[:, 0].max() <= x_max
        assert y_min <= polygon[:, 1].min() and polygon[:, 1].max() <= y_max
    assert not frame.static[: env.unwrapped.world.n_moving].any()


@pytest.mark.parametrize(
    ("rounds", "steps"), [(3, 2000), pytest.param(25, 4000, marks=pytest.mark.slow)], ids=["6k", "100k"]
)
def test_memory_does_not_grow_over_steps_and_resets(rounds: int, steps: int) -> None:
    env = gym.make(dovs_gym.ENV_ID)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 2)).astype(np.float32)

    def run() -> int:
        """Step with a reset at least every 20 steps; return the traced memory after a collection."""
        env.reset(seed=int(rng.integers(1 << 30)))
        for i, action in enumerate(actions):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated or i % 20 == 0:
                env.reset()
        gc.collect()
        return tracemalloc.get_traced_memory()[0]

    run()  # warm caches
    tracemalloc.start()
    try:
        first = run()
        last = max(run() for _ in range(rounds - 1))
    finally:
        tracemalloc.stop()
    assert last - first < 20_000, f"memory grew by {last - first} bytes"


def test_a_longer_goal_distance_stretches_the_default_time_limit() -> None:
    steps = {}
    for distance in (4.0, 8.0, 20.0):
        env = DynamicObstaclesEnv(goal_distance=distance)
        env.reset(seed=0)
        steps[distance] = env.max_episode_steps
    assert steps == {4.0: 250, 8.0: 250, 20.0: 625}  # 50 s at 8 m or nearer; 125 s at 20 m
    env = DynamicObstaclesEnv(goal_distance=20.0, time_limit=30.0)
    env.reset(seed=0)
    assert env.max_episode_steps == 150  # a given limit is kept


def test_a_hand_made_scene_is_checked_as_a_scene_file_is() -> None:
    env = DynamicObstaclesEnv()
    env.reset(seed=0)
    assert env.world is not None
    scene = env.world.scene
    first = scene.obstacles[0]
    too_fast = Obstacle.moving(first.vertices, first.position, LinearMotion((9.0, 0.0)))
    with pytest.raises(ValueError, match=r"options\['scene'\]: obstacles\[0\].motion.velocity: its speed 9"):
        env.reset(options={"scene": dataclasses.replace(scene, obstacles=(too_fast, *scene.obstacles[1:]))})
    env.reset(options={"scene": scene})  # the family's own scene passes
    # Made as a scene file is: a clockwise polygon is played (and observed) counter-clockwise ...
    clockwise = Obstacle(first.vertices[::-1].copy(), first.position, np.zeros(2))
    observation, _ = env.reset(options={"scene": dataclasses.replace(scene, obstacles=(clockwise,))})
    x, y = observation["obstacles"][0].T.astype(np.float64)
    assert np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0.0
    # ... and an obstacle wider than the observation space bounds is refused.
    bar = Obstacle(np.array([[-3.0, -0.1], [3.0, -0.1], [3.0, 0.1], [-3.0, 0.1]]), np.array([4.0, 2.0]), np.zeros(2))
    with pytest.raises(ValueError, match=r"options\['scene'\]: obstacle 0 is 6.00 m wide"):
        env.reset(options={"scene": dataclasses.replace(scene, obstacles=(bar,))})
    with pytest.raises(ValueError, match="within goal_radius"):  # a goal the robot starts at
        env.reset(options={"scene": dataclasses.replace(scene, goal=(0.2, 0.0))})


def test_robot_visible_false_the_default_is_taken_by_any_scenario() -> None:
    for scenario in ("crossing", "arcs", "circle_crossing"):
        DynamicObstaclesEnv(scenario=scenario, robot_visible=False).reset(seed=0)
