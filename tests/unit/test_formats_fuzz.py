"""Property: whatever text the readers get, they fail only with PdrError, or return clean data."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdr.errors import PdrError
from pdr.formats import FORMAT_NAMES, read_recording
from pdr.samples import Recording

DATA = Path(__file__).resolve().parents[1] / "data" / "formats"
#: format -> (fixture file or folder, the file in it that gets mutated)
CASES = {
    "msft-txt": (DATA / "msft" / "tiny_path.txt", None),
    "oxford-csv": (DATA / "oxford" / "Pixel_Test_Hard_FrontPocket_1", "accelerometer.csv"),
    "mobgap-csv": (DATA / "mobgap" / "HA_999_TimeMeasure1_Test5_Trial1_lowerback_imu.csv",
                   None),
    "tyrex-dir": (DATA / "tyrex" / "Test_Nexus5_Dist_BackPocket", "accelerometer.txt"),
    "pdr-csv": (DATA / "pdr" / "walk.csv", None),
    "inemo-log": (DATA.parent / "inemo" / "iNemo_02092014_061806.tsv", None),
    "phyphox": (DATA / "phyphox" / "Walk_FrontPocket_2024-05-01", "Accelerometer.csv"),
    "sensor-logger": (DATA / "sensorlogger" / "Corridor_BackPocket-2024-05-01_10-00-00",
                      "TotalAcceleration.csv"),
}
#: The files of a folder format that get mutated, one at a time.
MEMBERS = {
    "tyrex-dir": ("accelerometer.txt", "gyroscope.txt", "magnetometer-calibrated.txt",
                  "timeAlignment.txt", "record.properties"),
    "phyphox": ("Accelerometer.csv", "Gyroscope.csv", "Magnetometer.csv", "meta/device.csv"),
    "sensor-logger": ("TotalAcceleration.csv", "Gyroscope.csv", "Magnetometer.csv",
                      "Metadata.csv"),
}
SETTINGS = settings(max_examples=100, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
PIECES = st.text(alphabet=st.sampled_from(list("0123456789.,-+e \t\n#:nafiTYPE_xé\r")),
                 max_size=8) | st.text(max_size=4)


@st.composite
def _mutated_text(draw: st.DrawFn, text: str) -> str:
    """``text`` after a few random edits: inserts, deletions, repeated or cut lines."""
    for _ in range(draw(st.integers(1, 5))):
        pos = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(("insert", "delete", "repeat", "cut", "replace")))
        if op == "insert":
            text = text[:pos] + draw(PIECES) + text[pos:]
        elif op == "delete":
            text = text[:pos] + text[pos + draw(st.integers(1, 20)):]
        elif op == "repeat":
            lines = text.split("\n")
            i = pos % len(lines)
            lines[i:i] = [lines[i]] * draw(st.integers(1, 3))
            text = "\n".join(lines)
        elif op == "cut":
            text = text[:pos]
        else:
            text = text[:pos] + draw(PIECES) + text[pos + draw(st.integers(1, 6)):]
    return text


@st.composite
def _case(draw: st.DrawFn) -> tuple[str, str | None, str]:
    name = draw(st.sampled_from(sorted(CASES)))
    source, member = CASES[name]
    if name in MEMBERS:
        member = draw(st.sampled_from(MEMBERS[name]))
    file = source / member if member else source
    return name, member, draw(_mutated_text(file.read_text(encoding="utf-8")))


def _check_clean(rec: Recording) -> None:
    """A recording that was read satisfies the promises of formats.validate."""
    assert len(rec) >= 2 and np.all(np.diff(rec.t) > 0)
    for arr in (rec.t, rec.acc, rec.gyro, rec.mag):
        assert arr is None or np.isfinite(arr).all()
    assert 5.0 <= rec.sample_rate_hz <= 2000.0


def _read_all_ways(target: Path, name: str | None) -> None:
    for fmt in ("auto", *((name,) if name else FORMAT_NAMES)):
        try:
            rec = read_recording(target, fmt)
        except PdrError as exc:
            assert str(exc) and "\n" not in str(exc).strip()
        else:
            _check_clean(rec)


@SETTINGS
@given(_case())
def test_mutated_fixtures_raise_only_pdr_errors(case: tuple[str, str | None, str]) -> None:
    name, member, text = case
    source, _ = CASES[name]
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / source.name
        if member is None:
            target.write_text(text, encoding="utf-8")
        else:
            shutil.copytree(source, target)
            (target / member).write_text(text, encoding="utf-8")
        _read_all_ways(target, name)


@SETTINGS
@given(st.binary(max_size=600) | st.text(max_size=300).map(lambda s: s.encode("utf-8")))
def test_random_bytes_raise_only_pdr_errors(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "random.txt"
        target.write_bytes(data)
        _read_all_ways(target, None)
