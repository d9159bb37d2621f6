"""Shared fixtures of the Python tests."""

from __future__ import annotations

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
