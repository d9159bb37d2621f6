"""Atomic output: a file, or a folder of files, is either written whole or not at all (never
half-written); output paths are checked before the work, so that a bad one costs nothing."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yields a temporary path beside `path`; on success it replaces `path` in one rename, on
    error it is removed and `path` is left as it was. The parent folder is created if needed; a
    symbolic link is kept, its target replaced."""
    target = Path(os.path.realpath(path)) if Path(path).is_symlink() else Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Writes `text` to `path` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Writes `obj` as indented JSON, atomically. NaN and infinity are refused (not JSON)."""
    return write_text(path, json.dumps(obj, indent=2, allow_nan=False, sort_keys=False) + "\n")


def write_with(path: str | os.PathLike[str], writer: Callable[[Path], None]) -> Path:
    """Calls `writer(tmp_path)` and moves the result to `path` atomically (for plots and GIFs)."""
    with atomic_path(path) as tmp:
        writer(tmp)
    return Path(path)


@contextmanager
def atomic_folder(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yields a temporary folder beside `path` to write a set of files into; on success they move
    into `path` (created if needed; files of the same name replaced, others kept), on error the
    temporary folder goes and `path` is left as it was."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        if not target.exists():
            os.replace(tmp, target)
            return
        for entry in sorted(tmp.iterdir()):
            dest = target / entry.name
            if entry.is_dir() and dest.is_dir() and not dest.is_symlink():
                shutil.rmtree(dest)
            os.replace(entry, dest)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def check_output_file(path: str | os.PathLike[str], what: str) -> Path:
    """`path` as a Path, or ValueError naming `what` when a file cannot be written there: it is a
    folder or a special file, or its first existing parent is not a writable folder."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{what} {p}: is a folder, not a file")
    if p.exists() and not p.is_file():
        raise ValueError(f"{what} {p}: is not a regular file")
    if p.is_file() and not os.access(p, os.W_OK):
        raise ValueError(f"{what} {p}: is not writable")
    _check_parent(p, what)
    return p


def check_output_folder(path: str | os.PathLike[str], what: str) -> Path:
    """`path` as a Path, or ValueError naming `what` when a folder of files cannot be written
    there: it is a file, or it (or its first existing parent) is not a writable folder."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{what} {p}: is not a folder")
    if p.is_dir() and not os.access(p, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {p}: is not writable")
    _check_parent(p, what)
    return p


def _check_parent(p: Path, what: str) -> None:
    probe = p.absolute().parent
    while not probe.exists():  # missing folders are created: check the first that exists
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {p}: cannot write into {probe}")
