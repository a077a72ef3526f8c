"""``python -m train.ship RUN_DIR NAME [--checkpoint N]``: copy a run's model into ``train/agents/``.

``RUN_DIR/model.zip``, ``config.yml``, ``vecnormalize.pkl`` (if any) and ``learning_curve.png`` become
``train/agents/NAME.zip``, ``NAME.config.yml``, ``NAME.vecnormalize.pkl`` and ``NAME.png`` (`train.config.companion`
finds them there by those names). With ``--checkpoint N`` the model (and its normalisation) is the checkpoint of
``N`` steps instead, and the shipped config says so (``shipped_checkpoint``, ``trained_timesteps``).
"""

from __future__ import annotations

import argparse
import shutil
from collections.abc import Sequence
from pathlib import Path

from train.config import companion, read_config, write_config

__all__ = ["AGENTS_DIR", "ship"]

AGENTS_DIR = Path(__file__).resolve().parent / "agents"


def ship(run: str | Path, name: str, agents: str | Path = AGENTS_DIR, checkpoint: int | None = None) -> Path:
    """Copy the run in ``run`` (or its checkpoint of ``checkpoint`` steps) to ``agents/NAME.*``; return the model.

    Raises:
        ValueError: the folder holds no finished run, or not that checkpoint.
    """
    model = Path(run) / "model.zip"
    if not model.is_file():
        raise ValueError(f"{run} holds no model.zip")
    config = read_config(model)
    if config.get("status") not in ("done", "interrupted"):
        raise ValueError(f"{run}: the run has not finished (status {config.get('status')!r})")
    stats = companion(model, "vecnormalize.pkl")
    if checkpoint is not None:
        model = Path(run) / "checkpoints" / f"model_{checkpoint}_steps.zip"
        stats = model.with_name(f"model_vecnormalize_{checkpoint}_steps.pkl")
        if not model.is_file():
            raise ValueError(f"{run} holds no checkpoint of {checkpoint} steps ({model})")
        config.update(shipped_checkpoint=checkpoint, trained_timesteps=checkpoint)
    target = Path(agents) / f"{name}.zip"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(model, target)
    write_config(companion(target, "config.yml"), config)
    if config.get("normalize"):
        shutil.copyfile(stats, companion(target, "vecnormalize.pkl"))
    if (Path(run) / "learning_curve.png").is_file():
        shutil.copyfile(Path(run) / "learning_curve.png", target.with_suffix(".png"))
    return target


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line and ship the run."""
    parser = argparse.ArgumentParser(prog="python -m train.ship", description=__doc__.splitlines()[0])
    parser.add_argument("run", help="the run's folder (python -m train --out)")
    parser.add_argument("name", help="the agent's name in train/agents/")
    parser.add_argument("--checkpoint", type=int, default=None, help="ship the checkpoint of this many steps")
    args = parser.parse_args(argv)
    try:
        print(f"wrote {ship(args.run, args.name, checkpoint=args.checkpoint)}")
    except ValueError as error:
        raise SystemExit(f"python -m train.ship: {error}") from error


if __name__ == "__main__":
    main()
