"""``python -m train``: train a stable-baselines3 agent on the dovs_gym env (run from the repository's root)."""

from __future__ import annotations

import argparse
import shlex
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

from train.config import ALGOS
from train.observations import OBSERVATION_TYPES


def _trained_agent(text: str) -> Path:
    """Return ``-i``'s model file: a shipped agent's name (`dovs_gym.evaluation.shipped_agents`) as its file, else
    the path given, as ``dovs-gym evaluate --policy`` takes them.

    Raises:
        argparse.ArgumentTypeError: a name without a suffix that names no shipped agent.
    """
    from dovs_gym.evaluation import shipped_agents

    agents = shipped_agents()
    if text in agents:
        return agents[text]
    if not Path(text).suffix:
        known = ", ".join(agents) or "none installed"
        raise argparse.ArgumentTypeError(f"no shipped agent {text!r} ({known}): give a model's path (.zip)")
    return Path(text)


def parse(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Return the parsed command line."""
    parser = argparse.ArgumentParser(prog="python -m train", description=__doc__)
    parser.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    parser.add_argument("--scenario", default="crossing")
    parser.add_argument("--n-obstacles", type=int, default=None, help="moving obstacles (default: the scenario's)")
    parser.add_argument("--timesteps", type=int, default=None, help="total env steps (default: the file's)")
    parser.add_argument("--n-envs", type=int, default=None, help="envs stepped together (default: the file's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True, help="the run's folder")
    parser.add_argument("--obs", default="raw", help=f"observation type: {', '.join(OBSERVATION_TYPES)}")
    parser.add_argument(
        "--normalize", action=argparse.BooleanOptionalAction, default=None, help="VecNormalize the observations"
    )
    parser.add_argument("--resume", action="store_true", help="continue the run in --out")
    parser.add_argument("--force", action="store_true", help="replace the run in --out")
    parser.add_argument("--eval-every", type=int, default=50_000, help="env steps between evaluations (0: none)")
    parser.add_argument("--eval-episodes", type=int, default=50)
    parser.add_argument("--checkpoint-every", type=int, default=100_000, help="env steps between checkpoints")
    parser.add_argument(
        "--save-replay-buffer",
        action="store_true",
        help="SAC, TD3: save the replay buffer with each checkpoint and the model, for --resume to load",
    )
    parser.add_argument("--vec-env", default="auto", choices=("auto", "subproc", "dummy"))
    parser.add_argument("--hyperparams", default=None, help="another hyperparameter file")
    parser.add_argument("--shield", action="store_true", help="train behind the DOVS safety shield (ShieldWrapper)")
    parser.add_argument("--shield-penalty", type=float, default=0.0, help="reward taken per shield intervention")
    parser.add_argument(
        "-i",
        "--trained-agent",
        default=None,
        type=_trained_agent,
        help="a trained agent's model (.zip), or a shipped agent's name (train/agents/NAME.zip), to go on training "
        "with this run's hyperparameters (no pretraining)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser.parse_args(argv)


def parse_sweep(argv: Sequence[str]) -> argparse.Namespace:
    """Return the parsed command line of ``python -m train sweep``."""
    parser = argparse.ArgumentParser(prog="python -m train sweep", description="a sweep of training runs")
    parser.add_argument("--config", required=True, help="the sweep file (YAML: base, grid, validation)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local", help="trials here, or on Ray Tune")
    parser.add_argument("--address", help="the Ray cluster to join (default: RAY_ADDRESS, else a local instance)")
    return parser.parse_args(argv)


def sweep(argv: Sequence[str]) -> None:
    """Run the sweep of the command line and print its table."""
    args = parse_sweep(argv)
    from train.sweep import load_sweep, run_sweep

    try:
        spec = load_sweep(args.config)
        run_sweep(spec, args.backend, args.address)
    except (ValueError, TypeError, FileNotFoundError, RuntimeError) as error:
        raise SystemExit(f"python -m train sweep: {error}") from error
    except KeyboardInterrupt as interruption:
        raise SystemExit(f"python -m train sweep: interrupted ({interruption}); run it again to resume") from None
    print((spec.out / "trials.md").read_text())
    print(f"wrote {spec.out / 'trials.md'}")


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line and train (or, ``sweep ...``, run a sweep)."""
    words = sys.argv[1:] if argv is None else list(argv)
    # Ctrl-C or a plain kill stops a run early and saves it as it stands (status: interrupted). SIGINT is set
    # again because a shell starts background jobs (nohup ... &) with it ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    if words[:1] == ["sweep"]:
        sweep(words[1:])
        return
    args = parse(argv)
    from train.run import RunSettings, train

    settings = RunSettings(
        algo=args.algo,
        out=Path(args.out),
        scenario=args.scenario,
        n_obstacles=args.n_obstacles,
        timesteps=args.timesteps,
        n_envs=args.n_envs,
        seed=args.seed,
        obs=args.obs,
        normalize=args.normalize,
        resume=args.resume,
        force=args.force,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        checkpoint_every=args.checkpoint_every,
        save_replay_buffer=args.save_replay_buffer,
        vec_env=args.vec_env,
        hyperparams=Path(args.hyperparams) if args.hyperparams else None,
        shield=args.shield,
        shield_penalty=args.shield_penalty,
        trained_agent=args.trained_agent,
        progress=not args.no_progress,
        command=shlex.join(["python", "-m", "train", *words]),
    )
    try:
        path = train(settings)
    except (ValueError, TypeError, FileNotFoundError) as error:
        raise SystemExit(f"python -m train: {error}") from error
    print(f"wrote {path} and {path.with_name('config.yml')}")


if __name__ == "__main__":
    main()
