"""Image-folder data sets (FER-2013's layout): one sub-folder per class, images inside."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from emonav.face.model import INPUT_SIZE
from emonav.face.preprocess import read_gray, resize_face

__all__ = ["ImageFolder", "load_image_folder"]

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp", ".pgm")


@dataclass(frozen=True)
class ImageFolder:
    """Faces of an image folder, loaded and resized.

    Attributes
    ----------
    images : (N, S, S) uint8 grayscale (S = 64 unless loaded at another size)
    labels : (N,) int64, indices into `classes`
    classes : class names, in label order
    counts : images per class
    skipped : images per sub-folder that is not one of `classes` (not loaded)
    root : the folder
    unreadable : (path, reason) of each image file that could not be read (with
        `skip_unreadable`; otherwise the first one raises)
    """

    images: NDArray[np.uint8]
    labels: NDArray[np.int64]
    classes: tuple[str, ...]
    counts: dict[str, int]
    skipped: dict[str, int]
    root: Path
    unreadable: tuple[tuple[str, str], ...] = ()

    def __len__(self) -> int:
        return len(self.labels)


def _images_in(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)


def load_image_folder(
    root: str | os.PathLike[str],
    classes: Sequence[str],
    *,
    limit_per_class: int | None = None,
    seed: int = 0,
    size: int = INPUT_SIZE,
    skip_unreadable: bool = False,
) -> ImageFolder:
    """Loads the images of `classes` from `root/<class>/`, as size×size grayscale (default 64).

    Parameters
    ----------
    root : folder with one sub-folder per class (names matched case-insensitively)
    classes : the classes to load, in label order; each must have a sub-folder with images
    limit_per_class : keep at most this many images per class (a seeded random subset), ≥ 1
    seed : seed of that subset
    skip_unreadable : leave out image files that cannot be read (empty, truncated, not an
        image), listing them in `unreadable`, instead of raising

    Raises FileNotFoundError naming the folder when it or a class sub-folder is missing, and
    ValueError for a class folder without images (readable ones, with `skip_unreadable`) or a
    file that is not an image.
    """
    folder = Path(root)
    if not folder.is_dir():
        raise FileNotFoundError(f"image folder not found: {folder}")
    if limit_per_class is not None and limit_per_class < 1:
        raise ValueError(f"limit_per_class must be ≥ 1, got {limit_per_class}")
    subdirs = {p.name.lower(): p for p in folder.iterdir() if p.is_dir()}
    rng = np.random.default_rng(seed)
    images: list[NDArray[np.uint8]] = []
    labels: list[int] = []
    counts: dict[str, int] = {}
    unreadable: list[tuple[str, str]] = []
    for label, name in enumerate(classes):
        sub = subdirs.get(name.lower())
        if sub is None:
            raise FileNotFoundError(
                f"{folder} has no sub-folder for class {name!r} (found {sorted(subdirs)})"
            )
        files = _images_in(sub)
        if not files:
            raise ValueError(f"{sub} holds no images ({', '.join(IMAGE_SUFFIXES)})")
        if limit_per_class is not None and len(files) > limit_per_class:
            keep = np.sort(rng.choice(len(files), limit_per_class, replace=False))
            files = [files[i] for i in keep]
        read = 0
        for f in files:
            try:
                images.append(resize_face(read_gray(f), size))
            except (ValueError, OSError) as exc:
                if not skip_unreadable:
                    raise
                unreadable.append((str(f), str(exc)))
                continue
            read += 1
        if read == 0:
            raise ValueError(f"{sub} holds no readable images ({len(files)} unreadable)")
        labels += [label] * read
        counts[name] = read
    wanted = {c.lower() for c in classes}
    skipped = {
        name: len(_images_in(path)) for name, path in sorted(subdirs.items()) if name not in wanted
    }
    return ImageFolder(
        images=np.stack(images),
        labels=np.asarray(labels, dtype=np.int64),
        classes=tuple(classes),
        counts=counts,
        skipped=skipped,
        root=folder,
        unreadable=tuple(unreadable),
    )
