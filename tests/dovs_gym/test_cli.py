"""The dovs-gym command: keyword arguments as JSON, what the JSON document records, scenarios and scene files."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dovs_gym
from dovs_gym.cli import main

ROOT = Path(__file__).resolve().parents[2]


def git_head() -> str | None:
    try:
        result = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=False)
    except OSError:
        return None
    return result.stdout.strip() if result.returncode == 0 else None


def test_evaluate_passes_the_kwargs_and_records_them(tmp_path: Path) -> None:
    out = tmp_path / "goal.json"
    argv = ["evaluate", "--policy", "goal", "--n-obstacles", "0", "--episodes", "2", "--quiet", "--json", str(out)]
    main([*argv, "--env-kwargs", '{"goal_distance": 6.0}', "--policy-kwargs", '{"heading_gain": 1.5}'])
    document = json.loads(out.read_text())
    assert document["env_kwargs"] == {"goal_distance": 6.0}
    assert document["policy_kwargs"] == {"heading_gain": 1.5}
    assert document["metrics"]["path_length"] == pytest.approx(6.0 - 0.3, abs=0.05)  # the env got goal_distance
    assert document["version"] == dovs_gym.__version__
    assert document["commit"] == git_head()
    assert document["commit"] is None or re.fullmatch("[0-9a-f]{40}", document["commit"])


def test_workers_get_the_kwargs(tmp_path: Path) -> None:
    out = tmp_path / "goal.json"
    argv = ["evaluate", "--policy", "goal", "--n-obstacles", "0", "--episodes", "2", "--jobs", "2", "--quiet"]
    main([*argv, "--json", str(out), "--env-kwargs", '{"goal_distance": 6.0}', "--policy-kwargs", "{}"])
    assert json.loads(out.read_text())["metrics"]["path_length"] == pytest.approx(6.0 - 0.3, abs=0.05)


@pytest.mark.parametrize(
    ("flag", "text", "message"),
    [
        ("--env-kwargs", '{"goal_distance": 6.0', "--env-kwargs is not valid JSON"),
        ("--policy-kwargs", "horizon=3", "--policy-kwargs is not valid JSON"),
        ("--env-kwargs", "[1, 2]", "--env-kwargs must be a JSON object"),
        ("--env-kwargs", '{"goal_distance": "far"}', "goal_distance"),
        ("--env-kwargs", '{"scenario": "static"}', "must not hold \\['scenario'\\]"),
        ("--policy-kwargs", '{"gain": 1.0}', "gain"),
    ],
)
def test_bad_kwargs_are_a_one_line_error(flag: str, text: str, message: str) -> None:
    with pytest.raises(SystemExit, match=message) as error:
        main(["evaluate", "--policy", "goal", "--episodes", "1", "--quiet", flag, text])
    assert "\n" not in str(error.value)


def test_obstacle_speed_given_twice_is_an_error() -> None:
    argv = ["evaluate", "--policy", "goal", "--episodes", "1", "--quiet", "--obstacle-speed", "0.2", "0.4"]
    with pytest.raises(SystemExit, match="obstacle_speed once"):
        main([*argv, "--env-kwargs", '{"obstacle_speed": [0.2, 0.4]}'])


@pytest.mark.parametrize("command", ["evaluate", "render", "plot-dovs", "demo"])
def test_any_scenario_string_reaches_the_env(command: str, tmp_path: Path) -> None:
    # Not refused by the parser: the env's own error, as a one-line exit.
    argv = [command, "--scenario", str(tmp_path / "no_such_scene.yml")]
    if command in ("evaluate", "render"):
        argv += ["--policy", "goal"]
    with pytest.raises(SystemExit, match=f"dovs-gym {command}: .*no_such_scene") as error:
        main(argv)
    assert "\n" not in str(error.value)


def test_benchmark_refuses_the_other_backends_options(tmp_path: Path) -> None:
    argv = ["benchmark", "--policies", "goal", "--entries", "static", "--episodes", "1", "--out", str(tmp_path)]
    with pytest.raises(SystemExit, match="--jobs are the local backend's"):
        main([*argv, "--backend", "ray", "--jobs", "2"])
    with pytest.raises(SystemExit, match="--address is the Ray cluster's"):
        main([*argv, "--address", "ray://nowhere:10001"])


def test_plot_dovs_refuses_its_own_arguments_in_env_kwargs() -> None:
    with pytest.raises(SystemExit, match=r"plot-dovs: --env-kwargs must not hold \['scenario'\]"):
        main(["plot-dovs", "--env-kwargs", '{"scenario": "static"}'])


def test_render_passes_the_kwargs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    gif = tmp_path / "episode.gif"
    argv = ["render", "--policy", "goal", "--n-obstacles", "0", "--out", str(gif)]
    main([*argv, "--env-kwargs", '{"goal_distance": 3.0}', "--policy-kwargs", '{"heading_gain": 1.0}'])
    # 2.7 m at up to 0.7 m/s from rest: about 4.5 s (8 m would take 12 s).
    time = float(re.search(r"success after ([0-9.]+) s", capsys.readouterr().out).group(1))  # type: ignore[union-attr]
    assert time < 6.0 and gif.stat().st_size > 0
    with pytest.raises(SystemExit, match="gain"):
        main([*argv, "--policy-kwargs", '{"gain": 1.0}'])


def test_evaluate_passes_motion_arguments_to_the_env(tmp_path: Path) -> None:
    out = tmp_path / "goal.json"
    kwargs = '{"obstacle_motion": "unicycle", "turn_rate": [0, 0.52]}'
    argv = ["evaluate", "--policy", "goal", "--n-obstacles", "3", "--episodes", "2", "--quiet", "--json", str(out)]
    main([*argv, "--env-kwargs", kwargs])
    assert json.loads(out.read_text())["env_kwargs"] == {"obstacle_motion": "unicycle", "turn_rate": [0, 0.52]}
    with pytest.raises(SystemExit, match="obstacle_motion"):
        main([*argv, "--env-kwargs", '{"obstacle_motion": "teleport"}'])


def test_scene_check_prints_the_summary_or_the_error(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    scenes = pytest.importorskip("dovs_gym.scenes")
    scene = {
        "goal": [6.0, 0.0],
        "obstacles": [
            {"shape": {"circle": 0.3}, "position": [3.0, 1.0], "motion": {"type": "static"}},
            {"shape": {"circle": 0.3}, "position": [3.0, -2.0], "motion": {"type": "linear", "velocity": [0, 0.5]}},
        ],
    }
    good = tmp_path / "good.json"
    good.write_text(json.dumps(scene))
    main(["scene", "check", str(good)])
    assert capsys.readouterr().out.strip() == scenes.check_scene_file(good)
    scene["obstacles"][1]["shape"] = {"circle": -1.0}  # type: ignore[index]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(scene))
    with pytest.raises(SystemExit) as exit_status:
        main(["scene", "check", str(bad)])
    assert exit_status.value.code == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "bad.json" in captured.err and "obstacles[1]" in captured.err
    # As a command: the exit status and the streams.
    result = subprocess.run(
        [sys.executable, "-m", "dovs_gym.cli", "scene", "check", str(bad)], cwd=ROOT, capture_output=True, text=True
    )
    assert (result.returncode, result.stdout) == (1, "") and result.stderr.count("\n") == 1


def test_render_draws_a_scene_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    gif = tmp_path / "scene.gif"
    main(
        ["render", "--policy", "goal", "--scenario", str(ROOT / "examples/scenes/every_motion.yml"), "--out", str(gif)]
    )
    assert "every_motion.yml" in capsys.readouterr().out
    from PIL import Image

    with Image.open(gif) as image:
        assert image.n_frames >= 2 and image.size == (600, 600)


def test_a_missing_extra_is_one_line_that_names_it(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from dovs_gym.cli import _missing_extra

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # `import matplotlib` fails as where it is not installed
    with pytest.raises(SystemExit, match=r"^dovs-gym demo: matplotlib is not installed: .*'\.\[plot\]'"):
        main(["demo", "--episodes", "1", "--out", str(tmp_path)])  # before the episodes run
    assert _missing_extra(ModuleNotFoundError("a bug", name="dovs_gym.nothing")) is None  # a real error stays one
    # An installed module that lacks a name (a version mismatch) is not a missing one: its error stays.
    assert _missing_extra(ImportError("cannot import name 'x' from 'torch'", name="torch")) is None
    assert _missing_extra(ModuleNotFoundError("No module named 'torch.x'", name="torch.x")) is None
    monkeypatch.setitem(sys.modules, "torch", None)
    assert "torch is not installed" in str(_missing_extra(ModuleNotFoundError("no torch", name="torch")))


def test_a_shipped_agent_goes_by_its_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.chdir(ROOT)
    out = tmp_path / "agent.json"
    main(["evaluate", "--policy", "ppo_dovs", "--n-obstacles", "0", "--episodes", "1", "--quiet", "--json", str(out)])
    assert json.loads(out.read_text())["policy"] == str(Path("train/agents/ppo_dovs.zip"))
    from dovs_gym.cli import _policy_argument

    assert [_policy_argument(name) for name in ("dovs", "missing/agent.zip")] == ["dovs", "missing/agent.zip"]
    with pytest.raises(SystemExit) as error:  # argparse's error, naming the shipped agents
        main(["evaluate", "--policy", "no_such_agent"])
    assert error.value.code == 2 and "ppo_dovs" in capsys.readouterr().err
    monkeypatch.chdir(tmp_path)  # outside the checkout: the file's absolute path
    (tmp_path / "ppo_dovs").mkdir()  # a folder of that name (a run's, say) is no policy: the agent comes first
    assert _policy_argument("ppo_dovs") == str(ROOT / "train" / "agents" / "ppo_dovs.zip")


def test_the_wheel_ships_the_agents(tmp_path: Path) -> None:
    """An install from the wheel has every shipped agent's files (model, config, learning curve, eval JSON), the
    hyperparameter files and the scene schema, as the checkout has them. Built from a copy of the checkout's files
    (those git tracks or would), so that no build folder of an earlier build lends it files."""
    import shutil
    import zipfile

    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    )
    source = tmp_path / "source"
    for name in filter(None, listed.stdout.decode().split("\0")):
        if (ROOT / name).is_file():
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, source / name)
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path)]
    subprocess.run([*build, str(source)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("dovs_gym-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {f"train/agents/{path.name}" for path in (ROOT / "train" / "agents").iterdir()}
    assert any(name.endswith(".zip") for name in shipped) and shipped <= names
    assert {"train/hyperparams/ppo.yml", "dovs_gym/scene.schema.json"} <= names
