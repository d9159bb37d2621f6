"""BlazeFace: MediaPipe's anchors and decoding written here, the detector in the registry, the
fetch from a mediapipe wheel; and the face channel's ensemble and test-time flips. The models come
from the user cache (`make setup` fetches them, failing loudly when it cannot): without them the
tests that run the models skip, saying so."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from emonav import face
from emonav.face.blazeface import (
    BLAZEFACE_MODELS,
    blazeface_paths,
    decode_boxes,
    fetch_blazeface,
    ssd_anchor_centres,
    tile_squares,
    weighted_nms,
)

MODELS = blazeface_paths()
HAVE_MODELS = MODELS["short"].is_file() and MODELS["full"].is_file()


@pytest.fixture(scope="module")
def blazeface_models() -> None:
    """`make setup` fetches the models (a failed fetch stops it): missing is a failure, not a
    skip."""
    if not HAVE_MODELS:
        pytest.fail(
            f"BlazeFace models not in the cache ({MODELS['short'].parent}): "
            "run `make setup` or `emonav face weights fetch blazeface`"
        )


needs_models = pytest.mark.usefixtures("blazeface_models")


def astronaut() -> np.ndarray:
    import skimage.data as skdata

    img: np.ndarray = skdata.astronaut()
    return img


def test_anchor_layout_of_both_models() -> None:
    short = BLAZEFACE_MODELS["short"]
    a = ssd_anchor_centres(short.input_size, short.strides, short.interpolated_anchor)
    # stride 8: a 16×16 map with 2 anchors per cell; the three stride-16 layers: 8×8 with 6
    assert a.shape == (16 * 16 * 2 + 8 * 8 * 6, 2) == (896, 2)
    np.testing.assert_allclose(a[0], [0.5 / 16, 0.5 / 16])
    np.testing.assert_allclose(a[1], a[0])  # the interpolated anchor shares the centre
    np.testing.assert_allclose(a[2], [1.5 / 16, 0.5 / 16])
    np.testing.assert_allclose(a[512], [0.5 / 8, 0.5 / 8])
    np.testing.assert_allclose(a[512:518], np.repeat(a[512:513], 6, axis=0))
    np.testing.assert_allclose(a[-1], [7.5 / 8, 7.5 / 8])
    full = BLAZEFACE_MODELS["full"]
    b = ssd_anchor_centres(full.input_size, full.strides, full.interpolated_anchor)
    assert b.shape == (48 * 48, 2)
    np.testing.assert_allclose(b[48], [0.5 / 48, 1.5 / 48])


def test_box_decoding_and_weighted_nms_numerics() -> None:
    anchors = np.array([[0.5, 0.5], [0.25, 0.75]])
    raw = np.array([[12.8, -6.4, 25.6, 51.2], [0.0, 0.0, 12.8, 12.8]])
    boxes = decode_boxes(raw, anchors, 128)
    # centre (0.5 + 0.1, 0.5 − 0.05), size (0.2, 0.4); centre (0.25, 0.75), size 0.1
    np.testing.assert_allclose(boxes, [[0.5, 0.25, 0.7, 0.65], [0.2, 0.7, 0.3, 0.8]])
    b = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [50, 50, 60, 60]], np.float64)
    merged, scores = weighted_nms(b, [0.9, 0.3, 0.6])
    np.testing.assert_allclose(scores, [0.9, 0.6])
    np.testing.assert_allclose(merged[0], [0.3 / 1.2, 0, 10 + 0.3 / 1.2, 10])  # score-weighted
    np.testing.assert_allclose(merged[1], b[2])


def test_windows_cover_the_image() -> None:
    assert tile_squares(640, 480, None) == [(0, 0, 640)]
    windows = tile_squares(640, 480, 240)
    assert windows[0] == (0, 0, 640)
    tiles = windows[1:]
    assert {x for x, _, _ in tiles} == {0, 133, 267, 400}  # ⌈400 / 180⌉ + 1 columns
    assert {y for _, y, _ in tiles} == {0, 120, 240}
    covered = np.zeros((480, 640), bool)
    for x, y, s in tiles:
        covered[y : y + s, x : x + s] = True
    assert covered.all()
    with pytest.raises(ValueError, match="tile must be ≥ 16"):
        tile_squares(640, 480, 8)


@needs_models
@pytest.mark.parametrize("model", ["short", "full"])
def test_blazeface_finds_the_astronaut_where_she_is(model: str) -> None:
    det = face.make_detector("blazeface", model=model)
    assert isinstance(det, face.BlazeFaceDetector) and det.name == "blazeface"
    boxes = det.detect(astronaut())
    assert boxes.shape == (1, 4), boxes
    x, y, w, h = boxes[0]
    # Eileen Collins' face: eyebrows to chin, ear to ear, about (178, 81)–(273, 176)
    assert abs(x + w / 2 - 226) < 12 and abs(y + h / 2 - 128) < 15, boxes
    assert 80 < w < 115 and 80 < h < 115, boxes
    # at a third of the size, pasted into a grey 640×480 frame at (400, 300)
    frame = np.full((480, 640, 3), 128, np.uint8)
    small = astronaut()[::3, ::3][:170, :170]
    frame[300:470, 400:570] = small
    found = face.make_detector("blazeface", model=model, tile=240).detect(frame)
    centres = found[:, :2] + found[:, 2:] / 2
    assert np.any(np.hypot(centres[:, 0] - (400 + 226 / 3), centres[:, 1] - (300 + 128 / 3)) < 8)


@needs_models
def test_blazeface_finds_nothing_in_a_blank_frame_and_checks_its_settings() -> None:
    det = face.BlazeFaceDetector()
    assert det.detect(np.zeros((480, 640, 3), np.uint8)).shape == (0, 4)
    boxes, scores = det.detect_scored(astronaut())
    assert len(boxes) == len(scores) >= 1 and scores.max() > 0.9
    with pytest.raises(ValueError, match=r"min_score must be in \(0, 1\), got 1.5"):
        face.BlazeFaceDetector(min_score=1.5)
    with pytest.raises(ValueError, match="model must be one of"):
        face.BlazeFaceDetector(model="long")


def test_blazeface_model_missing_or_not_tflite(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="emonav face weights fetch blazeface"):
        face.BlazeFaceDetector(path=tmp_path / "none.tflite")
    bad = tmp_path / "bad.tflite"
    bad.write_text("hello")
    with pytest.raises(ValueError, match=r"bad\.tflite is not a TFLite model"):
        face.BlazeFaceDetector(path=bad)


def test_fetch_checks_the_wheel(tmp_path: Path) -> None:
    junk = tmp_path / "junk.whl"
    junk.write_text("not a zip")
    with pytest.raises(ValueError, match="not a wheel"):
        fetch_blazeface(cache=tmp_path / "c", wheel=junk)
    empty = tmp_path / "mediapipe-0.10.21-x.whl"
    with zipfile.ZipFile(empty, "w") as zf:
        zf.writestr("mediapipe/__init__.py", "")
    with pytest.raises(ValueError, match="lacks mediapipe/modules/face_detection"):
        fetch_blazeface(cache=tmp_path / "c", wheel=empty)
    wrong = tmp_path / "mediapipe-0.10.21-y.whl"
    with zipfile.ZipFile(wrong, "w") as zf:
        for m in BLAZEFACE_MODELS.values():
            zf.writestr(m.member, b"other bytes")
    with pytest.raises(ValueError, match="SHA-256"):
        fetch_blazeface(cache=tmp_path / "c", wheel=wrong)
    assert not (tmp_path / "c" / "blazeface" / "face_detection_short_range.tflite").exists()


@needs_models
def test_fetch_extracts_both_models_from_a_wheel(tmp_path: Path) -> None:
    wheel = tmp_path / "mediapipe-0.10.21-z.whl"
    with zipfile.ZipFile(wheel, "w") as zf:
        for key, m in BLAZEFACE_MODELS.items():
            zf.write(MODELS[key], m.member)
        zf.writestr("mediapipe-0.10.21.dist-info/LICENSE", "Apache License 2.0")
    paths = fetch_blazeface(cache=tmp_path / "cache", wheel=wheel)
    for key in ("short", "full"):
        assert paths[key].read_bytes() == MODELS[key].read_bytes()
    assert paths["license"].read_text() == "Apache License 2.0"


# --- the classifier's ensemble and test-time flips -----------------------------------------


def test_flip_averages_the_mirrored_face() -> None:
    plain = face.FaceClassifier.load("emonav")
    flipped = face.FaceClassifier.load("emonav", flip=True)
    x = face.preprocess(np.random.default_rng(1).integers(0, 256, (5, 64, 64), np.uint8))
    expected = 0.5 * (plain.probabilities(x) + plain.probabilities(x[..., ::-1].copy()))
    np.testing.assert_allclose(flipped.probabilities(x), expected, atol=1e-12)
    # a mirror-symmetric face gives the same answer either way
    sym = np.concatenate([x[..., :32], x[..., :32][..., ::-1]], axis=-1)
    np.testing.assert_allclose(flipped.probabilities(sym), plain.probabilities(sym), atol=1e-6)


def test_ensemble_weights_average_the_four_class_probabilities(tmp_path: Path) -> None:
    import torch

    from emonav.face.classes import FER_CLASSES, FOUR_CLASSES, restrict_to_four
    from emonav.face.model import MiniXception

    torch.manual_seed(0)
    seven = face.FaceClassifier(MiniXception(7).eval(), FER_CLASSES, source="seven")
    four = face.FaceClassifier.load("emonav")
    x = face.preprocess(np.random.default_rng(2).integers(0, 256, (4, 48, 48), np.uint8))
    ens = face.FaceEnsemble([four, seven], weights=[3, 1])
    np.testing.assert_allclose(ens.weights, [0.75, 0.25])
    want = 0.75 * four.probabilities(x) + 0.25 * restrict_to_four(
        seven.probabilities(x), FER_CLASSES
    )
    got = ens.probabilities(x)
    np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_allclose(got.sum(axis=1), 1.0, atol=1e-12)
    em = ens.classify(np.random.default_rng(2).integers(0, 256, (4, 48, 48), np.uint8))
    assert ens.classes == FOUR_CLASSES and ens.source == "emonav+seven" and len(em) == 4
    with pytest.raises(ValueError, match="weights must be 2 finite numbers"):
        face.FaceEnsemble([four, seven], weights=[1, -1])
    with pytest.raises(ValueError, match="at least one"):
        face.FaceEnsemble([])
    assert isinstance(face.load_classifier("emonav+emonav"), face.FaceEnsemble)
    with pytest.raises(ValueError, match="empty name"):
        face.load_classifier("emonav+")
