"""The face channel smoothed over time per track (emonav.face.FaceSmoother): its numerics against
a hand computation and the closed form over irregular frame times, a contrary frame that does
not flip a steady face's label, decay and forgetting, bad input, the off switch; fuse's
face_weight; the smoother on the control loop's face path."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from emonav.cli import build_parser, main
from emonav.emotion import fuse
from emonav.face import FaceSmoother, SmoothedFaces
from emonav.face.smoothing import FORGET_AFTER, HALF_LIFE, MIN_CONFIDENCE
from emonav.navigation import Navigator
from emonav.robot_link import LoopOptions, SimulatedClock, SimulatedLink, run_navigation
from emonav.robot_link.cli import _face_smoother
from emonav.robot_link.loop import CycleRecord
from emonav.robot_link.run import RunLog, run_robot

HAPPY = (0.8, 0.1, 0.1)
SAD = (0.1, 0.1, 0.8)


def top(e: Any) -> int:
    return int(np.argmax(e))


def test_defaults_are_the_documented_ones() -> None:
    s = FaceSmoother()
    assert (s.half_life, s.forget_after, s.min_confidence) == (1.0, 5.0, 0.5)
    assert (HALF_LIFE, FORGET_AFTER, MIN_CONFIDENCE) == (1.0, 5.0, 0.5) and s.enabled


def test_two_observations_a_half_life_apart_weigh_one_half_and_one() -> None:
    s = FaceSmoother(half_life=1.0)
    first = s.update(0.0, {7: (0.8, 0.1, 0.1)})
    assert first.id.tolist() == [7] and first.e_f.tolist() == [[0.8, 0.1, 0.1]]
    assert first.evidence.tolist() == [1.0] and first.confidence.tolist() == [0.5]
    got = s.update(1.0, {7: (0.2, 0.1, 0.7)})
    # weights 2^(−1/1) = ½ on the first frame, 1 on the second: (½·E₁ + E₂) / 1.5
    assert got.e_f[0] == pytest.approx([0.4, 0.1, 0.5], abs=1e-15)
    assert got.evidence[0] == 1.5 and got.confidence[0] == pytest.approx(0.6, abs=1e-15)
    assert got.seen.tolist() == [True] and got.t == 1.0


def test_two_observations_dt_apart_with_half_life_h() -> None:
    h, dt = 0.8, 0.3
    e1, e2 = np.array([0.9, 0.05, 0.05]), np.array([0.3, 0.6, 0.1])
    s = FaceSmoother(half_life=h)
    s.update(10.0, {3: e1})
    got = s.update(10.0 + dt, {3: e2})
    d = 2.0 ** (-dt / h)
    assert got.e_f[0] == pytest.approx((d * e1 + e2) / (d + 1.0), abs=1e-15)
    assert got.evidence[0] == pytest.approx(d + 1.0, abs=1e-15)
    assert got.confidence[0] == pytest.approx((d + 1.0) / (d + 2.0), abs=1e-15)
    # Unseen for a further 0.5 s: the mean stays, the evidence decays by 2^(−0.5/h).
    later = s.update(10.0 + dt + 0.5, {})
    assert later.e_f[0].tolist() == got.e_f[0].tolist() and later.seen.tolist() == [False]
    w = (d + 1.0) * 2.0 ** (-0.5 / h)
    assert later.evidence[0] == pytest.approx(w, abs=1e-15)
    assert later.confidence[0] == pytest.approx(w / (w + 1.0), abs=1e-15)


def test_irregular_frame_times_agree_with_the_closed_form() -> None:
    """Weights follow time, not frame counts: after frames at irregular times the mean is
    Σ 2^(−(t−t_k)/h)·E_k / Σ 2^(−(t−t_k)/h), whatever frames without the face came between."""
    rng = np.random.default_rng(21)
    h = 0.7
    times = np.cumsum(rng.uniform(0.01, 0.6, size=40))
    seen = rng.random(40) < 0.7
    seen[0] = True
    e = rng.dirichlet(np.ones(4), size=40)[:, :3]  # a 4-class softmax without neutral
    s = FaceSmoother(half_life=h, forget_after=100.0)
    for k, t in enumerate(times):
        got = s.update(float(t), {5: e[k]} if seen[k] else None)
        w = np.where(seen[: k + 1], 2.0 ** (-(t - times[: k + 1]) / h), 0.0)
        assert got.e_f[0] == pytest.approx(w @ e[: k + 1] / w.sum(), abs=1e-12)
        assert got.evidence[0] == pytest.approx(w.sum(), rel=1e-12)
        assert got.confidence[0] == pytest.approx(w.sum() / (w.sum() + 1.0), rel=1e-12)


def test_the_same_time_span_weighs_the_same_at_any_frame_rate() -> None:
    """A face seen steadily for 2 s and then changed for 0.5 s: the share the change takes in
    the mean is set by the time it lasted, not by how many frames showed it. As the frame rate
    grows it tends to (1 − 2^(−0.5)) / (1 − 2^(−2.5)) = 0.356, the ratio of the integrals of
    2^(−τ/h) (a per-frame smoother's share would tend to 1 instead)."""
    limit = (1 - 2**-0.5) / (1 - 2**-2.5)
    errors = []
    for fps in (10, 40, 160):
        s = FaceSmoother(half_life=1.0)
        for k in range(int(2.5 * fps) + 1):
            got = s.update(k / fps, {1: HAPPY if k < 2 * fps else SAD})
        share = (got.e_f[0][2] - HAPPY[2]) / (SAD[2] - HAPPY[2])
        errors.append(share - limit)
    assert errors[0] > errors[1] > errors[2] > 0  # the frame at τ = 0 weighs 1: from above
    assert errors[2] < 0.005 and errors[0] < 0.06


def test_a_single_contrary_frame_does_not_flip_a_steady_face() -> None:
    s, off = FaceSmoother(), FaceSmoother(half_life=0.0)
    t = 0.0
    for _ in range(30):  # 3 s of a happy face at 10 fps
        s.update(t, {7: HAPPY})
        off.update(t, {7: HAPPY})
        t += 0.1
    s.update(t, {7: SAD})
    off.update(t, {7: SAD})
    assert top(s.faces()[7]) == 0  # still happy
    assert top(off.faces()[7]) == 2  # unsmoothed, the one frame flips it
    # A sustained change takes over after about one half-life (the old and new weights cross
    # where 2^(−τ/h) = ½ for these symmetric vectors).
    flipped_at = None
    while flipped_at is None:
        t += 0.1
        s.update(t, {7: SAD})
        if top(s.faces()[7]) == 2:
            flipped_at = t
    assert 3.0 + 0.8 < flipped_at < 3.0 + 1.2


def test_an_unseen_face_loses_confidence_and_is_forgotten() -> None:
    s = FaceSmoother(half_life=1.0, forget_after=5.0)
    for k in range(11):  # seen from 0 to 1 s at 10 fps
        got = s.update(0.1 * k, {4: HAPPY, 9: SAD} if k == 0 else {4: HAPPY})
    w_seen = float(got.evidence[got.id == 4][0])
    assert 9 not in s.faces() and got.id.tolist() == [4, 9]  # remembered, not confident
    conf = [float(got.confidence[0])]
    t = 1.0
    while t < 5.9:
        t = round(t + 0.3, 10)
        got = s.update(t, {})
        if t - 1.0 <= 5.0:
            assert 4 in got.id.tolist()
            w = w_seen * 2.0 ** (-(t - 1.0))
            assert got.confidence[0] == pytest.approx(w / (w + 1.0), rel=1e-12)
            assert got.confidence[0] < conf[-1]
            conf.append(float(got.confidence[0]))
            # sent to the navigator while the decayed evidence is at least one fresh frame's
            assert (4 in s.faces()) == (w >= 1.0)
        else:
            assert 4 not in got.id.tolist() and 4 not in s.faces()
    assert len(s) == 0 and len(s.last) == 0
    # Seen again after being dropped: starts afresh.
    again = s.update(t + 0.1, {4: SAD})
    assert again.e_f.tolist() == [list(SAD)] and again.evidence.tolist() == [1.0]


def test_forgetting_is_by_time_since_the_face_was_last_seen() -> None:
    s = FaceSmoother(half_life=1.0, forget_after=2.0)
    s.update(0.0, {1: HAPPY})
    assert s.update(2.0, {}).id.tolist() == [1]  # 2 s: not longer than forget_after
    assert s.update(2.0 + 1e-9, {}).id.tolist() == []
    s.update(3.0, {1: HAPPY})
    s.update(3.5, {1: HAPPY})
    # last seen 2.5 s before: forgotten, so this frame starts the track afresh
    assert s.update(6.0, {1: SAD}).e_f.tolist() == [list(SAD)] and s.last.evidence[0] == 1.0


def test_the_faces_for_the_navigator_keep_only_the_tracks_asked_for() -> None:
    s = FaceSmoother()
    s.update(0.0, {1: HAPPY, 2: SAD, 3: HAPPY})
    assert sorted(s.faces()) == [1, 2, 3]
    assert sorted(s.faces([3, 1, 99])) == [1, 3]
    assert s.faces([]) == {}


def test_no_nan_when_the_evidence_underflows() -> None:
    s = FaceSmoother(half_life=1e-3, forget_after=10.0)
    s.update(0.0, {1: HAPPY})
    got = s.update(4.0, {})  # 4000 half-lives: 2^(−4000) is 0.0 in float64
    assert got.evidence.tolist() == [0.0] and got.confidence.tolist() == [0.0]
    assert got.e_f.tolist() == [list(HAPPY)]
    got = s.update(8.0, {1: SAD})
    assert got.e_f.tolist() == [list(SAD)] and got.evidence.tolist() == [1.0]
    rng = np.random.default_rng(0)
    s = FaceSmoother(half_life=0.05, forget_after=0.5)
    t = 0.0
    for _ in range(500):
        t += float(rng.exponential(0.2)) + 1e-6
        faces = {int(i): rng.dirichlet(np.ones(3)) for i in rng.choice(6, rng.integers(0, 4))}
        got = s.update(t, faces)
        assert np.isfinite(got.e_f).all() and np.isfinite(got.confidence).all()
        assert ((got.e_f >= 0) & (got.e_f <= 1)).all()
        assert ((got.confidence >= 0) & (got.confidence < 1)).all()


def test_the_off_switch_passes_each_frames_faces_unchanged() -> None:
    s = FaceSmoother(half_life=0.0)
    assert not s.enabled
    frames = [
        {7: (0.8, 0.1, 0.1), 2: (0.0, 1.0, 0.0)},
        {7: (0.1, 0.123456789012345, 0.7)},
        {},
        {2: (1 / 3, 1 / 7, 0.5)},
    ]
    for k, faces in enumerate(frames):
        got = s.update(0.05 * k, faces)
        assert s.faces() == faces  # exactly the unsmoothed E_f, nothing remembered
        assert got.confidence.tolist() == [1.0] * len(faces) and got.seen.all()
    assert s.faces([7]) == {}


def test_bad_input_is_refused_naming_the_argument() -> None:
    s = FaceSmoother()
    s.update(1.0, {1: HAPPY})
    before = s.last
    cases: list[tuple[Any, Any, str]] = [
        (math.nan, {}, "t must be finite, got nan"),
        ("soon", {}, "t must be a number, got 'soon'"),
        (1.0, {}, "t must be later than the previous update's 1.0, got 1.0"),
        (0.5, {}, "t must be later than the previous update's 1.0, got 0.5"),
        (
            2.0,
            {1: (0.5, math.nan, 0.1)},
            "faces[1] must be (happy, angry, sad), finite and in [0, 1], got [0.5, nan, 0.1]",
        ),
        (
            2.0,
            {1: (1.2, 0.0, 0.0)},
            "faces[1] must be (happy, angry, sad), finite and in [0, 1], got [1.2, 0.0, 0.0]",
        ),
        (
            2.0,
            {1: (-0.1, 0.0, 0.0)},
            "faces[1] must be (happy, angry, sad), finite and in [0, 1], got [-0.1, 0.0, 0.0]",
        ),
        (
            2.0,
            {1: (0.5, 0.5)},
            "faces[1] must be (happy, angry, sad), finite and in [0, 1], got [0.5, 0.5]",
        ),
        (2.0, {"7": HAPPY}, "faces keys must be track ids (int), got '7'"),
        (2.0, {True: HAPPY}, "faces keys must be track ids (int), got True"),
    ]
    for t, faces, message in cases:
        with pytest.raises(ValueError) as err:
            s.update(t, faces)
        assert str(err.value) == message
    assert s.last is before and s.update(1.5, {}).t == 1.5  # nothing changed by the refusals
    for kwargs, message in [
        ({"half_life": -1.0}, "half_life must be ≥ 0 s (0: off), got -1.0"),
        ({"half_life": math.inf}, "half_life must be finite, got inf"),
        ({"forget_after": 0.0}, "forget_after must be > 0 s, got 0.0"),
        ({"min_confidence": 1.5}, "min_confidence must be in [0, 1], got 1.5"),
    ]:
        with pytest.raises(ValueError) as err:
            FaceSmoother(**kwargs)
        assert str(err.value) == message


def test_reset_forgets_the_tracks_and_the_time() -> None:
    s = FaceSmoother()
    s.update(5.0, {1: HAPPY})
    s.reset()
    assert len(s) == 0 and s.faces() == {}
    assert s.update(0.0, {2: SAD}).id.tolist() == [2]  # earlier than before the reset: allowed


def test_fuse_face_weight_one_is_eq3_exactly_and_scales_the_face() -> None:
    rng = np.random.default_rng(3)
    n = 200
    e_t = rng.random((n, 3))
    e_f = rng.dirichlet(np.ones(3), size=n)
    alpha = rng.random(n)
    alpha[:10] = 0.0
    mask = rng.random(n) < 0.8
    eq3 = fuse(e_t, e_f, confidence=alpha, has_face=mask)
    ones = fuse(e_t, e_f, confidence=alpha, has_face=mask, face_weight=1.0)
    assert ones.tobytes() == eq3.tobytes()  # to the bit
    c = rng.random(n)
    got = fuse(e_t, e_f, confidence=alpha, has_face=mask, face_weight=c)
    w = np.where(mask, c * np.floor(e_f.max(axis=1) + 0.5), 0.0)
    want = np.where(
        (alpha + w > 0)[:, None],
        (alpha[:, None] * e_t + w[:, None] * e_f) / np.maximum(alpha + w, 1e-300)[:, None],
        e_t,
    )
    assert got == pytest.approx(want, abs=1e-15)
    # A hand case: α = 0.5, a face (0.9, 0.05, 0.05) at confidence 0.25 → w_f = 0.25
    one = fuse([[0.2, 0.2, 0.6]], [[0.9, 0.05, 0.05]], confidence=0.5, face_weight=[0.25])
    assert one[0] == pytest.approx(
        [(0.1 + 0.225) / 0.75, (0.1 + 0.0125) / 0.75, (0.3 + 0.0125) / 0.75], abs=1e-15
    )
    # weight 0, or a face whose top emotion is below ½: E = E_t
    assert fuse(
        [[0.2, 0.2, 0.6]], [[0.9, 0.05, 0.05]], confidence=0.5, face_weight=0.0
    ).tolist() == [[0.2, 0.2, 0.6]]
    assert fuse([[0.2, 0.2, 0.6]], [[0.4, 0.3, 0.3]], confidence=0.5, face_weight=1.0).tolist() == [
        [0.2, 0.2, 0.6]
    ]
    with pytest.raises(ValueError, match=r"^face_weight\[1\] must be in \[0, 1\], got 1.5$"):
        fuse(e_t[:2], e_f[:2], confidence=0.5, face_weight=[0.5, 1.5])
    with pytest.raises(ValueError, match=r"^face_weight must be a scalar or have shape \(2,\)"):
        fuse(e_t[:2], e_f[:2], confidence=0.5, face_weight=[0.5, 0.5, 0.5])


def test_smoother_confidence_feeds_fuse() -> None:
    s = FaceSmoother()
    s.update(0.0, {1: HAPPY, 2: SAD})
    got = s.update(0.1, {1: HAPPY})
    e = fuse(np.full((2, 3), 0.2), got.e_f, confidence=0.5, face_weight=got.confidence)
    w = got.confidence
    assert e[0] == pytest.approx((0.5 * 0.2 + w[0] * np.array(HAPPY)) / (0.5 + w[0]), abs=1e-15)
    assert e[1] == pytest.approx((0.5 * 0.2 + w[1] * np.array(SAD)) / (0.5 + w[1]), abs=1e-15)


def _faces_run(smoother: FaceSmoother | None) -> list[CycleRecord]:
    """The loop on a simulated link and clock with pedestrian 7 standing ahead, whose face the
    camera sees happy, once sad, and not at all for a while."""
    clock = SimulatedClock()
    calls = 0

    def camera(state: Any, ids: Any, positions: Any) -> dict[int, Any]:
        nonlocal calls
        calls += 1
        if calls == 20:
            return {7: SAD}  # one misread frame
        if 30 <= calls < 40:
            return {}  # the face turned away
        return {7: HAPPY}

    records: list[CycleRecord] = []
    with SimulatedLink(start=(0.0, 0.0), clock=clock) as link:
        run_navigation(
            link,
            Navigator("holonomic"),
            lambda t: ([7], [[3.0, 2.0]]),
            (6.0, 0.0),
            LoopOptions(
                clock=clock,
                sleep=clock.sleep,
                max_time=6.0,
                face_source=camera,
                face_smoother=smoother,
                on_cycle=records.append,
            ),
        )
    assert len(records) >= 45
    return records


def test_the_loop_sends_the_smoothed_faces_to_the_navigator() -> None:
    smoother = FaceSmoother()
    smoother.update(1e6, {7: SAD})  # a previous run's history: the loop resets it
    records = _faces_run(smoother)
    again = FaceSmoother()
    for k, rec in enumerate(records):
        again.update(rec.t, rec.faces_seen)
        assert dict(rec.faces) == again.faces([7])  # what the navigator got
        if k == 19:
            assert top(rec.faces_seen[7]) == 2 and top(rec.faces[7]) == 0  # not flipped
            assert rec.step.pedestrians.face[0]
        if 29 <= k < 39:
            assert rec.faces_seen == {} and rec.faces[7] == records[28].faces[7]  # held
    # the navigator counted the held face: its label came from it while it was unseen
    assert all(rec.step.pedestrians.face[0] for rec in records[29:39])


def test_without_a_smoother_the_loop_sends_each_frames_faces() -> None:
    records = _faces_run(None)
    for k, rec in enumerate(records):
        assert dict(rec.faces) == dict(rec.faces_seen)
        assert (k == 19) == (rec.faces.get(7) == SAD)
        assert (29 <= k < 39) == (rec.faces == {})


def test_the_loop_refuses_a_face_smoother_that_is_not_one() -> None:
    clock = SimulatedClock()
    message = r"^face_smoother must be an emonav\.face\.FaceSmoother, got <object"
    with pytest.raises(ValueError, match=message):
        run_navigation(
            SimulatedLink(clock=clock),
            Navigator(),
            lambda t: ([], np.zeros((0, 2))),
            (1.0, 0.0),
            LoopOptions(clock=clock, sleep=clock.sleep, face_smoother=object()),  # type: ignore[arg-type]
        )


def test_smoothed_faces_is_sorted_by_id() -> None:
    s = FaceSmoother()
    got = s.update(0.0, {9: HAPPY, 2: SAD, 5: HAPPY})
    assert isinstance(got, SmoothedFaces) and got.id.tolist() == [2, 5, 9] and len(got) == 3
    assert got.e_f.tolist() == [list(SAD), list(HAPPY), list(HAPPY)]


def test_run_robot_logs_the_faces_seen_and_those_sent(tmp_path: Path) -> None:
    calls = 0

    def camera(state: Any, ids: Any, positions: Any) -> dict[int, Any]:
        nonlocal calls
        calls += 1
        return {7: SAD} if calls == 6 else {7: HAPPY}

    with SimulatedLink(start=(0.0, 0.0)) as link:  # in real time, like emonav run
        summary, reason, _ = run_robot(
            link,
            lambda t: ([7], [[3.0, 2.0]]),
            (6.0, 0.0),
            navigator=Navigator("holonomic"),
            face_source=camera,
            face_smoother=FaceSmoother(),
            max_time=1.0,
            log=RunLog(tmp_path / "run.jsonl"),
        )
    assert summary is not None and reason == "timeout"
    lines = [json.loads(x) for x in (tmp_path / "run.jsonl").read_text().splitlines()][:-1]
    assert len(lines) >= 7
    assert lines[5]["faces_seen"] == {"7": list(SAD)}
    assert top(lines[5]["faces"]["7"]) == 0  # sent still happy
    assert all(x["faces_seen"] == {"7": list(HAPPY)} for i, x in enumerate(lines) if i != 5)


def test_emonav_run_face_half_life(capsys: Any) -> None:
    run = ["run", "--robot", "sim", "--tracks", "sim", "--goal", "1,0"]
    assert main([*run, "--face-half-life", "-1"]) == 2
    assert "--face-half-life must be finite and ≥ 0 s (0: off), got -1.0" in capsys.readouterr().err
    assert main([*run, "--face-half-life", "nan"]) == 2
    assert "--face-half-life must be finite and ≥ 0 s (0: off), got nan" in capsys.readouterr().err

    def smoother(*argv: str) -> Any:
        return _face_smoother(build_parser().parse_args([*run, *argv]))

    assert smoother() is None  # no --camera: no faces to smooth
    assert smoother("--camera", "--face-half-life", "0") is None  # off: faces as seen
    on = smoother("--camera")
    assert isinstance(on, FaceSmoother) and on.half_life == 1.0
    assert smoother("--camera", "--face-half-life", "0.4").half_life == 0.4
