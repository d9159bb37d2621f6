"""A synthetic MOTChallenge sequence with known answers: walkers drawn as upright blocks over a
static textured background, seen through a known image → ground homography. The tests and the
tracker's speed probe use it; the ground truth (``gt/gt.txt``, world columns included) and
``seqinfo.ini`` are written beside the frames, as MOTChallenge lays them out."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from emonav import io

#: Image → ground of the synthetic camera: 40 px per metre, the origin at pixel (40, 440), y up.
SYNTHETIC_H = np.array([[1 / 40, 0.0, -1.0], [0.0, -1 / 40, 11.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Walker:
    """A person walking at constant velocity from `start` [m] at `t0` until `t1` [s]."""

    start: tuple[float, float]
    velocity: tuple[float, float]
    t0: float = 0.0
    t1: float = float("inf")
    height_px: float = 60.0
    colour: tuple[int, int, int] = (40, 40, 200)


def walker_box(w: Walker, t: float) -> tuple[float, float, float, float] | None:
    """(x, y, w, h) of `w` at time `t` in the synthetic image (bottom centre on its ground
    position), or None when it is not there."""
    if not (w.t0 <= t <= w.t1):
        return None
    x = w.start[0] + w.velocity[0] * (t - w.t0)
    y = w.start[1] + w.velocity[1] * (t - w.t0)
    h_inv = np.linalg.inv(SYNTHETIC_H)
    q = h_inv @ np.array([x, y, 1.0])
    u, v = q[0] / q[2], q[1] / q[2]
    width = 0.4 * w.height_px
    return (u - width / 2, v - w.height_px, width, w.height_px)


def background(size: tuple[int, int], seed: int = 0) -> np.ndarray:
    """A static textured (H, W, 3) uint8 background: smooth noise, no person-like shapes."""
    rng = np.random.default_rng(seed)
    w, h = size
    small = rng.integers(90, 170, size=(h // 16 + 1, w // 16 + 1, 3)).astype(np.uint8)
    return cv2.GaussianBlur(cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR), (9, 9), 0)


def render(
    folder: str | Path,
    walkers: list[Walker],
    *,
    frames: int,
    fps: float = 10.0,
    size: tuple[int, int] = (640, 480),
    occluders: list[tuple[int, int, int, int]] = (),  # type: ignore[assignment]
    seed: int = 0,
) -> Path:
    """Writes ``img1/000001.png …``, ``gt/gt.txt`` and ``seqinfo.ini`` into `folder`; returns it.
    `occluders` are static (x, y, w, h) boxes drawn over everyone (a pillar): a walker behind
    one is absent from the ground truth's visible boxes while fully hidden."""
    root = Path(folder)
    (root / "img1").mkdir(parents=True, exist_ok=True)
    base = background(size, seed)
    rng = np.random.default_rng(seed + 1)
    rows: list[str] = []
    for k in range(frames):
        t = k / fps
        img = base.copy()
        for pid, w in enumerate(walkers, start=1):
            box = walker_box(w, t)
            if box is None:
                continue
            x, y, bw, bh = box
            p0, p1 = (round(x), round(y)), (round(x + bw), round(y + bh))
            cv2.rectangle(img, p0, p1, w.colour, -1)
            head = (round(x + bw / 2), round(y + bh * 0.12))
            cv2.circle(img, head, max(2, round(bw * 0.3)), (60, 90, 160), -1)
            hidden = any(
                ox <= x and x + bw <= ox + ow and oy <= y and y + bh <= oy + oh
                for ox, oy, ow, oh in occluders
            )
            if hidden:
                continue
            q = SYNTHETIC_H @ np.array([x + bw / 2, y + bh, 1.0])
            gx, gy = q[0] / q[2], q[1] / q[2]
            rows.append(f"{k + 1},{pid},{x:.2f},{y:.2f},{bw:.2f},{bh:.2f},1,{gx:.4f},{gy:.4f},0")
        for ox, oy, ow, oh in occluders:
            cv2.rectangle(img, (ox, oy), (ox + ow, oy + oh), (30, 30, 30), -1)
        noise = rng.normal(0, 2.0, img.shape)
        img = np.clip(img.astype(float) + noise, 0, 255).astype(np.uint8)
        if not cv2.imwrite(str(root / "img1" / f"{k + 1:06d}.png"), img):
            raise OSError(f"{root / 'img1'}: cannot write frame {k + 1}")
    io.write_text(root / "gt" / "gt.txt", "\n".join(rows) + "\n")
    io.write_text(
        root / "seqinfo.ini",
        f"[Sequence]\nname={root.name}\nimDir=img1\nframeRate={fps:g}\nseqLength={frames}\n"
        f"imWidth={size[0]}\nimHeight={size[1]}\nimExt=.png\n",
    )
    return root
