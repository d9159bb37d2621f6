"""TEM, the trajectory → emotion mapping of the IROS paper (§IV-B, Eq. 1–2), its refitting,
the emotion label, and the emotion-dependent bounds on the motion parameters (§V-A).

E_t = clip(M · P [+ b], 0, 1), P = (τ [s], r [m], s [m/s]), E = (happy, angry, sad). The paper's
matrix (rows happy, angry, sad; columns τ, r, s)::

        τ      r      s
    h [ -0.15   0.00  -0.12 ]
    a [  0.24  -0.61   0.20 ]
    s [ -0.02   0.79   0.11 ]

Two findings about it, documented rather than patched: the paper's sentence about preferred
speed contradicts the sign of its third column (the matrix wins), and with physical P (all
positive) the happy row is always ≤ 0, so TEM alone never labels anyone happy. `TEM.fit` and
`TEM.cross_validate` let a user with labelled walks refit it: they produce matrices; evaluating
TEM, the label, the bounds and the clamp is the C++ core's (emotion.hpp, the same code the
Navigator runs), here over arrays of rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray, as_float_array

#: The paper's TEM matrix: rows (happy, angry, sad), columns (τ, r, s).
PAPER_MATRIX: FloatArray = np.array(
    [[-0.15, 0.00, -0.12], [0.24, -0.61, 0.20], [-0.02, 0.79, 0.11]]
)
#: Emotion labels; index i of E is EMOTIONS[i] for i < 3.
EMOTIONS = ("happy", "angry", "sad", "neutral")
#: Label threshold θ of Eq. 2.
THETA = 0.55
#: Bound width γ of §V-A.
GAMMA = 0.05


def _as_rows(value: Any, name: str, width: int = 3) -> FloatArray:
    arr = as_float_array(value, name)
    single = arr.ndim == 1
    rows = arr[None, :] if single else arr
    if rows.ndim != 2 or rows.shape[1] != width:
        raise ValueError(f"{name} must have shape ({width},) or (N, {width}), got {arr.shape}")
    if not np.isfinite(rows).all():
        i = int(np.flatnonzero(~np.isfinite(rows).all(axis=1))[0])
        raise ValueError(f"{name}[{i}] is not finite: {rows[i].tolist()}")
    return rows


@dataclass(frozen=True)
class CrossValidation:
    """k-fold accuracy of the labels predicted by a refitted TEM, over repetitions."""

    accuracy: float  #: mean over repetitions
    std: float  #: standard deviation over repetitions
    per_repeat: FloatArray  #: (repeats,) accuracy of each repetition
    folds: int
    repeats: int


class TEM:
    """The linear map from motion parameters P = (τ, r, s) to emotion E = (happy, angry, sad).

    Parameters
    ----------
    matrix : (3, 3), rows (happy, angry, sad), columns (τ, r, s); default the paper's
    intercept : (3,) or None
    """

    def __init__(self, matrix: Any = PAPER_MATRIX, intercept: Any = None) -> None:
        m = as_float_array(matrix, "matrix")
        if m.shape != (3, 3) or not np.isfinite(m).all():
            raise ValueError(f"matrix must be a finite (3, 3) array, got shape {m.shape}")
        self.matrix: FloatArray = m.copy()
        b = np.zeros(3) if intercept is None else as_float_array(intercept, "intercept")
        if b.shape != (3,) or not np.isfinite(b).all():
            raise ValueError(f"intercept must be a finite (3,) array, got shape {b.shape}")
        self.intercept: FloatArray = b.copy()

    def raw(self, P: Any) -> FloatArray:
        """(N, 3) M · P + b before clipping, for P of shape (3,) or (N, 3)."""
        rows = _as_rows(P, "P")
        return np.asarray(
            _core.tem_raw(rows, self.matrix.ravel().tolist(), self.intercept.tolist()), np.float64
        )

    def __call__(self, P: Any) -> FloatArray:
        """(N, 3) E_t = clip(M · P + b, 0, 1) (paper Eq. 1)."""
        return np.clip(self.raw(P), 0.0, 1.0)

    def inverse(self, E: Any) -> FloatArray:
        """(N, 3) P = M⁻¹ (E − b), the parameters that map to E (ignoring the clip); ValueError
        for a singular M."""
        rows = _as_rows(E, "E")
        return np.asarray(
            _core.tem_inverse(rows, self.matrix.ravel().tolist(), self.intercept.tolist()),
            np.float64,
        )

    @classmethod
    def fit(cls, P: Any, E: Any, *, intercept: bool = False) -> TEM:
        """Multiple linear regression of E (N, 3) on P (N, 3), least squares, as in the paper;
        with `intercept`, also a constant per emotion. Needs N ≥ 3 (4 with the intercept)."""
        p = _as_rows(P, "P")
        e = _as_rows(E, "E")
        if len(p) != len(e):
            raise ValueError(
                f"P and E must have the same number of rows, got {len(p)} and {len(e)}"
            )
        design = np.hstack([p, np.ones((len(p), 1))]) if intercept else p
        if len(p) < design.shape[1]:
            raise ValueError(f"fit needs at least {design.shape[1]} rows, got {len(p)}")
        coef, *_ = np.linalg.lstsq(design, e, rcond=None)
        return cls(coef[:3].T, coef[3] if intercept else None)

    @classmethod
    def cross_validate(
        cls,
        P: Any,
        E: Any,
        *,
        folds: int = 10,
        repeats: int = 100,
        intercept: bool = False,
        theta: float = THETA,
        seed: int = 0,
    ) -> CrossValidation:
        """The paper's protocol: `repeats` times, shuffle, split into `folds`, fit on the rest,
        and count how often the label of the predicted E matches the label of the true E."""
        p = _as_rows(P, "P")
        e = _as_rows(E, "E")
        if len(p) != len(e):
            raise ValueError(
                f"P and E must have the same number of rows, got {len(p)} and {len(e)}"
            )
        if not 2 <= folds <= len(p):
            raise ValueError(f"folds must be in [2, {len(p)}], got {folds}")
        if repeats < 1:
            raise ValueError(f"repeats must be >= 1, got {repeats}")
        rng = np.random.default_rng(seed)
        truth = label(e, theta=theta)
        acc = np.empty(repeats)
        for k in range(repeats):
            order = rng.permutation(len(p))
            hits = 0
            for test in np.array_split(order, folds):
                train = np.setdiff1d(order, test, assume_unique=True)
                model = cls.fit(p[train], e[train], intercept=intercept)
                hits += int((label(model(p[test]), theta=theta) == truth[test]).sum())
            acc[k] = hits / len(p)
        return CrossValidation(float(acc.mean()), float(acc.std()), acc, folds, repeats)

    def __repr__(self) -> str:
        return f"TEM(matrix={self.matrix.tolist()}, intercept={self.intercept.tolist()})"


def label(E: Any, *, theta: float = THETA) -> np.ndarray:
    """(N,) labels of E (3,) or (N, 3) by paper Eq. 2: happy if h > a, h > s and h > θ; angry and
    sad likewise; otherwise (ties included) neutral. Values are strings from EMOTIONS."""
    e = _as_rows(E, "E")
    if not (np.isfinite(theta) and 0 <= theta <= 1):
        raise ValueError(f"theta must be in [0, 1], got {theta}")
    return np.array(EMOTIONS, dtype=object)[np.asarray(_core.emotion_labels(e, float(theta)))]


def bounds(
    E: Any,
    labels: Any,
    *,
    tem: TEM | None = None,
    gamma: float = GAMMA,
) -> tuple[FloatArray, FloatArray]:
    """(P_lb, P_ub), each (N, 3), from §V-A: E_ub scales the labelled emotion by (1 + γ) and the
    others by (1 + γ/3); E_lb by (1 − γ) and (1 − γ/3); neutral scales all three by 1 ± γ/3.
    P_lb, P_ub are the element-wise min and max of TEM⁻¹(E_lb) and TEM⁻¹(E_ub) (the inverse does
    not preserve order)."""
    e = _as_rows(E, "E")
    names = np.atleast_1d(np.asarray(labels, dtype=object))
    if names.shape != (len(e),):
        raise ValueError(f"labels must have shape ({len(e)},), got {names.shape}")
    bad = [str(n) for n in names if n not in EMOTIONS]
    if bad:
        raise ValueError(f"labels must be among {EMOTIONS}, got {bad[0]!r}")
    if not (np.isfinite(gamma) and 0 <= gamma < 1):
        raise ValueError(f"gamma must be in [0, 1), got {gamma}")
    model = tem if tem is not None else TEM()
    codes = np.array([EMOTIONS.index(str(n)) for n in names], dtype=np.int32)
    lower, upper = _core.emotion_bounds(
        e, codes, model.matrix.ravel().tolist(), model.intercept.tolist(), float(gamma)
    )
    return np.asarray(lower, np.float64), np.asarray(upper, np.float64)


def clamp(P: Any, lower: Any, upper: Any) -> FloatArray:
    """(N, 3) P clamped into [lower, upper] per component (the paper's "∀i" read per component,
    not all-or-nothing)."""
    p = _as_rows(P, "P")
    lo = _as_rows(lower, "lower")
    hi = _as_rows(upper, "upper")
    if not (lo.shape == hi.shape and lo.shape[0] in (1, len(p))):
        raise ValueError(
            f"lower and upper must match P's {len(p)} rows, got {lo.shape}, {hi.shape}"
        )
    if (lo > hi).any():
        raise ValueError("lower must not exceed upper")
    return np.asarray(_core.clamp_params(p, lo, hi), np.float64)
