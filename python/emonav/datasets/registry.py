"""Finding the shared data folder, known scenes by name, and loading any supported file."""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from pathlib import Path

import numpy as np

from emonav.datasets._text import read_lines, where
from emonav.datasets.mot import load_mot
from emonav.datasets.opentraj import load_opentraj
from emonav.datasets.scene import Scene
from emonav.datasets.sgan import load_sgan
from emonav.datasets.tracks import load_tracks
from emonav.datasets.ucy import load_vsp

#: The repository root when emonav runs from its checkout (``python/emonav/datasets/`` → root).
_REPO_ROOT = Path(__file__).resolve().parents[3]

#: Scene names → (format, path under the data folder).
KNOWN_SCENES: dict[str, tuple[str, str]] = {
    "eth": ("opentraj", "trajectories/ETH/seq_eth"),
    "hotel": ("opentraj", "trajectories/ETH/seq_hotel"),
    "zara01": ("opentraj", "trajectories/UCY/zara01"),
    "zara01-vsp": ("vsp", "trajectories/UCY/zara01/annotation.vsp"),
    "eth-sgan": ("sgan", "trajectories/sgan/biwi_eth.txt"),
    "hotel-sgan": ("sgan", "trajectories/sgan/biwi_hotel.txt"),
    "zara01-sgan": ("sgan", "trajectories/sgan/crowds_zara01.txt"),
    "zara03": ("sgan", "trajectories/sgan/crowds_zara03.txt"),
    "students01": ("sgan", "trajectories/sgan/students001.txt"),
    "pets09": ("mot", "video/PETS09-S2L1"),
}

#: The five development scenes (`--suite dev` of the benchmarks): every parameter is chosen on
#: them, by leaving one out to report it. The planner's benchmark takes eth, hotel and zara01 in
#: their obsmat form (with their maps).
DEV_SCENES: tuple[str, ...] = ("eth", "hotel", "zara01", "zara03", "students01")
#: The same five in their Social-GAN form, the files trajectory-prediction papers report on.
DEV_SCENES_SGAN: tuple[str, ...] = ("eth-sgan", "hotel-sgan", "zara01-sgan", "zara03", "students01")

#: Format → loader(path, name, fps); fps None: the format's own (file, seqinfo.ini or default).
_LOADERS: dict[str, Callable[[Path, str | None, float | None], Scene]] = {
    "opentraj": lambda p, name, fps: load_opentraj(p, fps=fps, name=name),
    "vsp": lambda p, name, fps: load_vsp(p, name=name, fps=25.0 if fps is None else fps),
    "sgan": lambda p, name, fps: load_sgan(p, fps=fps, name=name),
    "mot": lambda p, name, fps: load_mot(p, fps=fps, name=name),
    "tracks": lambda p, name, fps: load_tracks(p, fps=fps, name=name),
}


def find_data_root(data_root: str | Path | None = None) -> Path:
    """The shared data folder (the one holding ``trajectories/`` and ``video/``).

    `data_root` if given, else ``$EMONAV_DATA`` if set, else the first of
    ``<repository>/../shared/data`` and ``<cwd>/../shared/data`` that exists. A missing folder
    is a FileNotFoundError naming each path tried.
    """
    hint = "set EMONAV_DATA to the folder that holds trajectories/ and video/"
    if data_root is not None:
        p = Path(data_root).expanduser()
        if not p.is_dir():
            raise FileNotFoundError(f"data folder {p} does not exist; pass another, or {hint}")
        return p
    env = os.environ.get("EMONAV_DATA")
    if env:
        p = Path(env).expanduser()
        if not p.is_dir():
            raise FileNotFoundError(f"EMONAV_DATA is {env!r}, which is not a folder; {hint}")
        return p
    tried = list(
        dict.fromkeys(
            [_REPO_ROOT.parent / "shared" / "data", Path.cwd().parent / "shared" / "data"]
        )
    )
    for p in tried:
        if p.is_dir():
            return p
    raise FileNotFoundError(f"no data folder: tried {', '.join(str(p) for p in tried)}; {hint}")


def detect_format(path: str | Path) -> str:
    """``"opentraj"``, ``"vsp"``, ``"sgan"``, ``"mot"`` (ground truth) or ``"tracks"`` (a
    tracker's MOTChallenge output): by the folder's files, the file's name, else by the number
    of fields on the file's first line (8, 4, or 10 or 7 with commas). A MOTChallenge file is
    ground truth when named ``gt.txt`` or inside a ``gt/`` folder, else a tracker's output."""
    p = Path(path)
    if p.is_dir():
        for fmt, inside in (
            ("opentraj", "obsmat.txt"),
            ("vsp", "annotation.vsp"),
            ("mot", "gt/gt.txt"),
        ):
            if (p / inside).is_file():
                return fmt
        raise ValueError(f"{p}: holds none of obsmat.txt, annotation.vsp, gt/gt.txt")
    if p.suffix == ".vsp":
        return "vsp"
    if p.name == "obsmat.txt":
        return "opentraj"
    for number, text in enumerate(read_lines(p), start=1):
        if not text.strip():
            continue
        commas = len(text.split(","))
        if commas in (10, 7):
            ground_truth = p.name == "gt.txt" or p.parent.name == "gt"
            return "mot" if commas == 10 and ground_truth else "tracks"
        fields = len(text.split())
        if fields in (8, 4):
            return "opentraj" if fields == 8 else "sgan"
        raise ValueError(
            f"{where(p, number)}: unknown format: {fields} fields (obsmat has 8, Social-GAN 4, "
            "MOT ground truth and tracks 10 comma-separated)"
        )
    raise ValueError(f"{p}: empty")


def load_scene(
    name_or_path: str | Path, *, data_root: str | Path | None = None, fps: float | None = None
) -> Scene:
    """A scene by known name (see KNOWN_SCENES: ``eth``, ``hotel``, ``zara01``,
    ``zara01-vsp``, ``eth-sgan``, ``hotel-sgan``, ``zara01-sgan``, ``zara03``, ``students01``,
    ``pets09``) under the data
    folder (:func:`find_data_root`), or from a file or folder in any supported format
    (:func:`detect_format`), a tracker's output (``emonav track --out tracks.txt``,
    :func:`~emonav.datasets.tracks.load_tracks`) included; a relative path is tried from the
    working directory, then from the data folder. `fps` overrides the video frame rate the
    format would otherwise take (needed for tracks with no ``seqinfo.ini`` beside them)."""
    if isinstance(name_or_path, str) and name_or_path in KNOWN_SCENES:
        fmt, rel = KNOWN_SCENES[name_or_path]
        path = find_data_root(data_root) / rel
        if not path.exists():
            raise FileNotFoundError(f"scene {name_or_path!r}: {path} does not exist")
        return _at_least_two_frames(_LOADERS[fmt](path, name_or_path, fps))
    path = Path(name_or_path).expanduser()
    if not path.exists() and not path.is_absolute():
        try:
            under_root = find_data_root(data_root) / path
        except FileNotFoundError:
            under_root = path
        path = under_root if under_root.exists() else path
    if not path.exists():
        raise FileNotFoundError(
            f"{str(name_or_path)!r} is neither a known scene ({', '.join(KNOWN_SCENES)}) nor an "
            "existing file or folder"
        )
    if not (path.is_dir() or stat.S_ISREG(path.stat().st_mode)):
        raise ValueError(f"{path}: is neither a regular file nor a folder (a pipe or a device?)")
    return _at_least_two_frames(_LOADERS[detect_format(path)](path, None, fps))


def _at_least_two_frames(scene: Scene) -> Scene:
    """`scene`, or ValueError naming its file: every command needs time to pass in it."""
    if len(scene.t) == 0 or np.all(scene.t == scene.t[0]):
        raise ValueError(f"{scene.source}: all of its rows are in one frame; a scene needs two")
    return scene
