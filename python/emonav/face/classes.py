"""Expression classes, the 4-class restriction and the face emotion vector E_f.

The Keras mini-Xception (and FER-2013's label numbers) use `FER_CLASSES`; the paper uses four of
them, `FOUR_CLASSES`. E vectors throughout emonav are ordered `EMOTION_ORDER` = (happy, angry, sad).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "EMOTION_ORDER",
    "FER_CLASSES",
    "FOUR_CLASSES",
    "emotion_vector",
    "restrict_to_four",
]

#: FER-2013's label order, which is also the output order of the `fer` package's Keras model.
FER_CLASSES: tuple[str, ...] = ("angry", "disgust", "fear", "happy", "sad", "surprise", "neutral")
#: The paper's four classes, in emonav's output order for 4-class weights.
FOUR_CLASSES: tuple[str, ...] = ("angry", "happy", "sad", "neutral")
#: Order of the components of every emotion vector E (E_t, E_f, the fused E).
EMOTION_ORDER: tuple[str, ...] = ("happy", "angry", "sad")


def _class_index(classes: Sequence[str], wanted: Sequence[str]) -> list[int]:
    missing = [c for c in wanted if c not in classes]
    if missing:
        raise ValueError(f"classes {list(classes)} lack {missing}")
    return [list(classes).index(c) for c in wanted]


def restrict_to_four(probabilities: Any, classes: Sequence[str]) -> NDArray[np.float64]:
    """Class probabilities restricted to angry, happy, sad, neutral and renormalised.

    Parameters
    ----------
    probabilities : (N, K) float, each row a probability vector over `classes` (a softmax output)
    classes : the K class names of the columns; must include the four

    Returns
    -------
    (N, 4) float64 in [0, 1], rows summing to 1, columns in `FOUR_CLASSES` order. Equivalent to a
    softmax over the four classes' logits.
    """
    p = np.asarray(probabilities, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != len(classes):
        raise ValueError(f"probabilities must have shape (N, {len(classes)}), got {p.shape}")
    if not np.isfinite(p).all() or (p < 0).any():
        raise ValueError("probabilities must be finite and ≥ 0")
    sub = p[:, _class_index(classes, FOUR_CLASSES)]
    total = sub.sum(axis=1, keepdims=True)
    if (total <= 0).any():
        i = int(np.flatnonzero(total[:, 0] <= 0)[0])
        raise ValueError(f"row {i} gives the four classes zero probability: {p[i].tolist()}")
    out: NDArray[np.float64] = sub / total
    return out


def emotion_vector(probabilities4: Any) -> NDArray[np.float64]:
    """E_f = (p_happy, p_angry, p_sad) from 4-class probabilities.

    Parameters
    ----------
    probabilities4 : (N, 4) float in [0, 1], columns in `FOUR_CLASSES` order

    Returns
    -------
    (N, 3) float64, columns in `EMOTION_ORDER` (happy, angry, sad). The neutral probability is
    left out, so a row sums to 1 − p_neutral.
    """
    p = np.asarray(probabilities4, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != len(FOUR_CLASSES):
        raise ValueError(f"probabilities4 must have shape (N, 4), got {p.shape}")
    out: NDArray[np.float64] = p[:, _class_index(FOUR_CLASSES, EMOTION_ORDER)].copy()
    return out
