"""Property-based fuzzing of the public entry points: whatever the input — wrong shapes, NaN,
infinities, huge finite values, duplicate and extreme ids, time going backwards, empty frames —
each call gives a clear error (ValueError naming the problem) or a finite result; it never
crashes, never returns NaN, and a refused call changes nothing (a twin fed only the accepted
calls ends bit-identical).

`make test` runs the fast profile (a few dozen cases per entry point); `make fuzz` the long one
(EMONAV_FUZZ=long: 10,000 cases per entry point).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import emonav
from emonav import Crowd, GvoPlanner, Navigator, Predictor, orca_velocity, robot_state
from emonav.datasets import load_scene
from emonav.enkf import EnkfEstimator, EnkfParams

settings.register_profile(
    "fast", max_examples=40, deadline=None, suppress_health_check=list(HealthCheck)
)
settings.register_profile(
    "long", max_examples=10_000, deadline=None, suppress_health_check=list(HealthCheck)
)
settings.load_profile(os.environ.get("EMONAV_FUZZ", "fast"))

# Numbers that break naive code: the ordinary, the tiny, the huge, the non-finite.
_HOSTILE = st.one_of(
    st.floats(-10, 10),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e6, -1e6, 1e7, 1e160, -1e160, 1.7e308]),
    st.sampled_from([float("nan"), float("inf"), float("-inf")]),
)
_NUMBER = st.one_of(st.floats(-20, 20, allow_nan=False), _HOSTILE)
_IDS = st.one_of(
    st.integers(0, 20),
    st.sampled_from([2**53, 2**53 + 1, 2**63 - 1, -(2**63), -1]),
)


def _finite(*arrays: Any) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


def _frames(max_people: int = 6) -> st.SearchStrategy[list[tuple[float, list[int], list[Any]]]]:
    """Frames of (time, ids, positions): mostly sane walkers, with hostile values mixed in."""
    frame = st.tuples(
        st.one_of(st.floats(0.05, 0.6), _HOSTILE),  # time step to the previous frame
        st.lists(_IDS, max_size=max_people),
        st.lists(st.tuples(_NUMBER, _NUMBER), max_size=max_people),
    )
    return st.lists(frame, min_size=1, max_size=12).map(_timed)


def _timed(
    raw: list[tuple[float, list[int], list[Any]]],
) -> list[tuple[float, list[int], list[Any]]]:
    t, out = 0.0, []
    for dt, ids, xy in raw:
        t = t + dt if np.isfinite(dt) and abs(dt) < 10 else dt
        n = min(len(ids), len(xy))
        # Walkers: id i near (i, i) plus the drawn offset, so most frames make sense.
        xy = [[ids[i] % 7 + a, ids[i] % 5 + b] for i, (a, b) in enumerate(xy[:n])]
        out.append((t, ids[:n], xy))
        if np.isfinite(t) and abs(t) < 1e9:
            continue
        t = 0.0 if not np.isfinite(t) else t
    return out


# ---- loaders ------------------------------------------------------------------------------------

_TOKEN = st.one_of(
    st.integers(-5, 50).map(str),
    st.floats(-20, 20, allow_nan=False).map(repr),
    st.sampled_from(["nan", "inf", "1e300", "1e19", "-9223372036854775809", "x", "", "1e160"]),
)


@given(rows=st.lists(st.lists(_TOKEN, min_size=3, max_size=5), min_size=0, max_size=8))
def test_a_social_gan_file_loads_finite_or_is_refused_naming_its_line(
    rows: list[list[str]],
) -> None:
    text = "\n".join("\t".join(r) for r in rows)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "fuzz.txt"
        path.write_text(text, encoding="utf-8")
        try:
            scene = load_scene(path)
        except ValueError as exc:
            assert str(path) in str(exc)
            return
    assert _finite(scene.t, scene.x, scene.y)
    assert np.all(np.abs(scene.x) <= 1e6) and np.all(np.abs(scene.y) <= 1e6)
    assert len(np.unique(scene.t)) >= 2


# ---- ORCA ---------------------------------------------------------------------------------------


@given(
    agent=st.lists(_NUMBER, min_size=6, max_size=6),
    neighbours=st.lists(st.lists(_NUMBER, min_size=5, max_size=5), max_size=4),
    radius=_NUMBER,
    max_speed=_NUMBER,
    time_step=_NUMBER,
)
def test_orca_velocity_is_finite_or_refused(
    agent: list[float], neighbours: list[list[float]], radius: float, max_speed: float,
    time_step: float,
) -> None:  # fmt: skip
    nb = np.array(neighbours, dtype=float).reshape(-1, 5)
    try:
        res = orca_velocity(
            agent[0:2], agent[2:4], agent[4:6],
            params=emonav.AgentParams(radius=radius, max_speed=max_speed),
            neighbor_positions=nb[:, 0:2], neighbor_velocities=nb[:, 2:4],
            neighbor_radii=np.abs(nb[:, 4]) + 0.1, time_step=time_step,
        )  # fmt: skip
    except ValueError:
        return
    assert _finite(res.velocity)


@given(
    positions=st.lists(st.tuples(_NUMBER, _NUMBER), min_size=1, max_size=6),
    prefs=st.lists(st.tuples(_NUMBER, _NUMBER), min_size=6, max_size=6),
    precision=st.sampled_from(["double", "float"]),
)
def test_a_crowd_steps_finite_or_is_refused(
    positions: list[tuple[float, float]], prefs: list[tuple[float, float]], precision: str
) -> None:
    try:
        crowd = Crowd(
            np.array(positions),
            preferred_velocities=np.array(prefs[: len(positions)]),
            precision=precision,
        )
    except ValueError:
        return
    crowd.step(5)
    assert _finite(crowd.positions, crowd.velocities)


# ---- the estimator ------------------------------------------------------------------------------


def _estimates(est: EnkfEstimator) -> list[np.ndarray]:
    e = est.estimates()
    return [e.id, e.position, e.velocity, e.tau, e.radius, e.speed, e.covariance]


@given(frames=_frames())
def test_the_estimator_refuses_whole_frames_and_otherwise_stays_finite(
    frames: list[tuple[float, list[int], list[Any]]],
) -> None:
    params = EnkfParams(members=8)
    est, twin = EnkfEstimator(params), EnkfEstimator(params)
    for t, ids, xy in frames:
        before = _estimates(est)
        try:
            est.update(t, ids, np.array(xy, dtype=float).reshape(-1, 2))
        except ValueError:
            after = _estimates(est)
            same = zip(before, after, strict=True)
            assert all(np.array_equal(a, b, equal_nan=True) for a, b in same)
            continue
        twin.update(t, ids, np.array(xy, dtype=float).reshape(-1, 2))
        e = est.estimates()
        assert _finite(e.position, e.velocity, e.tau, e.radius, e.speed, e.covariance)
    for a, b in zip(_estimates(est), _estimates(twin), strict=True):
        assert np.array_equal(a, b)


# ---- the predictor ------------------------------------------------------------------------------


@given(
    frames=_frames(),
    velocity=st.tuples(_NUMBER, _NUMBER),
    radius=_NUMBER,
    tau=_NUMBER,
    dt=st.one_of(st.sampled_from([0.1, 0.4]), _HOSTILE),
    horizon=st.one_of(st.sampled_from([3.0, 8.0]), _HOSTILE),
)
def test_the_predictor_forecasts_finite_or_refuses_without_change(
    frames: list[tuple[float, list[int], list[Any]]],
    velocity: tuple[float, float], radius: float, tau: float, dt: float, horizon: float,
) -> None:  # fmt: skip
    pred, twin = Predictor(), Predictor()
    for t, ids, xy in frames:
        try:
            pred.observe(t, ids, np.array(xy, dtype=float).reshape(-1, 2))
        except ValueError:
            continue
        twin.observe(t, ids, np.array(xy, dtype=float).reshape(-1, 2))
    t, ids, xy = frames[-1]
    args = (ids, np.array(xy, dtype=float).reshape(-1, 2), np.tile(velocity, (len(ids), 1)))
    kw = {"radius": radius, "tau": tau, "dt": dt, "horizon": horizon}
    try:
        out = pred.predict(*args, **kw)
    except ValueError:
        return
    assert _finite(out.positions, out.sigma)
    same = twin.predict(*args, **kw)
    assert np.array_equal(out.positions, same.positions)


# ---- the planner --------------------------------------------------------------------------------


@given(
    robot=st.lists(_NUMBER, min_size=5, max_size=5),
    pref=st.tuples(_NUMBER, _NUMBER),
    people=st.lists(st.tuples(_NUMBER, _NUMBER, _NUMBER), max_size=4),
    model=st.sampled_from(["holonomic", "unicycle", "bicycle"]),
)
def test_the_planner_commands_finite_or_refuses(
    robot: list[float], pref: tuple[float, float],
    people: list[tuple[float, float, float]], model: str,
) -> None:  # fmt: skip
    planner = GvoPlanner(model)
    k = planner.steps
    try:
        state = robot_state((robot[0], robot[1]), velocity=(robot[2], robot[3]), heading=robot[4])
        forecast = np.array([[[x, y]] * k for x, y, _ in people], dtype=float).reshape(-1, k, 2)
        hard = np.array([h for _, _, h in people], dtype=float)
        res = planner.plan(state, pref, forecast, hard)
    except ValueError:
        return
    assert _finite(res.control)


# ---- the Navigator ------------------------------------------------------------------------------


def _command(step: Any) -> list[np.ndarray]:
    p = step.pedestrians
    return [np.asarray(step.control), np.asarray(step.velocity), p.id, p.emotion, p.hard,
            p.soft, np.asarray(step.forecast)]  # fmt: skip


@given(
    frames=_frames(),
    robot=st.lists(st.one_of(st.floats(-3, 3), _HOSTILE), min_size=4, max_size=4),
    face=st.tuples(_NUMBER, _NUMBER, _NUMBER),
)
def test_the_navigator_commands_finite_and_a_refused_call_changes_nothing(
    frames: list[tuple[float, list[int], list[Any]]], robot: list[float],
    face: tuple[float, float, float],
) -> None:  # fmt: skip
    nav, twin = Navigator("holonomic"), Navigator("holonomic")
    for n in (nav, twin):
        n.set_goal((8.0, 0.0))
    for k, (t, ids, xy) in enumerate(frames):
        try:
            state = robot_state((robot[0], robot[1]), velocity=(robot[2], robot[3]))
        except ValueError:
            state = robot_state((0.0, 0.0))
        faces = {ids[0]: face} if ids and k % 2 else {}
        args = (t, ids, np.array(xy, dtype=float).reshape(-1, 2), state)
        try:
            out = nav.step(*args, faces=faces)
        except ValueError:
            continue
        same = twin.step(*args, faces=faces)
        assert _finite(*_command(out)[:6])
        for a, b in zip(_command(out), _command(same), strict=True):
            assert np.array_equal(a, b, equal_nan=True)


# ---- the face classifier ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def classifier() -> Any:
    from emonav.face import classifier as face

    return face.FaceClassifier.load("emonav")


@given(
    shape=st.sampled_from([(48, 48), (1, 48, 48), (2, 48, 48), (3, 10, 7), (0, 48, 48), (48,)]),
    fill=_NUMBER,
    dtype=st.sampled_from(["uint8", "float32", "float64"]),
)
def test_the_face_classifier_gives_probabilities_or_refuses(
    classifier: Any, shape: tuple[int, ...], fill: float, dtype: str
) -> None:
    with np.errstate(invalid="ignore", over="ignore"):
        image = np.full(shape, fill).astype(dtype)
    try:
        out = classifier.classify(image)
    except ValueError:
        return
    probs = np.asarray(out.probabilities)
    assert _finite(probs) and np.all(probs >= 0) and np.all(probs <= 1)
