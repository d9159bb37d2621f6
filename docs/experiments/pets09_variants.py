"""Make the two "another camera" folders of docs/perception.md from PETS09-S2L1 (issue #16):

- PETS09-S2L1-3.5fps: every second frame as a 3.5 fps sequence (symlinks to the odd frames
  1, 3, ..., 399; the ground truth's odd frames renumbered 1, 2, ...);
- PETS09-S2L1-x0.75: every frame downscaled to 576 x 432 (cv2.resize, INTER_AREA), the ground
  truth's boxes scaled alike, its world columns as they are.

  .venv/bin/python docs/experiments/pets09_variants.py --out /tmp/t16/seqs

Both hold the same frames as the headline run, so they are not independent data: they check that
the defaults carry over to another frame rate and image size, nothing more.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from emonav.datasets.registry import find_data_root

FIELDS = "%d,%d,%.3f,%.3f,%.3f,%.3f,%d,%.4f,%.4f,%d"


def seqinfo(name: str, fps: float, length: int, width: int, height: int) -> str:
    return (
        f"[Sequence]\nname={name}\nimDir=img1\nframeRate={fps:g}\nseqLength={length}\n"
        f"imWidth={width}\nimHeight={height}\nimExt=.jpg\n"
    )


def half_rate(src: Path, out: Path) -> None:
    (out / "img1").mkdir(parents=True, exist_ok=True)
    (out / "gt").mkdir(exist_ok=True)
    images = sorted((src / "img1").glob("*.jpg"))
    for k, image in enumerate(images[::2], start=1):
        link = out / "img1" / f"{k:06d}.jpg"
        link.unlink(missing_ok=True)
        link.symlink_to(image.resolve())
    gt = np.loadtxt(src / "gt" / "gt.txt", delimiter=",")
    gt = gt[(gt[:, 0] - 1) % 2 == 0]
    gt[:, 0] = (gt[:, 0] - 1) // 2 + 1
    np.savetxt(out / "gt" / "gt.txt", gt, delimiter=",", fmt=FIELDS.split(","))
    n = len(images[::2])
    (out / "seqinfo.ini").write_text(seqinfo(out.name, 3.5, n, 768, 576), encoding="utf-8")


def downscaled(src: Path, out: Path, scale: float) -> None:
    (out / "img1").mkdir(parents=True, exist_ok=True)
    (out / "gt").mkdir(exist_ok=True)
    size = (round(768 * scale), round(576 * scale))
    for image in sorted((src / "img1").glob("*.jpg")):
        frame = cv2.imread(str(image), cv2.IMREAD_COLOR)
        cv2.imwrite(
            str(out / "img1" / image.name), cv2.resize(frame, size, interpolation=cv2.INTER_AREA)
        )
    gt = np.loadtxt(src / "gt" / "gt.txt", delimiter=",")
    gt[:, 2:6] *= scale
    np.savetxt(out / "gt" / "gt.txt", gt, delimiter=",", fmt=FIELDS.split(","))
    info = seqinfo(out.name, 7, 795, size[0], size[1])
    (out / "seqinfo.ini").write_text(info, encoding="utf-8")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    src = find_data_root(None) / "video" / "PETS09-S2L1"
    half_rate(src, args.out / "PETS09-S2L1-3.5fps")
    downscaled(src, args.out / "PETS09-S2L1-x0.75", 0.75)


if __name__ == "__main__":
    main()
