"""The ``dovs-gym`` command: ``demo``, ``evaluate``, ``benchmark``, ``render``, ``plot-dovs``, ``paper`` and
``scene check``."""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium.error import DependencyNotInstalled

from dovs_gym import ENV_ID
from dovs_gym.evaluation import BACKENDS, policy_names, shipped_agents, write_atomically
from dovs_gym.scenarios import SCENARIOS

if TYPE_CHECKING:
    from dovs_gym.rendering import Frame

__all__ = ["main"]


def _record_episode(
    env: gym.Env[Any, Any], policy: Any, seed: int, capture: Callable[[], Any] | None = None
) -> tuple[list[Any], list[Any], dict[str, Any]]:
    """Run one episode of ``policy``; return what ``capture`` gives at every step (by default the world's
    `Frame`), the observed velocity (v, w) of every step, and the last info."""
    if capture is None:
        capture = env.unwrapped.frame  # type: ignore[attr-defined]
    observation, info = env.reset(seed=seed)
    captured = [capture()]
    velocities = [observation["velocity"]]
    episode_start, state = True, None
    while True:
        action, state = policy.predict(observation, state, episode_start=np.array([episode_start]), deterministic=True)
        episode_start = False
        observation, _, terminated, truncated, info = env.step(action)
        captured.append(capture())
        velocities.append(observation["velocity"])
        if terminated or truncated:
            return captured, velocities, info


def _outcome(info: dict[str, Any]) -> str:
    return "success" if info["is_success"] else "collision" if info["collision"] else "timeout"


def _draw_episode(frames: list[Frame], velocities: list[Any], out: Path, stem: str, title: str) -> list[Path]:
    """Write an episode's trajectory and velocity profiles; return the two paths."""
    from dovs_gym.plotting import plot_episode, plot_velocity_profiles

    trajectory, profiles = out / f"{stem}_trajectory.png", out / f"{stem}_velocities.png"
    plot_episode(frames, trajectory, title=title)
    v, w = zip(*velocities, strict=True)
    plot_velocity_profiles([frame.time for frame in frames], v, w, profiles, title=title)
    return [trajectory, profiles]


def demo(args: argparse.Namespace) -> None:
    """Evaluate the DOVS planner on a few seeded episodes, print the metrics and draw the first episode."""
    import matplotlib  # noqa: F401  (the pictures need it: fail before the episodes run, not after)

    from dovs_gym.evaluation import evaluate as run
    from dovs_gym.evaluation import make_policy

    try:
        result = run(
            "dovs", scenario=args.scenario, n_obstacles=args.n_obstacles, episodes=args.episodes, seed=args.seed
        )
    except (ValueError, TypeError) as error:
        raise SystemExit(f"dovs-gym demo: {error}") from error
    print(result.table())
    env = gym.make(ENV_ID, scenario=args.scenario, n_obstacles=args.n_obstacles)
    frames, velocities, info = _record_episode(env, make_policy("dovs", env), args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    title = f"DOVS planner on {args.scenario}, seed {args.seed}: {_outcome(info)} after {info['time']:.1f} s"
    written = _draw_episode(frames, velocities, out, "episode", title)
    print("wrote " + " and ".join(str(path) for path in written))


def evaluate(args: argparse.Namespace) -> None:
    """Score a policy on seeded episodes, print the metrics and optionally write them as JSON and CSV."""
    from dovs_gym.evaluation import RecordLog
    from dovs_gym.evaluation import evaluate as run

    env_kwargs = _json_object("evaluate", "--env-kwargs", args.env_kwargs)
    if args.obstacle_speed is not None:
        if "obstacle_speed" in env_kwargs:
            raise SystemExit("dovs-gym evaluate: give obstacle_speed once, by --obstacle-speed or in --env-kwargs")
        env_kwargs["obstacle_speed"] = tuple(args.obstacle_speed)
    if args.resume and not args.json:
        raise SystemExit("dovs-gym evaluate: --resume reads the records written beside --json FILE: give --json too")
    records = None if args.json is None else Path(f"{args.json}.records.jsonl")
    try:
        result = run(
            args.policy,
            scenario=args.scenario,
            n_obstacles=args.n_obstacles,
            episodes=args.episodes,
            seed=args.seed,
            jobs=args.jobs,
            env_kwargs=env_kwargs,
            policy_kwargs=_json_object("evaluate", "--policy-kwargs", args.policy_kwargs),
            shield=_shield_options("evaluate", args),
            backend=args.backend,
            address=args.address,
            records_file=records,
            resume=args.resume,
            progress=not args.quiet,
        )
    except (ValueError, TypeError) as error:
        raise SystemExit(f"dovs-gym evaluate: {error}") from error
    print(result.table())
    if records is not None:
        result.write_json(args.json)
        print(f"wrote {args.json}")
        others = RecordLog.seeds(records) - {record.seed for record in result.records}
        if others:  # a resumed file's records of other seeds stay for a later run of those
            print(f"kept {records}: it also holds the records of {len(others)} seeds outside {args.json}")
        else:
            records.unlink(missing_ok=True)  # the JSON holds them all now
    if args.csv:
        result.write_csv(args.csv)
        print(f"wrote {args.csv}")


def _shield_options(command: str, args: argparse.Namespace) -> dict[str, Any] | None:
    """Return the shield's options of ``--shield`` and ``--shield-kwargs`` (None: no shield), or exit."""
    options = _json_object(command, "--shield-kwargs", args.shield_kwargs)
    if options and not args.shield:
        raise SystemExit(f"dovs-gym {command}: --shield-kwargs sets the shield's options: give --shield too")
    return options if args.shield else None


def _json_object(command: str, flag: str, text: str | None) -> dict[str, Any]:
    """Return the JSON object ``text`` given to ``flag`` as a dict ({} for None), or exit with a one-line error."""
    if text is None:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise SystemExit(f"dovs-gym {command}: {flag} is not valid JSON ({error}): {text!r}") from error
    if not isinstance(value, dict):
        raise SystemExit(f"dovs-gym {command}: {flag} must be a JSON object of keyword arguments, got {text!r}")
    return value


def benchmark(args: argparse.Namespace) -> None:
    """Run a suite for every policy and write its tables and plots."""
    from dovs_gym.benchmark import (
        crowdnav_table,
        ladder_table,
        leaderboard,
        plot_ladder,
        plot_suite,
        read_suite,
        run_suite,
    )

    out = Path(args.out)
    options = _json_object("benchmark", "--policy-kwargs", args.policy_kwargs)
    if args.backend == "ray" and args.jobs is not None:
        raise SystemExit("dovs-gym benchmark: --jobs are the local backend's processes: Ray uses the cluster's CPUs")
    if args.address is not None and args.backend != "ray":
        raise SystemExit("dovs-gym benchmark: --address is the Ray cluster's: give --backend ray too")
    try:
        ran = run_suite(
            args.policies,
            out,
            args.episodes,
            args.seed,
            2 if args.jobs is None else args.jobs,
            progress=not args.quiet,
            entries=args.entries,
            suite=args.suite,
            policy_kwargs=options,
            shield=_shield_options("benchmark", args),
            backend=args.backend,
            address=args.address,
        )
    except (ValueError, TypeError) as error:
        raise SystemExit(f"dovs-gym benchmark: {error}") from error
    documents = {**read_suite(out, args.episodes, args.seed, args.suite), **ran}
    if args.suite == "ladder":
        table, written = ladder_table(documents, args.episodes, args.seed), ["ladder.md", "ladder_success.png"]
        board = leaderboard(documents, args.episodes, args.seed, "ladder")
        write_atomically(out / "ladder.md", lambda f: f.write(table + "\n"))
        write_atomically(out / "leaderboard.md", lambda f: f.write(board + "\n"))
        plot_ladder(documents, out)
        written += ["ladder_time.png", "leaderboard.md"]
        if any(name == "circle_crossing" for _, name in documents):
            crowdnav = out / "crowdnav.md"
            # Written whole or not at all: its rows of earlier runs (the previous file's) exist nowhere else.
            text = crowdnav_table(documents, crowdnav.read_text() if crowdnav.is_file() else None)
            write_atomically(crowdnav, lambda f: f.write(text))
            written.append("crowdnav.md")
    else:
        table, written = leaderboard(documents, args.episodes, args.seed), ["leaderboard.md"]
        write_atomically(out / "leaderboard.md", lambda f: f.write(table + "\n"))
        plot_suite(documents, out)
        written += ["success_vs_obstacles.png", "time_to_goal.png"]
    print(table)
    print("wrote " + ", ".join(str(out / name) for name in written))


def render(args: argparse.Namespace) -> None:
    """Run one episode of a policy and write it as an animated GIF."""
    from PIL import Image

    from dovs_gym.evaluation import make_policy

    env_kwargs = _json_object("render", "--env-kwargs", args.env_kwargs)
    policy_kwargs = _json_object("render", "--policy-kwargs", args.policy_kwargs)
    taken = sorted(set(env_kwargs) & {"scenario", "n_obstacles", "render_mode"})
    if taken:
        raise SystemExit(f"dovs-gym render: --env-kwargs must not hold {taken}: they are render's own")
    try:
        env = gym.make(
            ENV_ID, scenario=args.scenario, n_obstacles=args.n_obstacles, render_mode="rgb_array", **env_kwargs
        )
        policy = make_policy(args.policy, env, **policy_kwargs)
    except (ValueError, TypeError) as error:
        raise SystemExit(f"dovs-gym render: {error}") from error
    frames, _, info = _record_episode(env, policy, args.seed, capture=env.render)
    images = [Image.fromarray(np.asarray(frame)) for frame in frames if frame is not None]
    duration_ms = round(1000 * env.unwrapped.dt)  # type: ignore[attr-defined]
    images[0].save(args.out, save_all=True, append_images=images[1:], duration=duration_ms, loop=0)
    outcome = _outcome(info)
    print(f"{args.policy} on {args.scenario}, seed {args.seed}: {outcome} after {info['time']:.1f} s; wrote {args.out}")


def plot_dovs(args: argparse.Namespace) -> None:
    """Run the DOVS planner for some periods, then draw the model and the plan of the next one."""
    from planners import DOVSPlanner
    from planners.dovs import compute_dovs
    from planners.dovs.plot import plot_dovs as draw

    kwargs = _json_object("plot-dovs", "--env-kwargs", args.env_kwargs)
    taken = sorted(set(kwargs) & {"scenario", "n_obstacles"})
    if taken:
        raise SystemExit(f"dovs-gym plot-dovs: --env-kwargs must not hold {taken}: they are plot-dovs's own")
    kwargs |= {} if args.n_obstacles is None else {"n_obstacles": args.n_obstacles}
    try:
        env = gym.make(ENV_ID, scenario=args.scenario, **kwargs)
        planner = DOVSPlanner.from_env(env, horizon=args.horizon)
    except ValueError as error:
        raise SystemExit(f"dovs-gym plot-dovs: {error}") from error
    observation, info = env.reset(seed=args.seed)
    for _ in range(args.step):
        action, _ = planner.predict(observation)
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            raise SystemExit(f"dovs-gym plot-dovs: the episode ended at t = {info['time']:.1f} s, before --step")
    planner.predict(observation)
    plan = planner.last_plan  # type: ignore[attr-defined]
    if plan is None or plan.situation is None:
        raise SystemExit("dovs-gym plot-dovs: the robot is at the goal, there is no model to draw")
    if plan.turn_rates is not None:  # the model's obstacles turn at the rates the planner tracked
        observation = {**observation, "obstacle_turn_rates": plan.turn_rates}
    unwrapped = env.unwrapped
    # A period that drove the last plan on computed no model (the planner's reseed_every): draw the period's.
    dovs = plan.dovs if plan.dovs is not None else compute_dovs(observation, unwrapped.robot, planner.horizon)  # type: ignore[attr-defined]
    title = f"DOVS of {args.scenario}, seed {args.seed}, t = {info['time']:.1f} s"
    title += f": situation {plan.situation.name}"
    draw(observation, unwrapped.robot, dovs, args.out, plan, title, dt=unwrapped.dt)  # type: ignore[attr-defined]
    print(f"wrote {args.out}")


def paper(args: argparse.Namespace) -> None:
    """Run the DOVS planner on one of the paper's experiments and draw Fig. 4 or 5: trajectory and velocities."""
    from dovs_gym.evaluation import make_policy

    scenario = f"paper_{args.experiment}"
    env = gym.make(ENV_ID, scenario=scenario)
    frames, velocities, info = _record_episode(env, make_policy("dovs", env), seed=0)  # fixed scene
    outcome = _outcome(info)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    title = f"DOVS planner, the paper's experiment {args.experiment}: {outcome} after {info['time']:.1f} s"
    written = _draw_episode(frames, velocities, out, f"experiment_{args.experiment}", title)
    print(f"experiment {args.experiment} ({scenario}): {outcome} after {info['time']:.1f} s")
    for i, passing in enumerate(_passing_order(frames)):
        print(f"  O{i + 1}: {passing}")
    print("wrote " + " and ".join(str(path) for path in written))


def _passing_order(frames: Sequence[Frame]) -> list[str]:
    """Return, per obstacle, whether the robot crossed the obstacle's line of motion before or after it got there.

    The obstacle's centre (its vertices' mean) moves along a line; where the robot's centre first crosses that
    line (between two frames, linearly), the obstacle's centre is there at ``(P - c0) . u / |u|^2`` [s].
    """
    first = frames[0]
    times = np.array([frame.time for frame in frames])
    track = np.array([frame.robot_pose[:2] for frame in frames])
    lines = []
    for vertices, velocity in zip(first.obstacles, first.obstacle_velocities, strict=True):
        u = np.asarray(velocity, dtype=np.float64)
        if not np.any(u):
            lines.append("static")
            continue
        centre = np.mean(vertices, axis=0)
        side = u[0] * (track[:, 1] - centre[1]) - u[1] * (track[:, 0] - centre[0])
        crossed = np.flatnonzero(np.sign(side[1:]) != np.sign(side[:-1]))
        if not crossed.size:
            lines.append("the robot never crossed its path")
            continue
        k = int(crossed[0])
        fraction = side[k] / (side[k] - side[k + 1])
        t_robot = times[k] + fraction * (times[k + 1] - times[k])
        point = track[k] + fraction * (track[k + 1] - track[k])
        t_obstacle = float(np.dot(point - centre, u) / np.dot(u, u))
        order = "before" if t_robot < t_obstacle else "after"
        lines.append(
            f"passed {order} it: the robot crossed its path at t = {t_robot:.1f} s, "
            f"its centre got there at t = {t_obstacle:.1f} s ({abs(t_obstacle - t_robot):.1f} s apart)"
        )
    return lines


def scene_check(args: argparse.Namespace) -> None:
    """Validate a scene file: print its summary (exit status 0), or the error on stderr (exit status 1)."""
    from dovs_gym.scenes import check_scene_file

    try:
        summary = check_scene_file(args.file)
    except ValueError as error:
        print(f"dovs-gym scene check: {error}", file=sys.stderr)
        raise SystemExit(1) from error
    print(summary)


def _backend_flags(command: argparse.ArgumentParser) -> None:
    command.add_argument("--backend", choices=BACKENDS, default="local", help="run the episodes here or on Ray")
    command.add_argument("--address", help="the Ray cluster to join (default: RAY_ADDRESS, else a local instance)")


def _shield_flags(command: argparse.ArgumentParser) -> None:
    command.add_argument("--shield", action="store_true", help="run the policy behind the DOVS safety shield")
    command.add_argument(
        "--shield-kwargs",
        metavar="JSON",
        help='the shield\'s options, a JSON object (e.g. \'{"horizon": 3.0}\'; \'{"check": "plan"}\': the DOVS '
        "planner's check, model predictive shielding, docs/shield.md)",
    )


def _policy_argument(text: str) -> str:
    """Return a ``--policy`` argument as `make_policy` takes it: a policy's name as it is, else a shipped agent's
    name (`dovs_gym.evaluation.shipped_agents`) as its file's path (relative to the working directory where it lies
    inside it), else a saved policy's path (a name with a suffix) as it is.

    Raises:
        argparse.ArgumentTypeError: a name without a suffix that names no policy and no shipped agent.
    """
    names, agents = policy_names(), shipped_agents()
    if text in names or (text not in agents and Path(text).suffix):
        return text
    if text not in agents:
        raise argparse.ArgumentTypeError(
            f"unknown policy {text!r}: give a policy's name ({', '.join(names) or 'none installed'}), a shipped "
            f"agent's name ({', '.join(agents) or 'none installed'}) or a saved agent's path (.zip)"
        )
    agent = agents[text].absolute()
    return str(agent.relative_to(Path.cwd())) if agent.is_relative_to(Path.cwd()) else str(agent)


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line and run the command."""
    parser = argparse.ArgumentParser(prog="dovs-gym", description="dovs-gym: planners among moving obstacles")
    scenario_help = f"a scenario family ({', '.join(sorted(SCENARIOS))}) or a scene file (.yml, .json)"
    shipped = ", ".join(shipped_agents()) or "none installed"
    policy_help = (
        "a policy's name (dovs, dwa, vo, orca, goal, or an entry point of 'dovs_gym.policies'), a shipped agent's "
        f"name ({shipped}: train/agents/NAME.zip), or a saved agent's .zip"
    )
    env_kwargs_help = "more arguments of the env, a JSON object (e.g. '{\"goal_distance\": 6.0}')"
    policy_kwargs_help = "options of the policy's factory, a JSON object (e.g. '{\"horizon\": 4.0}')"
    commands = parser.add_subparsers(dest="command", required=True)
    run_demo = commands.add_parser("demo", help="evaluate the DOVS planner briefly and draw an episode")
    run_demo.add_argument("--scenario", default="crossing", help=scenario_help)
    run_demo.add_argument("--n-obstacles", type=int, default=None, help="moving obstacles (the scenario's default)")
    run_demo.add_argument("--episodes", type=int, default=10)
    run_demo.add_argument("--seed", type=int, default=0)
    run_demo.add_argument("--out", default="demo", help="folder for the pictures")
    run_demo.set_defaults(run=demo)
    run_evaluate = commands.add_parser("evaluate", help="score a policy on seeded episodes")
    run_evaluate.add_argument("--policy", required=True, type=_policy_argument, help=policy_help)
    run_evaluate.add_argument("--scenario", default="crossing", help=scenario_help)
    run_evaluate.add_argument("--n-obstacles", type=int, default=None, help="moving obstacles")
    run_evaluate.add_argument("--obstacle-speed", type=float, nargs=2, metavar=("LO", "HI"), help="[m/s]")
    run_evaluate.add_argument("--env-kwargs", metavar="JSON", help=env_kwargs_help)
    run_evaluate.add_argument("--policy-kwargs", metavar="JSON", help=policy_kwargs_help)
    run_evaluate.add_argument("--episodes", type=int, default=100)
    run_evaluate.add_argument("--seed", type=int, default=0, help="the first episode's seed")
    run_evaluate.add_argument("--jobs", type=int, default=1, help="worker processes")
    run_evaluate.add_argument("--json", help="write the metrics and per-episode records here")
    run_evaluate.add_argument("--csv", help="write the per-episode records here")
    run_evaluate.add_argument("--quiet", action="store_true", help="no progress bar")
    run_evaluate.add_argument(
        "--resume", action="store_true", help="keep the records an interrupted run wrote beside --json, run the rest"
    )
    _shield_flags(run_evaluate)
    _backend_flags(run_evaluate)
    run_evaluate.set_defaults(run=evaluate)
    run_benchmark = commands.add_parser("benchmark", help="a suite (standard or ladder): every policy, tables, plots")
    run_benchmark.add_argument("--suite", choices=("standard", "ladder"), default="standard")
    run_benchmark.add_argument(
        "--policies",
        nargs="+",
        type=_policy_argument,
        default=["dovs", "dwa", "vo", "orca", "goal"],
        help="the policies, each as evaluate's --policy takes it",
    )
    run_benchmark.add_argument("--episodes", type=int, default=500)
    run_benchmark.add_argument("--seed", type=int, default=0)
    run_benchmark.add_argument("--jobs", type=int, default=None, help="local worker processes (default: 2)")
    run_benchmark.add_argument("--out", default="results")
    run_benchmark.add_argument("--entries", nargs="+", help="run only these entries of the suite (default: all)")
    run_benchmark.add_argument("--policy-kwargs", help="options of every policy's factory, a JSON object")
    run_benchmark.add_argument("--quiet", action="store_true", help="no progress bars")
    _shield_flags(run_benchmark)
    _backend_flags(run_benchmark)
    run_benchmark.set_defaults(run=benchmark)
    run_render = commands.add_parser("render", help="write one episode of a policy as an animated GIF")
    run_render.add_argument("--policy", required=True, type=_policy_argument, help=policy_help)
    run_render.add_argument("--scenario", default="crossing", help=scenario_help)
    run_render.add_argument("--n-obstacles", type=int, default=None)
    run_render.add_argument("--env-kwargs", metavar="JSON", help=env_kwargs_help)
    run_render.add_argument("--policy-kwargs", metavar="JSON", help=policy_kwargs_help)
    run_render.add_argument("--seed", type=int, default=0)
    run_render.add_argument("--out", default="episode.gif")
    run_render.set_defaults(run=render)
    run_plot_dovs = commands.add_parser("plot-dovs", help="draw the DOVS model and the DOVS planner's plan")
    run_plot_dovs.add_argument("--scenario", default="crossing", help=scenario_help)
    run_plot_dovs.add_argument("--seed", type=int, default=0)
    run_plot_dovs.add_argument("--n-obstacles", type=int, default=None, help="moving obstacles")
    run_plot_dovs.add_argument("--env-kwargs", metavar="JSON", help=env_kwargs_help)
    run_plot_dovs.add_argument("--step", type=int, default=0, help="periods to run the planner first")
    run_plot_dovs.add_argument("--horizon", type=float, default=5.0, help="the model's time horizon [s]")
    run_plot_dovs.add_argument("--out", default="dovs.png", help="the PNG to write")
    run_plot_dovs.set_defaults(run=plot_dovs)
    run_paper = commands.add_parser("paper", help="the paper's experiments (Fig. 4, 5) with the DOVS planner")
    run_paper.add_argument("--experiment", type=int, choices=(1, 2), required=True)
    run_paper.add_argument("--out", default="paper", help="folder for the pictures")
    run_paper.set_defaults(run=paper)
    run_scene = commands.add_parser("scene", help="scene files").add_subparsers(dest="scene_command", required=True)
    run_scene_check = run_scene.add_parser("check", help="validate a scene file (exit status 0, or 1 and the error)")
    run_scene_check.add_argument("file", help="the scene file (.yml, .yaml or .json)")
    run_scene_check.set_defaults(run=scene_check)
    args = parser.parse_args(argv)
    try:
        args.run(args)
    except (ImportError, DependencyNotInstalled) as error:
        message = _missing_extra(error)
        if message is None:
            raise
        raise SystemExit(f"dovs-gym {args.command}: {message}") from error


_EXTRAS = {
    "torch": "rl",
    "stable_baselines3": "rl",
    "tensorboard": "rl",
    "matplotlib": "plot",
    "pygame": "render",
    "PIL": "render",
    "pyrvo": "crowd",
    "ray": "ray",
}
"""The extra that installs each optional module a command may import."""


def _missing_extra(error: ImportError | DependencyNotInstalled) -> str | None:
    """Return the one line for an optional module that is not installed (None for any other import error, such as
    a name missing from an installed module): the project's own message where it gives one, else the module and
    the extra that installs it."""
    if "pip install" in str(error):
        return str(error)
    if not isinstance(error, ModuleNotFoundError):
        return None
    name = (error.name or "").partition(".")[0]
    if name not in _EXTRAS or importlib.util.find_spec(name) is not None:
        return None
    return (
        f"{name} is not installed: pip install -c constraints.txt -e '.[{_EXTRAS[name]}]' (the {_EXTRAS[name]} extra)"
    )


if __name__ == "__main__":
    main()
