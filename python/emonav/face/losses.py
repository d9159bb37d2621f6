"""The training loss of the face CNN (:mod:`emonav.face.train`): label-smoothed cross-entropy,
class-balanced weights, mixup and CutMix of whole batches, and distillation from a teacher.

- **Class-balanced** (`class_weights`): class c's samples weigh w_c = N / (K · n_c), so every
  class carries the same total weight (the mean weight over the training set is 1). FER-2013's
  four classes are 3995 / 7215 / 4830 / 4965: happy would otherwise count 1.8 × angry.
- **Mixup** (Zhang et al., ICLR 2018) and **CutMix** (Yun et al., ICCV 2019) (`mix_batch`): each
  batch is blended with a shuffled copy of itself, λ ~ Beta(α, α); mixup blends the pixels,
  CutMix pastes a box of the copy covering 1 − λ of the face (λ then the exact uncovered share).
  With both on, each batch takes one of the two at random. The label term is then λ · CE(y) +
  (1 − λ) · CE(y[perm]); the teacher sees the mixed face, so its soft term needs no mixing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

__all__ = ["Mix", "class_weights", "label_loss", "mix_batch", "smoothed_cross_entropy"]


@dataclass(frozen=True)
class Mix:
    """How a batch was mixed: share `lam` of every face is its own, 1 − lam is face `perm[i]`'s."""

    lam: float
    perm: torch.Tensor
    kind: str  #: "mixup" or "cutmix"


def class_weights(labels: np.ndarray, num_classes: int) -> torch.Tensor:
    """w_c = N / (K · n_c) for the K = `num_classes` classes of `labels` (ValueError if one is
    absent: its weight would be infinite)."""
    counts = np.bincount(np.asarray(labels, dtype=np.int64), minlength=num_classes)
    if len(counts) != num_classes or (counts == 0).any():
        raise ValueError(f"class-balanced weights need every class present, got counts {counts}")
    return torch.tensor(len(labels) / (num_classes * counts), dtype=torch.float32)


def smoothed_cross_entropy(
    logits: torch.Tensor,
    labels: torch.Tensor,
    smoothing: float,
    weights: torch.Tensor | None = None,
) -> torch.Tensor:
    """Per-sample −Σ_k q_k log p_k with q = (1 − ε) · one-hot + ε / K (PyTorch's label
    smoothing), times w[label] with `weights`; shape (N,)."""
    if logits.shape[1] < 2:
        raise ValueError(f"need at least 2 classes, got {logits.shape[1]}")
    logp = F.log_softmax(logits, dim=1)
    ce = -(1 - smoothing) * logp.gather(1, labels[:, None])[:, 0] - smoothing * logp.mean(dim=1)
    return ce if weights is None else ce * weights[labels]


def _beta(alpha: float, rng: np.random.Generator) -> float:
    return float(rng.beta(alpha, alpha))


def _cut_box(side_h: int, side_w: int, lam: float, rng: np.random.Generator) -> tuple[int, ...]:
    """A box of about (1 − lam) of the image, centred uniformly, clipped: (y0, y1, x0, x1)."""
    cut = math.sqrt(1.0 - lam)
    h, w = round(side_h * cut), round(side_w * cut)
    cy, cx = int(rng.integers(0, side_h)), int(rng.integers(0, side_w))
    y0, y1 = max(cy - h // 2, 0), min(cy + h - h // 2, side_h)
    x0, x1 = max(cx - w // 2, 0), min(cx + w - w // 2, side_w)
    return y0, y1, x0, x1


def mix_batch(
    x: torch.Tensor,
    mixup: float,
    cutmix: float,
    rng: np.random.Generator,
    gen: torch.Generator,
) -> tuple[torch.Tensor, Mix | None]:
    """`x` (N, C, H, W) mixed with a permutation of itself (see the module's docstring); α =
    `mixup` / `cutmix` (0: off). Returns (x, None) when both are off."""
    if mixup < 0 or cutmix < 0 or not (math.isfinite(mixup) and math.isfinite(cutmix)):
        raise ValueError(f"mixup and cutmix must be finite and ≥ 0, got {mixup}, {cutmix}")
    if mixup == 0 and cutmix == 0:
        return x, None
    use_cut = cutmix > 0 and (mixup == 0 or rng.random() < 0.5)
    lam = _beta(cutmix if use_cut else mixup, rng)
    perm = torch.randperm(x.shape[0], generator=gen)
    if not use_cut:
        return lam * x + (1 - lam) * x[perm], Mix(lam, perm, "mixup")
    y0, y1, x0, x1 = _cut_box(x.shape[2], x.shape[3], lam, rng)
    out = x.clone()
    out[:, :, y0:y1, x0:x1] = x[perm][:, :, y0:y1, x0:x1]
    lam = 1.0 - (y1 - y0) * (x1 - x0) / (x.shape[2] * x.shape[3])
    return out, Mix(lam, perm, "cutmix")


def label_loss(
    logits: torch.Tensor,
    labels: torch.Tensor,
    smoothing: float,
    weights: torch.Tensor | None = None,
    mix: Mix | None = None,
) -> torch.Tensor:
    """The batch mean of the (mixed) label term; without weights and mixing exactly PyTorch's
    `cross_entropy` (so the default recipe trains as before, to the bit)."""
    if weights is None and mix is None:
        return F.cross_entropy(logits, labels, label_smoothing=smoothing)
    ce = smoothed_cross_entropy(logits, labels, smoothing, weights)
    if mix is not None:
        other = smoothed_cross_entropy(logits, labels[mix.perm], smoothing, weights)
        ce = mix.lam * ce + (1 - mix.lam) * other
    return ce.mean()
