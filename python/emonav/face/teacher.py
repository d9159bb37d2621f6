"""Where a face-CNN training run's weights come from besides its own steps
(:mod:`emonav.face.train`): the weights it starts from (`--init`) and the teacher it distils
from (`--teacher`, one source or an ensemble joined by "+")."""

from __future__ import annotations

import os
from collections.abc import Callable

import torch
import torch.nn.functional as F

from emonav.face.model import MiniXception, fold_batch_norm
from emonav.face.weights import LoadedWeights, load_weights

__all__ = ["initialise", "teacher_logits"]

CL = torch.channels_last


def _load_rows(source: str, classes: tuple[str, ...], role: str) -> tuple[LoadedWeights, list[int]]:
    """`source`'s weights and the output row of each of `classes` (ValueError naming the missing
    ones; `role` says what the weights are for)."""
    loaded = load_weights(source)
    missing = [c for c in classes if c not in loaded.classes]
    if missing:
        raise ValueError(f"{role} weights {source} have no output for {missing}")
    return loaded, [loaded.classes.index(c) for c in classes]


def teacher_logits(source: str, classes: tuple[str, ...]) -> Callable[[torch.Tensor], torch.Tensor]:
    """`source`'s logits restricted to `classes` (batch norm folded, inference only). Several
    sources joined by "+" ("emonav+fer") teach as their ensemble: the mean of the members'
    log-probabilities over `classes` (a geometric mean of their distributions, as logits)."""
    parts = source.split("+") if "+" in source and not os.path.exists(source) else [source]
    if any(not part for part in parts):
        raise ValueError(f"teacher {source!r}: an empty name between '+'")
    nets = []
    for part in parts:
        loaded, rows = _load_rows(part, classes, "teacher")
        net = fold_batch_norm(loaded.model).to(memory_format=CL)  # type: ignore[call-overload]
        nets.append((net, torch.tensor(rows)))

    def logits(x: torch.Tensor) -> torch.Tensor:
        with torch.inference_mode():
            if len(nets) == 1:
                out: torch.Tensor = nets[0][0](x)[:, nets[0][1]]
            else:
                out = torch.stack([F.log_softmax(n(x)[:, r], dim=1) for n, r in nets]).mean(0)
        return out.clone()

    return logits


def initialise(model: MiniXception, source: str, classes: tuple[str, ...]) -> None:
    """Copies `source`'s weights into `model`; the head keeps the rows of `classes`."""
    loaded, rows = _load_rows(source, classes, "init")
    sd = loaded.model.state_dict()
    sd["classifier.weight"] = sd["classifier.weight"][rows].clone()
    sd["classifier.bias"] = sd["classifier.bias"][rows].clone()
    model.load_state_dict(sd)
