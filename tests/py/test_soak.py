"""`emonav bench soak`: its crowd brings newcomers, and its verdict catches state kept per person
ever seen (a planted leak per newcomer) that the RSS ratio alone would miss."""

from __future__ import annotations

from typing import Any

import pytest

from emonav.bench import soak
from emonav.navigation import Navigator


def test_the_soak_sees_newcomers_and_reports_each_block() -> None:
    rep = soak.run(2000, block=200, people=8)
    assert rep["people_seen"] > 8 + 20  # people came and went
    assert [b["step"] for b in rep["blocks"]] == list(range(200, 2001, 200))
    assert abs(rep["rss_growth"]) < 0.05, soak.format_report(rep)
    # (Per newcomer, a short run is allocator noise: the verdict is the 100,000-step run's.)


def test_the_soak_catches_state_kept_for_everyone_ever_seen(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    kept: dict[int, bytes] = {}
    step = Navigator.step

    def leaky(self: Navigator, time: float, ids: Any, *args: Any, **kw: Any) -> Any:
        for i in ids.tolist():
            # 1 MiB a person ever seen, every byte written (fresh pages the RSS must count,
            # not free memory an earlier test left resident)
            kept.setdefault(i, b"\x01" * 2**20)
        return step(self, time, ids, *args, **kw)

    monkeypatch.setattr(Navigator, "step", leaky)
    rep = soak.run(2000, block=200, people=8)
    assert rep["bytes_per_person_seen"] > 100_000 and not rep["flat"]


def test_the_soak_needs_ten_blocks() -> None:
    with pytest.raises(ValueError, match="steps must be at least 10 blocks"):
        soak.run(100, block=20)
