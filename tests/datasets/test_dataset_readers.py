"""Every real recording of the four shared data sets reads, with plausible rate and duration.

The sets live in ``../shared/datasets`` next to the repository (see its README); a fresh
clone without them skips these tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pdr.formats import detect_format, read_recording

DATASETS = Path(__file__).resolve().parents[2].parent / "shared" / "datasets"


@dataclass(frozen=True)
class Expect:
    """What every recording of one set must look like."""

    format: str
    pattern: str  # glob under DATASETS
    count: int  # recordings in the set
    rate_hz: tuple[float, float]
    duration_s: tuple[float, float]
    sensors: tuple[str, ...]
    placements: frozenset[str]


_ALL = ("accelerometer", "gyroscope", "magnetometer")
SETS = (
    Expect("msft-txt", "msft-indoor-2020/site1-F1/path_data_files/*.txt", 10, (45, 55),
           (10, 120), _ALL, frozenset({"hand"})),
    # The upstream README says ~50 Hz; the files hold 100-406 Hz depending on the phone.
    Expect("oxford-csv", "oxford-step-counter/data/*/", 13, (90, 420), (140, 230),
           ("accelerometer",), frozenset({"hand", "front-pocket", "back-pocket"})),
    Expect("mobgap-csv", "mobgap-lowerback/*_lowerback_imu.csv", 6, (99, 101), (5, 170), _ALL,
           frozenset({"lower-back"})),
    Expect("tyrex-dir", "tyrex-pocket/*/", 5, (190, 205), (25, 135), _ALL,
           frozenset({"front-pocket", "back-pocket", "unknown"})),
)


def _cases() -> list[Any]:
    if not DATASETS.is_dir():
        return [pytest.param(None, None, marks=pytest.mark.skip(
            reason=f"shared data sets not found at {DATASETS} (see the project README)"))]
    return [pytest.param(expect, path, id=f"{expect.format}:{path.name}")
            for expect in SETS for path in sorted(DATASETS.glob(expect.pattern))]


@pytest.mark.parametrize(("expect", "path"), _cases())
def test_reads_plausibly(expect: Expect, path: Path) -> None:
    assert detect_format(path) == expect.format
    rec = read_recording(path)
    assert rec.format == expect.format
    low, high = expect.rate_hz
    assert low <= rec.sample_rate_hz <= high
    low, high = expect.duration_s
    assert low <= rec.duration_s <= high
    assert tuple(rec.sensors) == expect.sensors
    assert rec.meta["placement"] in expect.placements
    gravity = np.median(np.linalg.norm(rec.acc, axis=1))
    assert 8.5 < gravity < 11.0  # m/s², so the units are right
    if rec.gyro is not None:
        assert np.median(np.linalg.norm(rec.gyro, axis=1)) < 5.0  # rad/s, not °/s
    if rec.mag is not None:
        assert 5.0 < np.median(np.linalg.norm(rec.mag, axis=1)) < 150.0  # µT, calibrated-ish


@pytest.mark.parametrize("expect", SETS, ids=[e.format for e in SETS])
def test_set_is_complete(expect: Expect) -> None:
    if not DATASETS.is_dir():
        pytest.skip(f"shared data sets not found at {DATASETS}")
    assert len(sorted(DATASETS.glob(expect.pattern))) == expect.count


def test_msft_waypoints_inside_the_walk() -> None:
    if not DATASETS.is_dir():
        pytest.skip(f"shared data sets not found at {DATASETS}")
    for path in sorted(DATASETS.glob(SETS[0].pattern)):
        rec = read_recording(path)
        waypoints = np.array(rec.meta["waypoints"])
        assert len(waypoints) >= 3 and np.all(np.diff(waypoints[:, 0]) >= 0)
        assert rec.t[0] - 1.0 <= waypoints[0, 0] and waypoints[-1, 0] <= rec.t[-1] + 1.0
        assert np.all((waypoints[:, 1:] > 0) & (waypoints[:, 1:] < 240))  # metres on the map


def test_tyrex_alignment_and_disturbance() -> None:
    if not DATASETS.is_dir():
        pytest.skip(f"shared data sets not found at {DATASETS}")
    for path in sorted(DATASETS.glob("tyrex-pocket/*_Nexus5_*Dist_*/")):
        meta = read_recording(path).meta
        assert -10.0 < meta["time_alignment_s"] < 10.0
        assert meta["magnetic_disturbance"] is ("_Dist_" in path.name)
