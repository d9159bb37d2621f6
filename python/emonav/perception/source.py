"""What `emonav track SOURCE` can read: a video file, a folder of frames, a camera, or a
MOTChallenge sequence folder (``seqinfo.ini`` with ``img1/`` or a video beside it)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from emonav.datasets.mot import read_seqinfo

VIDEO_SUFFIXES = (".mp4", ".avi", ".mkv", ".mov", ".webm", ".mpg", ".mpeg")


@dataclass(frozen=True)
class SourceSpec:
    """A resolved source. `path` is what the C++ FrameSource opens (a video file, a folder of
    images, or a camera index as digits); `fps` is None when the source itself says (a video's
    container, a camera); `gt` is the ground truth of a MOT sequence folder, when present."""

    name: str
    path: str
    kind: str  # "video", "folder", "camera"
    fps: float | None
    gt: Path | None = None
    sequence: Path | None = None  # the MOT sequence folder

    @property
    def is_camera(self) -> bool:
        return self.kind == "camera"


def _video_in(folder: Path) -> Path | None:
    videos = sorted(p for p in folder.iterdir() if p.suffix.lower() in VIDEO_SUFFIXES)
    return videos[0] if videos else None


def resolve_source(source: str | Path, *, fps: float | None = None) -> SourceSpec:
    """Resolves SOURCE; `fps` overrides what the source says. Raises FileNotFoundError for a
    missing path and ValueError when a folder of frames has no frame rate (give fps)."""
    if fps is not None and not (fps > 0 and fps < float("inf")):
        raise ValueError(f"fps must be finite and > 0, got {fps}")
    text = str(source)
    if text.isdigit():
        return SourceSpec(name=f"camera{text}", path=text, kind="camera", fps=fps)
    p = Path(text)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such video, folder of frames or camera index")
    if p.is_file():
        return SourceSpec(name=p.stem, path=str(p), kind="video", fps=fps)
    if not p.is_dir():
        raise ValueError(f"{p}: neither a video file nor a folder of frames")
    seqinfo = p / "seqinfo.ini"
    if seqinfo.is_file():  # the MOTChallenge layout
        info = read_seqinfo(seqinfo)
        rate = fps if fps is not None else float(info.get("framerate", "nan"))
        if not rate > 0:
            raise ValueError(f"{seqinfo}: no valid frameRate (give --fps)")
        gt = p / "gt" / "gt.txt"
        name = info.get("name", p.name)
        images = p / info.get("imdir", "img1")
        if images.is_dir():
            return SourceSpec(name, str(images), "folder", rate, gt if gt.is_file() else None, p)
        video = _video_in(p)
        if video is None:
            raise FileNotFoundError(f"{p}: a MOT sequence folder without {images.name}/ or a video")
        return SourceSpec(name, str(video), "video", rate, gt if gt.is_file() else None, p)
    if fps is None:
        raise ValueError(f"{p}: a folder of frames has no frame rate: give --fps")
    return SourceSpec(name=p.name, path=str(p), kind="folder", fps=fps)
