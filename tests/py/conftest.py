"""Shared fixtures of the Python tests."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from emonav.datasets import find_data_root


@pytest.fixture(scope="session")
def data() -> Path:
    """The shared data folder; a test that needs it skips, naming the paths tried, when there is
    none (set EMONAV_DATA)."""
    try:
        return find_data_root()
    except FileNotFoundError as exc:
        pytest.skip(f"shared data folder not found: {exc}")


@pytest.fixture(scope="module")
def torch_one_thread() -> Iterator[None]:
    """Torch on one thread for the module (the face tests: reproducible, and fair to the other
    process on a 2-core machine)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def shipped() -> object:
    """The shipped face classifier (emonav.face.FaceClassifier.load("emonav"))."""
    from emonav import face

    return face.FaceClassifier.load("emonav")


@pytest.fixture
def run_face_cli() -> Callable[[list[str]], int]:
    """`emonav face …` in-process: its exit status (2 with the one-line message on bad input)."""
    from emonav.face import cli as face_cli

    def run(argv: list[str]) -> int:
        parser = argparse.ArgumentParser(prog="emonav")
        sub = parser.add_subparsers(dest="command", required=True)
        face_cli.register(sub)
        args = parser.parse_args(argv)
        try:
            return int(args.func(args))
        except ValueError as exc:
            print(f"emonav: error: {exc}")
            return 2

    return run
