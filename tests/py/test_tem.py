"""TEM (trajectory → emotion), its refit and cross-validation, labels, bounds and clamping."""

from __future__ import annotations

import numpy as np
import pytest

from emonav.tem import EMOTIONS, PAPER_MATRIX, TEM, bounds, clamp, label


def table_one_parameters(n: int, seed: int = 0) -> np.ndarray:
    """P drawn from the paper's Table I ranges: τ [0.09, 2.21] s, r [0.30, 0.92] m, s [0.93,
    2.33] m/s."""
    rng = np.random.default_rng(seed)
    return np.stack(
        [rng.uniform(0.09, 2.21, n), rng.uniform(0.30, 0.92, n), rng.uniform(0.93, 2.33, n)], 1
    )


def test_paper_matrix_in_documented_order() -> None:
    # Radius lowers anger and raises sadness and does not affect happiness; a longer horizon
    # looks angrier (the paper's reading of its coefficients).
    happy, angry, sad = PAPER_MATRIX
    assert happy[1] == 0.0 and angry[1] < 0 < sad[1] and angry[0] > 0


def test_tem_is_clipped_linear_and_never_happy_on_physical_parameters() -> None:
    P = table_one_parameters(1000)
    E = TEM()(P)
    np.testing.assert_allclose(E, np.clip(P @ PAPER_MATRIX.T, 0, 1))
    assert E.min() >= 0 and E.max() <= 1
    assert (E[:, 0] == 0).all(), "the happy row is <= 0 for positive P"
    assert "happy" not in set(label(E))


def test_fit_reproduces_the_paper_matrix_on_data_generated_from_it() -> None:
    P = table_one_parameters(500, seed=1)
    rng = np.random.default_rng(2)
    E = P @ PAPER_MATRIX.T + rng.normal(0, 0.01, (500, 3))
    fitted = TEM.fit(P, E)
    np.testing.assert_allclose(fitted.matrix, PAPER_MATRIX, atol=0.01)
    with_b = TEM.fit(P, E + [0.1, 0.2, 0.3], intercept=True)
    np.testing.assert_allclose(with_b.matrix, PAPER_MATRIX, atol=0.02)
    np.testing.assert_allclose(with_b.intercept, [0.1, 0.2, 0.3], atol=0.03)


def test_cross_validation_recovers_labels_of_a_linear_model() -> None:
    P = table_one_parameters(200, seed=3)
    truth = TEM(PAPER_MATRIX * 1.5, [0.6, 0.0, 0.0])
    E = truth.raw(P)
    cv = TEM.cross_validate(P, E, folds=10, repeats=5, intercept=True)
    assert cv.accuracy > 0.97 and cv.per_repeat.shape == (5,)
    with pytest.raises(ValueError, match=r"folds must be in \[2, 200\], got 1"):
        TEM.cross_validate(P, E, folds=1)


def test_label_rule_threshold_and_ties() -> None:
    E = np.array(
        [
            [0.9, 0.1, 0.2],  # happy
            [0.1, 0.7, 0.2],  # angry
            [0.1, 0.2, 0.6],  # sad
            [0.5, 0.1, 0.1],  # below θ = 0.55: neutral
            [0.8, 0.8, 0.1],  # tie: neutral
            [0.6, 0.1, 0.6],  # tie: neutral
        ]
    )
    assert list(label(E)) == ["happy", "angry", "sad", "neutral", "neutral", "neutral"]
    assert list(label(E[3], theta=0.4)) == ["happy"]


def test_bounds_contain_the_parameters_and_scale_with_the_label() -> None:
    tem = TEM()
    P = np.array([[1.5, 0.4, 1.2], [0.3, 0.9, 1.0]])
    E = tem.raw(P)
    labels = label(E)
    lo, hi = bounds(E, labels, tem=tem)
    assert (lo <= P + 1e-12).all() and (P <= hi + 1e-12).all()
    assert (lo <= hi).all()
    narrow_lo, narrow_hi = bounds(E, ["neutral", "neutral"], tem=tem)
    assert ((narrow_hi - narrow_lo) <= (hi - lo) + 1e-12).all()
    np.testing.assert_array_equal(bounds(E, labels, tem=tem, gamma=0.0)[0], tem.inverse(E))


def test_clamp_is_per_component() -> None:
    P = np.array([[3.0, 0.5, 0.2]])
    out = clamp(P, [[0.1, 0.3, 0.9]], [[2.2, 0.9, 2.3]])
    np.testing.assert_array_equal(out, [[2.2, 0.5, 0.9]])


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match=r"P must have shape \(3,\) or \(N, 3\), got \(2, 2\)"):
        TEM()(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"E\[1\] is not finite"):
        label([[0, 0, 0], [np.nan, 0, 0]])
    with pytest.raises(ValueError, match="labels must be among"):
        bounds([[0.1, 0.2, 0.3]], ["furious"])
    with pytest.raises(ValueError, match=r"lower must not exceed upper"):
        clamp([[1, 1, 1]], [[2, 2, 2]], [[1, 1, 1]])
    assert EMOTIONS[-1] == "neutral"


# --- the readings of the paper's matrix (TEM(normalisation=…, speed_sign=…)) ---------------

HAND_P = np.array([1.0, 0.5, 1.5])  # τ 1 s, r 0.5 m, s 1.5 m/s


@pytest.mark.parametrize(
    ("normalisation", "speed_sign", "expected"),
    [
        # literal: M · P; h = -0.15 - 0.18, a = 0.24 - 0.305 + 0.30, s = -0.02 + 0.395 + 0.165
        ("literal", "matrix", [-0.33, 0.235, 0.54]),
        # speed column negated: h = -0.15 + 0.18, a = 0.24 - 0.305 - 0.30, s = -0.02 + 0.395 - 0.165
        ("literal", "text", [0.03, -0.365, 0.21]),
        # standardised: P_n = ((1 - 1.25)/√0.57, (0.5 - 0.61)/√0.05, (1.5 - 1.39)/√0.11)
        (
            "standardised",
            "matrix",
            PAPER_MATRIX
            @ np.array([-0.25 / np.sqrt(0.57), -0.11 / np.sqrt(0.05), 0.11 / np.sqrt(0.11)]),
        ),
        # range: P_n = ((1 - 0.09)/2.12, (0.5 - 0.30)/0.62, (1.5 - 0.93)/1.40)
        ("range", "matrix", PAPER_MATRIX @ np.array([0.91 / 2.12, 0.20 / 0.62, 0.57 / 1.40])),
        (
            "range",
            "text",
            (PAPER_MATRIX * [1, 1, -1]) @ np.array([0.91 / 2.12, 0.20 / 0.62, 0.57 / 1.40]),
        ),
    ],
)
def test_every_reading_on_a_hand_computed_P(
    normalisation: str, speed_sign: str, expected: object
) -> None:
    tem = TEM(normalisation=normalisation, speed_sign=speed_sign)
    np.testing.assert_allclose(tem.raw(HAND_P)[0], expected, atol=1e-12)
    np.testing.assert_allclose(tem(HAND_P)[0], np.clip(expected, 0, 1), atol=1e-12)
    # the affine form (what C++ and the Navigator take) is the same map
    a, c = tem.affine()
    np.testing.assert_allclose(a @ HAND_P + c, expected, atol=1e-12)
    # and the inverse undoes it
    np.testing.assert_allclose(tem.inverse(tem.raw(HAND_P)), [HAND_P], atol=1e-12)


def test_standardised_reading_maps_table_one_mean_to_zero_and_can_say_happy() -> None:
    tem = TEM(normalisation="standardised")
    np.testing.assert_allclose(tem.raw([1.25, 0.61, 1.39]), [[0, 0, 0]], atol=1e-15)
    # a short horizon and a slow walk: the happy row is positive
    e = tem([0.2, 0.61, 1.0])[0]
    assert e[0] == pytest.approx(-0.15 * (-1.05 / np.sqrt(0.57)) - 0.12 * (-0.39 / np.sqrt(0.11)))
    assert e[0] > 0


def test_range_reading_is_zero_at_table_one_minimum_and_still_never_happy() -> None:
    tem = TEM(normalisation="range")
    np.testing.assert_allclose(tem.raw([0.09, 0.30, 0.93]), [[0, 0, 0]], atol=1e-15)
    E = tem(table_one_parameters(500))
    assert (E[:, 0] == 0).all()  # P_n ≥ 0 in the range and the happy row ≤ 0


def test_reading_refit_and_bounds_use_the_normalised_parameters() -> None:
    P = table_one_parameters(300, seed=4)
    truth = TEM(normalisation="standardised")
    fitted = TEM.fit(P, truth.raw(P), normalisation="standardised")
    np.testing.assert_allclose(fitted.matrix, PAPER_MATRIX, atol=1e-12)
    assert fitted.normalisation == "standardised"
    raw = truth.raw(P[:5])
    lo, hi = bounds(raw, label(np.clip(raw, 0, 1)), tem=truth)
    assert (lo <= P[:5] + 1e-9).all() and (P[:5] <= hi + 1e-9).all()


def test_unknown_readings_are_refused() -> None:
    with pytest.raises(ValueError, match=r"normalisation must be one of .*got 'z-score'"):
        TEM(normalisation="z-score")
    with pytest.raises(ValueError, match=r"speed_sign must be one of .*got 'prose'"):
        TEM(speed_sign="prose")


def test_the_navigator_takes_every_reading() -> None:
    from emonav.navigation import NavigatorParams

    tem = TEM(normalisation="standardised", speed_sign="text")
    params = NavigatorParams(**tem.navigator_fields())
    a, c = tem.affine()
    np.testing.assert_allclose(np.asarray(params.tem_matrix), a, atol=1e-15)
    np.testing.assert_allclose(np.asarray(params.tem_intercept), c, atol=1e-15)
    assert NavigatorParams().tem_intercept == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"tem_intercept must be a finite \(3,\) vector"):
        NavigatorParams(tem_intercept=[0.0, float("nan"), 0.0])
