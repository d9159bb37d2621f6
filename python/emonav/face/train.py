"""Training the mini-Xception on an image-folder data set (`emonav face train`).

Recipe: AdamW, one warm-up epoch then cosine decay of the learning rate, label smoothing,
augmentation on whole batches (horizontal flip, a random rotation/scale/shift, brightness and
contrast), random 48×48 crops of the 64×64 faces in all but the last epochs (the same pixel
scale as at inference, for 0.56× the compute; the last epochs see whole faces), validation at
64×64 after every epoch, early stopping on validation accuracy (the best epoch's weights are
kept), and a wall-clock budget: training stops before an epoch that would not fit, and cuts
cropped epochs first so that the whole-face ones still run.
Everything random draws from `seed`.
"""

from __future__ import annotations

import copy
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from numpy.typing import NDArray

from emonav.face.classes import FOUR_CLASSES
from emonav.face.dataset import ImageFolder, load_image_folder
from emonav.face.model import MiniXception, fold_batch_norm
from emonav.face.weights import LoadedWeights, load_weights, save_weights

__all__ = ["TrainConfig", "TrainResult", "augment", "train", "train_arrays", "training_loss"]

CL = torch.channels_last


@dataclass(frozen=True)
class TrainConfig:
    """Training settings; defaults are those of the shipped weights (see MODEL_CARD.md).

    Attributes
    ----------
    epochs : most epochs, ≥ 1 (the cosine schedule spans them)
    batch_size : images per step, ≥ 1
    learning_rate : peak AdamW learning rate, > 0
    weight_decay : AdamW decoupled weight decay, ≥ 0
    label_smoothing : in [0, 1)
    patience : stop after this many epochs without a better validation accuracy on the epoch's
        own inputs (centre crops in cropped epochs), ≥ 1
    max_minutes : wall-clock budget for the epochs [min], > 0
    seed : seed of initialisation, shuffling, augmentation and subsets
    augment : use augmentation
    limit_per_class : train on at most this many images per class (None: all)
    threads : PyTorch CPU threads (None: leave PyTorch's setting)
    bn_momentum : batch-norm running-statistics momentum while training, in (0, 1] (PyTorch's
        0.1; Keras' 0.99 ≙ 0.01 lags too far behind the weights in a short run)
    crop_epochs : the first epochs, in [0, epochs), train on random crop_size² crops of the
        64×64 faces (the same pixel scale; the fully convolutional network costs (crop/64)² per
        image), the rest on whole faces; validation is always on whole faces. Default 0: tried
        for the shipped weights, it saves time but the crop-trained network transfers poorly
        to whole faces (see MODEL_CARD.md)
    crop_size : side of the random crops [px], in [16, 64]
    init : start from these weights instead of a random initialisation: "fer", "emonav" or a
        file (see `load_weights`); the output layer keeps the rows of `classes` (so "fer"
        starts exactly at fer's 4-class restriction). None: from scratch
    classes : class names, in output order (sub-folders of the data folders)
    teacher : distil from these weights ("fer", "emonav" or a file; None: labels only): each
        augmented batch also goes through the teacher, whose logits restricted to `classes`
        and softened by `distill_temperature` are a second target (Hinton et al. 2015)
    distill_weight : share of the distillation term in the loss, in [0, 1]: (1 − w) · label
        cross-entropy + w · T² · KL(teacher_T ‖ student_T)
    distill_temperature : T, > 0
    """

    epochs: int = 12
    batch_size: int = 64
    learning_rate: float = 3e-3
    weight_decay: float = 1e-4
    label_smoothing: float = 0.1
    patience: int = 6
    max_minutes: float = 28.0
    seed: int = 0
    augment: bool = True
    limit_per_class: int | None = None
    threads: int | None = None
    bn_momentum: float = 0.1
    crop_epochs: int = 0
    crop_size: int = 48
    init: str | None = None
    classes: tuple[str, ...] = FOUR_CLASSES
    teacher: str | None = None
    distill_weight: float = 0.7
    distill_temperature: float = 3.0

    def __post_init__(self) -> None:
        checks = [
            ("epochs", self.epochs >= 1),
            ("batch_size", self.batch_size >= 1),
            ("learning_rate", math.isfinite(self.learning_rate) and self.learning_rate > 0),
            ("weight_decay", math.isfinite(self.weight_decay) and self.weight_decay >= 0),
            ("label_smoothing", 0 <= self.label_smoothing < 1),
            ("patience", self.patience >= 1),
            ("max_minutes", math.isfinite(self.max_minutes) and self.max_minutes > 0),
            ("limit_per_class", self.limit_per_class is None or self.limit_per_class >= 1),
            ("threads", self.threads is None or self.threads >= 1),
            ("bn_momentum", 0 < self.bn_momentum <= 1),
            ("crop_epochs", 0 <= self.crop_epochs < self.epochs),
            ("crop_size", 16 <= self.crop_size <= 64),
            ("classes", len(self.classes) >= 2 and len(set(self.classes)) == len(self.classes)),
            ("distill_weight", 0 <= self.distill_weight <= 1),
            (
                "distill_temperature",
                math.isfinite(self.distill_temperature) and self.distill_temperature > 0,
            ),
        ]
        for name, ok in checks:
            if not ok:
                raise ValueError(f"TrainConfig.{name} is out of range: {getattr(self, name)!r}")

    @property
    def low_res_epochs(self) -> int:
        """How many of the first epochs train on crops."""
        return self.crop_epochs


@dataclass(frozen=True)
class TrainResult:
    """What a training run did."""

    model: MiniXception  #: the best epoch's weights, eval mode
    classes: tuple[str, ...]
    best_epoch: int  #: 1-based
    val_accuracy: float  #: of the best epoch
    epochs_run: int
    seconds: float
    stopped: str  #: "epochs", "early stopping" or "time budget"
    history: list[dict[str, float]] = field(default_factory=list)
    path: Path | None = None


def augment(x: torch.Tensor, gen: torch.Generator, size: int | None = None) -> torch.Tensor:
    """A random variant of each face: flip, rotation ±10°, scale ×0.9–1.1, shift ±8 %,
    contrast ×0.8–1.2, brightness ±0.15, and with `size` < the input side a random size×size
    crop at the same pixel scale. x: (N, 1, S, S) in [−1, 1]; result (N, 1, size, size)."""
    n, side = x.shape[0], x.shape[-1]
    out = side if size is None else size
    if not 1 <= out <= side:
        raise ValueError(f"crop size must be in [1, {side}], got {size}")
    frac = out / side  # the crop's share of the face, in grid coordinates

    def u(lo: float, hi: float) -> torch.Tensor:
        return lo + (hi - lo) * torch.rand(n, generator=gen)

    angle = u(-10.0, 10.0) * (math.pi / 180.0)
    scale = u(0.9, 1.1)
    flip = torch.where(torch.rand(n, generator=gen) < 0.5, -1.0, 1.0)
    cos, sin = frac * torch.cos(angle) / scale, frac * torch.sin(angle) / scale
    reach = 1.0 - frac  # where the crop may sit
    theta = torch.stack(
        [
            torch.stack([cos * flip, -sin, u(-0.08, 0.08) + u(-reach, reach)], dim=1),
            torch.stack([sin * flip, cos, u(-0.08, 0.08) + u(-reach, reach)], dim=1),
        ],
        dim=1,
    )
    grid = F.affine_grid(theta, [n, x.shape[1], out, out], align_corners=False)
    y = F.grid_sample(x, grid, mode="bilinear", padding_mode="border", align_corners=False)
    contrast = u(0.8, 1.2).view(n, 1, 1, 1)
    brightness = u(-0.15, 0.15).view(n, 1, 1, 1)
    return torch.clamp(y * contrast + brightness, -1.0, 1.0)


def _to_input(images: NDArray[np.uint8]) -> torch.Tensor:
    x = torch.from_numpy(images).float().unsqueeze(1)
    return (x / 127.5 - 1.0).contiguous(memory_format=CL)


def _accuracy(model: MiniXception, images: NDArray[np.uint8], labels: NDArray[np.int64]) -> float:
    model.eval()
    correct = 0
    with torch.inference_mode():
        for s in range(0, len(images), 256):
            pred = model(_to_input(images[s : s + 256])).argmax(dim=1).numpy()
            correct += int((pred == labels[s : s + 256]).sum())
    return correct / max(1, len(images))


def training_loss(
    logits: torch.Tensor,
    labels: torch.Tensor,
    config: TrainConfig,
    teacher_logits: torch.Tensor | None = None,
) -> torch.Tensor:
    """Label-smoothed cross-entropy; with `teacher_logits`, (1 − w) · that + w · T² ·
    KL(softmax(teacher / T) ‖ softmax(student / T)), w = distill_weight, T =
    distill_temperature (the T² keeps the soft term's gradients on the scale of the hard one's)."""
    loss = F.cross_entropy(logits, labels, label_smoothing=config.label_smoothing)
    if teacher_logits is None:
        return loss
    temp, w = config.distill_temperature, config.distill_weight
    soft = F.kl_div(
        F.log_softmax(logits / temp, dim=1),
        F.log_softmax(teacher_logits / temp, dim=1),
        reduction="batchmean",
        log_target=True,
    )
    return (1 - w) * loss + w * temp * temp * soft


def _load_rows(source: str, classes: tuple[str, ...], role: str) -> tuple[LoadedWeights, list[int]]:
    """`source`'s weights and the output row of each of `classes` (ValueError naming the missing
    ones; `role` says what the weights are for)."""
    loaded = load_weights(source)
    missing = [c for c in classes if c not in loaded.classes]
    if missing:
        raise ValueError(f"{role} weights {source} have no output for {missing}")
    return loaded, [loaded.classes.index(c) for c in classes]


def _teacher(source: str, classes: tuple[str, ...]) -> Callable[[torch.Tensor], torch.Tensor]:
    """`source`'s logits restricted to `classes` (batch norm folded, inference only)."""
    loaded, rows = _load_rows(source, classes, "teacher")
    index = torch.tensor(rows)
    net = fold_batch_norm(loaded.model).to(memory_format=CL)  # type: ignore[call-overload]

    def logits(x: torch.Tensor) -> torch.Tensor:
        with torch.inference_mode():
            out: torch.Tensor = net(x)[:, index]
        return out.clone()

    return logits


def _initialise(model: MiniXception, source: str, classes: tuple[str, ...]) -> None:
    """Copies `source`'s weights into `model`; the head keeps the rows of `classes`."""
    loaded, rows = _load_rows(source, classes, "init")
    sd = loaded.model.state_dict()
    sd["classifier.weight"] = sd["classifier.weight"][rows].clone()
    sd["classifier.bias"] = sd["classifier.bias"][rows].clone()
    model.load_state_dict(sd)


def train_arrays(
    train: ImageFolder,
    val: ImageFolder,
    *,
    config: TrainConfig = TrainConfig(),
    progress: bool = True,
    log: Callable[[str], None] | None = None,
    max_steps: int | None = None,
) -> TrainResult:
    """Trains on loaded 64×64 data; `max_steps` caps the optimiser steps per epoch (smoke tests)."""
    from tqdm import tqdm

    say = log or (lambda _msg: None)
    if train.classes != config.classes or val.classes != config.classes:
        raise ValueError(f"data classes {train.classes}/{val.classes} ≠ {config.classes}")
    if config.threads is not None:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    gen = torch.Generator().manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    model = MiniXception(len(config.classes))
    if config.init is not None:
        _initialise(model, config.init, config.classes)
        say(f"initialised from {config.init} weights")
    teacher = None if config.teacher is None else _teacher(config.teacher, config.classes)
    if teacher is not None:
        say(
            f"distilling from {config.teacher} (weight {config.distill_weight}, T = "
            f"{config.distill_temperature})"
        )
    model = model.to(memory_format=CL)  # type: ignore[call-overload]
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.momentum = config.bn_momentum
    opt = torch.optim.AdamW(
        model.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    n = len(train)
    steps_per_epoch = math.ceil(n / config.batch_size)
    if max_steps is not None:
        steps_per_epoch = min(steps_per_epoch, max_steps)
    total = steps_per_epoch * config.epochs
    warmup = steps_per_epoch

    def lr_at(step: int) -> float:  # one warm-up epoch, then cosine to zero
        if step < warmup:
            return config.learning_rate * (step + 1) / warmup
        return (
            config.learning_rate
            * 0.5
            * (1 + math.cos(math.pi * (step - warmup) / max(1, total - warmup)))
        )

    budget = config.max_minutes * 60.0
    t0 = time.perf_counter()
    best_acc, best_epoch, best_state = -1.0, 0, copy.deepcopy(model.state_dict())
    c0 = (train.images.shape[1] - config.crop_size) // 2
    val_crops = val.images[:, c0 : c0 + config.crop_size, c0 : c0 + config.crop_size]
    best_same_size: dict[int, tuple[float, int]] = {}  # size → (best val accuracy, its epoch)
    history: list[dict[str, float]] = []
    stopped = "epochs"
    epoch = 1
    while epoch <= config.epochs:
        t_epoch = time.perf_counter()
        is_low = epoch <= config.low_res_epochs
        data = train
        size = config.crop_size if is_low else int(train.images.shape[1])
        model.train()
        order = rng.permutation(n)
        loss_sum, correct, seen = 0.0, 0, 0
        lr = config.learning_rate
        bar = tqdm(
            range(steps_per_epoch),
            desc=f"epoch {epoch}/{config.epochs} ({size}×{size})",
            disable=not progress,
            leave=False,
            unit="batch",
        )
        for step in bar:
            lr = lr_at((epoch - 1) * steps_per_epoch + step)
            for group in opt.param_groups:
                group["lr"] = lr
            idx = order[step * config.batch_size : (step + 1) * config.batch_size]
            x = _to_input(data.images[idx])
            y = torch.from_numpy(data.labels[idx])
            if config.augment:
                x = augment(x, gen, size=size).contiguous(memory_format=CL)
            elif is_low:
                x = x[:, :, c0 : c0 + size, c0 : c0 + size].contiguous(memory_format=CL)
            logits = model(x)
            loss = training_loss(logits, y, config, None if teacher is None else teacher(x))
            opt.zero_grad(set_to_none=True)
            torch.autograd.backward(loss)
            opt.step()
            loss_sum += loss.item() * len(idx)
            correct += int((logits.argmax(dim=1) == y).sum())
            seen += len(idx)
            if step % 20 == 0:
                bar.set_postfix(loss=f"{loss_sum / seen:.3f}", acc=f"{correct / seen:.3f}")
        bar.close()
        val_acc = _accuracy(model, val.images, val.labels)  # at 64×64, as deployed
        # the patience signal: val accuracy at the size this epoch trained on
        same = _accuracy(model, val_crops, val.labels) if is_low else val_acc
        spent = time.perf_counter() - t0
        history.append(
            {
                "epoch": float(epoch),
                "size": float(size),
                "train_loss": loss_sum / max(1, seen),
                "train_accuracy": correct / max(1, seen),
                "val_accuracy": val_acc,
                "val_accuracy_same_size": same,
                "learning_rate": lr,
                "seconds": spent,
            }
        )
        better = val_acc > best_acc
        if better:
            best_acc, best_epoch = val_acc, epoch
            best_state = copy.deepcopy(model.state_dict())
        say(
            f"epoch {epoch:2d} ({size}×{size}): loss {loss_sum / max(1, seen):.4f}  "
            f"train acc {correct / max(1, seen):.4f}  val acc {val_acc:.4f}"
            + (f" (at {size}×{size}: {same:.4f})" if is_low else "")
            + f"{'  (best)' if better else ''}  [{spent / 60:.1f} min]"
        )
        prev = best_same_size.get(size)
        if prev is None or same > prev[0]:
            best_same_size[size] = (same, epoch)
        if epoch - best_same_size[size][1] >= config.patience:
            stopped = "early stopping"
            break
        if epoch == config.epochs:
            break
        epoch_time = time.perf_counter() - t_epoch
        full_res_left = config.epochs - max(epoch, config.low_res_epochs)
        full_epoch_time = epoch_time * (train.images.shape[1] / size) ** 2
        if is_low and spent + epoch_time + full_res_left * full_epoch_time > budget:
            if spent + full_res_left * full_epoch_time > budget:
                stopped = "time budget"
                break
            # keep the budget for the full-resolution epochs: skip the rest of the low ones
            say(f"time budget: skipping to the {train.images.shape[1]}×… epochs")
            epoch = config.low_res_epochs + 1
            stopped = "time budget (low-resolution epochs cut)"
            continue
        if not is_low and spent + epoch_time > budget:
            stopped = "time budget"
            break
        epoch += 1
    model.load_state_dict(best_state)
    model.eval()
    return TrainResult(
        model=model,
        classes=config.classes,
        best_epoch=best_epoch,
        val_accuracy=best_acc,
        epochs_run=len(history),
        seconds=time.perf_counter() - t0,
        stopped=stopped,
        history=history,
    )


def train(
    train_dir: str | os.PathLike[str],
    val_dir: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    config: TrainConfig = TrainConfig(),
    progress: bool = True,
    log: Callable[[str], None] | None = None,
    extra_meta: dict[str, Any] | None = None,
    max_steps: int | None = None,
) -> TrainResult:
    """Trains on `train_dir`, early-stops on `val_dir`, writes the best weights to `out` (.npz).

    Both folders hold one sub-folder per class of `config.classes` (other sub-folders, e.g.
    FER-2013's disgust, fear, surprise, are ignored). The file's metadata records the
    configuration, the data counts, the best epoch and its validation accuracy, the history and
    the time taken, so a model card can be written from it.
    """
    say = log or (lambda _msg: None)
    t0 = time.perf_counter()
    tr = load_image_folder(
        train_dir, config.classes, limit_per_class=config.limit_per_class, seed=config.seed
    )
    va = load_image_folder(val_dir, config.classes)
    say(
        f"train: {len(tr)} images {tr.counts} from {tr.root}; val: {len(va)} images from {va.root}"
        f" (loaded in {time.perf_counter() - t0:.1f} s)"
    )
    result = train_arrays(tr, va, config=config, progress=progress, log=say, max_steps=max_steps)
    meta: dict[str, Any] = {
        "classes": list(config.classes),
        "trained_by": "emonav face train",
        "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(config).items()},
        "train_counts": tr.counts,
        "val_counts": va.counts,
        "best_epoch": result.best_epoch,
        "epochs_run": result.epochs_run,
        "stopped": result.stopped,
        "val_accuracy": result.val_accuracy,
        "train_seconds": result.seconds,
        "torch_version": torch.__version__,
        "history": result.history,
        **(extra_meta or {}),
    }
    path = save_weights(out, result.model, meta)
    say(
        f"best epoch {result.best_epoch} of {result.epochs_run} ({result.stopped}): val accuracy "
        f"{result.val_accuracy:.4f}; {result.seconds / 60:.1f} min; wrote {path}"
    )
    return TrainResult(**{**result.__dict__, "path": path})
