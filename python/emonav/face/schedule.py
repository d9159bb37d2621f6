"""The schedule of a face-CNN training run (:mod:`emonav.face.train`): the learning rate at
each step, and which epoch runs next under the wall-clock budget."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

__all__ = ["learning_rate_schedule", "next_epoch"]


def learning_rate_schedule(config: Any, steps_per_epoch: int) -> Callable[[int], float]:
    """The learning rate at a step: one warm-up epoch, then cosine to zero."""
    total = steps_per_epoch * int(config.epochs)
    warmup = steps_per_epoch
    peak = float(config.learning_rate)

    def lr_at(step: int) -> float:
        if step < warmup:
            return peak * (step + 1) / warmup
        return peak * 0.5 * (1 + math.cos(math.pi * (step - warmup) / max(1, total - warmup)))

    return lr_at


def next_epoch(
    config: Any,
    epoch: int,
    full: int,
    spent: float,
    epoch_time: float,
    say: Callable[[str], None],
) -> tuple[int | None, str | None]:
    """The epoch to run next under the time budget (None: stop) and the reason training stops or
    is cut (None: no change). Cropped epochs are cut first so that the whole-face ones still run."""
    if epoch == config.epochs:
        return None, None
    budget = config.max_minutes * 60.0
    is_low = epoch <= config.low_res_epochs
    size = config.crop_size if is_low else full
    full_res_left = config.epochs - max(epoch, config.low_res_epochs)
    full_epoch_time = epoch_time * (full / size) ** 2
    if is_low and spent + epoch_time + full_res_left * full_epoch_time > budget:
        if spent + full_res_left * full_epoch_time > budget:
            return None, "time budget"
        # keep the budget for the full-resolution epochs: skip the rest of the low ones
        say(f"time budget: skipping to the {full}×… epochs")
        return config.low_res_epochs + 1, "time budget (low-resolution epochs cut)"
    if not is_low and spent + epoch_time > budget:
        return None, "time budget"
    return epoch + 1, None
