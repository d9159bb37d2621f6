"""Argument types shared by the command lines (`emonav …` and `emonav face …`): each raises
argparse.ArgumentTypeError quoting the bad text, so argparse prints one clear line."""

from __future__ import annotations

import argparse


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
