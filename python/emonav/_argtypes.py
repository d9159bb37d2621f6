"""Argument types shared by the command lines (`emonav …` and `emonav face …`): each raises
argparse.ArgumentTypeError quoting the bad text, so argparse prints one clear line."""

from __future__ import annotations

import argparse
from pathlib import Path

from emonav import io


def positive_int(text: str) -> int:
    """An integer ≥ 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def positive_float(text: str) -> float:
    """A number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {value}")
    return value


def non_negative_float(text: str) -> float:
    """A finite number ≥ 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number ≥ 0, got {text!r}") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number ≥ 0, got {value}")
    return value


def names(text: str) -> list[str]:
    """Comma-separated names, at least one (spaces around each dropped)."""
    found = [s.strip() for s in text.split(",") if s.strip()]
    if not found:
        raise argparse.ArgumentTypeError(f"expected names like straight,orca, got {text!r}")
    return found


def seed(text: str) -> int:
    """A random seed: an integer in [0, 2**63)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a seed (integer >= 0), got {text!r}") from None
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"expected a seed in [0, 2**63), got {value}")
    return value


def output_file(text: str) -> Path:
    """A file to write: refused now (before any work) when it is a folder or cannot be written."""
    try:
        return io.check_output_file(text, "")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).strip()) from None


def output_folder(text: str) -> Path:
    """A folder to write files into: refused now when it is a file or cannot be written."""
    try:
        return io.check_output_folder(text, "")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).strip()) from None
