"""Ray: a local instance and a real head node joined by address give the records of ``--jobs``."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from dovs_gym.evaluation import evaluate
from tests.dovs_gym.test_backends import outcomes, untimed

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    from dovs_gym.ray_backend import OBJECT_STORE_BYTES, TEMP_DIR

    ray.init(num_cpus=2, include_dashboard=False, object_store_memory=OBJECT_STORE_BYTES, _temp_dir=TEMP_DIR)
    yield
    ray.shutdown()


@pytest.mark.xdist_group("ray")
def test_ray_gives_the_records_of_jobs(local_ray: None) -> None:
    on_ray = evaluate("dwa", n_obstacles=6, episodes=12, seed=3, backend="ray")
    on_jobs = evaluate("dwa", n_obstacles=6, episodes=12, seed=3, jobs=2)
    assert outcomes(on_ray) == outcomes(on_jobs)
    assert on_ray.metrics["success_rate"] == on_jobs.metrics["success_rate"]
    assert on_ray.metrics["time_to_goal"] == on_jobs.metrics["time_to_goal"]
    with pytest.raises(ValueError, match="cluster's CPUs"):
        evaluate("dwa", episodes=1, backend="ray", jobs=2)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.xdist_group("ray")
def test_evaluate_joins_a_real_head_node_by_address(tmp_path: Path) -> None:
    port = free_port()
    ray_cli = Path(sys.executable).with_name("ray")
    temp = f"/tmp/dgr{port}"  # short: Ray's socket paths must stay under 107 bytes
    start = [str(ray_cli), "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}", "--num-cpus=2"]
    head = subprocess.Popen(
        [*start, "--include-dashboard=false", f"--temp-dir={temp}", "--block"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: this test stops its head node, and only it
    )
    try:
        out = tmp_path / "dwa.json"
        address = f"127.0.0.1:{port}"
        argv = [sys.executable, "-m", "dovs_gym.cli", "evaluate", "--policy", "dwa", "--n-obstacles", "6"]
        argv += ["--episodes", "6", "--seed", "3", "--quiet", "--json", str(out), "--backend", "ray"]
        env = {key: value for key, value in os.environ.items() if key != "RAY_ADDRESS"}
        deadline = time.monotonic() + 120
        while True:  # the head node takes a few seconds to come up
            done = subprocess.run([*argv, "--address", address], env=env, capture_output=True, text=True)
            if done.returncode == 0 or time.monotonic() > deadline:
                break
            time.sleep(2)
        assert done.returncode == 0, done.stderr[-2000:]
        on_head = json.loads(out.read_text())
        local = evaluate("dwa", n_obstacles=6, episodes=6, seed=3).to_dict()
        assert untimed(on_head["records"]) == untimed(local["records"])
    finally:
        os.killpg(head.pid, signal.SIGTERM)
        try:
            head.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
        subprocess.run(["pkill", "-KILL", "-f", temp], check=False)  # any of its processes left behind


@pytest.mark.xdist_group("ray")
def test_the_benchmark_runs_its_cells_on_ray(local_ray: None, tmp_path: Path) -> None:
    from dovs_gym.benchmark import run_suite

    on_ray = run_suite(["goal"], tmp_path / "ray", 4, 0, 2, progress=False, entries=["crossing-6"], backend="ray")
    local = run_suite(["goal"], tmp_path / "local", 4, 0, 2, progress=False, entries=["crossing-6"])
    assert untimed(on_ray[("goal", "crossing-6")]["records"]) == untimed(local[("goal", "crossing-6")]["records"])
    assert not list((tmp_path / "ray").glob("*.records.jsonl"))  # the cell's JSON holds its records now


def test_the_tasks_find_files_by_their_absolute_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A worker on another node starts in a folder of its own: relative paths are made absolute, names stay."""
    from dovs_gym.evaluation import Work
    from dovs_gym.ray_backend import anchored

    root = Path(__file__).resolve().parents[2]
    monkeypatch.chdir(root)
    work = Work("train/agents/ppo_dovs.zip", {"scenario": "examples/scenes/waypoints.yml"}, {}, None)
    moved = anchored(work)
    assert moved.policy == str(root / "train/agents/ppo_dovs.zip")
    assert moved.env_kwargs == {"scenario": str(root / "examples/scenes/waypoints.yml")} and moved.call == work.call
    (tmp_path / "dovs").write_text("")  # a file named as a policy, and one named as a scenario family, where it runs
    (tmp_path / "crossing").write_text("")
    monkeypatch.chdir(tmp_path)
    named = Work("dovs", {"scenario": "crossing", "n_obstacles": 6}, {}, None)
    assert anchored(named) == named
