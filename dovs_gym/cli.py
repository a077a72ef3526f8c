"""The ``dovs-gym`` command: ``evaluate`` (score a policy on seeded episodes) and ``demo``."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym

from dovs_gym import ENV_ID
from dovs_gym.scenarios import SCENARIOS

__all__ = ["main"]


def demo(args: argparse.Namespace) -> None:
    """Run a go-to-goal policy on seeded episodes, print their outcomes and write a picture of the first."""
    from dovs_gym.plotting import plot_episode, plot_velocity_profiles
    from planners import GoalSeeker

    env = gym.make(ENV_ID, scenario=args.scenario, n_obstacles=args.n_obstacles)
    policy = GoalSeeker.from_env(env)
    outcomes = {"success": 0, "collision": 0, "timeout": 0}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for episode in range(args.episodes):
        seed = args.seed + episode
        observation, info = env.reset(seed=seed)
        frames = [env.unwrapped.frame()]  # type: ignore[attr-defined]
        velocities = [observation["velocity"]]
        while True:
            action, _ = policy.predict(observation)
            observation, _, terminated, truncated, info = env.step(action)
            frames.append(env.unwrapped.frame())  # type: ignore[attr-defined]
            velocities.append(observation["velocity"])
            if terminated or truncated:
                break
        outcome = "success" if info["is_success"] else "collision" if info["collision"] else "timeout"
        outcomes[outcome] += 1
        print(f"seed {seed:4d}: {outcome:9s} after {info['time']:5.1f} s")
        if episode == 0:
            title = f"go-to-goal on {args.scenario}, seed {seed}: {outcome}"
            plot_episode(frames, out / "episode.png", title=title)
            times = [frame.time for frame in frames]
            v, w = zip(*velocities, strict=True)
            plot_velocity_profiles(times, v, w, out / "velocities.png", title=title)
    rates = ", ".join(f"{name} {count / args.episodes:.0%}" for name, count in outcomes.items())
    print(f"{args.episodes} episodes of {args.scenario} with {args.n_obstacles} obstacles: {rates}")
    print(f"wrote {out / 'episode.png'} and {out / 'velocities.png'}")


def evaluate(args: argparse.Namespace) -> None:
    """Score a policy on seeded episodes, print the metrics and optionally write them as JSON and CSV."""
    from dovs_gym.evaluation import evaluate as run

    env_kwargs = {} if args.obstacle_speed is None else {"obstacle_speed": tuple(args.obstacle_speed)}
    try:
        result = run(
            args.policy,
            scenario=args.scenario,
            n_obstacles=args.n_obstacles,
            episodes=args.episodes,
            seed=args.seed,
            jobs=args.jobs,
            env_kwargs=env_kwargs,
            progress=not args.quiet,
        )
    except (ValueError, TypeError) as error:
        raise SystemExit(f"dovs-gym evaluate: {error}") from error
    print(result.table())
    if args.json:
        result.write_json(args.json)
        print(f"wrote {args.json}")
    if args.csv:
        result.write_csv(args.csv)
        print(f"wrote {args.csv}")


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line and run the command."""
    parser = argparse.ArgumentParser(prog="dovs-gym", description="dovs-gym: planners among moving obstacles")
    commands = parser.add_subparsers(dest="command", required=True)
    run_demo = commands.add_parser("demo", help="run a policy on a default scenario and draw an episode")
    run_demo.add_argument("--scenario", default="crossing", choices=sorted(SCENARIOS))
    run_demo.add_argument("--n-obstacles", type=int, default=6)
    run_demo.add_argument("--episodes", type=int, default=10)
    run_demo.add_argument("--seed", type=int, default=0)
    run_demo.add_argument("--out", default="demo", help="folder for the pictures")
    run_demo.set_defaults(run=demo)
    run_evaluate = commands.add_parser("evaluate", help="score a policy on seeded episodes")
    run_evaluate.add_argument("--policy", required=True, help="dovs, dwa, vo, goal, or a trained agent's .zip")
    run_evaluate.add_argument("--scenario", default="crossing", help=f"one of {', '.join(sorted(SCENARIOS))}")
    run_evaluate.add_argument("--n-obstacles", type=int, default=None, help="moving obstacles")
    run_evaluate.add_argument("--obstacle-speed", type=float, nargs=2, metavar=("LO", "HI"), help="[m/s]")
    run_evaluate.add_argument("--episodes", type=int, default=100)
    run_evaluate.add_argument("--seed", type=int, default=0, help="the first episode's seed")
    run_evaluate.add_argument("--jobs", type=int, default=1, help="worker processes")
    run_evaluate.add_argument("--json", help="write the metrics and per-episode records here")
    run_evaluate.add_argument("--csv", help="write the per-episode records here")
    run_evaluate.add_argument("--quiet", action="store_true", help="no progress bar")
    run_evaluate.set_defaults(run=evaluate)
    args = parser.parse_args(argv)
    args.run(args)


if __name__ == "__main__":
    main()
