"""Detection and frame sources through emonav._core: the ONNX plumbing on tiny models built here,
the NumPy interface, and HOG on real PETS09 frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx  # a test dependency (pyproject's [test]): make setup installs it
import pytest
from onnx import TensorProto, helper

from emonav import _core


def constant_yolo_model(
    path: Path, rows: np.ndarray, out_shape: tuple[int, ...], size: int
) -> None:
    """An ONNX model whose output is `rows` reshaped to `out_shape` whatever the input image
    ([1, 3, size, size] float): GlobalAveragePool → Flatten → Gemm with zero weights and `rows`
    as the bias → Reshape. OpenCV's importer supports each of these nodes."""
    flat = rows.astype(np.float32).reshape(-1)
    k = flat.size
    weights = helper.make_tensor("W", TensorProto.FLOAT, [k, 3], np.zeros(3 * k, np.float32))
    bias = helper.make_tensor("B", TensorProto.FLOAT, [k], flat)
    shape = helper.make_tensor("S", TensorProto.INT64, [len(out_shape)], list(out_shape))
    nodes = [
        helper.make_node("GlobalAveragePool", ["images"], ["pooled"]),
        helper.make_node("Flatten", ["pooled"], ["flat"], axis=1),
        helper.make_node("Gemm", ["flat", "W", "B"], ["gemm"], transB=1),
        helper.make_node("Reshape", ["gemm", "S"], ["output"]),
    ]
    graph = helper.make_graph(
        nodes,
        "constant_yolo",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, size, size])],
        [helper.make_tensor_value_info("output", TensorProto.FLOAT, list(out_shape))],
        [weights, bias, shape],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 12)])
    model.ir_version = 7
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


# YOLOv5 rows (cx, cy, w, h, objectness, class 0, class 1) in the 64×64 letterboxed input.
V5_ROWS = np.array(
    [
        [32, 32, 16, 8, 0.9, 0.1, 0.8],  # person 0.72
        [10, 20, 4, 8, 0.5, 0.9, 0.4],  # person 0.2 < threshold (class 0 would score 0.45)
        [33, 32, 16, 8, 0.8, 0.0, 0.8],  # person 0.64, IoU 0.88 with the first: suppressed
        [48, 40, 8, 16, 1.0, 0.0, 0.5],  # person 0.5
    ]
)


def onnx_detector(model: Path, **fields: object) -> _core.Detector:
    params = _core.DetectorParams()
    params.onnx.model = str(model)
    params.onnx.input_width = 64
    params.onnx.input_height = 64
    params.onnx.person_class = 1
    for name, value in fields.items():
        setattr(params.onnx, name, value)
    return _core.make_detector("onnx", params)


def test_onnx_yolov5_decoding_and_letterbox_mapping(tmp_path: Path) -> None:
    # Eight candidates ([1, 8, 7]: more candidates than columns, so "auto" reads yolov5).
    model = tmp_path / "v5.onnx"
    constant_yolo_model(model, np.vstack([V5_ROWS, np.zeros((4, 7))]), (1, 8, 7), 64)
    # A 200×100 image: scale r = 0.32 to 64×32, padded by 16 rows above and below.
    image = np.zeros((100, 200, 3), np.uint8)
    dets = onnx_detector(model).detect(image)
    # x = (cx − w/2 − 0) / r, y = (cy − h/2 − 16) / r, size / r; by decreasing score.
    expected = np.array([[75, 37.5, 50, 25, 0.72], [137.5, 50, 25, 50, 0.5]])
    assert dets.shape == (2, 5) and dets.dtype == np.float64
    np.testing.assert_allclose(dets, expected, rtol=1e-5)
    # Four candidates ([1, 4, 7]) would read as yolov8 under "auto": the layout parameter says.
    few = tmp_path / "v5_few.onnx"
    constant_yolo_model(few, V5_ROWS, (1, 4, 7), 64)
    np.testing.assert_allclose(
        onnx_detector(few, layout="yolov5").detect(image), expected, rtol=1e-5
    )
    with pytest.raises(ValueError, match=r"output \[1, 4, 7\] read as yolov8 has 0 classes"):
        onnx_detector(few).detect(image)


def test_onnx_yolov8_layout_and_horizontal_padding(tmp_path: Path) -> None:
    # YOLOv8: [1, 4 + C, N], no objectness; the class scores are the score. Eight candidates,
    # two of them people above the threshold.
    cand = np.zeros((8, 6))
    cand[0] = [32, 32, 16, 8, 0.3, 0.9]
    cand[1] = [20, 50, 8, 4, 0.95, 0.1]  # class 0, not a person
    cand[2] = [40, 16, 10, 20, 0.0, 0.4]
    model = tmp_path / "v8.onnx"
    constant_yolo_model(model, cand.T.copy(), (1, 6, 8), 64)
    # A 100×200 (W×H) image: r = 0.32 to 32×64, padded by 16 columns left and right.
    dets = onnx_detector(model).detect(np.zeros((200, 100, 3), np.uint8))
    # x = (cx − w/2 − 16) / r, y = (cy − h/2 − 0) / r.
    expected = np.array([[25, 87.5, 50, 25, 0.9], [59.375, 18.75, 31.25, 62.5, 0.4]])
    np.testing.assert_allclose(dets, expected, rtol=1e-5)


def test_onnx_person_class_out_of_range_and_bad_models(tmp_path: Path) -> None:
    model = tmp_path / "v5.onnx"
    constant_yolo_model(model, V5_ROWS, (1, 4, 7), 64)
    with pytest.raises(ValueError, match="has 2 classes, person_class is 2"):
        onnx_detector(model, person_class=2, layout="yolov5").detect(
            np.zeros((64, 64, 3), np.uint8)
        )
    corrupt = tmp_path / "corrupt.onnx"
    corrupt.write_bytes(b"this is not an onnx model")
    with pytest.raises(ValueError, match=f"onnx model '{corrupt}' could not be loaded"):
        onnx_detector(corrupt)
    missing = tmp_path / "missing.onnx"
    with pytest.raises(ValueError, match=f"onnx model '{missing}' does not exist"):
        onnx_detector(missing)


def test_detect_checks_the_array_and_takes_grey_images() -> None:
    hog = _core.make_detector("hog")
    assert hog.name == "hog"
    with pytest.raises(ValueError, match="image must be a uint8 array, got dtype float32"):
        hog.detect(np.zeros((64, 64, 3), np.float32))
    with pytest.raises(
        ValueError, match=r"shape \(H, W, 3\) \(BGR\) or \(H, W\), got \(64, 64, 4\)"
    ):
        hog.detect(np.zeros((64, 64, 4), np.uint8))
    with pytest.raises(ValueError, match="C-contiguous"):
        hog.detect(np.zeros((64, 128, 3), np.uint8)[:, ::2])
    with pytest.raises(ValueError, match=r"must not be empty, got \(0, 64, 3\)"):
        hog.detect(np.zeros((0, 64, 3), np.uint8))
    blank = hog.detect(np.full((200, 150), 128, np.uint8))
    assert blank.shape == (0, 5) and blank.dtype == np.float64


def test_registry_and_params_from_python() -> None:
    assert _core.detector_names() == ["fused", "hog", "mog2", "onnx"]
    with pytest.raises(ValueError, match="unknown detector 'ssd': known detectors are fused, hog"):
        _core.make_detector("ssd")
    params = _core.DetectorParams()
    params.hog.scale_step = 1.0
    with pytest.raises(ValueError, match=r"hog\.scale_step must be in \(1, 2\], got 1"):
        params.hog.validate()
    with pytest.raises(ValueError, match=r"hog\.scale_step"):
        _core.make_detector("hog", params)
    body = _core.hog_window_to_body(np.array([[100.0, 40, 64, 128, 0.7]]))
    np.testing.assert_array_equal(body, [[116, 56, 32, 96, 0.7]])


def ppm(path: Path, width: int, height: int, level: int) -> None:
    """A flat grey binary PPM (OpenCV reads it; no image library needed here)."""
    path.write_bytes(f"P6 {width} {height} 255\n".encode() + bytes([level] * (3 * width * height)))


def test_frame_source_folder_reads_frames_and_names_a_bad_one(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=f"folder '{tmp_path}' holds no image"):
        _core.FrameSource(str(tmp_path), 5.0)
    for i in range(3):
        ppm(tmp_path / f"{i:03d}.ppm", 4, 2, 40 * i)
    with pytest.raises(ValueError, match="has no frame rate: give fps > 0"):
        _core.FrameSource(str(tmp_path))
    source = _core.FrameSource(str(tmp_path), 5.0)
    assert (source.info.width, source.info.height, source.info.fps, source.info.frames) == (
        4,
        2,
        5.0,
        3,
    )
    for i in range(3):
        item = source.read()
        assert item is not None
        index, time, image = item
        assert (index, time) == (i, i / 5.0)
        assert image.shape == (2, 4, 3) and image.dtype == np.uint8 and image.flags.c_contiguous
        assert (image == 40 * i).all()
    assert source.read() is None
    ppm(tmp_path / "003.ppm", 5, 2, 0)
    source = _core.FrameSource(str(tmp_path), 5.0)
    for _ in range(3):
        assert source.read() is not None
    with pytest.raises(RuntimeError, match=r"frame 3 .*003\.ppm'\) is 5x2, the first frame is 4x2"):
        source.read()


def gt_boxes(gt: Path, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """PETS09 ground truth of one frame: counted boxes and flag-0 (ignore) boxes, [x, y, w, h]."""
    rows = np.loadtxt(gt, delimiter=",")
    rows = rows[rows[:, 0] == frame]
    return rows[rows[:, 6] != 0, 2:6], rows[rows[:, 6] == 0, 2:6]


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax1, ay1, bx1, by1 = a[:, None, 0], a[:, None, 1], b[None, :, 0], b[None, :, 1]
    iw = np.minimum(ax1 + a[:, None, 2], bx1 + b[None, :, 2]) - np.maximum(ax1, bx1)
    ih = np.minimum(ay1 + a[:, None, 3], by1 + b[None, :, 3]) - np.maximum(ay1, by1)
    inter = np.clip(iw, 0, None) * np.clip(ih, 0, None)
    return inter / (a[:, None, 2] * a[:, None, 3] + b[None, :, 2] * b[None, :, 3] - inter)


def test_hog_finds_the_people_of_pets09_frames(data: Path) -> None:
    seq = data / "video" / "PETS09-S2L1"
    if not (seq / "img1").is_dir():
        pytest.skip(f"PETS09-S2L1 frames not found in {seq}")
    source = _core.FrameSource(str(seq / "img1"), 7.0)
    assert (source.info.width, source.info.height, source.info.frames) == (768, 576, 400)
    hog = _core.make_detector("hog")
    found = people = false_positives = 0
    for _ in range(0, 400):
        item = source.read()
        assert item is not None
        index, time, image = item
        if index % 40:
            continue
        assert image.shape == (576, 768, 3) and time == pytest.approx(index / 7.0)
        dets = hog.detect(image)
        counted, ignored = gt_boxes(seq / "gt" / "gt.txt", index + 1)
        overlap = (
            iou(dets[:, :4], counted)
            if len(dets) and len(counted)
            else np.zeros((len(dets), len(counted)))
        )
        found += int((overlap.max(axis=0) >= 0.5).sum()) if len(dets) else 0
        away = overlap.max(axis=1, initial=0) < 0.3
        if len(ignored) and len(dets):
            away &= iou(dets[:, :4], ignored).max(axis=1) < 0.3
        false_positives += int(away.sum())
        people += len(counted)
    assert source.read() is None
    # The region of interest: the right half only.
    params = _core.DetectorParams()
    params.hog.roi_x, params.hog.roi_w = 0.5, 0.5
    right = _core.make_detector("hog", params).detect(image)
    assert len(right) and (right[:, 0] >= 384 - params.hog.padding).all()
    assert found >= 0.7 * people, f"HOG found {found} of {people} people"
    assert false_positives <= 0.15 * people, f"{false_positives} boxes away from anybody"


def test_fused_agrees_with_full_frame_hog_on_pets09(data: Path) -> None:
    """Fused runs HOG only around foreground; where people move it must find what full-frame HOG
    finds (same HOG, same parameters), and score its foreground-confirmed boxes high."""
    seq = data / "video" / "PETS09-S2L1" / "img1"
    if not seq.is_dir():
        pytest.skip(f"PETS09-S2L1 frames not found in {seq}")
    params = _core.DetectorParams()
    source = _core.FrameSource(str(seq), 7.0)
    fused, hog = _core.make_detector("fused", params), _core.make_detector("hog", params)
    agreed = hog_total = confirmed = 0
    for _ in range(60):
        item = source.read()
        assert item is not None
        index, _time, image = item
        dets = fused.detect(image)
        if index == 0:  # no background model yet: full-frame HOG, the same boxes and scores
            np.testing.assert_array_equal(dets, hog.detect(image))
        if index < 20 or index % 10:  # the background model needs a few frames
            continue
        ref = hog.detect(image)
        high = dets[dets[:, 4] >= params.fused.confirmed_min]
        confirmed += len(high)
        if len(ref) and len(high):
            agreed += int((iou(ref[:, :4], high[:, :4]).max(axis=1) >= 0.5).sum())
        hog_total += len(ref)
    assert hog_total > 12, f"full-frame HOG found only {hog_total} boxes"
    assert agreed >= 0.8 * hog_total, f"fused confirmed {agreed} of full-frame HOG's {hog_total}"
    assert confirmed <= 1.2 * hog_total


def test_fused_gives_the_same_boxes_run_to_run_on_pets09(data: Path) -> None:
    """The detector run twice over the same frames (one OpenCV thread, as `track` runs it) gives
    bit-identical boxes and scores: nothing in it reads uninitialised or thread-ordered data."""
    seq = data / "video" / "PETS09-S2L1" / "img1"
    if not seq.is_dir():
        pytest.skip(f"PETS09-S2L1 frames not found in {seq}")
    before = _core.opencv_threads()
    _core.set_opencv_threads(1)
    try:
        runs = []
        for _ in range(2):
            source = _core.FrameSource(str(seq), 7.0)
            fused = _core.make_detector("fused")
            runs.append([fused.detect(source.read()[2]) for _ in range(8)])
    finally:
        _core.set_opencv_threads(before)
    assert sum(len(d) for d in runs[0]) >= 20  # 23 boxes in these 8 frames
    for k, (a, b) in enumerate(zip(*runs, strict=True)):
        np.testing.assert_array_equal(a, b, err_msg=f"frame {k + 1}")
