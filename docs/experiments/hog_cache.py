"""Cache HOG detections (cv2 wheel) on PETS09-S2L1 frames 1-400 -> /tmp/pets09_hog.npz.

HOG default people detector, image upscaled x1.6, winStride (8, 8), hitThreshold -1 (so that
windows below the SVM's decision boundary survive as low-score detections for ByteTrack's second
stage), body-box correction (x + 0.25w, 0.5w, y + 0.125h, 0.75h), score = logistic(weight).
Usage: python hog_cache.py [--scale 1.0] [--out /tmp/pets09_hog.npz]
"""

import argparse
import time
from pathlib import Path

import cv2
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument(
    "--scale", type=float, default=1.0, help="downscale frames first (0.75: another camera)"
)
ap.add_argument("--out", default="/tmp/pets09_hog.npz")
ap.add_argument("--hit", type=float, default=0.0)
ap.add_argument("--first", type=int, default=1)
ap.add_argument("--last", type=int, default=400)
args = ap.parse_args()
cv2.setNumThreads(1)
img_dir = Path("/work/shared/data/video/PETS09-S2L1/img1")
hog = cv2.HOGDescriptor()
hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
up = 1.6
rows = []
t0 = time.time()
for f in range(args.first, args.last + 1):
    img = cv2.imread(str(img_dir / f"{f:06d}.jpg"))
    if args.scale != 1.0:
        img = cv2.resize(img, None, fx=args.scale, fy=args.scale, interpolation=cv2.INTER_AREA)
    big = cv2.resize(img, None, fx=up, fy=up, interpolation=cv2.INTER_LINEAR)
    boxes, weights = hog.detectMultiScale(big, hitThreshold=args.hit, winStride=(8, 8))
    for (x, y, w, h), s in zip(np.asarray(boxes).reshape(-1, 4), np.asarray(weights).ravel()):
        x, y, w, h = x / up, y / up, w / up, h / up
        rows.append([f, x + 0.25 * w, y + 0.125 * h, 0.5 * w, 0.75 * h, 1 / (1 + np.exp(-s)), s])
    if f % 50 == 0:
        print(f, len(rows), f"{(time.time() - t0) / f:.3f} s/frame", flush=True)
np.savez(args.out, dets=np.array(rows), scale=args.scale, hit=args.hit)
print("saved", args.out, len(rows))
