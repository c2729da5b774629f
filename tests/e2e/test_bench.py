"""The redraw benchmark runs in the dashboard and prints its figure (target ≤ 16 ms)."""

from __future__ import annotations

from typing import Any

import pytest
from bench_redraw import measure
from e2e_support import Server

#: A failing bound well above the 16 ms target: this machine's figure is printed, and the
#: test catches a regression (e.g. decimation lost), not a slow machine on a busy CI.
REGRESSION_MS = 50.0


def test_fifty_tracks_of_ten_thousand_points_redraw_fast(
        page: Any, server: Server, capsys: pytest.CaptureFixture[str]) -> None:
    result = measure(page, server.url)
    whole, zoomed = result["whole_view_ms"], result["zoomed_8x_ms"]
    with capsys.disabled():
        print(f"\nredraw of 50 tracks × 10,000 points: median {whole['median']:.1f} ms "
              f"(p95 {whole['p95']:.1f}) whole view, {zoomed['median']:.1f} ms "
              f"(p95 {zoomed['p95']:.1f}) zoomed 8× [target ≤ 16 ms]")
    assert whole["median"] < REGRESSION_MS and zoomed["median"] < REGRESSION_MS
