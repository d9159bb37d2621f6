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
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from numpy.typing import NDArray

from emonav.face.augment import augment
from emonav.face.checkpoint import RunState, load_checkpoint, save_checkpoint
from emonav.face.classes import FOUR_CLASSES
from emonav.face.dataset import ImageFolder, load_image_folder
from emonav.face.losses import Mix, class_weights, label_loss, mix_batch
from emonav.face.model import MiniXception
from emonav.face.schedule import learning_rate_schedule, next_epoch
from emonav.face.teacher import initialise, teacher_logits
from emonav.face.weights import save_weights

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
    class_balanced : weigh each class's samples by N / (K · n_c) in the label term
        (`emonav.face.losses.class_weights`)
    mixup : α of mixup's Beta(α, α) blend of each batch with a shuffled copy (0: off)
    cutmix : α of CutMix's box pasted from a shuffled copy (0: off; with mixup too, each batch
        takes one of the two at random)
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
    class_balanced: bool = False
    mixup: float = 0.0
    cutmix: float = 0.0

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
            ("mixup", math.isfinite(self.mixup) and self.mixup >= 0),
            ("cutmix", math.isfinite(self.cutmix) and self.cutmix >= 0),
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
    *,
    weights: torch.Tensor | None = None,
    mix: Mix | None = None,
) -> torch.Tensor:
    """Label-smoothed cross-entropy (class-weighted with `weights`, mixed with `mix`: see
    `emonav.face.losses`); with `teacher_logits`, (1 − w) · that + w · T² ·
    KL(softmax(teacher / T) ‖ softmax(student / T)), w = distill_weight, T =
    distill_temperature (the T² keeps the soft term's gradients on the scale of the hard one's)."""
    loss = label_loss(logits, labels, config.label_smoothing, weights, mix)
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


def _model_for(config: TrainConfig, say: Callable[[str], None]) -> tuple[MiniXception, Any]:
    """The network to train (from `config.init` if given, batch-norm momentum set) and the
    teacher's logits (None without `config.teacher`)."""
    model = MiniXception(len(config.classes))
    if config.init is not None:
        initialise(model, config.init, config.classes)
        say(f"initialised from {config.init} weights")
    teacher = None if config.teacher is None else teacher_logits(config.teacher, config.classes)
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


@dataclass(frozen=True)
class _Run:
    """What stays fixed over a run's epochs."""

    model: MiniXception
    opt: torch.optim.Optimizer
    train: ImageFolder
    val: ImageFolder
    config: TrainConfig
    lr_at: Callable[[int], float]
    steps_per_epoch: int
    teacher: Any
    weights: torch.Tensor | None
    progress: bool


@dataclass
class _Epoch:
    """One epoch's training figures: summed loss, correct and seen images, the last rate."""

    loss_sum: float = 0.0
    correct: int = 0
    seen: int = 0
    lr: float = 0.0


def _train_epoch(
    run: _Run, epoch: int, random: tuple[np.random.Generator, torch.Generator]
) -> _Epoch:
    """One pass over a permutation of the training data (random[0] shuffles and mixes,
    random[1] augments and pairs), on random crops in the low-resolution epochs."""
    from tqdm import tqdm

    rng, gen = random
    config, data, model = run.config, run.train, run.model
    is_low = epoch <= config.low_res_epochs
    size = config.crop_size if is_low else int(data.images.shape[1])
    c0 = (data.images.shape[1] - config.crop_size) // 2
    model.train()
    order = rng.permutation(len(data))
    out = _Epoch(lr=config.learning_rate)
    bar = tqdm(
        range(run.steps_per_epoch),
        desc=f"epoch {epoch}/{config.epochs} ({size}×{size})",
        disable=not run.progress,
        leave=False,
        unit="batch",
    )
    for step in bar:
        out.lr = run.lr_at((epoch - 1) * run.steps_per_epoch + step)
        for group in run.opt.param_groups:
            group["lr"] = out.lr
        idx = order[step * config.batch_size : (step + 1) * config.batch_size]
        x = _to_input(data.images[idx])
        y = torch.from_numpy(data.labels[idx])
        if config.augment:
            x = augment(x, gen, size=size).contiguous(memory_format=CL)
        elif is_low:
            x = x[:, :, c0 : c0 + size, c0 : c0 + size].contiguous(memory_format=CL)
        x, mix = mix_batch(x, config.mixup, config.cutmix, rng, gen)
        logits = model(x)
        soft = None if run.teacher is None else run.teacher(x)
        loss = training_loss(logits, y, config, soft, weights=run.weights, mix=mix)
        run.opt.zero_grad(set_to_none=True)
        torch.autograd.backward(loss)
        run.opt.step()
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


def _run_epoch(run: _Run, state: RunState, random: Any, t0: float, say: Any) -> None:
    """Trains epoch `state.next_epoch`, validates it and moves `state` on (best weights,
    early stopping, the next epoch under the time budget)."""
    config, epoch = run.config, state.next_epoch
    assert epoch is not None
    t_epoch = time.perf_counter()
    full = int(run.train.images.shape[1])
    is_low = epoch <= config.low_res_epochs
    size = config.crop_size if is_low else full
    e = _train_epoch(run, epoch, random)
    val_acc = _accuracy(run.model, run.val.images, run.val.labels)  # at 64×64, as deployed
    # the patience signal: val accuracy at the size this epoch trained on
    c0 = (full - config.crop_size) // 2
    crops = run.val.images[:, c0 : c0 + config.crop_size, c0 : c0 + config.crop_size]
    same = _accuracy(run.model, crops, run.val.labels) if is_low else val_acc
    spent = time.perf_counter() - t0
    state.history.append(_epoch_row(epoch, size, e, val_acc, same, state.seconds + spent))
    better = val_acc > state.best_accuracy
    if better:
        state.best_accuracy, state.best_epoch = val_acc, epoch
        state.best_state = copy.deepcopy(run.model.state_dict())
    say(_epoch_line(state.history[-1], is_low, better))
    prev = state.best_same_size.get(size)
    if prev is None or same > prev[0]:
        state.best_same_size[size] = (same, epoch)
    if epoch - state.best_same_size[size][1] >= config.patience:
        state.next_epoch, state.stopped = None, "early stopping"
        return
    nxt, why = next_epoch(config, epoch, full, spent, time.perf_counter() - t_epoch, say)
    state.next_epoch, state.stopped = nxt, why or state.stopped


def train_arrays(
    train: ImageFolder,
    val: ImageFolder,
    *,
    config: TrainConfig = TrainConfig(),
    progress: bool = True,
    log: Callable[[str], None] | None = None,
    max_steps: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    resume: bool = False,
) -> TrainResult:
    """Trains on loaded 64×64 data; `max_steps` caps the optimiser steps per epoch (smoke tests).

    With `checkpoint`, the run's state is written there after every epoch (`emonav.face.
    checkpoint`); with `resume` too, the run continues from it (the time budget counts this
    call only)."""
    say = log or (lambda _msg: None)
    if train.classes != config.classes or val.classes != config.classes:
        raise ValueError(f"data classes {train.classes}/{val.classes} ≠ {config.classes}")
    if resume and checkpoint is None:
        raise ValueError("resume needs the checkpoint file to resume from")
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
    weights = class_weights(train.labels, len(config.classes)) if config.class_balanced else None
    lr_at = learning_rate_schedule(config, steps_per_epoch)
    run = _Run(model, opt, train, val, config, lr_at, steps_per_epoch, teacher, weights, progress)
    state = RunState(best_state=copy.deepcopy(model.state_dict()))
    if resume:
        state, random = load_checkpoint(checkpoint, config, model, opt)  # type: ignore[arg-type]
        say(f"resumed from {checkpoint} after epoch {len(state.history)}")
    t0 = time.perf_counter()
    while state.next_epoch is not None and state.next_epoch <= config.epochs:
        _run_epoch(run, state, random, t0, say)
        if checkpoint is not None:
            spent = replace(state, seconds=state.seconds + time.perf_counter() - t0)
            save_checkpoint(checkpoint, config, spent, model, opt, random)
    model.load_state_dict(state.best_state)
    model.eval()
    return TrainResult(
        model=model,
        classes=config.classes,
        best_epoch=state.best_epoch,
        val_accuracy=state.best_accuracy,
        epochs_run=len(state.history),
        seconds=state.seconds + time.perf_counter() - t0,
        stopped=state.stopped,
        history=state.history,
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
    checkpoint: str | os.PathLike[str] | None = None,
    resume: bool = False,
) -> TrainResult:
    """Trains on `train_dir`, early-stops on `val_dir`, writes the best weights to `out` (.npz).

    Both folders hold one sub-folder per class of `config.classes` (other sub-folders, e.g.
    FER-2013's disgust, fear, surprise, are ignored). The file's metadata records the
    configuration, the data counts, the best epoch and its validation accuracy, the history and
    the time taken, so a model card can be written from it. `checkpoint` / `resume`: as in
    `train_arrays` (a run stopped by its time budget, or killed, goes on where it was).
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
    result = train_arrays(
        tr,
        va,
        config=config,
        progress=progress,
        log=say,
        max_steps=max_steps,
        checkpoint=checkpoint,
        resume=resume,
    )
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
