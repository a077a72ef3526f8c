"""Tests of a training run end to end: save, reload, evaluate through the harness; determinism; bad input."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.save_util import recursive_getattr
from stable_baselines3.common.vec_env import DummyVecEnv

import dovs_gym
from dovs_gym.evaluation import evaluate
from train.__main__ import main, parse
from train.agent import Agent, load_agent, stacked_space
from train.config import companion, load_hyperparams, read_config
from train.observations import make_observation
from train.run import (
    RunSettings,
    _close,
    _latest_state,
    _normalize_kwargs,
    _restore_replay_buffer,
    _resumed_seed,
    _whole,
    default_vec_env,
    train,
)
from train.ship import AGENTS_DIR
from train.trained_agent import check_trained_agent

TINY = """
crossing:
  n_envs: 2
  normalize: true
  n_steps: 128
  batch_size: 64
  n_epochs: 2
  policy_kwargs: {net_arch: [32, 32]}
  env_kwargs: {reward_weights: {collision: -20.0}}
crossing-dovs:
  n_envs: 2
  policy: MlpPolicy
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy_kwargs: {net_arch: [32]}
  observation_kwargs: {horizon: 2.0, n_v: 5, n_w: 8}
"""


@pytest.fixture(scope="module")
def hyperparams(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("hyperparams") / "ppo.yml"
    path.write_text(TINY)
    return path


def settings(out: Path, hyperparams: Path, **kwargs: object) -> RunSettings:
    defaults: dict[str, object] = {
        "algo": "ppo",
        "out": out,
        "n_obstacles": 6,
        "timesteps": 256,
        "vec_env": "dummy",
        "hyperparams": hyperparams,
        "eval_every": 0,
        "checkpoint_every": 0,
        "progress": False,
    }
    return RunSettings(**{**defaults, **kwargs})  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory, hyperparams: Path) -> Path:
    out = tmp_path_factory.mktemp("runs") / "tiny"
    return train(settings(out, hyperparams, timesteps=2048, eval_every=1024, eval_episodes=2, checkpoint_every=1024))


def test_tiny_run_writes_what_rebuilds_it(tiny_run: Path) -> None:
    out = tiny_run.parent
    for name in ("model.zip", "config.yml", "vecnormalize.pkl", "evaluations.csv", "learning_curve.png"):
        assert (out / name).is_file(), name
    assert not list(out.glob("*.partial.*"))  # each written whole, then put in place
    assert sorted(p.name for p in (out / "checkpoints").glob("*.zip")) == [
        "model_1024_steps.zip",
        "model_2048_steps.zip",
    ]
    assert list((out / "tb").rglob("events.out.tfevents.*"))
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["seed"] == 0 and config["algo"] == "ppo" and config["status"] == "done"
    assert config["trained_timesteps"] == 2048
    assert config["env_kwargs"] == {"reward_weights": {"collision": -20.0}, "scenario": "crossing", "n_obstacles": 6}
    assert config["observation"] == {"type": "raw", "params": {}}
    assert config["normalize"] == {"norm_obs": True, "norm_reward": False}
    assert config["hyperparams"]["n_steps"] == 128
    assert {"python", "stable-baselines3", "torch", "gymnasium", "dovs-gym"} <= set(config["versions"])
    rows = (out / "evaluations.csv").read_text().splitlines()
    assert rows[0].startswith("timesteps,success_rate,collision_rate") and [r.split(",")[0] for r in rows[1:]] == [
        "1024",
        "2048",
    ]


def test_tiny_run_reloads_and_evaluates_through_the_harness(tiny_run: Path) -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    agent = load_agent(tiny_run, env)
    assert isinstance(agent, Agent) and agent.normalizer is not None
    observation, _ = env.reset(seed=0)
    action, _ = agent.predict(observation)
    assert action.shape == (2,) and action.dtype == np.float32 and np.all(np.abs(action) <= 1.0)
    # A batch gives each observation's own action.
    observations = [env.step(action)[0] for _ in range(3)]
    batch = {key: np.stack([o[key] for o in observations]) for key in observations[0]}
    actions, _ = agent.predict(batch)
    np.testing.assert_allclose(actions, np.stack([agent.predict(o)[0] for o in observations]), rtol=1e-6)
    # The harness scores the object and the path alike (the path through make_policy and load_agent).
    by_object = evaluate(agent, scenario="crossing", n_obstacles=6, episodes=3, seed=0)
    by_path = evaluate(str(tiny_run), scenario="crossing", n_obstacles=6, episodes=3, seed=0)
    assert [r.outcome for r in by_object.records] == [r.outcome for r in by_path.records]
    assert set(by_path.metrics) >= {"success_rate", "collision_rate", "timeout_rate"}


def first_update(out: Path, hyperparams: Path, seed: int) -> dict[str, torch.Tensor]:
    """Return the policy's parameters after one rollout and one update (128 steps x 2 envs)."""
    path = train(settings(out, hyperparams, seed=seed, timesteps=256))
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    return load_agent(path, env).model.policy.state_dict()


def test_same_seed_gives_the_same_first_update(tmp_path: Path, hyperparams: Path) -> None:
    threads = torch.get_num_threads()
    torch.set_num_threads(3)
    try:
        train(settings(tmp_path / "threads", hyperparams, timesteps=256))
        assert torch.get_num_threads() == 3  # the caller's, back after the run's one thread and its updates'
    finally:
        torch.set_num_threads(threads)
    a = first_update(tmp_path / "a", hyperparams, seed=7)
    b = first_update(tmp_path / "b", hyperparams, seed=7)
    c = first_update(tmp_path / "c", hyperparams, seed=8)
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key
    assert any(not torch.equal(a[key], c[key]) for key in a)


def test_occupied_folder_is_refused_unless_resume_or_force(tmp_path: Path, hyperparams: Path) -> None:
    out = tmp_path / "run"
    train(settings(out, hyperparams, checkpoint_every=128))
    with pytest.raises(ValueError, match=r"holds another run .* --resume .* --force"):
        train(settings(out, hyperparams))
    with pytest.raises(ValueError, match=r"other \['seed'\]"):
        train(settings(out, hyperparams, seed=3, timesteps=512, resume=True))
    train(settings(out, hyperparams, timesteps=512, resume=True))
    assert yaml.safe_load((out / "config.yml").read_text())["trained_timesteps"] == 512
    (out / "unrelated.txt").write_text("kept")
    train(settings(out, hyperparams, force=True))
    assert yaml.safe_load((out / "config.yml").read_text())["trained_timesteps"] == 256
    assert (out / "unrelated.txt").read_text() == "kept"  # --force removes only what a run writes
    with pytest.raises(ValueError, match="no run to resume"):
        train(settings(tmp_path / "empty", hyperparams, resume=True))


def test_a_resume_passes_over_a_state_a_crash_cut_short(tiny_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "crashed"
    shutil.copytree(tiny_run.parent, out)
    config = {**read_config(out / "model.zip"), "status": "running"}  # a resume that crashed before it saved
    checkpoints = out / "checkpoints"
    (checkpoints / "model_2048_steps.zip").unlink()
    assert _latest_state(out, config) == out / "model.zip"  # the state that resume started from, 2048 steps
    whole = (out / "model.zip").read_bytes()
    (out / "model.zip").write_bytes(whole[: len(whole) // 2])  # cut inside the model (in its policy's own zip)
    assert _latest_state(out, config) == checkpoints / "model_1024_steps.zip"
    companion(checkpoints / "model_1024_steps.zip", "vecnormalize.pkl").unlink()  # cut before its statistics
    with pytest.raises(ValueError, match="neither a checkpoint nor a finished model"):
        _latest_state(out, config)


def test_a_count_may_be_written_as_yaml_reads_1e6() -> None:
    assert [_whole(value, "n_timesteps") for value in (1_000_000, "1e6", 1e6, "1.0e6")] == [1_000_000] * 4
    for value in ("lots", 2.5, True, None):
        with pytest.raises(ValueError, match="n_timesteps must be a whole number"):
            _whole(value, "n_timesteps")


def test_a_resumed_stretch_draws_from_seeds_no_table_uses() -> None:
    seeds = {_resumed_seed(seed, steps) for seed in (0, 1) for steps in (100_000, 1_000_000, 1_000_001)}
    assert len(seeds) == 6 and all(2**31 <= seed < 2**32 for seed in seeds)


def test_envs_that_ctrl_c_stopped_close_without_an_error() -> None:
    class Stopped(DummyVecEnv):
        def close(self) -> None:
            raise EOFError  # SubprocVecEnv's, its workers gone

    _close(Stopped([lambda: gym.make("CartPole-v1")]))


def test_model_of_another_observation_type_is_a_clear_error(tmp_path: Path, hyperparams: Path) -> None:
    tiny_run = train(settings(tmp_path / "raw", hyperparams))
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    model = tmp_path / "other" / "model.zip"
    model.parent.mkdir()
    model.write_bytes(tiny_run.read_bytes())
    config = yaml.safe_load(tiny_run.with_name("config.yml").read_text())
    config["observation"] = {"type": "dovs", "params": {}}
    (model.parent / "config.yml").write_text(yaml.safe_dump(config))
    with pytest.raises(ValueError, match="do not match"):
        load_agent(model, env)
    (model.parent / "config.yml").unlink()
    plain = load_agent(model, env)  # without a config: a plain SB3 model of the raw observation, no statistics
    assert type(plain.model).__name__ == "PPO" and plain.normalizer is None
    with pytest.raises(ValueError, match="do not match"):  # a raw observation of 8 obstacle slots, not 6
        load_agent(tiny_run, gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=8))


def test_cli_trains_on_the_dovs_observation(tmp_path: Path, hyperparams: Path) -> None:
    out = tmp_path / "dovs"
    args = ["--algo", "ppo", "--obs", "dovs", "--n-obstacles", "6", "--timesteps", "128", "--n-envs", "2"]
    main([*args, "--out", str(out), "--hyperparams", str(hyperparams), "--eval-every", "0", "--no-progress"])
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["vec_env"] == default_vec_env(2) and config["observation"]["params"]["n_v"] == 5
    assert config["command"].startswith("python -m train --algo ppo --obs dovs")
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=9)  # the grid does not depend on the count
    action, _ = load_agent(out / "model.zip", env).predict(env.reset(seed=0)[0])
    assert action.shape == (2,)


FINE_TUNE = """
crossing:
  n_envs: 2
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 128
  batch_size: 64
  n_epochs: 1
  learning_rate: 0.0
  policy_kwargs: {net_arch: [32, 32], log_std_init: -2.0}
"""


def test_a_run_goes_on_from_a_trained_agent_with_its_own_hyperparameters(tiny_run: Path, tmp_path: Path) -> None:
    path = tmp_path / "ppo.yml"
    path.write_text(FINE_TUNE)
    out = train(settings(tmp_path / "tuned", path, trained_agent=tiny_run))
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    agent, tuned = load_agent(tiny_run, env), load_agent(out, env)
    assert tuned.model.n_epochs == 1 and tuned.model.learning_rate == 0.0  # the run's, not the agent's (2, 3e-4)
    # At a learning rate of 0 the weights stay the agent's; the log std restarts from the file's log_std_init.
    before, after = agent.model.policy.state_dict(), tuned.model.policy.state_dict()
    for key in before:
        expected = torch.full_like(before[key], -2.0) if key == "log_std" else before[key]
        assert torch.equal(after[key], expected), key
    # The observation statistics go on from the agent's, over the run's first reset of its 2 envs and its 256 steps.
    assert agent.normalizer is not None and tuned.normalizer is not None
    counts = agent.normalizer.obs_rms["velocity"].count, tuned.normalizer.obs_rms["velocity"].count
    assert counts[1] == pytest.approx(counts[0] + 2 + 256)
    assert tuned.normalizer.norm_reward and not agent.normalizer.norm_reward  # the run's options, the agent's counts
    config = yaml.safe_load(out.with_name("config.yml").read_text())
    assert config["trained_agent"]["path"] == str(tiny_run) and "pretrained" not in config
    path.write_text(FINE_TUNE.replace("[32, 32]", "[64]"))
    with pytest.raises(ValueError, match=r"policy_kwargs \['net_arch'\] differ from the agent's"):
        train(settings(tmp_path / "other-networks", path, trained_agent=tiny_run))
    with pytest.raises(ValueError, match="learnt from the observation"):
        train(settings(tmp_path / "other-observation", path, obs="dovs", trained_agent=tiny_run))
    path.write_text(FINE_TUNE.replace("{norm_obs: true, norm_reward: true}", "false"))
    with pytest.raises(ValueError, match="learnt from observations normalised"):
        train(settings(tmp_path / "unnormalised", path, trained_agent=tiny_run))
    path.write_text("crossing:\n  normalize: true\n")
    with pytest.raises(ValueError, match="is a ppo agent, not sac"):
        train(settings(tmp_path / "sac", path, algo="sac", trained_agent=tiny_run))
    assert parse(["--algo", "ppo", "--out", "x", "-i", str(tiny_run)]).trained_agent == tiny_run
    shipped = parse(["--algo", "ppo", "--out", "x", "-i", "ppo_dovs"]).trained_agent  # a shipped agent, by its name
    assert shipped == AGENTS_DIR / "ppo_dovs.zip" and shipped.is_file()
    with pytest.raises(SystemExit):  # argparse's error, naming the shipped agents
        parse(["--algo", "ppo", "--out", "x", "-i", "no_such_agent"])


def _fit(path: Path, section: dict[str, Any], n_obstacles: int = 6, algo: str = "ppo") -> dict[str, str]:
    """Return `check_trained_agent`'s record of the agent at ``path`` for a run of ``section`` on crossing's raw
    observation."""
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=n_obstacles)
    unwrapped: Any = env.unwrapped
    observation = make_observation("raw", unwrapped.robot)
    normalize = _normalize_kwargs(None, section.get("normalize", False))
    return check_trained_agent(
        path, algo, observation, env.observation_space, normalize, section, unwrapped.robot, unwrapped.dt
    )


def test_a_trained_agent_is_checked_against_the_run_before_its_folder_is_touched(
    tiny_run: Path, tmp_path: Path
) -> None:
    section = yaml.safe_load(FINE_TUNE)["crossing"]
    assert _fit(tiny_run, section)["sha256"] == hashlib.sha256(tiny_run.read_bytes()).hexdigest()[:16]
    # Networks written otherwise but built alike are the agent's; others are not.
    alike = {**section, "policy_kwargs": {"net_arch": {"pi": [32, 32], "vf": [32, 32]}, "activation_fn": "tanh"}}
    assert _fit(tiny_run, alike)["path"] == str(tiny_run)
    with pytest.raises(ValueError, match=r"policy_kwargs \['activation_fn'\] differ"):
        _fit(tiny_run, {**section, "policy_kwargs": {"net_arch": [32, 32], "activation_fn": "relu"}})
    # Normalised rewards alone do not feed the weights other inputs; raw observations do.
    with pytest.raises(ValueError, match=r"normalised \(VecNormalize, keys \[.*\]\), this run's are not normalised"):
        _fit(tiny_run, {**section, "normalize": {"norm_obs": False, "norm_reward": True}})
    with pytest.raises(ValueError, match=r"this run's are normalised \(keys \['velocity'\]\)"):
        _fit(tiny_run, {**section, "normalize": {"norm_obs_keys": ["velocity"]}})
    with pytest.raises(ValueError, match="takes observations"):  # another number of obstacle slots
        _fit(tiny_run, section, n_obstacles=12)
    # A plain SB3 model names its algorithm by its policy.
    plain = tmp_path / "plain.zip"
    PPO("MultiInputPolicy", gym.make(dovs_gym.ENV_ID, n_obstacles=6), n_steps=64, device="cpu").save(plain)
    with pytest.raises(ValueError, match="is a ppo agent, not sac"):
        _fit(plain, {"normalize": False}, algo="sac")
    assert _fit(plain, {})["path"] == str(plain)
    # --force would remove an agent that lies among the run's own files before loading it: refused, and kept.
    out = tmp_path / "in-place"
    shutil.copytree(tiny_run.parent, out)
    path = tmp_path / "ppo.yml"
    path.write_text(FINE_TUNE)
    with pytest.raises(ValueError, match="which a new run there replaces"):
        train(settings(out, path, trained_agent=out / "checkpoints" / "model_1024_steps.zip", force=True))
    assert (out / "checkpoints" / "model_1024_steps.zip").is_file() and (out / "model.zip").is_file()
    with pytest.raises(ValueError, match="policy_kwargs"):  # checked before --force clears the folder
        path.write_text(FINE_TUNE.replace("[32, 32]", "[64]"))
        train(settings(out, path, trained_agent=tiny_run, force=True))
    assert (out / "model.zip").is_file()


@pytest.mark.parametrize("name", sorted(p.stem for p in Path("train/agents").glob("*.zip")))
def test_every_shipped_agent_fits_a_run_of_its_own_settings(name: str) -> None:
    path = Path("train/agents") / f"{name}.zip"
    config = read_config(path)
    section = {key: value for key, value in config["hyperparams"].items() if key != "pretrain"}
    section["observation_kwargs"] = config["observation"]["params"]  # older configs left the grid's defaults out
    env = gym.make(dovs_gym.ENV_ID, **config["env_kwargs"])
    unwrapped = env.unwrapped
    observation = make_observation(
        config["observation"]["type"], unwrapped.robot, section["observation_kwargs"], unwrapped.dt
    )
    space = stacked_space(observation.space(env.observation_space), int(section.get("frame_stack", 1)))
    normalize = _normalize_kwargs(None, config["normalize"])
    record = check_trained_agent(
        path, config["algo"], observation, space, normalize, section, unwrapped.robot, unwrapped.dt
    )
    assert record["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def test_auto_picks_subprocess_envs_only_where_there_are_cores_to_run_them() -> None:
    assert default_vec_env(8, cores=2) == "dummy" and default_vec_env(8, cores=16) == "subproc"
    assert default_vec_env(1, cores=16) == "dummy"


def test_cli_rejects_bad_input_clearly(tmp_path: Path, hyperparams: Path) -> None:
    with pytest.raises(SystemExit, match="unknown algorithm 'a2c'"):
        main(["--algo", "a2c", "--out", str(tmp_path / "x")])
    with pytest.raises(SystemExit, match="unknown observation type 'image'"):
        main(["--algo", "ppo", "--obs", "image", "--out", str(tmp_path / "x")])
    bad = tmp_path / "bad.yml"
    bad.write_text("crossing:\n  n_step: 128\n")
    with pytest.raises(SystemExit, match=r"unknown hyperparameters \['n_step'\]"):
        main(["--algo", "ppo", "--out", str(tmp_path / "x"), "--hyperparams", str(bad)])
    with pytest.raises(SystemExit, match="unknown scenario 'maze'"):
        main(["--algo", "ppo", "--scenario", "maze", "--out", str(tmp_path / "x"), "--hyperparams", str(hyperparams)])


def test_shipped_agent_loads_from_its_companion_files(tiny_run: Path, tmp_path: Path) -> None:
    from train.ship import ship

    shipped = ship(tiny_run.parent, "tiny", tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("tiny")) == [
        "tiny.config.yml",
        "tiny.png",
        "tiny.vecnormalize.pkl",
        "tiny.zip",
    ]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp-")]
    # A run without the statistics it names is refused before anything is written over the shipped agent.
    broken = tmp_path / "broken"
    shutil.copytree(tiny_run.parent, broken)
    (broken / "vecnormalize.pkl").unlink()
    before = shipped.read_bytes()
    with pytest.raises(ValueError, match=r"vecnormalize\.pkl is missing"):
        ship(broken, "tiny", tmp_path)
    assert shipped.read_bytes() == before
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    observation, _ = env.reset(seed=1)
    checkpoint = ship(tiny_run.parent, "early", tmp_path, checkpoint=1024)
    assert yaml.safe_load(checkpoint.with_name("early.config.yml").read_text())["trained_timesteps"] == 1024
    assert load_agent(checkpoint, env).model.num_timesteps == 1024
    np.testing.assert_array_equal(
        load_agent(shipped, env).predict(observation)[0], load_agent(tiny_run, env).predict(observation)[0]
    )
    # A run's own checkpoint loads with the run's config and its own normalisation, as shipping it does.
    own = load_agent(tiny_run.parent / "checkpoints" / "model_1024_steps.zip", env)
    assert own.normalizer is not None
    np.testing.assert_array_equal(own.predict(observation)[0], load_agent(checkpoint, env).predict(observation)[0])


OFF_POLICY = """
crossing:
  n_envs: 2
  normalize: true
  learning_starts: 64
  buffer_size: 1000
  batch_size: 32
  train_freq: 8
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.2
  policy_kwargs: {net_arch: [16, 16]}
"""


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_algorithms_train_and_reload(algo: str, tmp_path: Path) -> None:
    file = tmp_path / f"{algo}.yml"
    file.write_text(OFF_POLICY if algo == "td3" else OFF_POLICY.replace("  noise_type: normal\n  noise_std: 0.2\n", ""))
    path = train(
        settings(tmp_path / algo, file, algo=algo, timesteps=160, checkpoint_every=80, save_replay_buffer=True)
    )
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6)
    agent = load_agent(path, env)
    assert type(agent.model).__name__ == algo.upper() and agent.model.num_timesteps == 160
    assert evaluate(agent, scenario="crossing", n_obstacles=6, episodes=1, seed=0).episodes == 1
    # A resume loads the replay buffer saved with the state it continues: the checkpoint's of 80 steps of 2 envs,
    # saved by SB3's callback before the 40th vector step's transitions are stored...
    checkpoint = path.parent / "checkpoints" / "model_80_steps.zip"
    resumed = type(agent.model).load(checkpoint)
    buffer = companion(checkpoint, "replay_buffer.pkl")
    _restore_replay_buffer(resumed, buffer, 64)
    assert resumed.replay_buffer.size() == 39
    # ... and without one (or with one a crash cut short) refills the empty buffer for the hyperparameters'
    # learning_starts steps before it updates, however often the run was resumed so.
    for _ in range(2):
        with pytest.warns(UserWarning, match="no replay buffer"):
            _restore_replay_buffer(resumed, tmp_path / "missing.pkl", 64)
        assert resumed.learning_starts == 64 + 80
    cut = tmp_path / "cut.pkl"
    cut.write_bytes(buffer.read_bytes()[: buffer.stat().st_size // 2])
    with pytest.warns(UserWarning, match="cut short"):
        _restore_replay_buffer(resumed, cut, 64)
    assert resumed.learning_starts == 64 + 80
    # A shipped agent leaves out the state of every optimizer (the actor's and the critic's, SAC's entropy's).
    from train.ship import ship

    shipped = type(agent.model).load(ship(path.parent, algo, tmp_path / "agents"))
    optimizers = [name for name in shipped._get_torch_save_params()[0] if name.endswith("optimizer")]
    assert len(optimizers) == (3 if algo == "sac" else 2)
    assert all(not recursive_getattr(shipped, name).state for name in optimizers)
    if algo == "sac":  # its learned entropy coefficient does not go on as a fixed one
        file.write_text(file.read_text() + "  ent_coef: 0.1\n")
        with pytest.raises(ValueError, match=r"a learned \('auto'\) and a fixed entropy coefficient"):
            train(settings(tmp_path / "fixed", file, algo=algo, timesteps=160, trained_agent=path))
        # A fixed coefficient is the run's, not the agent's that SB3's load would restore.
        fixed = train(settings(tmp_path / "fixed-agent", file, algo=algo, timesteps=96))
        file.write_text(file.read_text().replace("ent_coef: 0.1", "ent_coef: 0.05"))
        tuned = train(settings(tmp_path / "fixed-tuned", file, algo=algo, timesteps=96, trained_agent=fixed))
        assert float(type(agent.model).load(fixed).ent_coef_tensor) == pytest.approx(0.1)
        assert float(type(agent.model).load(tuned).ent_coef_tensor) == pytest.approx(0.05)


def test_a_scenarios_dovs_run_falls_back_to_the_grids_defaults(tmp_path: Path) -> None:
    key, section = load_hyperparams("ppo", "head_on", "dovs")
    assert key == "default-dovs" and section["policy"] == "MlpPolicy" and section["normalize"] is False
    assert load_hyperparams("ppo", "crossing", "dovs")[1] == section  # crossing's is the grid's defaults
    assert load_hyperparams("ppo", "head_on", "raw")[0] == "default"
    file = tmp_path / "ppo.yml"
    # No section of the grid: crossing's, for the raw Dict.
    file.write_text(TINY.split("crossing-dovs:")[0].replace("crossing:\n", "crossing:\n  policy: MultiInputPolicy\n"))
    with pytest.raises(ValueError, match="MultiInputPolicy does not take the dovs observation"):
        train(settings(tmp_path / "run", file, obs="dovs"))


def test_zoo_style_normalize_strings_are_read_or_refused() -> None:
    from train.run import _normalize_kwargs

    assert _normalize_kwargs(None, "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 5.0}") == {
        "norm_obs": True,
        "norm_reward": True,
        "clip_obs": 5.0,
    }
    assert _normalize_kwargs(None, "False") is False
    for bad in ("yes please", 3, [1]):
        with pytest.raises(ValueError, match="normalize: expected"):
            _normalize_kwargs(None, bad)
    with pytest.raises(ValueError, match="save_replay_buffer"):
        train(RunSettings(algo="ppo", out=Path("unused"), save_replay_buffer=True))
