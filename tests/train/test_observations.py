"""Tests of the DOVS grid observation against the DOVS model queried cell by cell."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import dovs_gym
from planners.dovs.model import compute_dovs
from train.agent import Agent
from train.observations import DOVSGridObservation, LearningObservation, RawObservation, make_observation


def crossing_observations(n: int, seed: int = 3) -> list[dict[str, np.ndarray]]:
    """Return ``n`` observations of a crossing-6 episode driven straight at full speed (obstacles come close)."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    observation, _ = env.reset(seed=seed)
    observations = [observation]
    while len(observations) < n:
        observation, _, terminated, truncated, _ = env.step(np.array([1.0, 0.3], np.float32))
        observations.append(observation)
        if terminated or truncated:
            observation, _ = env.reset(seed=seed + len(observations))
    return observations


@pytest.fixture(scope="module")
def env() -> gym.Env:
    return gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)


def test_grid_is_compute_dovs_queried_cell_by_cell(env: gym.Env) -> None:
    robot = env.unwrapped.robot
    grid = DOVSGridObservation(robot, horizon=3.0, n_v=20, n_w=40, margin=0.03)
    v, w = grid.centres()
    colliding_cells = 0
    for observation in crossing_observations(12)[::3]:
        features = grid.observe(observation)
        model = compute_dovs(observation, robot, 3.0, margin=0.03)
        cells = features[:800].reshape(20, 40)
        for i in range(20):
            for j in range(40):
                assert cells[i, j] == float(model.collides(float(v[i]), float(w[j]))), (i, j)
        colliding_cells += int(cells.sum())
    assert colliding_cells > 0  # the episode meets obstacles: the comparison is not of empty grids


def test_time_encoding_is_how_soon_each_cell_collides(env: gym.Env) -> None:
    robot = env.unwrapped.robot
    binary = DOVSGridObservation(robot, horizon=3.0, n_v=10, n_w=20)
    timed = DOVSGridObservation(robot, horizon=3.0, n_v=10, n_w=20, encoding="time")
    vv, ww = (np.ravel(c) for c in np.meshgrid(*timed.centres(), indexing="ij"))
    for observation in crossing_observations(12)[::4]:
        soon = timed.observe(observation)
        times = compute_dovs(observation, robot, 3.0, margin=0.03).time_to_collision(vv, ww)
        np.testing.assert_allclose(soon[:200], np.where(times <= 3.0, 1.0 - times / 3.0, 0.0), atol=1e-6)
        assert np.all((soon[:200] > 0.0) <= (binary.observe(observation)[:200] == 1.0))  # colliding where > 0
        np.testing.assert_array_equal(soon[200:], binary.observe(observation)[200:])
    assert timed.space().contains(soon)
    with pytest.raises(ValueError, match="encoding"):
        DOVSGridObservation(robot, encoding="seconds")


def test_cell_centres_span_the_velocity_limits(env: gym.Env) -> None:
    robot = env.unwrapped.robot
    v, w = DOVSGridObservation(robot, n_v=20, n_w=40).centres()
    assert v.shape == (20,) and w.shape == (40,)
    np.testing.assert_allclose(np.diff(v), robot.v_max / 20)
    np.testing.assert_allclose([v[0], v[-1]], [robot.v_max / 40, robot.v_max * 39 / 40])
    np.testing.assert_allclose(w[:20], -w[::-1][:20])  # symmetric about w = 0
    assert w[0] == pytest.approx(-robot.w_max + robot.w_max / 40)


def test_goal_and_velocity_follow_the_grid(env: gym.Env) -> None:
    observation = crossing_observations(5)[4]
    features = DOVSGridObservation(env.unwrapped.robot).observe(observation)
    gx, gy = observation["goal"]
    np.testing.assert_allclose(features[800:802], [math.hypot(gx, gy), math.atan2(gy, gx)], rtol=1e-6)
    np.testing.assert_allclose(features[802:], observation["velocity"], rtol=1e-6)


def test_wrapper_observations_lie_in_its_finite_space(env: gym.Env) -> None:
    wrapped = LearningObservation(gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6), "dovs")
    space = wrapped.observation_space
    assert isinstance(space, gym.spaces.Box) and space.shape == (804,) and space.dtype == np.float32
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    observation, _ = wrapped.reset(seed=0)
    for _ in range(10):
        assert space.contains(observation)
        observation, *_ = wrapped.step(np.array([1.0, 0.0], np.float32))


def test_the_wrapped_env_is_made_again_from_its_spec() -> None:
    # Gymnasium's own check_env closes and remakes an env through its spec.
    wrapped = LearningObservation(gym.make(dovs_gym.ENV_ID, n_obstacles=6), "dovs", {"encoding": "time"})
    again = gym.make(wrapped.spec)
    assert isinstance(again, LearningObservation)
    first, _ = wrapped.reset(seed=3)
    second, _ = again.reset(seed=3)
    np.testing.assert_array_equal(first, second)


def test_make_observation_rejects_unknown_names_and_parameters(env: gym.Env) -> None:
    robot = env.unwrapped.robot
    assert isinstance(make_observation("raw", robot), RawObservation)
    with pytest.raises(ValueError, match="unknown observation type 'pixels'"):
        make_observation("pixels", robot)
    with pytest.raises(ValueError, match="unknown DOVS observation parameters"):
        make_observation("dovs", robot, {"cells": 5})
    with pytest.raises(ValueError, match="horizon"):
        make_observation("dovs", robot, {"horizon": -1.0})


def arcs_observations(n: int, seed: int = 3) -> list[dict[str, np.ndarray]]:
    """Return the first ``n`` observations of an episode of arcs-6 (turning discs), with their true turn rates,
    the robot driving a slight left turn."""
    env = gym.make(dovs_gym.ENV_ID, scenario="arcs", n_obstacles=6, observe_turn_rates=True)
    observation, _ = env.reset(seed=seed)
    observations = [observation]
    for _ in range(n - 1):
        observation, *_ = env.step(np.array([0.2, 0.1], np.float32))
        observations.append(observation)
    return observations


def test_a_tracked_grid_predicts_the_obstacles_on_their_arcs() -> None:
    """Without the true turn rates, the tracked grid comes far nearer the grid of the true arcs than the grid of
    lines does, once the tracker has seen a second of each disc's headings."""
    env = gym.make(dovs_gym.ENV_ID, scenario="arcs", n_obstacles=6)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt
    params = {"n_v": 10, "n_w": 20, "horizon": 3.0, "encoding": "time"}
    tracking = make_observation("dovs", robot, {**params, "track_obstacles": True}, dt)
    grid = make_observation("dovs", robot, params, dt)
    memory, tracked_miss, line_miss = tracking.new_memory(), 0.0, 0.0
    for step, observation in enumerate(arcs_observations(60)):
        truth = grid.observe(observation)
        blind = {key: value for key, value in observation.items() if key != "obstacle_turn_rates"}
        features, memory = tracking.observe_step(blind, memory)
        if step >= 10:
            tracked_miss += float(np.abs(features - truth).sum())
            line_miss += float(np.abs(grid.observe(blind) - truth).sum())
        np.testing.assert_array_equal(tracking.observe(observation), truth)  # observed turn rates are kept
    assert line_miss > 100.0  # the discs turn enough to matter
    assert tracked_miss < 0.1 * line_miss


def test_tracking_needs_the_control_period_and_a_bool() -> None:
    robot = gym.make(dovs_gym.ENV_ID).unwrapped.robot
    with pytest.raises(ValueError, match="dt"):
        make_observation("dovs", robot, {"track_obstacles": True})
    with pytest.raises(ValueError, match="track_obstacles"):
        make_observation("dovs", robot, {"track_obstacles": 1}, 0.2)
    assert make_observation("dovs", robot, {"track_obstacles": True}, 0.2).params()["track_obstacles"] is True


class Counting:
    """An observation type whose memory counts the observations of the episode so far (its feature)."""

    def new_memory(self) -> int:
        return 0

    def observe_step(self, observation: dict[str, np.ndarray], memory: int) -> tuple[np.ndarray, int]:
        return np.array([memory, 0.0], np.float32), memory + 1


class Echo:
    """A model whose action is its input."""

    def predict(
        self, features: np.ndarray, state: object = None, episode_start: object = None, deterministic: bool = True
    ) -> tuple[np.ndarray, object]:
        return np.asarray(features), state


def test_the_wrapper_and_the_agent_carry_the_memory_over_each_episode() -> None:
    """The training wrapper starts the observation type's memory again at every reset, and a batched agent keeps
    one per env, restarted by ``episode_start``."""
    env = LearningObservation(gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6), "dovs")
    env.kind = Counting()  # type: ignore[assignment]
    for seed in (3, 4):
        assert env.reset(seed=seed)[0][0] == 0.0
        assert [env.step(np.zeros(2, np.float32))[0][0] for _ in range(3)] == [1.0, 2.0, 3.0]
    agent = Agent(Echo(), Counting())  # type: ignore[arg-type]
    observation = crossing_observations(1)[0]
    batch = {key: np.stack([value] * 3) for key, value in observation.items()}
    starts = [[True, True, True], [False, False, False], [False, True, False], [False, False, True]]
    counts = [agent.predict(batch, episode_start=np.array(start))[0][:, 0].tolist() for start in starts]
    assert counts == [[0, 0, 0], [1, 1, 1], [2, 0, 2], [3, 1, 0]]
    alone = Agent(Echo(), Counting())  # type: ignore[arg-type]
    assert [alone.predict(observation, episode_start=np.array([k == 0]))[0][0] for k in range(3)] == [0, 1, 2]
