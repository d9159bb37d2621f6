"""Real crowds: loaders for the ETH/UCY, Social-GAN and MOTChallenge annotations, and for a
tracker's MOTChallenge output (:mod:`.tracks`).

Every loader returns a :class:`Scene`: columnar arrays ``t`` [s], ``ped_id``, ``x``, ``y`` [m,
world frame] sorted by time then id, the annotation interval ``time_step``, the static map,
goals, groups and the image homography where the source has them.

>>> from emonav.datasets import load_scene
>>> eth = load_scene("eth")                     # doctest: +SKIP
>>> times, xy = eth.track(1)                    # doctest: +SKIP
>>> ids, xy = eth.frame(0.4)                    # doctest: +SKIP
>>> walls = eth.obstacle_map()                  # doctest: +SKIP

The data is read from ``$EMONAV_DATA`` or ``../shared/data`` beside the repository and never
copied. Malformed input is a ValueError naming the file and the line. The quirks found in the
published files are listed in each format's module (:mod:`.opentraj`, :mod:`.ucy`, :mod:`.sgan`,
:mod:`.mot`).
"""

from __future__ import annotations

from emonav.datasets.homography import ROW_COL, apply_homography, fit_homography
from emonav.datasets.mot import load_mot, read_seqinfo
from emonav.datasets.opentraj import (
    load_opentraj,
    read_destinations,
    read_groups,
    read_homography,
    read_map_xml,
    read_obsmat,
)
from emonav.datasets.registry import (
    DEV_SCENES,
    DEV_SCENES_SGAN,
    KNOWN_SCENES,
    detect_format,
    find_data_root,
    load_scene,
)
from emonav.datasets.scene import Scene, SceneObstacles
from emonav.datasets.sgan import load_sgan
from emonav.datasets.tracks import load_tracks
from emonav.datasets.ucy import Spline, load_vsp, read_vsp

__all__ = [
    "DEV_SCENES",
    "DEV_SCENES_SGAN",
    "KNOWN_SCENES",
    "ROW_COL",
    "Scene",
    "SceneObstacles",
    "Spline",
    "apply_homography",
    "detect_format",
    "find_data_root",
    "fit_homography",
    "load_mot",
    "load_opentraj",
    "load_scene",
    "load_sgan",
    "load_tracks",
    "load_vsp",
    "read_destinations",
    "read_groups",
    "read_homography",
    "read_map_xml",
    "read_obsmat",
    "read_seqinfo",
    "read_vsp",
]
