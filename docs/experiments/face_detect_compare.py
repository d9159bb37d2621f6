"""Haar against BlazeFace on faces as a robot sees them: small, in cluttered scenes
(docs/experiments/face_detection.md).

    EMONAV_DATA=/work/shared/data .venv/bin/python docs/experiments/face_detect_compare.py \
        --json docs/experiments/data/face_detect_compare.json

Test images: 640×480 scenes (PETS09-S2L1 frames 1, 101, 201, 301 and the ETH/UCY reference
images of eth, hotel, zara01, resized), each with six faces pasted at seeded random places that do
not overlap, all of one height h ∈ {16, 24, 32, 48, 64, 96} px: FER-2013 PublicTest faces of the
four classes (grayscale, seeded choice) and, one in six, the face of skimage's astronaut photo
(colour). The pasted square is the ground truth; a detection matches it when their IoU ≥ 0.3
(each at most once). The scenes without pasted faces give the false positives of the background
too (they are counted in every size's precision through the pasted copies).

Per detector and size: recall and precision at the detector's own threshold, and the recall at
the best threshold reaching precision ≥ 0.9 (scores: BlazeFace's sigmoid, Haar's neighbour
count), plus milliseconds per 640×480 frame on one thread.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from emonav import io
from emonav.datasets import find_data_root
from emonav.face.detect import BlazeFaceDetector, FaceDetector, HaarFaceDetector
from emonav.face.preprocess import read_gray, read_image

SIZES = (16, 24, 32, 48, 64, 96)
FACES_PER_IMAGE = 6
ASTRONAUT_FACE = (171, 73, 110, 110)  # (x, y, w, h) of the face in skimage's astronaut photo


def backgrounds(root: Path) -> list[tuple[str, np.ndarray]]:
    out = []
    for k in (1, 101, 201, 301):
        img = read_image(root / "video/PETS09-S2L1/img1" / f"{k:06d}.jpg")
        out.append((f"pets09_{k:06d}", cv2.resize(img, (640, 480), interpolation=cv2.INTER_AREA)))
    for scene in ("ETH/seq_eth", "ETH/seq_hotel", "UCY/zara01"):
        img = read_image(root / "trajectories" / scene / "reference.png")
        out.append((scene, cv2.resize(img, (640, 480), interpolation=cv2.INTER_AREA)))
    return out


def fer_faces(root: Path, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    files = []
    for c in ("angry", "happy", "sad", "neutral"):
        files += sorted((root / "fer2013/val" / c).glob("*.jpg"))
    pick = rng.choice(len(files), n, replace=False)
    return [np.repeat(read_gray(files[i])[..., None], 3, axis=2) for i in pick]


def astronaut_face() -> np.ndarray:
    from skimage import data

    x, y, w, h = ASTRONAUT_FACE
    return np.ascontiguousarray(data.astronaut()[y : y + h, x : x + w])


def paste(bg: np.ndarray, faces: list[np.ndarray], size: int, rng: np.random.Generator) -> Any:
    img = bg.copy()
    boxes: list[tuple[int, int, int, int]] = []
    for face in faces:
        for _ in range(200):
            x = int(rng.integers(0, 640 - size))
            y = int(rng.integers(0, 480 - size))
            if all(
                x + size + 8 <= bx or bx + size + 8 <= x or y + size + 8 <= by or by + size + 8 <= y
                for bx, by, _, _ in boxes
            ):
                break
        img[y : y + size, x : x + size] = cv2.resize(
            face, (size, size), interpolation=cv2.INTER_AREA
        )
        boxes.append((x, y, size, size))
    return img, np.asarray(boxes, np.float64)


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if len(a) == 0 or len(b) == 0:
        return np.zeros((len(a), len(b)))
    ax0, ay0, ax1, ay1 = a[:, 0], a[:, 1], a[:, 0] + a[:, 2], a[:, 1] + a[:, 3]
    bx0, by0, bx1, by1 = b[:, 0], b[:, 1], b[:, 0] + b[:, 2], b[:, 1] + b[:, 3]
    w = np.clip(np.minimum(ax1[:, None], bx1) - np.maximum(ax0[:, None], bx0), 0, None)
    h = np.clip(np.minimum(ay1[:, None], by1) - np.maximum(ay0[:, None], by0), 0, None)
    inter = w * h
    union = (a[:, 2] * a[:, 3])[:, None] + b[:, 2] * b[:, 3] - inter
    return inter / union


def match(dets: np.ndarray, scores: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(K,) bool: detection k (in descending score order) is a true positive (greedy, IoU ≥ 0.3)."""
    order = np.argsort(-scores, kind="stable")
    iou = iou_matrix(dets[order].astype(np.float64), truth)
    used = np.zeros(len(truth), bool)
    tp = np.zeros(len(dets), bool)
    for k in range(len(dets)):
        if len(truth) == 0:
            break
        cand = np.where(~used, iou[k], 0.0)
        j = int(cand.argmax())
        if cand[j] >= 0.3:
            used[j] = True
            tp[order[k]] = True
    return tp


def evaluate(det: FaceDetector, images: list[dict[str, Any]], default_threshold: float) -> Any:
    per_size: dict[int, dict[str, list[Any]]] = {
        s: {"scores": [], "tp": [], "n": []} for s in SIZES
    }
    seconds = []
    for item in images:
        t0 = time.perf_counter()
        boxes, scores = det.detect_scored(item["image"])
        seconds.append(time.perf_counter() - t0)
        tp = match(boxes, scores, item["truth"])
        rec = per_size[item["size"]]
        rec["scores"].append(scores)
        rec["tp"].append(tp)
        rec["n"].append(len(item["truth"]))
    out: dict[str, Any] = {"ms_per_frame_median": 1000 * float(np.median(seconds)), "sizes": {}}
    for size, rec in per_size.items():
        s = np.concatenate(rec["scores"])
        tp = np.concatenate(rec["tp"])
        n = int(sum(rec["n"]))
        keep = s >= default_threshold
        row = {
            "faces": n,
            "recall": float(tp[keep].sum() / n),
            "precision": float(tp[keep].sum() / max(1, keep.sum())),
            "false_positives": int((~tp[keep]).sum()),
        }
        best = 0.0
        for thr in np.unique(s):
            k = s >= thr
            if k.sum() and tp[k].sum() / k.sum() >= 0.9:
                best = max(best, float(tp[k].sum() / n))
        row["recall_at_precision_0.9"] = best
        out["sizes"][str(size)] = row
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, required=True)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    root = find_data_root()
    rng = np.random.default_rng(0)
    bgs = backgrounds(root)
    astro = astronaut_face()
    images: list[dict[str, Any]] = []
    for size in SIZES:
        for name, bg in bgs:
            faces = fer_faces(root, rng, FACES_PER_IMAGE - 1) + [astro]
            img, truth = paste(bg, faces, size, rng)
            images.append({"name": name, "size": size, "image": img, "truth": truth})
    detectors: dict[str, tuple[FaceDetector, float]] = {
        "haar (min_size 16, min_neighbors 5)": (HaarFaceDetector(min_size=16), 5.0),
        "haar (default: min_size 30)": (HaarFaceDetector(), 5.0),
        "blazeface short": (BlazeFaceDetector(model="short"), 0.5),
        "blazeface full": (BlazeFaceDetector(model="full"), 0.6),
        "blazeface short, tile 160": (BlazeFaceDetector(model="short", tile=160), 0.5),
        "blazeface full, tile 240": (BlazeFaceDetector(model="full", tile=240), 0.6),
    }
    results: dict[str, Any] = {}
    for name, (det, thr) in detectors.items():
        results[name] = evaluate(det, images, thr)
        r = results[name]
        cells = "  ".join(
            f"{s}px R{v['recall']:.2f} P{v['precision']:.2f} R@P.9 {v['recall_at_precision_0.9']:.2f}"
            for s, v in r["sizes"].items()
        )
        print(f"{name:38s} {r['ms_per_frame_median']:6.1f} ms  {cells}")
    io.write_json(
        args.json,
        {
            "command": "EMONAV_DATA=/work/shared/data .venv/bin/python "
            f"docs/experiments/face_detect_compare.py --json {args.json}",
            "images": len(images),
            "faces_per_image": FACES_PER_IMAGE,
            "backgrounds": [n for n, _ in bgs],
            "detectors": results,
        },
    )
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
