"""The evaluation harness: metrics by hand, seeds, workers, files and bad input."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import dovs_gym
from dovs_gym.cli import main
from dovs_gym.evaluation import EpisodeRecord, evaluate, make_policy, policy_names, run_episode, summarize
from planners import DWAPlanner, GoalSeeker

ROOT = Path(__file__).resolve().parents[2]


def record(
    seed: int, outcome: str, time: float, length: float, clearance: float, ms: tuple[float, ...], close: int = 0
) -> EpisodeRecord:
    return EpisodeRecord(seed, outcome, time, length, clearance, len(ms), close, float(np.mean(ms)), max(ms), ms)


def test_metrics_of_hand_made_episodes() -> None:
    records = [
        record(0, "success", 12.0, 8.5, 0.40, (1.0, 2.0)),
        record(1, "success", 14.0, 9.5, 0.20, (3.0,)),
        record(2, "collision", 3.0, 2.0, 0.0, (4.0, 5.0), close=2),
        record(3, "timeout", 50.0, 1.0, 1.00, (6.0, 7.0, 8.0, 9.0, 10.0)),
    ]
    metrics = summarize(records)
    assert metrics["success_rate"] == 0.5
    assert metrics["collision_rate"] == 0.25
    assert metrics["timeout_rate"] == 0.25
    assert metrics["time_to_goal"] == 13.0  # successes only
    assert metrics["path_length"] == 9.0
    assert metrics["min_clearance"] == pytest.approx((0.4 + 0.2 + 0.0 + 1.0) / 4)
    assert metrics["discomfort_frequency"] == 2 / 10  # of every step of every episode
    # Every decision of every episode: 1..10 ms.
    assert metrics["decision_ms_median"] == 5.5
    assert metrics["decision_ms_p95"] == pytest.approx(np.percentile(np.arange(1, 11), 95))


def test_no_success_means_no_time_to_goal() -> None:
    metrics = summarize([record(0, "collision", 3.0, 2.0, 0.0, (1.0,))])
    assert math.isnan(metrics["time_to_goal"]) and math.isnan(metrics["path_length"])


def test_run_episode_measures_the_episode() -> None:
    env = gym.make(dovs_gym.ENV_ID, n_obstacles=0)
    episode = run_episode(GoalSeeker.from_env(env), env, seed=0)
    assert episode.outcome == "success"
    assert episode.path_length == pytest.approx(8.0 - 0.3, abs=0.05)  # straight to the goal's edge
    assert episode.time == pytest.approx(episode.steps * 0.2)
    assert math.isinf(episode.min_clearance) and episode.discomfort_steps == 0
    assert len(episode.decision_ms) == episode.steps and episode.decision_ms_max >= episode.decision_ms_mean > 0


def test_same_seeds_same_outcomes_with_one_and_two_jobs() -> None:
    one = evaluate("goal", scenario="mixed", episodes=8, seed=5, jobs=1)
    two = evaluate("goal", scenario="mixed", episodes=8, seed=5, jobs=2)
    assert [r.seed for r in one.records] == list(range(5, 13))
    assert [r.row() | {"decision_ms_mean": 0, "decision_ms_max": 0} for r in one.records] == [
        r.row() | {"decision_ms_mean": 0, "decision_ms_max": 0} for r in two.records
    ]


def test_cli_writes_the_contract_json_and_csv(tmp_path: pytest.TempPathFactory) -> None:
    out = tmp_path / "goal.json"  # type: ignore[operator]
    rows = tmp_path / "goal.csv"  # type: ignore[operator]
    argv = ["evaluate", "--policy", "goal", "--scenario", "crossing", "--n-obstacles", "3"]
    main(
        [
            *argv,
            "--obstacle-speed",
            "0.2",
            "0.4",
            "--episodes",
            "4",
            "--seed",
            "2",
            "--quiet",
            "--json",
            str(out),
            "--csv",
            str(rows),
        ]
    )
    document = json.loads(out.read_text())
    assert {"policy", "scenario", "n_obstacles", "episodes", "seed", "metrics"} <= set(document)
    assert (document["policy"], document["n_obstacles"], document["episodes"], document["seed"]) == ("goal", 3, 4, 2)
    assert set(document["metrics"]) >= {
        "success_rate",
        "collision_rate",
        "timeout_rate",
        "time_to_goal",
        "path_length",
        "min_clearance",
        "decision_ms_median",
        "decision_ms_p95",
    }
    assert document["env_kwargs"] == {"obstacle_speed": [0.2, 0.4]}
    assert document["shield"] is None and document["version"] == dovs_gym.__version__
    assert all(0 <= r["discomfort_steps"] <= r["steps"] for r in document["records"])
    assert len(rows.read_text().splitlines()) == 5


@pytest.mark.parametrize(
    ("policy", "message"),
    [("walk", "unknown policy 'walk'"), ("missing/agent.zip", "does not exist"), ("agent.pkl", "unknown policy")],
)
def test_bad_policy_is_a_clear_error(policy: str, message: str, capsys) -> None:  # type: ignore[no-untyped-def]
    env = gym.make(dovs_gym.ENV_ID)
    with pytest.raises(ValueError, match=message):
        make_policy(policy, env)
    with pytest.raises(SystemExit) as error:  # the harness's error, or argparse's for a name it knows none of
        main(["evaluate", "--policy", policy, "--episodes", "1", "--quiet"])
    assert re.search(message, f"{error.value} {capsys.readouterr().err}")


def test_bad_scenario_and_counts_fail_before_any_episode() -> None:
    with pytest.raises(SystemExit, match="known scenarios"):
        main(["evaluate", "--policy", "goal", "--scenario", "mall", "--quiet"])
    with pytest.raises(ValueError, match="episodes"):
        evaluate("goal", episodes=0)


def test_benchmark_writes_a_leaderboard_and_resumes(tmp_path: pytest.TempPathFactory, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "results"  # type: ignore[operator]
    main(["benchmark", "--policies", "goal", "--episodes", "2", "--jobs", "1", "--out", str(out), "--quiet"])
    table = (out / "leaderboard.md").read_text()
    assert "### crossing-6" in table and "| goal | 0.0% | 100.0% |" in table
    assert (out / "success_vs_obstacles.png").stat().st_size > 0 and (out / "time_to_goal.png").stat().st_size > 0
    before = (out / "goal__mixed.json").stat().st_mtime_ns
    main(["benchmark", "--policies", "goal", "--episodes", "2", "--jobs", "1", "--out", str(out), "--quiet"])
    assert (out / "goal__mixed.json").stat().st_mtime_ns == before  # read back, not run again
    main(["benchmark", "--policies", "vo", "--entries", "head_on", "--episodes", "2", "--jobs", "1", "--out", str(out)])
    table = (out / "leaderboard.md").read_text()
    assert "| goal | 0.0% | 100.0% |" in table.split("### crossing-6")[1]  # earlier runs in the folder stay
    assert "| vo |" in table.split("### head_on")[1].split("###")[0] and "| vo |" not in table.split("### head_on")[0]


def test_render_writes_an_animated_gif(tmp_path: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    from PIL import Image

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    gif = tmp_path / "episode.gif"  # type: ignore[operator]
    main(["render", "--policy", "goal", "--scenario", "crossing", "--seed", "0", "--out", str(gif)])
    with Image.open(gif) as image:
        assert image.n_frames > 5


# --- policies found through entry points ------------------------------------------------------------------------

_THIRD_PARTY = """
import numpy as np


class Cruise:
    def __init__(self, env, speed=0.0):
        self.action = env.unwrapped.robot.command_to_action(speed, 0.0)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.action, state


def make(env, **options):
    return Cruise(env, **options)
"""


@pytest.fixture
def third_party(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Install a distribution of one module that declares the policy ``cruise`` (drive straight ahead at
    ``speed``, by default standing still) in the ``dovs_gym.policies`` group, on ``sys.path``; return its folder."""
    (tmp_path / "cruise_policy.py").write_text(_THIRD_PARTY)
    info = tmp_path / "cruise_policy-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: cruise-policy\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[dovs_gym.policies]\ncruise = cruise_policy:make\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_the_project_declares_its_planners_as_entry_points() -> None:
    assert {"dovs", "dwa", "vo", "orca", "goal"} <= set(policy_names())
    env = gym.make(dovs_gym.ENV_ID)
    dwa = make_policy("dwa", env, horizon=2.0, n_w=9)
    assert isinstance(dwa, DWAPlanner) and (dwa.horizon, dwa.n_w) == (2.0, 9)
    with pytest.raises(TypeError, match="gain"):
        make_policy("goal", env, gain=1.0)


def test_unknown_policy_lists_the_installed_ones(third_party: Path) -> None:
    with pytest.raises(ValueError, match="unknown policy 'walk'") as error:
        make_policy("walk", gym.make(dovs_gym.ENV_ID))
    assert "cruise, dovs, dwa, goal, orca, vo" in str(error.value) and ".zip" in str(error.value)


def test_a_third_party_policy_is_found_by_its_entry_point(third_party: Path) -> None:
    assert "cruise" in policy_names()
    env = gym.make(dovs_gym.ENV_ID, n_obstacles=0, goal_distance=6.0)
    policy = make_policy("cruise", env, speed=0.7)
    assert type(policy).__module__ == "cruise_policy"
    # Full speed straight at the goal ahead reaches it; the default, standing still, never does. Two worker
    # processes build the policy with the same options.
    kwargs = {"n_obstacles": 0, "episodes": 2, "env_kwargs": {"goal_distance": 6.0}}
    driven = evaluate("cruise", jobs=2, policy_kwargs={"speed": 0.7}, **kwargs)  # type: ignore[arg-type]
    assert driven.metrics["success_rate"] == 1.0
    assert driven.metrics["path_length"] == pytest.approx(6.0 - 0.3, abs=0.05)  # to the goal's edge
    standing = evaluate("cruise", jobs=1, **kwargs)  # type: ignore[arg-type]
    assert standing.metrics["timeout_rate"] == 1.0


def test_the_cli_evaluates_a_third_party_policy(third_party: Path, tmp_path: Path) -> None:
    out = tmp_path / "cruise.json"
    path = os.pathsep.join([str(third_party), str(ROOT), os.environ.get("PYTHONPATH", "")])
    argv = ["evaluate", "--policy", "cruise", "--n-obstacles", "0", "--episodes", "2", "--quiet", "--json", str(out)]
    argv += ["--env-kwargs", '{"goal_distance": 6.0}', "--policy-kwargs", '{"speed": 0.7}']
    subprocess.run(
        [sys.executable, "-m", "dovs_gym.cli", *argv],
        env={**os.environ, "PYTHONPATH": path},
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    document = json.loads(out.read_text())
    assert (document["policy"], document["metrics"]["success_rate"]) == ("cruise", 1.0)
    assert (document["env_kwargs"], document["policy_kwargs"]) == ({"goal_distance": 6.0}, {"speed": 0.7})


def test_the_simulator_imports_no_policy() -> None:
    code = textwrap.dedent(
        """
        import sys
        import dovs_gym, dovs_gym.env, dovs_gym.world, dovs_gym.evaluation, dovs_gym.cli, dovs_gym.benchmark
        import gymnasium as gym
        gym.make(dovs_gym.ENV_ID).reset(seed=0)
        policies = {"planners", "train", "torch", "stable_baselines3"}
        print(",".join(sorted({name.split(".")[0] for name in sys.modules} & policies)))
        """
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True, capture_output=True, text=True)
    assert result.stdout.strip() == ""


def test_intervals() -> None:
    from dovs_gym.benchmark import mean_interval, wilson_interval

    # Wilson's interval of 0 in 10 and 10 in 10 stays inside [0, 1] and off the point; 50 in 100 is +- 9.6 points.
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert wilson_interval(50, 100) == pytest.approx((0.4038, 0.5962), abs=1e-4)
    mean, lo, hi = mean_interval([1.0, 2.0, 3.0])
    assert (mean, hi - mean, mean - lo) == pytest.approx((2.0, 4.303 / 3**0.5, 4.303 / 3**0.5), abs=1e-3)
    # One value has a mean but no interval: not one of zero width.
    mean, lo, hi = mean_interval([12.2])
    assert mean == 12.2 and math.isnan(lo) and math.isnan(hi)


def test_the_ladder_runs_resumes_and_reruns_what_changed(tmp_path: Path) -> None:
    from dovs_gym.benchmark import LADDER

    out = tmp_path / "ladder"
    cells = ["crossing-3-fast-unicycle", "crowd-3", "circle_crossing"]
    arguments = ["benchmark", "--suite", "ladder", "--policies", "goal", "--episodes", "2", "--jobs", "1"]
    main([*arguments, "--out", str(out), "--quiet", "--entries", *cells])
    table = (out / "ladder.md").read_text()
    assert "crossing-3-fast-unicycle" in table and "[" in table
    assert (out / "ladder_success.png").is_file() and (out / "ladder_time.png").is_file()
    board = (out / "leaderboard.md").read_text()  # the leaderboard's rows for every cell run
    assert all(f"### {cell}" in board for cell in cells) and "| goal |" in board
    crowdnav = (out / "crowdnav.md").read_text()  # CrowdNav's protocol beside its paper's figures
    assert "| goal |" in crowdnav and "SARL (CrowdNav's paper)" in crowdnav and "%" in crowdnav.split("| goal |")[1]
    document = json.loads((out / "goal__crowd-3.json").read_text())
    assert document["source"] and document["scenario"] == "crowd" and document["n_obstacles"] == 3
    stamp = (out / "goal__crowd-3.json").stat().st_mtime_ns
    earlier = "| goal (an earlier version, 0000000) | 1% | 99% | 8.0 | - | 500 (seeds 0..499) |"
    left_out = "| dwa | 73% | 26% | 12.4 | 500 |"  # a policy this run leaves out, in an older table's columns
    (out / "crowdnav.md").write_text(crowdnav.replace("| goal |", f"{earlier}\n{left_out}\n| goal |"))
    main([*arguments, "--out", str(out), "--quiet", "--entries", *cells])
    assert (out / "goal__crowd-3.json").stat().st_mtime_ns == stamp  # read back, not run again
    rows = (out / "crowdnav.md").read_text().splitlines()  # the rows of other policies are kept, the rest rewritten
    assert rows.count(earlier) == rows.count(left_out) == 1 and sum(r.startswith("| goal |") for r in rows) == 1
    assert rows.index(left_out) < [r.startswith("| goal |") for r in rows].index(True) < rows.index(earlier)
    assert sum(r.startswith("| SARL (CrowdNav's paper)") for r in rows) == 1
    assert len(rows) == len(crowdnav.splitlines()) + 2
    document["source"] = "another"
    (out / "goal__crowd-3.json").write_text(json.dumps(document))
    main([*arguments, "--out", str(out), "--quiet", "--entries", "crowd-3"])
    assert json.loads((out / "goal__crowd-3.json").read_text())["source"] != "another"  # run again
    document = json.loads((out / "goal__crowd-3.json").read_text())
    (out / "goal__crowd-3.json").write_text(json.dumps(document | {"version": "0.0.1"}))
    main([*arguments, "--out", str(out), "--quiet", "--entries", "crowd-3"])
    assert json.loads((out / "goal__crowd-3.json").read_text())["version"] == dovs_gym.__version__  # run again
    assert len(LADDER) == 25 and len({cell.name for cell in LADDER}) == 25


def test_a_policys_fingerprint_covers_its_own_code_and_not_the_other_planners() -> None:
    from dovs_gym.evaluation import _imported_files, source_fingerprint

    root = Path(dovs_gym.__file__).resolve().parents[1]
    project = {"dovs_gym", "planners"}
    dwa = {str(p.relative_to(root)) for p in _imported_files("planners.dwa", project)}
    assert {"planners/dwa.py", "planners/rollout.py", "dovs_gym/robot.py"} <= dwa
    assert not any(name.startswith("planners/dovs/") for name in dwa)
    # Only the project's packages: numpy and scipy are imported too, but are the environment's, not the source.
    assert all(name.startswith(("planners/", "dovs_gym/")) for name in dwa)
    dovs = {str(p.relative_to(root)) for p in _imported_files("planners.dovs.planner", project)}
    assert {"planners/dovs/planner.py", "planners/dovs/model.py", "planners/dovs/optimize.py"} <= dovs
    assert source_fingerprint("dwa") != source_fingerprint("dovs") == source_fingerprint("dovs")


def test_no_fingerprint_reads_code_that_makes_no_result_where_imports_reach_it(monkeypatch: pytest.MonkeyPatch) -> None:
    from dovs_gym.evaluation import _NOT_RESULTS, source_fingerprint

    read: list[Path] = []
    read_bytes = Path.read_bytes

    def recorded(path: Path) -> bytes:
        read.append(path)
        return read_bytes(path)

    monkeypatch.setattr(Path, "read_bytes", recorded)
    for policy, shielded in [("dovs", False), ("dovs", True), ("goal", True), ("orca", False)]:
        read.clear()
        source_fingerprint(policy, shielded)
        names = {path.name for path in read}
        assert "env.py" in names and not names & _NOT_RESULTS, (policy, shielded)  # the shield imports dovs_gym.env


def test_a_saved_agents_fingerprint_covers_the_planner_code_its_observation_is_built_with() -> None:
    from dovs_gym.evaluation import _PROJECT_PACKAGES, _imported_files, source_fingerprint

    root = Path(dovs_gym.__file__).resolve().parents[1]
    # A .zip agent's loader is train.agent, whose observations (the DOVS grid) come from planners/.
    agent = {str(p.relative_to(root)) for p in _imported_files("train.agent", set(_PROJECT_PACKAGES))}
    assert {"train/agent.py", "train/observations.py", "planners/dovs/model.py", "planners/tracking.py"} <= agent
    # A policy object's class module is followed as a named policy's entry point is.
    from planners import DOVSPlanner

    module = DOVSPlanner.__module__
    assert source_fingerprint("DOVSPlanner", module=module) == source_fingerprint("dovs") != source_fingerprint()


def test_a_saved_agents_fingerprint_covers_its_config_and_normalisation(tmp_path: Path) -> None:
    from dovs_gym.evaluation import source_fingerprint

    shipped = Path(dovs_gym.__file__).resolve().parents[1] / "train" / "agents"
    for name in ("ppo_raw.zip", "ppo_raw.config.yml", "ppo_raw.vecnormalize.pkl"):
        (tmp_path / name).write_bytes((shipped / name).read_bytes())
    agent = str(tmp_path / "ppo_raw.zip")
    before = source_fingerprint(agent)
    config = tmp_path / "ppo_raw.config.yml"
    config.write_text(config.read_text().replace("normalize:", "normalize: false\nnormalize_was:", 1))
    edited = source_fingerprint(agent)
    (tmp_path / "ppo_raw.vecnormalize.pkl").unlink()
    assert len({before, edited, source_fingerprint(agent)}) == 3


def test_a_fingerprint_follows_relative_imports_and_a_scripts_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dovs_gym.evaluation import _imported_files, source_fingerprint

    package = tmp_path / "plug"
    package.mkdir()
    (package / "__init__.py").write_text("from .policy import Policy\n")
    (package / "policy.py").write_text("from .helper import gain\n\n\nclass Policy:\n    pass\n")
    (package / "helper.py").write_text("gain = 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    found = {p.name for p in _imported_files("plug.policy", {"plug"})}
    assert found == {"__init__.py", "policy.py", "helper.py"}
    # A policy class of a script (__main__) is fingerprinted by the script's file; of a notebook or a shell, which
    # have no file, by the simulator's code alone.
    script = tmp_path / "run_policy.py"
    script.write_text("class Policy:\n    speed = 1.0\n")
    monkeypatch.setitem(sys.modules, "__main__", types.SimpleNamespace(__file__=str(script)))
    before = source_fingerprint("Policy", module="__main__")
    script.write_text("class Policy:\n    speed = -1.0\n")
    assert source_fingerprint("Policy", module="__main__") not in (before, source_fingerprint())
    monkeypatch.setitem(sys.modules, "__main__", types.SimpleNamespace())
    assert source_fingerprint("Policy", module="__main__") == source_fingerprint()


def test_the_harness_hands_a_recurrent_policy_its_state_back() -> None:
    class Counting:
        """Goes straight; its state counts its decisions since its episode began."""

        def __init__(self) -> None:
            self.seen: list[object] = []

        def predict(self, observation, state=None, episode_start=None, deterministic=True):  # type: ignore[no-untyped-def]
            self.seen.append(state)
            count = 0 if episode_start is not None and episode_start[0] else int(state) + 1  # type: ignore[call-overload]
            return np.array([1.0, 0.0], dtype=np.float32), count

    policy = Counting()
    run_episode(policy, gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=3), seed=0)
    assert policy.seen[0] is None and policy.seen[1:] == list(range(len(policy.seen) - 1))


def test_a_frames_velocities_are_its_own() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=6, obstacle_motion="unicycle")
    env.reset(seed=0)
    frame = env.unwrapped.frame()  # type: ignore[attr-defined]
    before = frame.obstacle_velocities.copy()
    for _ in range(10):
        env.step(np.array([0.0, 0.0], dtype=np.float32))
    np.testing.assert_array_equal(frame.obstacle_velocities, before)


def test_a_scene_files_evaluation_counts_its_own_moving_obstacles() -> None:
    from dovs_gym.scenes import load_scenes

    path = Path(dovs_gym.__file__).resolve().parents[1] / "examples" / "scenes" / "waypoints.yml"
    moving = max(sum(not o.is_static for o in scene.obstacles) for scene in load_scenes(str(path)))
    result = evaluate("goal", scenario=str(path), episodes=1)
    assert result.n_obstacles == moving != 6


def test_agents_whose_files_share_a_name_are_refused(tmp_path: Path) -> None:
    from dovs_gym.benchmark import run_suite

    with pytest.raises(ValueError, match="share their result files"):
        run_suite(["a/agent.zip", "b/agent.zip"], tmp_path, episodes=1, seed=0, jobs=1, progress=False)


def test_an_agent_named_as_a_policy_is_refused(tmp_path: Path) -> None:
    from dovs_gym.benchmark import run_suite

    with pytest.raises(ValueError, match=r"\['elsewhere/dovs.zip'\] would write the result files of the policies"):
        run_suite(["elsewhere/dovs.zip"], tmp_path, episodes=1, seed=0, jobs=1, progress=False)


def test_a_suites_tables_read_only_the_cells_of_its_worlds(tmp_path: Path) -> None:
    """A cell's file of another world under the entry's name (the suite's definition changed since, say) stays out
    of the tables."""
    from dovs_gym.benchmark import read_suite, run_suite

    ran = run_suite(["goal"], tmp_path, episodes=1, seed=0, jobs=1, progress=False, entries=["crossing-6"])
    assert read_suite(tmp_path, 1, 0).keys() == ran.keys() == {("goal", "crossing-6")}
    path = tmp_path / "goal__crossing-6.json"
    document = json.loads(path.read_text())
    for other in ({"n_obstacles": 12}, {"env_kwargs": {"goal_distance": 5.0}}, {"scenario": "head_on"}):
        path.write_text(json.dumps({**document, **other}))
        assert read_suite(tmp_path, 1, 0) == {}


def test_discomfort_counts_the_steps_closer_than_two_decimetres() -> None:
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12)
    policy = GoalSeeker.from_env(env)
    episode = run_episode(policy, env, seed=0)  # drives into the crossers
    # The same episode again, its steps' clearances counted by hand: those under 0.2 m, and none other.
    observation, _ = env.reset(seed=0)
    clearances = []
    for _ in range(episode.steps):
        action, _ = policy.predict(observation, deterministic=True)
        observation, _, _, _, info = env.step(action)
        clearances.append(info["clearance"])
    assert episode.outcome == "collision" and 0 < episode.discomfort_steps < episode.steps
    assert episode.discomfort_steps == sum(gap < 0.2 for gap in clearances)
    assert any(0.2 <= gap < 0.5 for gap in clearances)  # steps near, but not that near, are not counted


def test_an_install_inside_another_repository_records_no_commit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dovs_gym import evaluation

    project = tmp_path / "project"
    (project / ".venv" / "dovs_gym").mkdir(parents=True)
    git = ["git", "-C", str(project), "-c", "user.name=u", "-c", "user.email=u@e"]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "commit", "-q", "--allow-empty", "-m", "theirs"], check=True)
    monkeypatch.setattr(evaluation, "__file__", str(project / ".venv" / "dovs_gym" / "evaluation.py"))
    assert evaluation.source_commit() is None  # not the project's commit


def test_paths_are_taken_as_path_likes(tmp_path: Path) -> None:
    result = evaluate("goal", scenario=ROOT / "examples" / "scenes" / "waypoints.yml", episodes=1)
    result.write_json(tmp_path / "goal.json")
    assert json.loads((tmp_path / "goal.json").read_text())["scenario"] == str(ROOT / "examples/scenes/waypoints.yml")
    agent = evaluate(ROOT / "train" / "agents" / "ppo_dovs.zip", n_obstacles=0, episodes=1)
    assert agent.policy == str(ROOT / "train" / "agents" / "ppo_dovs.zip") and agent.episodes == 1
