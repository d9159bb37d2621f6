"""C++ and Python agree on TEM, the label and the bounds: python/emonav/tem.py's constants are the
C++ core's defaults (emotion.hpp, NavigatorParams), its functions (which call the core) match an
independent NumPy statement of the paper's equations, and the Navigator labels every pedestrian
as emonav.tem.label does."""

from __future__ import annotations

import numpy as np
import pytest

import emonav
from emonav import _core
from emonav.navigation import NavigatorParams
from emonav.tem import EMOTIONS, GAMMA, PAPER_MATRIX, TEM, THETA, bounds, clamp, label


def _reference_label(e: np.ndarray, theta: float) -> list[str]:
    """Eq. 2: the emotion strictly above both others and above θ; otherwise neutral."""
    out = []
    for row in e:
        name = "neutral"
        for i in range(3):
            others = np.delete(row, i)
            if row[i] > others.max() and row[i] > theta:
                name = EMOTIONS[i]
        out.append(name)
    return out


def _reference_bounds(e: np.ndarray, names: list[str], gamma: float) -> tuple[np.ndarray, ...]:
    """§V-A: the labelled emotion scaled by 1 ± γ, the others by 1 ± γ/3; P through M⁻¹."""
    inv = np.linalg.inv(PAPER_MATRIX)
    lo, hi = np.empty_like(e), np.empty_like(e)
    for n, (row, name) in enumerate(zip(e, names, strict=True)):
        scale = np.array([gamma if EMOTIONS[i] == name else gamma / 3 for i in range(3)])
        p_up, p_down = inv @ (row * (1 + scale)), inv @ (row * (1 - scale))
        lo[n], hi[n] = np.minimum(p_up, p_down), np.maximum(p_up, p_down)
    return lo, hi


def test_python_constants_are_the_cores_defaults() -> None:
    p = NavigatorParams()
    assert p.label_threshold == THETA
    assert p.bound_gamma == GAMMA
    np.testing.assert_array_equal(np.asarray(p.tem_matrix).reshape(3, 3), PAPER_MATRIX)
    for i, name in enumerate(EMOTIONS):  # the label codes the core returns
        assert _core.Emotion(i).name.lower() == name


def test_tem_label_bounds_and_clamp_match_the_papers_equations() -> None:
    rng = np.random.default_rng(22)
    P = np.stack(
        [rng.uniform(0.05, 2.5, 400), rng.uniform(0.2, 1.2, 400), rng.uniform(0.5, 2.5, 400)], 1
    )
    raw = P @ PAPER_MATRIX.T
    tem = TEM()
    np.testing.assert_allclose(tem.raw(P), raw, rtol=0, atol=1e-14)
    np.testing.assert_allclose(tem(P), np.clip(raw, 0, 1), rtol=0, atol=1e-14)
    np.testing.assert_allclose(tem.inverse(raw), P, rtol=0, atol=1e-12)
    # Labels of emotions spread over the unit cube, ties and values at θ included.
    E = rng.uniform(0, 1, (600, 3))
    E[:40] = np.round(E[:40], 1)  # many ties
    E[40:60, 1] = THETA
    for theta in (THETA, 0.3, 0.8):
        assert label(E, theta=theta).tolist() == _reference_label(E, theta)
    names = label(raw)
    assert set(names) >= {"angry", "sad", "neutral"}
    lo, hi = bounds(raw, names)
    ref_lo, ref_hi = _reference_bounds(raw, names.tolist(), GAMMA)
    np.testing.assert_allclose(lo, ref_lo, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(hi, ref_hi, rtol=1e-12, atol=1e-12)
    Q = P + rng.normal(0, 0.5, P.shape)
    np.testing.assert_array_equal(clamp(Q, lo, hi), np.minimum(np.maximum(Q, lo), hi))


@pytest.mark.parametrize("theta", [THETA, 0.35])
def test_the_navigator_labels_as_python_does(theta: float) -> None:
    # Walkers of different pace and spacing, some with a face; every cycle the navigator's label
    # of each converged or face-showing pedestrian is emonav.tem.label of its joint emotion, with
    # the navigator's θ.
    nav = emonav.Navigator("holonomic", params=NavigatorParams(label_threshold=theta))
    nav.set_goal([6.0, 0.0])
    starts = np.array([[8.0, 3.0], [-4.0, -3.0], [2.0, 5.0], [9.0, -4.0]])
    velocities = np.array([[-1.6, 0.0], [0.5, 0.1], [0.0, -1.1], [-0.9, 0.6]])
    robot = emonav.robot_state([0.0, 0.0])
    labelled = 0
    seen: set[str] = set()
    for k in range(40):
        t = 0.2 * k
        faces = {3: [0.05, 0.9, 0.05]} if k % 4 == 0 else {}
        out = nav.step(t, [1, 2, 3, 4], starts + velocities * t, robot, faces=faces)
        peds = out.pedestrians
        decided = peds.converged | peds.face
        expected = label(peds.emotion[decided], theta=theta)
        assert peds.label[decided].tolist() == expected.tolist(), f"t = {t}"
        labelled += int(decided.sum())
        seen |= set(expected.tolist())
    assert labelled >= 40
    assert len(seen) >= 2, seen
