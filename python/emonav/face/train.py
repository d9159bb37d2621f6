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

from emonav.face.augment import augment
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


def _model_for(config: TrainConfig, say: Callable[[str], None]) -> tuple[MiniXception, Any]:
    """The network to train (from `config.init` if given, batch-norm momentum set) and the
    teacher's logits (None without `config.teacher`)."""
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
    return model, teacher


def _schedule(config: TrainConfig, steps_per_epoch: int) -> Callable[[int], float]:
    """The learning rate at a step: one warm-up epoch, then cosine to zero."""
    total = steps_per_epoch * config.epochs
    warmup = steps_per_epoch

    def lr_at(step: int) -> float:
        if step < warmup:
            return config.learning_rate * (step + 1) / warmup
        return (
            config.learning_rate
            * 0.5
            * (1 + math.cos(math.pi * (step - warmup) / max(1, total - warmup)))
        )

    return lr_at


@dataclass
class _Epoch:
    """One epoch's training figures: summed loss, correct and seen images, the last rate."""

    loss_sum: float = 0.0
    correct: int = 0
    seen: int = 0
    lr: float = 0.0


def _train_epoch(
    model: MiniXception,
    opt: torch.optim.Optimizer,
    data: ImageFolder,
    config: TrainConfig,
    lr_at: Callable[[int], float],
    epoch: int,
    steps_per_epoch: int,
    random: tuple[np.random.Generator, torch.Generator],
    teacher: Any,
    progress: bool,
) -> _Epoch:
    """One pass over a permutation of `data` (random[0] shuffles, random[1] augments), on
    random crops in the low-resolution epochs."""
    from tqdm import tqdm

    rng, gen = random
    is_low = epoch <= config.low_res_epochs
    size = config.crop_size if is_low else int(data.images.shape[1])
    c0 = (data.images.shape[1] - config.crop_size) // 2
    model.train()
    order = rng.permutation(len(data))
    out = _Epoch(lr=config.learning_rate)
    bar = tqdm(
        range(steps_per_epoch),
        desc=f"epoch {epoch}/{config.epochs} ({size}×{size})",
        disable=not progress,
        leave=False,
        unit="batch",
    )
    for step in bar:
        out.lr = lr_at((epoch - 1) * steps_per_epoch + step)
        for group in opt.param_groups:
            group["lr"] = out.lr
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
        out.loss_sum += loss.item() * len(idx)
        out.correct += int((logits.argmax(dim=1) == y).sum())
        out.seen += len(idx)
        if step % 20 == 0:
            loss_now, acc_now = out.loss_sum / out.seen, out.correct / out.seen
            bar.set_postfix(loss=f"{loss_now:.3f}", acc=f"{acc_now:.3f}")
    bar.close()
    return out


def _epoch_row(
    epoch: int, size: int, e: _Epoch, val_acc: float, same: float, spent: float
) -> dict[str, float]:
    """The history's row of an epoch (`same`: validation accuracy at the size it trained on)."""
    return {
        "epoch": float(epoch),
        "size": float(size),
        "train_loss": e.loss_sum / max(1, e.seen),
        "train_accuracy": e.correct / max(1, e.seen),
        "val_accuracy": val_acc,
        "val_accuracy_same_size": same,
        "learning_rate": e.lr,
        "seconds": spent,
    }


def _epoch_line(row: dict[str, float], is_low: bool, better: bool) -> str:
    epoch, size, same = int(row["epoch"]), int(row["size"]), row["val_accuracy_same_size"]
    return (
        f"epoch {epoch:2d} ({size}×{size}): loss {row['train_loss']:.4f}  "
        f"train acc {row['train_accuracy']:.4f}  val acc {row['val_accuracy']:.4f}"
        + (f" (at {size}×{size}: {same:.4f})" if is_low else "")
        + f"{'  (best)' if better else ''}  [{row['seconds'] / 60:.1f} min]"
    )


def _next_epoch(
    config: TrainConfig,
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
    say = log or (lambda _msg: None)
    if train.classes != config.classes or val.classes != config.classes:
        raise ValueError(f"data classes {train.classes}/{val.classes} ≠ {config.classes}")
    if config.threads is not None:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    random = (np.random.default_rng(config.seed), torch.Generator().manual_seed(config.seed))
    model, teacher = _model_for(config, say)
    opt = torch.optim.AdamW(
        model.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    steps_per_epoch = math.ceil(len(train) / config.batch_size)
    if max_steps is not None:
        steps_per_epoch = min(steps_per_epoch, max_steps)
    lr_at = _schedule(config, steps_per_epoch)
    t0 = time.perf_counter()
    best_acc, best_epoch, best_state = -1.0, 0, copy.deepcopy(model.state_dict())
    full = int(train.images.shape[1])
    c0 = (full - config.crop_size) // 2
    val_crops = val.images[:, c0 : c0 + config.crop_size, c0 : c0 + config.crop_size]
    best_same_size: dict[int, tuple[float, int]] = {}  # size → (best val accuracy, its epoch)
    history: list[dict[str, float]] = []
    stopped = "epochs"
    epoch: int | None = 1
    while epoch is not None and epoch <= config.epochs:
        t_epoch = time.perf_counter()
        is_low = epoch <= config.low_res_epochs
        size = config.crop_size if is_low else full
        e = _train_epoch(
            model, opt, train, config, lr_at, epoch, steps_per_epoch, random, teacher, progress
        )
        val_acc = _accuracy(model, val.images, val.labels)  # at 64×64, as deployed
        # the patience signal: val accuracy at the size this epoch trained on
        same = _accuracy(model, val_crops, val.labels) if is_low else val_acc
        spent = time.perf_counter() - t0
        history.append(_epoch_row(epoch, size, e, val_acc, same, spent))
        better = val_acc > best_acc
        if better:
            best_acc, best_epoch = val_acc, epoch
            best_state = copy.deepcopy(model.state_dict())
        say(_epoch_line(history[-1], is_low, better))
        prev = best_same_size.get(size)
        if prev is None or same > prev[0]:
            best_same_size[size] = (same, epoch)
        if epoch - best_same_size[size][1] >= config.patience:
            stopped = "early stopping"
            break
        epoch, why = _next_epoch(config, epoch, full, spent, time.perf_counter() - t_epoch, say)
        stopped = why or stopped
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
