"""The frame parser benchmark: it runs, counts every frame, and meets 5 MB/s on one core."""

from __future__ import annotations

import pytest

from pdr.inemo import bench


def test_benchmark_parses_every_frame_fast_enough(capsys: pytest.CaptureFixture[str]) -> None:
    assert bench.main(["--frames", "20000"]) == 0  # exit status 1 below the target
    line = capsys.readouterr().out
    assert line.startswith("frame parser: ") and "MB/s" in line
    figures = bench.run(frames=20_000, repeats=2)
    assert figures["frames"] == 20_000 + 20  # the data frames and the ACKs between them
    assert figures["mb_per_s"] >= bench.TARGET_MB_PER_S
