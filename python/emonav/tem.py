"""TEM, the trajectory → emotion mapping of the IROS paper (§IV-B, Eq. 1–2), its refitting,
the emotion label, and the emotion-dependent bounds on the motion parameters (§V-A).

E_t = clip(M · P [+ b], 0, 1), P = (τ [s], r [m], s [m/s]), E = (happy, angry, sad). The paper's
matrix (rows happy, angry, sad; columns τ, r, s)::

        τ      r      s
    h [ -0.15   0.00  -0.12 ]
    a [  0.24  -0.61   0.20 ]
    s [ -0.02   0.79   0.11 ]

Two findings about it: the paper's sentence about preferred speed contradicts the sign of its
third column, and with physical P (all positive) the happy row is always ≤ 0, so TEM alone never
labels anyone happy. The paper does not say whether P was normalised before its regression, so
`TEM(normalisation=…, speed_sign=…)` offers the readings it allows (docs/model/tem.md,
docs/experiments/tem_readings.md): "literal" (the default, P in SI units), "standardised"
((P − mean) / √variance of the paper's Table I), "range" ((P − min) / (max − min) of Table I), and
speed_sign "text" (the third column's sign flipped to what the prose says). Each reading is an
affine map of the physical P, `TEM.affine()` = (A, c) with M·P_n + b = A·P + c, which is what the
C++ core (emotion.hpp's `Tem`: matrix and intercept) and the Navigator (`NavigatorParams`'
tem_matrix and tem_intercept, `TEM.navigator_fields()`) take, so both sides agree on every
reading. `TEM.fit` and `TEM.cross_validate` let a user with labelled walks refit it: they produce
matrices; evaluating TEM, the label, the bounds and the clamp is the C++ core's (emotion.hpp, the
same code the Navigator runs), here over arrays of rows.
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
#: The paper's Table I, columns (τ [s], r [m], s [m/s]): the range and average of the motion
#: parameters of its 23 simulated walks, and the column it calls "Variance".
TABLE_I_MIN: FloatArray = np.array([0.09, 0.30, 0.93])
TABLE_I_MAX: FloatArray = np.array([2.21, 0.92, 2.33])
TABLE_I_MEAN: FloatArray = np.array([1.25, 0.61, 1.39])
TABLE_I_VARIANCE: FloatArray = np.array([0.57, 0.05, 0.11])
#: How P enters the matrix (`TEM(normalisation=…)`): "literal" P in SI units (the default),
#: "standardised" (P − Table I's mean) / √(Table I's variance), "range" (P − Table I's min) /
#: (max − min).
NORMALISATIONS = ("literal", "standardised", "range")
#: The sign of the matrix's speed column (`TEM(speed_sign=…)`): "matrix" as printed, "text" flipped
#: to the prose's "speed affects happiness positively and anger and sadness negatively".
SPEED_SIGNS = ("matrix", "text")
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


def _normaliser(normalisation: str) -> tuple[FloatArray, FloatArray]:
    """(offset, scale) with P_n = (P − offset) / scale for a reading of NORMALISATIONS."""
    if normalisation == "standardised":
        return TABLE_I_MEAN, np.sqrt(TABLE_I_VARIANCE)
    if normalisation == "range":
        return TABLE_I_MIN, TABLE_I_MAX - TABLE_I_MIN
    return np.zeros(3), np.ones(3)


def _check_reading(normalisation: Any, speed_sign: Any) -> None:
    if normalisation not in NORMALISATIONS:
        raise ValueError(f"normalisation must be one of {NORMALISATIONS}, got {normalisation!r}")
    if speed_sign not in SPEED_SIGNS:
        raise ValueError(f"speed_sign must be one of {SPEED_SIGNS}, got {speed_sign!r}")


def normalise(P: Any, normalisation: str = "literal") -> FloatArray:
    """(N, 3) P_n, the motion parameters as a reading of NORMALISATIONS feeds them to the matrix:
    P itself ("literal"), (P − Table I's mean) / √(its variance) ("standardised"), or
    (P − Table I's min) / (max − min) ("range")."""
    _check_reading(normalisation, "matrix")
    offset, scale = _normaliser(normalisation)
    return (_as_rows(P, "P") - offset) / scale


class TEM:
    """The linear map from motion parameters P = (τ, r, s) to emotion E = (happy, angry, sad).

    E = M · P_n + b, P_n = `normalise(P, normalisation)`; with speed_sign "text" the third column
    of M is negated first.

    Parameters
    ----------
    matrix : (3, 3), rows (happy, angry, sad), columns (τ, r, s) of P_n; default the paper's
    intercept : (3,) or None
    normalisation : one of NORMALISATIONS ("literal", the default: P in SI units)
    speed_sign : one of SPEED_SIGNS ("matrix", the default: the speed column as printed)
    """

    def __init__(
        self,
        matrix: Any = PAPER_MATRIX,
        intercept: Any = None,
        *,
        normalisation: str = "literal",
        speed_sign: str = "matrix",
    ) -> None:
        _check_reading(normalisation, speed_sign)
        m = as_float_array(matrix, "matrix")
        if m.shape != (3, 3) or not np.isfinite(m).all():
            raise ValueError(f"matrix must be a finite (3, 3) array, got shape {m.shape}")
        self.matrix: FloatArray = m.copy()
        if speed_sign == "text":
            self.matrix[:, 2] = -self.matrix[:, 2]
        b = np.zeros(3) if intercept is None else as_float_array(intercept, "intercept")
        if b.shape != (3,) or not np.isfinite(b).all():
            raise ValueError(f"intercept must be a finite (3,) array, got shape {b.shape}")
        self.intercept: FloatArray = b.copy()
        self.normalisation = normalisation
        self.speed_sign = speed_sign

    def affine(self) -> tuple[FloatArray, FloatArray]:
        """(A (3, 3), c (3,)) with M · P_n + b = A · P + c for the physical P: A = M · diag(1/σ),
        c = b − A · μ for P_n = (P − μ) / σ. What the C++ core evaluates."""
        offset, scale = _normaliser(self.normalisation)
        a = self.matrix / scale[None, :]
        return a, self.intercept - a @ offset

    def navigator_fields(self) -> dict[str, Any]:
        """This reading as `NavigatorParams` fields: {"tem_matrix": A, "tem_intercept": c}."""
        a, c = self.affine()
        return {"tem_matrix": a.tolist(), "tem_intercept": c.tolist()}

    def raw(self, P: Any) -> FloatArray:
        """(N, 3) M · P_n + b before clipping, for P of shape (3,) or (N, 3)."""
        rows = _as_rows(P, "P")
        a, c = self.affine()
        return np.asarray(_core.tem_raw(rows, a.ravel().tolist(), c.tolist()), np.float64)

    def __call__(self, P: Any) -> FloatArray:
        """(N, 3) E_t = clip(M · P + b, 0, 1) (paper Eq. 1)."""
        return np.clip(self.raw(P), 0.0, 1.0)

    def inverse(self, E: Any) -> FloatArray:
        """(N, 3) P = M⁻¹ (E − b), the parameters that map to E (ignoring the clip); ValueError
        for a singular M."""
        rows = _as_rows(E, "E")
        a, c = self.affine()
        return np.asarray(_core.tem_inverse(rows, a.ravel().tolist(), c.tolist()), np.float64)

    @classmethod
    def fit(cls, P: Any, E: Any, *, intercept: bool = False, normalisation: str = "literal") -> TEM:
        """Multiple linear regression of E (N, 3) on P_n = `normalise(P, normalisation)` (N, 3),
        least squares, as in the paper; with `intercept`, also a constant per emotion. Needs
        N ≥ 3 (4 with the intercept). The result has the same `normalisation`."""
        p = normalise(P, normalisation)
        e = _as_rows(E, "E")
        if len(p) != len(e):
            raise ValueError(
                f"P and E must have the same number of rows, got {len(p)} and {len(e)}"
            )
        design = np.hstack([p, np.ones((len(p), 1))]) if intercept else p
        if len(p) < design.shape[1]:
            raise ValueError(f"fit needs at least {design.shape[1]} rows, got {len(p)}")
        coef, *_ = np.linalg.lstsq(design, e, rcond=None)
        return cls(coef[:3].T, coef[3] if intercept else None, normalisation=normalisation)

    @classmethod
    def cross_validate(
        cls,
        P: Any,
        E: Any,
        *,
        folds: int = 10,
        repeats: int = 100,
        intercept: bool = False,
        normalisation: str = "literal",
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
                model = cls.fit(
                    p[train], e[train], intercept=intercept, normalisation=normalisation
                )
                hits += int((label(model(p[test]), theta=theta) == truth[test]).sum())
            acc[k] = hits / len(p)
        return CrossValidation(float(acc.mean()), float(acc.std()), acc, folds, repeats)

    def __repr__(self) -> str:
        return (
            f"TEM(matrix={self.matrix.tolist()}, intercept={self.intercept.tolist()}, "
            f"normalisation={self.normalisation!r})"
        )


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
    a, c = (tem if tem is not None else TEM()).affine()
    codes = np.array([EMOTIONS.index(str(n)) for n in names], dtype=np.int32)
    lower, upper = _core.emotion_bounds(e, codes, a.ravel().tolist(), c.tolist(), float(gamma))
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
