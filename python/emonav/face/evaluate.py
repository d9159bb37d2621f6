"""Accuracy of a face classifier on an image folder (`emonav face eval`).

4-class figures always: the images of angry, happy, sad, neutral, classified with the softmax
restricted to those four classes (for 7-class weights, the paper's use of a FER model).
For 7-class weights also the 7-class figures on every FER class present.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emonav import io
from emonav.face.classes import FER_CLASSES, FOUR_CLASSES
from emonav.face.classifier import FaceClassifier, FaceEnsemble
from emonav.face.dataset import load_image_folder

__all__ = ["Evaluation", "evaluate", "plot_confusion"]


@dataclass(frozen=True)
class Evaluation:
    """Accuracy figures. Confusion matrices count images: row = true class, column = predicted.

    Attributes
    ----------
    n : images of the four classes
    accuracy_4class : fraction of them classified right among the four
    recall : per class of the four, fraction of its images classified right
    confusion : (4, 4) int counts, `FOUR_CLASSES` order
    n_7class, accuracy_7class, recall_7class, confusion_7class : the same over the 7 FER classes
        (7-class weights only; else None)
    weights : the weights' source
    data : the folder
    skipped : images per sub-folder not evaluated
    unreadable : (path, reason) of each image file that could not be read (left out)
    """

    n: int
    accuracy_4class: float
    recall: dict[str, float]
    confusion: NDArray[np.int64]
    weights: str
    data: str
    skipped: dict[str, int]
    unreadable: tuple[tuple[str, str], ...] = ()
    n_7class: int | None = None
    accuracy_7class: float | None = None
    recall_7class: dict[str, float] | None = None
    confusion_7class: NDArray[np.int64] | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: n, accuracy_4class, recall, confusion, classes (and the 7-class keys)."""
        out: dict[str, Any] = {
            "n": self.n,
            "accuracy_4class": self.accuracy_4class,
            "recall": self.recall,
            "confusion": self.confusion.tolist(),
            "classes": list(FOUR_CLASSES),
            "weights": self.weights,
            "data": self.data,
            "skipped": self.skipped,
            "unreadable": [{"path": p, "reason": r} for p, r in self.unreadable],
        }
        if self.confusion_7class is not None:
            out |= {
                "n_7class": self.n_7class,
                "accuracy_7class": self.accuracy_7class,
                "recall_7class": self.recall_7class,
                "confusion_7class": self.confusion_7class.tolist(),
                "classes_7class": list(FER_CLASSES),
            }
        return out


def _confusion(true: NDArray[np.int64], pred: NDArray[np.int64], k: int) -> NDArray[np.int64]:
    m = np.zeros((k, k), dtype=np.int64)
    np.add.at(m, (true, pred), 1)
    return m


def _recall(m: NDArray[np.int64], classes: tuple[str, ...]) -> dict[str, float]:
    rows = m.sum(axis=1)
    return {c: float(m[i, i] / rows[i]) if rows[i] else float("nan") for i, c in enumerate(classes)}


def evaluate(
    classifier: FaceClassifier | FaceEnsemble,
    data: str | os.PathLike[str],
    *,
    limit_per_class: int | None = None,
    seed: int = 0,
) -> Evaluation:
    """Evaluates `classifier` on the image folder `data` (one sub-folder per class).

    The four classes must be present; for 7-class weights all seven FER classes are evaluated
    where present. `limit_per_class` takes a seeded random subset of each class (for quick runs).
    An image file that cannot be read is left out and listed in `unreadable`.
    """
    seven = classifier.classes == FER_CLASSES
    root = Path(data)
    if seven:
        present = {p.name.lower() for p in root.iterdir() if p.is_dir()} if root.is_dir() else set()
        wanted = tuple(c for c in FER_CLASSES if c in present or c in FOUR_CLASSES)
    else:
        wanted = FOUR_CLASSES
    folder = load_image_folder(
        root, wanted, limit_per_class=limit_per_class, seed=seed, skip_unreadable=True
    )
    x = folder.images.astype(np.float32)[:, None] / np.float32(127.5) - np.float32(1.0)
    emotions = classifier.emotions(classifier.probabilities(x))
    names = np.array(folder.classes)[folder.labels]
    four = np.isin(names, FOUR_CLASSES)
    true4 = np.array([FOUR_CLASSES.index(c) for c in names[four]], dtype=np.int64)
    pred4 = emotions.probabilities4[four].argmax(axis=1)
    m4 = _confusion(true4, pred4, 4)
    skipped = dict(folder.skipped)
    result = Evaluation(
        n=int(four.sum()),
        accuracy_4class=float(np.trace(m4) / max(1, m4.sum())),
        recall=_recall(m4, FOUR_CLASSES),
        confusion=m4,
        weights=classifier.source,
        data=str(root),
        skipped=skipped,
        unreadable=folder.unreadable,
    )
    if not seven:
        return result
    true7 = np.array([FER_CLASSES.index(c) for c in names], dtype=np.int64)
    pred7 = emotions.probabilities.argmax(axis=1)
    m7 = _confusion(true7, pred7, 7)
    return Evaluation(
        **{
            **result.__dict__,
            "n_7class": len(true7),
            "accuracy_7class": float(np.trace(m7) / max(1, m7.sum())),
            "recall_7class": _recall(m7, FER_CLASSES),
            "confusion_7class": m7,
        }
    )


def plot_confusion(
    path: str | os.PathLike[str],
    confusion: NDArray[np.int64],
    classes: tuple[str, ...],
    *,
    title: str = "",
) -> Path:
    """A confusion-matrix PNG: rows true, columns predicted, cells "count\\nrow %"."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = np.asarray(confusion, dtype=np.float64)
    frac = m / np.maximum(m.sum(axis=1, keepdims=True), 1)
    k = len(classes)
    fig, ax = plt.subplots(figsize=(1.2 * k + 2.2, 1.1 * k + 1.6))
    try:
        im = ax.imshow(frac, cmap="Blues", vmin=0.0, vmax=1.0)
        ax.set_xticks(range(k), classes, rotation=30, ha="right")
        ax.set_yticks(range(k), classes)
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        for i in range(k):
            for j in range(k):
                colour = "white" if frac[i, j] > 0.6 else "black"
                ax.text(
                    j,
                    i,
                    f"{int(m[i, j])}\n{100 * frac[i, j]:.0f}%",
                    ha="center",
                    va="center",
                    fontsize=8,
                    color=colour,
                )
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="fraction of the true class")
        if title:
            ax.set_title(title, fontsize=10)
        fig.tight_layout()
        return io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    finally:
        plt.close(fig)
