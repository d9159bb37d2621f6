"""`emonav bench predict`'s metrics on synthetic straight-line scenes, against hand-computed values:
constant velocity predicts a straight walker with zero error, and a known kink at the last
observed step gives a known ADE and FDE (a one-step-stale velocity or an FDE read one step early
gives other numbers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from emonav.bench import predict as bench
from emonav.bench import predict_suite as suite
from emonav.datasets import Scene

DT = 0.4
LENGTH = bench.OBSERVED + bench.PREDICTED  # one protocol window per 20-step track


def _scene(tracks: dict[int, np.ndarray], name: str = "lines") -> Scene:
    """A scene of tracks {id: (20, 2) positions} annotated every DT from t = 0."""
    t = np.concatenate([DT * np.arange(len(p)) for p in tracks.values()])
    ids = np.concatenate([np.full(len(p), i) for i, p in tracks.items()])
    xy = np.concatenate(list(tracks.values()))
    return Scene(
        name=name, source=Path(name), t=t, ped_id=ids, x=xy[:, 0], y=xy[:, 1], time_step=DT
    )


def _line(start: tuple[float, float], velocity: tuple[float, float]) -> np.ndarray:
    return np.asarray(start) + np.asarray(velocity) * (DT * np.arange(LENGTH))[:, None]


def _kinked(delta: float) -> np.ndarray:
    """Walks along +x at 1 m/s, but the last observed position is `delta` m off to the side."""
    p = _line((0.0, 0.0), (1.0, 0.0))
    p[bench.OBSERVED - 1, 1] += delta
    return p


def test_constant_velocity_predicts_straight_walkers_with_zero_error() -> None:
    scene = _scene(
        {
            1: _line((0.0, 0.0), (1.2, 0.0)),
            2: _line((5.0, 8.0), (-0.3, -0.9)),
            3: _line((-4.0, 2.0), (0.7, 0.7)),
        }
    )
    r = bench.run(scene)
    assert len(r.windows) == 3
    np.testing.assert_allclose(r.errors("cv"), 0.0, atol=1e-12)
    rep = bench.report(r)
    assert rep["windows"] == 3
    assert rep["methods"]["cv"]["ade"] == pytest.approx(0.0, abs=1e-12)
    assert rep["methods"]["cv"]["fde"] == pytest.approx(0.0, abs=1e-12)
    for m in bench.METHODS:  # every method on every window, finite
        assert np.isfinite(r.predictions[m]).all(), m


def test_a_kink_at_the_last_observed_step_gives_the_hand_computed_ade_and_fde() -> None:
    # The cv velocity is (p8 − p7)/Δt = (1, δ/Δt): the k-th prediction p8 + k·Δt·v lies
    # (k + 1)·δ off the line the walker keeps to, so ADE = δ · mean(2…13) = 7.5 δ and
    # FDE = 13 δ. (A stale velocity (p7 − p6)/Δt would give δ for both; an FDE taken one step
    # early, 12 δ.)
    delta = 0.1
    r = bench.run(_scene({4: _kinked(delta)}))
    e = r.errors("cv")
    np.testing.assert_allclose(e[0], delta * np.arange(2, 14), atol=1e-12)
    rep = bench.report(r)
    assert rep["methods"]["cv"]["ade"] == pytest.approx(7.5 * delta, abs=1e-12)
    assert rep["methods"]["cv"]["fde"] == pytest.approx(13 * delta, abs=1e-12)
    # With a straight walker beside it, the figures are the means over the two windows.
    both = bench.report(bench.run(_scene({4: _kinked(delta), 5: _line((0.0, 9.0), (0.0, -1.0))})))
    assert both["methods"]["cv"]["ade"] == pytest.approx(7.5 * delta / 2, abs=1e-12)
    assert both["methods"]["cv"]["fde"] == pytest.approx(13 * delta / 2, abs=1e-12)


def test_the_suites_metrics_read_the_same_errors() -> None:
    delta = 0.2
    scene = _scene({4: _kinked(delta), 5: _line((0.0, 9.0), (0.0, -1.0))})
    cand = next(iter(suite.CANDIDATES))
    samples = next(iter(suite.SAMPLE_CANDIDATES))
    run = suite.run_scene(scene, "4.8s", [cand], k=4)
    m = suite.scene_metrics(run, cand, samples)
    assert m["cv_ade"] == pytest.approx(7.5 * delta / 2, abs=1e-12)
    assert m["cv_fde"] == pytest.approx(13 * delta / 2, abs=1e-12)
    # emonav's own figures: the mean of its per-step errors and of its last step's.
    truth = run.windows.xy[:, bench.OBSERVED :]
    err = np.linalg.norm(run.predictions[cand] - truth, axis=2)
    assert m["ade"] == pytest.approx(err.mean(), rel=1e-12)
    assert m["fde"] == pytest.approx(err[:, -1].mean(), rel=1e-12)
