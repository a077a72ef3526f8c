"""``python -m train.ship RUN_DIR NAME [--checkpoint N]``: copy a run's model into ``train/agents/``.

``RUN_DIR/model.zip``, ``config.yml``, ``vecnormalize.pkl`` (if any) and ``learning_curve.png`` become
``train/agents/NAME.zip``, ``NAME.config.yml``, ``NAME.vecnormalize.pkl`` and ``NAME.png`` (`train.config.companion`
finds them there by those names). With ``--checkpoint N`` the model (and its normalisation) is the checkpoint of
``N`` steps instead, and the shipped config says so (``shipped_checkpoint``, ``trained_timesteps``). The shipped
model leaves out the optimizer's state (``optimizer_state: dropped``): the policy is the same, the file smaller.
"""

from __future__ import annotations

import argparse
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from stable_baselines3.common.save_util import recursive_getattr

from train.config import ALGOS, companion, read_config, write_config

__all__ = ["AGENTS_DIR", "ship"]

AGENTS_DIR = Path(__file__).resolve().parent / "agents"


def ship(run: str | Path, name: str, agents: str | Path = AGENTS_DIR, checkpoint: int | None = None) -> Path:
    """Copy the run in ``run`` (or its checkpoint of ``checkpoint`` steps) to ``agents/NAME.*``; return the model.

    Every file is checked before any is written, and the agent's files are written under temporary names and then
    renamed, the config last; a companion the new agent lacks (an older agent's ``NAME.vecnormalize.pkl`` or
    ``NAME.png``) goes.

    Raises:
        ValueError: the folder holds no run, no finished model (without ``checkpoint``), not that checkpoint, or a
            normalised run without its statistics.
    """
    model = Path(run) / "model.zip"
    config = read_config(model)
    if checkpoint is None and not model.is_file():
        raise ValueError(f"{run} holds no model.zip")
    if checkpoint is None and config.get("status") not in ("done", "interrupted"):
        raise ValueError(f"{run}: the run has not finished (status {config.get('status')!r}); ship a checkpoint")
    stats = companion(model, "vecnormalize.pkl")
    if checkpoint is not None:
        model = Path(run) / "checkpoints" / f"model_{checkpoint}_steps.zip"
        stats = companion(model, "vecnormalize.pkl")
        if not model.is_file():
            raise ValueError(f"{run} holds no checkpoint of {checkpoint} steps ({model})")
        config.update(shipped_checkpoint=checkpoint, trained_timesteps=checkpoint, status="checkpoint")
    if config.get("normalize") and not stats.is_file():
        raise ValueError(f"{run}: the run normalised its observations, but {stats} is missing")
    target = Path(agents) / f"{name}.zip"
    target.parent.mkdir(parents=True, exist_ok=True)
    curve = Path(run) / "learning_curve.png"
    sources = {
        target: model,
        companion(target, "vecnormalize.pkl"): stats if config.get("normalize") else None,
        target.with_suffix(".png"): curve if curve.is_file() else None,
    }
    # Hidden names that keep each file's suffix (SB3 saves a model to a .zip).
    staged = {path: path.with_name(f".tmp-{path.name}") for path in (*sources, companion(target, "config.yml"))}
    for path, source in sources.items():
        if source is not None:
            shutil.copyfile(source, staged[path])
    _drop_optimizer_state(staged[target], config)
    write_config(staged[companion(target, "config.yml")], {**config, "optimizer_state": "dropped"})
    for path, source in sources.items():
        if source is not None:
            staged[path].replace(path)
        else:
            path.unlink(missing_ok=True)
    staged[companion(target, "config.yml")].replace(companion(target, "config.yml"))
    return target


def _drop_optimizer_state(target: Path, config: dict[str, Any]) -> None:
    """Re-save the model with its optimizers' state emptied (PPO's one, SAC's and TD3's actor's and critic's, SAC's
    entropy coefficient's): the policy is unchanged, the file a third of the size (Adam keeps two moments per
    weight). Resuming from a shipped agent restarts Adam's moments; a run's own files keep them."""
    model = ALGOS[config["algo"]].load(target, device="cpu")
    state_dicts, _ = model._get_torch_save_params()
    for name in state_dicts:
        if name.endswith("optimizer"):
            recursive_getattr(model, name).state.clear()
    model.save(target)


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
