"""``python -m train.ship RUN_DIR NAME``: copy a run's model into ``train/agents/`` as a shipped agent.

``RUN_DIR/model.zip``, ``config.yml``, ``vecnormalize.pkl`` (if any) and ``learning_curve.png`` become
``train/agents/NAME.zip``, ``NAME.config.yml``, ``NAME.vecnormalize.pkl`` and ``NAME.png`` (`train.config.companion`
finds them there by those names).
"""

from __future__ import annotations

import argparse
import shutil
from collections.abc import Sequence
from pathlib import Path

from train.config import companion, read_config

__all__ = ["AGENTS_DIR", "ship"]

AGENTS_DIR = Path(__file__).resolve().parent / "agents"


def ship(run: str | Path, name: str, agents: str | Path = AGENTS_DIR) -> Path:
    """Copy the run in ``run`` to ``agents/NAME.*``; return the shipped model's path.

    Raises:
        ValueError: the folder holds no finished run.
    """
    model = Path(run) / "model.zip"
    if not model.is_file():
        raise ValueError(f"{run} holds no model.zip")
    config = read_config(model)
    if config.get("status") not in ("done", "interrupted"):
        raise ValueError(f"{run}: the run has not finished (status {config.get('status')!r})")
    target = Path(agents) / f"{name}.zip"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(model, target)
    for file in ("config.yml", "vecnormalize.pkl"):
        if companion(model, file).is_file():
            shutil.copyfile(companion(model, file), companion(target, file))
    if (Path(run) / "learning_curve.png").is_file():
        shutil.copyfile(Path(run) / "learning_curve.png", target.with_suffix(".png"))
    return target


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line and ship the run."""
    parser = argparse.ArgumentParser(prog="python -m train.ship", description=__doc__.splitlines()[0])
    parser.add_argument("run", help="the run's folder (python -m train --out)")
    parser.add_argument("name", help="the agent's name in train/agents/")
    args = parser.parse_args(argv)
    try:
        print(f"wrote {ship(args.run, args.name)}")
    except ValueError as error:
        raise SystemExit(f"python -m train.ship: {error}") from error


if __name__ == "__main__":
    main()
