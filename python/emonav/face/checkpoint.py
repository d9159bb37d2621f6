"""Checkpoints of a face-CNN training run (`emonav face train --checkpoint FILE [--resume]`).

After every epoch the whole state of the run is written to one file, atomically: the network,
the optimiser, the random generators (shuffling, augmentation, mixing), the best epoch's weights,
the early-stopping state, the history and the time spent. A run resumed from it continues as if
it had never stopped — the same weights to the bit on the same number of threads — so a long
schedule can run in the background across sessions, each with its own `--max-minutes`.

A checkpoint belongs to one configuration: resuming checks that every setting that shapes the
schedule is the same (the time budget and the thread count may differ) and says which is not.
"""

from __future__ import annotations

import copy
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from emonav import io

__all__ = ["Generators", "RunState", "load_checkpoint", "save_checkpoint"]

#: settings that may change between a run and its resumption
MAY_CHANGE = ("max_minutes", "threads")
FORMAT = "emonav-face-train-checkpoint/1"


Generators = tuple[np.random.Generator, torch.Generator]  #: (shuffling and mixing, augmentation)


@dataclass
class RunState:
    """What a training run carries from one epoch to the next besides the network, the
    optimiser and the generators (which the checkpoint saves from the live objects)."""

    best_state: dict[str, torch.Tensor]
    best_accuracy: float = -1.0
    best_epoch: int = 0
    best_same_size: dict[int, tuple[float, int]] = field(default_factory=dict)
    history: list[dict[str, float]] = field(default_factory=list)
    next_epoch: int | None = 1
    stopped: str = "epochs"
    seconds: float = 0.0  #: training time spent before this invocation


def _schedule_settings(config: Any) -> dict[str, Any]:
    out = {k: v for k, v in asdict(config).items() if k not in MAY_CHANGE}
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in out.items()}


def save_checkpoint(
    path: str | os.PathLike[str],
    config: Any,
    state: RunState,
    model: torch.nn.Module,
    optimiser: torch.optim.Optimizer,
    random: Generators,
) -> Path:
    """Writes the run — `state`, `model`'s and `optimiser`'s state, the generators' and
    `config`'s schedule settings — to `path` atomically."""
    saved = {
        **state.__dict__,
        "best_same_size": dict(state.best_same_size),
        "model": model.state_dict(),
        "optimiser": optimiser.state_dict(),
        "numpy_rng": dict(random[0].bit_generator.state),
        "torch_rng": random[1].get_state(),
    }
    payload = {"format": FORMAT, "config": _schedule_settings(config), "state": saved}
    with io.atomic_path(path) as tmp:
        torch.save(copy.deepcopy(payload), tmp)
    return Path(path)


def load_checkpoint(
    path: str | os.PathLike[str],
    config: Any,
    model: torch.nn.Module,
    optimiser: torch.optim.Optimizer,
) -> tuple[RunState, Generators]:
    """Loads the run saved at `path` into `model` and `optimiser`; returns its state and its
    generators (FileNotFoundError if absent; ValueError if it is not a checkpoint or was made
    with other schedule settings than `config`, naming them)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no checkpoint to resume from: {p}")
    try:
        payload = torch.load(p, weights_only=False)
    except Exception as exc:  # a truncated or foreign file
        raise ValueError(f"{p} is not a readable training checkpoint: {exc}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{p} is not an emonav face-training checkpoint ({FORMAT})")
    want, have = _schedule_settings(config), payload["config"]
    differ = sorted(k for k in set(want) | set(have) if want.get(k) != have.get(k))
    if differ:
        pairs = ", ".join(f"{k}: checkpoint {have.get(k)!r}, now {want.get(k)!r}" for k in differ)
        raise ValueError(f"{p} was made with other settings ({pairs})")
    raw = payload["state"]
    model.load_state_dict(raw.pop("model"))
    optimiser.load_state_dict(raw.pop("optimiser"))
    rng = np.random.default_rng()
    rng.bit_generator.state = raw.pop("numpy_rng")
    gen = torch.Generator()
    gen.set_state(raw.pop("torch_rng"))
    raw["best_same_size"] = {int(k): tuple(v) for k, v in raw["best_same_size"].items()}
    return RunState(**raw), (rng, gen)
