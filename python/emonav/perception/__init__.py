"""Perception: video from a fixed, elevated camera → ground-plane tracks (DESIGN.md
"Perception"; docs/perception.md).

Detection, tracking and the image → ground homography run in the C++ core (Debian's OpenCV):
`track` feeds it one frame per call. This package resolves sources, writes MOTChallenge track
files and overlays, calibrates cameras and evaluates trackers. The submodules are imported on
first use, so `import emonav.perception` stays light.
"""

from __future__ import annotations

from typing import Any

_EXPORTS = {
    "track": "pipeline",
    "Tracks": "pipeline",
    "write_ground": "pipeline",
    "resolve_source": "source",
    "SourceSpec": "source",
    "Overlay": "overlay",
    "VideoOut": "overlay",
    "evaluate_tracks": "evaluate",
    "evaluate_sequence": "evaluate",
    "TrackMetrics": "track_metrics",
    "MotBoxes": "mot_io",
    "read_gt": "mot_io",
    "read_tracks": "mot_io",
    "write_tracks": "mot_io",
    "write_gt": "mot_io",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'emonav.perception' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f"emonav.perception.{_EXPORTS[name]}"), name)
