"""The shared checks and repairs of formats.validate, through a reader and directly."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from pdr.errors import FormatError
from pdr.formats import clean_samples, read_recording
from pdr.formats.validate import clean_stream
from pdr.samples import Recording

HEADER = "t_s,acc_x,acc_y,acc_z"


def _times(n: int, rate: float = 50.0) -> list[float]:
    return [i / rate for i in range(n)]


def _write(tmp_path: Path, times: Sequence[object], acc: Sequence[object] | None = None,
           header: str = HEADER) -> Path:
    """A pdr-csv file, one row per time stamp; data row i is on line i + 2."""
    acc = acc if acc is not None else ["0.1,0.2,9.81"] * len(times)
    path = tmp_path / "rec.csv"
    rows = [f"{t},{a}" for t, a in zip(times, acc, strict=True)]
    path.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


def _read(path: Path) -> Recording:
    return read_recording(path, "pdr-csv")


def _notes(rec: Recording) -> str:
    return " ".join(rec.notes)


# --- too few samples --------------------------------------------------------------------

def test_header_only(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="no samples with valid values; need at least 2"):
        _read(_write(tmp_path, []))


def test_one_sample(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="only 1 sample"):
        _read(_write(tmp_path, [0.0]))


# --- NaN / inf --------------------------------------------------------------------------

def test_nan_and_inf_rows_dropped(tmp_path: Path) -> None:
    times: list[object] = list(_times(100))
    acc: list[object] = ["0.1,0.2,9.81"] * 100
    acc[10] = "nan,0.2,9.81"
    acc[20] = "0.1,inf,9.81"
    times[30] = "NaN"
    rec = _read(_write(tmp_path, times, acc))
    assert len(rec) == 97
    assert "Dropped 3 of 100 samples holding NaN or infinite values (first at line 12)" \
        in _notes(rec)
    assert np.isfinite(rec.acc).all()


def test_mostly_nan_is_an_error(tmp_path: Path) -> None:
    acc = ["nan,0,9.8"] * 6 + ["0,0,9.8"] * 4
    with pytest.raises(FormatError, match=r"line 2: 6 of 10 rows hold NaN or infinite values"):
        _read(_write(tmp_path, _times(10), acc))


@pytest.mark.parametrize(("column", "value"), [("acc_x", "1e20"), ("gyro_z", "1e300"),
                                              ("mag_y", "-1e9")])
def test_values_no_sensor_measures_are_dropped_like_nan(tmp_path: Path, column: str,
                                                        value: str) -> None:
    """One finite but absurd sample (a corrupt field) was kept: on the gyro it made the
    heading NaN and the analysis crash, on the accelerometer it wrecked every step after it."""
    header = "t_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,mag_x,mag_y,mag_z"
    rows = [{"acc_x": "0.1", "acc_y": "0.2", "acc_z": "9.81", "gyro_x": "0", "gyro_y": "0",
             "gyro_z": "0.1", "mag_x": "20", "mag_y": "0", "mag_z": "-40"} for _ in range(100)]
    rows[10][column] = value
    acc = [",".join(row[name] for name in header.split(",")[1:]) for row in rows]
    rec = _read(_write(tmp_path, _times(100), acc, header=header))
    assert len(rec) == 99
    assert "Dropped 1 of 100 samples holding values no sensor measures" in _notes(rec)
    assert "(first at line 12)" in _notes(rec)


def test_mostly_values_no_sensor_measures_is_an_error(tmp_path: Path) -> None:
    acc = ["1e7,0,9.8"] * 6 + ["0,0,9.8"] * 4
    with pytest.raises(FormatError, match=r"line 2: 6 of 10 rows hold values no sensor"):
        _read(_write(tmp_path, _times(10), acc))


# --- time order -------------------------------------------------------------------------

def test_few_backward_steps_are_sorted(tmp_path: Path) -> None:
    times = _times(200)
    times[50], times[51] = times[51], times[50]
    acc = [f"{i},0,9.8" for i in range(200)]
    rec = _read(_write(tmp_path, times, acc))
    assert np.all(np.diff(rec.t) > 0)
    assert rec.acc[50, 0] == 51 and rec.acc[51, 0] == 50  # each value kept with its time
    assert "Sorted the samples by time: 1 time stamps went backwards" in _notes(rec)
    assert "(first at line 53)" in _notes(rec)


def test_many_backward_steps_are_an_error(tmp_path: Path) -> None:
    times = _times(200)
    for i in range(10, 200, 10):
        times[i - 1], times[i] = times[i], times[i - 1]
    with pytest.raises(FormatError, match=r"line 12: time stamps go backwards .*19 of 199 "
                                          r"steps go back"):
        _read(_write(tmp_path, times))


def test_large_backward_jump_is_an_error(tmp_path: Path) -> None:
    times = _times(200)
    times[150:] = [t - 2.5 for t in times[150:]]  # the clock restarted 2.5 s earlier
    with pytest.raises(FormatError, match=r"line 152: time stamps go backwards .*by up to 2.48 s"):
        _read(_write(tmp_path, times))


def test_repeated_time_stamps_keep_first(tmp_path: Path) -> None:
    times = _times(100)
    times[11] = times[10]
    times[31] = times[30]
    acc = [f"{i},0,9.8" for i in range(100)]
    rec = _read(_write(tmp_path, times, acc))
    assert len(rec) == 98
    assert 10 in rec.acc[:, 0] and 11 not in rec.acc[:, 0]
    assert "Dropped 2 samples whose time stamp repeated the one before (kept the first; " \
        "first at line 13)" in _notes(rec)


# --- gaps -------------------------------------------------------------------------------

def test_gap_is_kept_and_noted(tmp_path: Path) -> None:
    times = [t if t < 1.0 else t + 2.0 for t in _times(100)]
    rec = _read(_write(tmp_path, times))
    assert len(rec) == 100
    assert "Kept 1 gap longer than 0.2 s in the time stamps: 2.02 s after 0.980 s " \
           "(line 52)." in _notes(rec)


def test_many_gaps_listed_up_to_five(tmp_path: Path) -> None:
    times = [i / 50 + 1.5 * (i // 20) for i in range(160)]  # a 1.5 s gap every 20 samples
    notes = _notes(_read(_write(tmp_path, times)))
    assert "Kept 7 gaps" in notes and ", and 2 more." in notes


def test_a_sensor_that_never_changes_is_noted(tmp_path: Path) -> None:
    """A logger that fills in a sensor it lacks writes one value throughout (an emulated
    board playing an accelerometer-only walk sends zeros): the rate detector then flags
    almost every step, with nothing saying why."""
    times = _times(600)  # 12 s
    header = HEADER + ",gyro_x,gyro_y,gyro_z"
    acc = [f"0.1,{0.01 * (i % 7)},9.81,0,0,0" for i in range(600)]
    notes = _notes(_read(_write(tmp_path, times, acc, header)))
    assert "The gyroscope reads (0, 0, 0) in every sample: it is stuck" in notes
    assert "accelerometer reads" not in notes
    short = _notes(_read(_write(tmp_path, times[:400], acc[:400], header)))  # 8 s
    assert "stuck" not in short


def test_no_notes_for_clean_data(tmp_path: Path) -> None:
    rec = _read(_write(tmp_path, _times(100)))
    assert len(rec.notes) == 1  # only the reader's own time-base note


# --- rates ------------------------------------------------------------------------------

def test_rate_too_low_suggests_milliseconds(tmp_path: Path) -> None:
    times = [20 * i for i in range(50)]
    with pytest.raises(FormatError, match=r"median sample rate 0.05 Hz .* below 5 Hz; are the "
                                          r"time stamps in milliseconds"):
        _read(_write(tmp_path, times))


def test_rate_too_high(tmp_path: Path) -> None:
    times = [i * 1e-4 for i in range(50)]
    with pytest.raises(FormatError, match=r"median sample rate 1e\+04 Hz .* above 2000 Hz"):
        _read(_write(tmp_path, times))


@pytest.mark.parametrize("rate", [5.0, 2000.0])
@pytest.mark.parametrize("t0", [0.0, 1.7e9])
def test_the_rate_bounds_themselves_are_accepted(tmp_path: Path, rate: float,
                                                 t0: float) -> None:
    """A 2000 Hz grid's median step is a hair under 0.5 ms in floating point: it was refused
    as "median sample rate 2e+03 Hz (step 0.0005 s) is above 2000 Hz"."""
    times = (t0 + np.arange(200) / rate).tolist()
    rec = _read(_write(tmp_path, [repr(t) for t in times]))
    assert rec.sample_rate_hz == pytest.approx(rate, rel=1e-3)


# --- magnitudes -------------------------------------------------------------------------

def test_acc_in_milli_g_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match=r"median \|acc\| is 1e\+03 m/s², over 50 g"):
        _read(_write(tmp_path, _times(20), ["0,0,1000"] * 20))


def test_acc_in_g_gets_a_note(tmp_path: Path) -> None:
    rec = _read(_write(tmp_path, _times(20), ["0,0,1"] * 20))
    assert "Median |acc| is only 1 m/s²" in _notes(rec)


def test_gyro_in_degrees_is_an_error(tmp_path: Path) -> None:
    header = HEADER + ",gyro_x,gyro_y,gyro_z"
    with pytest.raises(FormatError, match="probably in degrees per second"):
        _read(_write(tmp_path, _times(20), ["0,0,9.8,90,0,45"] * 20, header))


def test_mag_in_nanotesla_is_an_error(tmp_path: Path) -> None:
    header = HEADER + ",mag_x,mag_y,mag_z"
    with pytest.raises(FormatError, match=r"median \|mag\| is 4e\+04 µT"):
        _read(_write(tmp_path, _times(20), ["0,0,9.8,0,0,40000"] * 20, header))


# --- direct use -------------------------------------------------------------------------

def test_clean_samples_without_lines_names_the_index() -> None:
    t = np.array([0.0, 0.02, 0.01, 0.03, 0.04])
    acc = np.tile([0.0, 0.0, 9.8], (5, 1))
    with pytest.raises(FormatError, match=r"src: time stamps go backwards .*\(at sample 2\)"):
        clean_samples(t, acc, None, None, path="src")


def test_clean_samples_returns_tuple() -> None:
    t = np.arange(10) / 50
    acc = np.tile([0.0, 0.0, 9.8], (10, 1))
    t_out, acc_out, gyro, mag, notes = clean_samples(t, acc, acc.copy(), None, path="src")
    np.testing.assert_array_equal(acc_out, acc)
    np.testing.assert_array_equal(t_out, t)
    assert gyro is not None and mag is None and notes == ()


def test_clean_stream_prefixes_its_notes() -> None:
    t = np.array([0.0, 0.02, 0.02, 0.04])
    values = np.arange(12.0).reshape(4, 3)
    ts, vs, notes = clean_stream("gyroscope", t, values, path="g.txt")
    np.testing.assert_array_equal(ts, [0.0, 0.02, 0.04])
    np.testing.assert_array_equal(vs[1], [3.0, 4.0, 5.0])
    assert notes[0].startswith("gyroscope: Dropped 1 sample whose time stamp repeated")
