"""The DOVS shield: never a colliding velocity where the window has a free one, the policy's action untouched where
it is free, the env wrapper's info and penalty, and batched calls equal to single ones."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_checker import check_env

import dovs_gym
from dovs_gym.benchmark import run_suite
from dovs_gym.cli import main
from dovs_gym.evaluation import run_episode
from planners import DOVSPlanner, GoalSeeker
from planners.dovs.model import compute_dovs
from planners.shield import DOVSShield, Shield, ShieldWrapper


class RandomPolicy:
    """Uniform random actions, seeded; its ``state`` counts its calls (to see it passed through)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        shape = (2,) if np.ndim(observation["velocity"]) == 1 else (len(observation["velocity"]), 2)
        return self.rng.uniform(-1.0, 1.0, shape).astype(np.float32), (0 if state is None else state + 1)


def observations(seeds: range, n_obstacles: int = 12, periods: int = 60) -> list[dict[str, np.ndarray]]:
    """Return observations of crossing episodes driven at full speed with random turns, into the obstacles."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=n_obstacles)
    rng = np.random.default_rng(0)
    seen = []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        for _ in range(periods):
            seen.append(observation)
            action = np.array([1.0, rng.uniform(-0.2, 0.2)], dtype=np.float32)
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return seen


@pytest.fixture(scope="module")
def seen() -> list[dict[str, np.ndarray]]:
    return observations(range(6))


def test_never_a_colliding_velocity_where_the_window_has_a_free_one(seen: list[dict[str, np.ndarray]]) -> None:
    env = gym.make(dovs_gym.ENV_ID)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt
    shield = Shield(robot, dt, track_obstacles=False)
    rng = np.random.default_rng(1)
    replaced = collided = 0
    for observation in seen:
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        out, intervention, _ = shield.filter(observation, action)
        model = compute_dovs(observation, robot, shield.horizon)
        velocity = tuple(float(c) for c in observation["velocity"])
        reached = robot.track(*velocity, *robot.action_to_command(out), dt)[1]
        # Every velocity the shield commands is reached within the period: it checked what the robot will drive.
        assert np.allclose(reached, robot.action_to_command(out), atol=1e-9) or not intervention.intervened
        _, v, w = shield._window(velocity)
        if np.any(~np.asarray(model.collides(v, w))):
            assert not model.collides(*reached)
            assert intervention.free
        else:
            assert not intervention.free
            collided += 1
            latest = np.max(np.asarray(model.time_to_collision(v, w)))
            assert intervention.time_to_collision == pytest.approx(latest)
        replaced += intervention.intervened
    assert replaced > 20  # the random actions do collide, often
    assert collided < len(seen)


def test_a_free_action_passes_bit_for_bit(seen: list[dict[str, np.ndarray]]) -> None:
    env = gym.make(dovs_gym.ENV_ID)
    robot, dt = env.unwrapped.robot, env.unwrapped.dt
    shield = Shield(robot, dt, track_obstacles=False)
    passed = 0
    for observation in seen:
        model = compute_dovs(observation, robot, shield.horizon)
        velocity = tuple(float(c) for c in observation["velocity"])
        for action in np.array([[-1.0, 0.0], [0.3, 0.1], [1.0, -0.05], [0.1234567, 0.7654321]], dtype=np.float32):
            reached = robot.track(*velocity, *robot.action_to_command(action), dt)[1]
            out, intervention, _ = shield.filter(observation, action)
            if not model.collides(*reached):
                passed += 1
                assert not intervention.intervened and intervention.distance == 0.0
                assert out.dtype == np.float32 and np.array_equal(out, action)
            else:
                assert intervention.intervened and intervention.distance > 0.0
    assert passed > 20


def test_the_shield_keeps_a_go_to_goal_policy_from_collisions() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    seeker = GoalSeeker.from_env(env)
    shielded = DOVSShield.from_env(seeker, env)
    plain = [run_episode(seeker, env, seed).outcome for seed in range(4)]
    safe = [run_episode(shielded, env, seed).outcome for seed in range(4)]
    assert plain.count("collision") >= 3
    assert safe.count("collision") == 0
    assert 0 < shielded.interventions < shielded.decisions


@pytest.mark.parametrize(("check", "n_envs", "periods"), [("velocity", 3, 40), ("plan", 2, 15)])
def test_batched_calls_equal_one_shield_per_env(check: str, n_envs: int, periods: int) -> None:
    envs = [gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12) for _ in range(n_envs)]
    observations = [env.reset(seed=10 + i)[0] for i, env in enumerate(envs)]
    batched = DOVSShield.from_env(GoalSeeker.from_env(envs[0]), envs[0], check=check)
    singles = [DOVSShield.from_env(GoalSeeker.from_env(env), env, check=check) for env in envs]
    starts = np.ones(n_envs, dtype=bool)
    for _ in range(periods):
        batch = {key: np.stack([o[key] for o in observations]) for key in observations[0]}
        actions, _ = batched.predict(batch, None, starts)
        expected = [
            shield.predict(o, None, starts[i : i + 1])[0]
            for i, (shield, o) in enumerate(zip(singles, observations, strict=True))
        ]
        np.testing.assert_array_equal(actions, np.stack(expected))
        for i, env in enumerate(envs):
            observations[i], _, terminated, truncated, _ = env.step(actions[i])
            starts[i] = terminated or truncated
            if starts[i]:
                observations[i] = env.reset(seed=100 + i)[0]
    assert batched.decisions == n_envs * periods
    assert batched.interventions == sum(shield.interventions for shield in singles) > 0


def test_the_wrapped_policys_state_passes_through() -> None:
    env = gym.make(dovs_gym.ENV_ID)
    shield = DOVSShield.from_env(RandomPolicy(3), env)
    observation, _ = env.reset(seed=0)
    state = None
    for calls in range(3):
        _, state = shield.predict(observation, state)
        assert state == calls
    batch = {key: np.stack([value, value]) for key, value in observation.items()}
    actions, state = shield.predict(batch, state)
    assert actions.shape == (2, 2) and actions.dtype == np.float32 and state == 3


def test_the_wrapper_reports_the_shield_and_its_penalty() -> None:
    env = ShieldWrapper(gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12), penalty=0.5)
    check_env(env, warn=False)
    plain = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    env.reset(seed=4)
    plain.reset(seed=4)
    full_speed = np.array([1.0, 0.0], dtype=np.float32)
    intervened = 0
    for _ in range(60):
        observation, reward, terminated, truncated, info = env.step(full_speed)
        shield = info["shield"]
        # The wrapped env ran the shield's action: the plain env, sent the same, agrees bit for bit.
        expected, _, _, _, plain_info = plain.step(shield["action"])
        for key in expected:
            np.testing.assert_array_equal(observation[key], expected[key])
        assert "shield" not in plain_info and "shield" not in plain_info["rewards"]
        assert isinstance(reward, float) and reward == pytest.approx(sum(info["rewards"].values()))
        assert info["rewards"]["shield"] == (-0.5 if shield["intervened"] else 0.0)
        assert np.array_equal(shield["action"], full_speed) != shield["intervened"]
        intervened += shield["intervened"]
        if terminated or truncated:
            break
    assert intervened > 0 and not info["collision"]
    unpenalised = ShieldWrapper(gym.make(dovs_gym.ENV_ID))
    unpenalised.reset(seed=0)
    assert "shield" not in unpenalised.step(full_speed)[4]["rewards"]


def test_the_wrapper_starts_each_episode_afresh_and_filter_leaves_its_memory_as_it_was() -> None:
    kwargs = {"scenario": "crossing", "n_obstacles": 12, "obstacle_motion": "unicycle"}
    used, fresh = (ShieldWrapper(gym.make(dovs_gym.ENV_ID, **kwargs)) for _ in range(2))
    full_speed = np.array([1.0, 0.1], dtype=np.float32)
    used.reset(seed=2)
    for _ in range(3):
        used.step(full_speed)
    used.reset(seed=2)  # the tracks of the last episode, close by, are forgotten: it shields as a fresh wrapper does
    observation, _ = fresh.reset(seed=2)
    memory = None
    for _ in range(30):
        a, b = used.step(full_speed)[4]["shield"], fresh.step(full_speed)[4]["shield"]
        assert a.keys() == b.keys() and all(np.array_equal(a[key], b[key]) for key in a)
        tracks = (wrapper._memory.tracker._tracks for wrapper in (used, fresh))  # type: ignore[union-attr]
        assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(*tracks, strict=True))
        # The pure form: filter returns the next memory and leaves the one it is given as it was.
        _, _, after = fresh.shield.filter(observation, full_speed, memory)
        if memory is not None:
            before = [np.copy(field) for field in memory.tracker._tracks]
            fresh.shield.filter(observation, full_speed, memory)
            kept = memory.tracker._tracks  # the memory given, after a second filter of it
            assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(before, kept, strict=True))
        observation, memory = fresh._observation, after


def test_the_shield_takes_the_planners_robot_and_checks_its_arguments() -> None:
    env = gym.make(dovs_gym.ENV_ID, robot="crowdnav", dt=0.25)
    shield = DOVSShield(DOVSPlanner.from_env(env))
    assert shield.shield.robot is env.unwrapped.robot and shield.shield.dt == 0.25
    assert shield.shield.horizon == pytest.approx(1.0)  # CrowdNav's robot stops in 0.5 s
    with pytest.warns(UserWarning, match="no robot"), pytest.warns(UserWarning, match="no control period"):
        assert DOVSShield(RandomPolicy(0)).shield.horizon == pytest.approx(0.7 / 0.3 + 0.5)
    with pytest.raises(ValueError, match="horizon"):
        Shield(env.unwrapped.robot, 0.2, horizon=-1.0)
    with pytest.raises(ValueError, match="horizon"):
        Shield(env.unwrapped.robot, 0.2, horizon="3")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="wheel_steps"):
        Shield(env.unwrapped.robot, 0.2, wheel_steps=4.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="action"):
        Shield(env.unwrapped.robot, 0.2).filter(env.reset(seed=0)[0], np.array([np.nan, 0.0]))


def test_evaluate_shield_records_its_settings_and_rate(tmp_path: Path) -> None:
    out = tmp_path / "goal.json"
    argv = ["evaluate", "--policy", "goal", "--n-obstacles", "12", "--episodes", "3", "--quiet", "--json", str(out)]
    main([*argv, "--shield", "--shield-kwargs", '{"horizon": 3.0}'])
    document = json.loads(out.read_text())
    assert document["shield"] == {"kind": "dovs", "horizon": 3.0, "wheel_steps": 9, "track_obstacles": True}
    metrics, records = document["metrics"], document["records"]
    assert metrics["collision_rate"] == 0.0
    assert metrics["shield_rate"] == sum(r["shield_steps"] for r in records) / sum(r["steps"] for r in records) > 0
    main(argv)
    plain = json.loads(out.read_text())
    assert plain["shield"] is None and "shield_rate" not in plain["metrics"]
    assert plain["metrics"]["collision_rate"] > 0.5
    assert all(r["shield_steps"] == 0 for r in plain["records"])
    with pytest.raises(SystemExit, match="--shield too"):
        main([*argv, "--shield-kwargs", '{"horizon": 3.0}'])
    with pytest.raises(SystemExit, match="horizon"):
        main([*argv, "--shield", "--shield-kwargs", '{"horizon": -3.0}'])


def test_the_benchmark_labels_shielded_runs_apart(tmp_path: Path) -> None:
    ran = run_suite(["goal"], tmp_path, 2, 0, 1, progress=False, entries=["crossing-12"], shield={})
    assert list(ran) == [("goal+shield", "crossing-12")]
    document = ran[("goal+shield", "crossing-12")]
    assert document["shield"]["horizon"] == pytest.approx(0.7 / 0.3 + 0.5)
    assert (tmp_path / "goal+shield__crossing-12.json").is_file()
    # Read back, not run again: the settings recorded are those asked for on the entry's robot.
    written = (tmp_path / "goal+shield__crossing-12.json").stat().st_mtime_ns
    run_suite(["goal"], tmp_path, 2, 0, 1, progress=False, entries=["crossing-12"], shield={})
    assert (tmp_path / "goal+shield__crossing-12.json").stat().st_mtime_ns == written
