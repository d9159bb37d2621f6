"""Perception: video from a fixed, elevated camera → ground-plane tracks (issue #16).

Detection, tracking and the image → ground homography run in the C++ core (Debian's OpenCV);
this package reads sources, writes MOTChallenge track files and overlays, and evaluates.
"""

from __future__ import annotations

__all__: list[str] = []
