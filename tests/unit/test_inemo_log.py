"""iNEMO Suite GUI logs (formats §2): the tolerant reader, the writers, round trips, fuzzing.

Fixtures in tests/data/inemo (made by hand from a short synthetic walk in board units):

* ``iNemo_02092014_061806.tsv`` named as the GUI names its files: one header line
  ``Time (ms),Acc_X (mg),...,Press (0.1mbar),Temp (0.1C)``, commas, 50 Hz, 3 s;
* ``headerless_cut.txt`` no header, tabs, 10 columns, the last line cut mid-write;
* ``semicolon_reordered.csv`` a title and a ``%`` line, semicolons with decimal commas,
  columns in another order with units g, s, rad/s, a counter and an unknown column.
"""

from __future__ import annotations

import itertools
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdr import cli
from pdr.errors import FormatError, PdrError
from pdr.formats import detect_format, read_recording
from pdr.formats.inemo_log import write_inemo_log
from pdr.inemo.errors import DeviceError
from pdr.inemo.logcolumns import Column, map_header_field
from pdr.inemo.recorder import RETRY_S, WRITE_SCALES, InemoLogWriter, log_file_name
from pdr.samples import STANDARD_GRAVITY, Recording
from pdr.sources.base import SampleBatch
from pdr.synthetic import walk

DATA = Path(__file__).resolve().parents[1] / "data" / "inemo"
GUI = DATA / "iNemo_02092014_061806.tsv"
HEADERLESS = DATA / "headerless_cut.txt"
SEMICOLON = DATA / "semicolon_reordered.csv"
FUZZ = settings(max_examples=120, deadline=None, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])


def board_units(rec: Recording) -> Recording:
    """``rec`` rounded to whole board units, as a calibrated board sends it."""
    def q(role: str, arr: np.ndarray | None) -> np.ndarray | None:
        scale = WRITE_SCALES[role]
        return None if arr is None else scale.to_si(np.rint(scale.from_si(arr)))

    return Recording(t=np.round(rec.t, 3), acc=q("acc", rec.acc), gyro=q("gyro", rec.gyro),
                     mag=q("mag", rec.mag), meta={"mounting": "inemo-waist"})


def test_fixtures_are_detected() -> None:
    for path in (GUI, HEADERLESS, SEMICOLON):
        assert detect_format(path) == "inemo-log"


def test_gui_log_with_header() -> None:
    rec = read_recording(GUI)
    assert rec.format == "inemo-log" and len(rec) == 150
    assert rec.sample_rate_hz == pytest.approx(50.0)
    np.testing.assert_allclose(rec.acc[0], np.array([42, -32, 1045]) * STANDARD_GRAVITY / 1000)
    np.testing.assert_allclose(rec.gyro[0], np.radians([0, 0, -20]))
    np.testing.assert_allclose(rec.mag[0], np.array([170, 2, -481]) * 0.1)  # mGauss -> µT
    assert rec.t[0] == 0.0 and rec.t[1] == pytest.approx(0.02)
    assert rec.meta["mounting"] == "inemo-waist" and rec.meta["placement"] == "waist"
    assert rec.meta["units"]["acc"] == "mg" and rec.meta["units"]["pressure"] == "0.1 mbar"
    assert rec.meta["pressure_pa_median"] == pytest.approx(101330.0)
    assert rec.meta["temperature_c_median"] == pytest.approx(25.1)
    assert rec.meta["unmapped_columns"] == []
    assert rec.meta["columns"]["Gyro_Y (dps)"] == "gyro_y"
    assert any("not kept per sample" in n for n in rec.notes)
    assert rec.meta["assumptions"] == [n for n in rec.notes if n in rec.meta["assumptions"]]


def test_headerless_tabs_and_cut_last_line() -> None:
    rec = read_recording(HEADERLESS)
    assert len(rec) == 40 and rec.mag is not None and rec.meta["header"] is False
    assert any("No header line" in n for n in rec.notes)
    assert any("Dropped the last line (41)" in n for n in rec.notes)
    assert any("acc: no unit in the file; taken as mg" in n for n in rec.notes)
    np.testing.assert_array_equal(rec.acc, read_recording(GUI).acc[:40])


def test_semicolons_decimal_commas_reordered_columns_and_units() -> None:
    rec = read_recording(SEMICOLON)
    gui = read_recording(GUI)
    assert len(rec) == 30 and rec.mag is None
    np.testing.assert_allclose(rec.acc, gui.acc[:30], atol=1e-4 * STANDARD_GRAVITY)
    np.testing.assert_allclose(rec.gyro, gui.gyro[:30], atol=1e-5)
    np.testing.assert_allclose(rec.t, gui.t[:30], atol=1e-9)
    assert rec.meta["units"] == {"acc": "g", "gyro": "rad/s", "time": "s"}
    assert rec.meta["unmapped_columns"] == ["Status (name not recognised)"]
    assert rec.meta["lost_frames"] == 0
    assert any("decimal commas" in n for n in rec.notes)
    assert any("Skipped 2 header or comment lines" in n for n in rec.notes)


@pytest.mark.parametrize(("field", "column"), [
    ("Time[ms]", Column("time", unit="ms")), ("AccX[mg]", Column("acc", "x", "mg")),
    ("acc_y_g", Column("acc", "y", "g")), ("Accelerometer Z (m/s^2)", Column("acc", "z", "ms^2")),
    ("gx", Column("gyro", "x")), ("Gyro Yaw (dps)", Column("gyro", "z", "dps")),
    ("MagY [uT]", Column("mag", "y", "ut")), ("mag_z_mGauss", Column("mag", "z", "mgauss")),
    ("Pressure", Column("pressure")), ("Temp (0.1 °C)", Column("temperature", unit="0.1c")),
    ("t_s", Column("time", unit="s")), ("SampleTimeStamp", Column("time")),
    ("Counter", Column("counter")), ("AccX [V]", Column("acc", "x", "?v")),
])
def test_header_names(field: str, column: Column) -> None:
    assert map_header_field(field) == column


@pytest.mark.parametrize("field", ["GyroX[°/s]", "Gyro Z (° / s)", "gyro_y °/s"])
def test_degrees_per_second_written_with_the_degree_sign(field: str) -> None:
    """'°/s' lost its '°' and became the time unit 's': 'unknown unit' for a gyro column."""
    column = map_header_field(field)
    assert column is not None and column.role == "gyro" and column.unit == "dps"


@pytest.mark.parametrize("field", ["Status", "", "x", "Yaw", "AHRS q0", "index2"])
def test_header_names_that_map_to_nothing(field: str) -> None:
    assert map_header_field(field) is None


def test_unlabelled_units_are_inferred_from_magnitudes(tmp_path: Path) -> None:
    rec = walk(duration_s=3.0).recording
    lines = ["t,ax,ay,az,mx,my,mz"] + [
        f"{t:.3f},{a[0]:.5f},{a[1]:.5f},{a[2]:.5f},{m[0]:.4f},{m[1]:.4f},{m[2]:.4f}"
        for t, a, m in zip(rec.t, rec.acc, rec.mag, strict=True)]
    path = tmp_path / "si.csv"
    path.write_text("\n".join(lines) + "\n")
    back = read_recording(path)
    np.testing.assert_allclose(back.acc, rec.acc, atol=1e-5)
    np.testing.assert_allclose(back.mag, rec.mag, atol=1e-4)
    np.testing.assert_allclose(back.t, rec.t, atol=1e-9)
    assert back.meta["units"] == {"acc": "m/s²", "mag": "µT", "time": "s"}
    assert any("fits m/s², not the default mg" in n for n in back.notes)
    assert any("under 1 ms: read as seconds" in n for n in back.notes)


def test_repeated_header_and_comments_among_rows(tmp_path: Path) -> None:
    text = GUI.read_text().splitlines()
    path = tmp_path / "paused.tsv"
    path.write_text("\n".join([*text[:50], "# paused", text[0], *text[50:]]) + "\n")
    rec = read_recording(path)
    assert len(rec) == 150 and any("1 repeated header lines" in n for n in rec.notes)


@pytest.mark.parametrize(("text", "message"), [
    ("Time,AccX[V],AccY,AccZ\n0,1,2,3\n20,1,2,3\n", "unknown unit 'v' for acc"),
    ("Time,GyroX,GyroY,GyroZ\n0,1,2,3\n20,1,2,3\n", "no accelerometer columns"),
    ("Time,AccX,AccY,AccZ\n0,1,2,3\n20,1,2\n40,1,2,3\n", "line 3: expected 4 fields"),
    ("Time,AccX,AccY,AccZ\n0,1,2,3\n", "only 1 data rows"),
    ("Time,AccX,AccY,AccZ\n0,1,2,3\n20,1,x,3\n40,1,2,3\n", "not a number"),
    ("Time,AccX,AccY[mg],AccZ[g]\n0,1,2,3\n20,1,2,3\n", "different units"),
    ("hello\nworld\n", "no numeric rows"),
])
def test_bad_logs_are_clear_format_errors(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.tsv"
    path.write_text(text)
    with pytest.raises(FormatError, match=message):
        read_recording(path, "inemo-log")


def test_write_then_read_gives_the_same_samples(tmp_path: Path) -> None:
    rec = board_units(walk(duration_s=10.0, rate_hz=100.0, turn_rate_dps=5.0,
                           noise=0.3).recording)
    path = tmp_path / "walk.tsv"
    write_inemo_log(rec, path)
    assert path.read_text().splitlines()[0] == ("Time[ms],AccX[mg],AccY[mg],AccZ[mg],"
                                                "GyroX[dps],GyroY[dps],GyroZ[dps],MagX[mGauss],"
                                                "MagY[mGauss],MagZ[mGauss]")
    back = read_recording(path)
    assert back.format == "inemo-log"
    np.testing.assert_array_equal(back.acc, rec.acc)  # whole board units: bit-identical
    np.testing.assert_array_equal(back.gyro, rec.gyro)
    np.testing.assert_array_equal(back.mag, rec.mag)
    np.testing.assert_allclose(back.t, rec.t, rtol=0, atol=1e-12)


def test_write_then_read_arbitrary_floats_and_missing_sensors(tmp_path: Path) -> None:
    rec = walk(duration_s=5.0, noise=0.5).recording
    only_acc = Recording(t=rec.t + 1.6e9, acc=rec.acc)  # absolute (unix) seconds
    path = tmp_path / "acc.tsv"
    write_inemo_log(only_acc, path)
    back = read_recording(path)
    assert back.gyro is None and back.mag is None
    np.testing.assert_allclose(back.acc, rec.acc, rtol=1e-11)
    np.testing.assert_allclose(back.t, only_acc.t, rtol=0, atol=1e-6)


def test_write_errors_are_format_errors(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="cannot write the file"):
        write_inemo_log(walk(duration_s=1.0).recording, tmp_path / "no" / "such" / "dir.tsv")


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def batch_of(rec: Recording, start: int, stop: int) -> SampleBatch:
    n = stop - start
    return SampleBatch(t=rec.t[start:stop], acc=rec.acc[start:stop],
                       gyro=None if rec.gyro is None else rec.gyro[start:stop],
                       mag=None if rec.mag is None else rec.mag[start:stop],
                       channels={"pressure_pa": np.full(n, 101320.0),
                                 "temperature_c": np.full(n, 25.0)}, index=start)


def test_live_writer_flushes_every_interval_and_appends(tmp_path: Path) -> None:
    rec = board_units(walk(duration_s=4.0, rate_hz=50.0).recording)
    clock = Clock()
    path = tmp_path / "live.tsv"
    writer = InemoLogWriter(path, flush_interval_s=0.5, clock=clock)
    assert path.read_text().count("\n") == 1  # the header is written at once
    for start in range(0, 100, 5):  # 2 s of samples, 0.1 s per batch
        writer.append(batch_of(rec, start, start + 5))
        on_disk = path.read_text().count("\n") - 1
        assert start + 5 - on_disk <= 25  # at most 0.5 s waits in memory
        clock.now += 0.1
    writer.close()
    writer.close()  # idempotent
    appended = InemoLogWriter(path, clock=clock)  # reopening appends, no second header
    appended.append(batch_of(rec, 100, 200))
    appended.close()
    back = read_recording(path)
    np.testing.assert_array_equal(back.acc, rec.acc)
    assert back.meta["pressure_pa_median"] == pytest.approx(101320.0)
    with pytest.raises(DeviceError, match="is closed"):
        appended.append(batch_of(rec, 0, 5))


def test_a_crash_loses_at_most_the_pending_lines_and_never_cuts_one(tmp_path: Path) -> None:
    rec = board_units(walk(duration_s=2.0, rate_hz=50.0).recording)
    clock = Clock()
    path = tmp_path / "crash.tsv"
    writer = InemoLogWriter(path, flush_interval_s=1.0, clock=clock)
    for start in range(0, 100, 10):
        writer.append(batch_of(rec, start, start + 10))
        clock.now += 0.2
    os.close(writer._fd)  # the process dies: nothing more is written
    text = path.read_text()
    assert text.endswith("\n")
    back = read_recording(path)
    assert 100 - len(back) <= 50  # at most the last second (50 samples at 50 Hz)
    np.testing.assert_array_equal(back.acc, rec.acc[:len(back)])


def filling_disk(monkeypatch: pytest.MonkeyPatch, writer: InemoLogWriter,
                 state: str) -> list[str]:
    """``os.write`` on the writer's log as a disk in ``state``: "room"; "filling", which takes
    17 bytes of the next write and then is "full"; "full" (ENOSPC). Returns the state, to
    change."""
    import errno

    real_write, disk = os.write, [state]

    def write(fd: int, data: Any) -> int:
        if fd != writer._fd or disk[0] == "room":
            return real_write(fd, data)
        if disk[0] == "filling":  # it fills up half-way through a line
            disk[0] = "full"
            return real_write(fd, bytes(data[:17]))
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "write", write)
    return disk


def test_a_full_disk_loses_nothing_the_rows_wait_and_go_out_when_there_is_room(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:

    rec = board_units(walk(duration_s=4.0, rate_hz=50.0).recording)
    clock = Clock()
    path = tmp_path / "full.tsv"
    writer = InemoLogWriter(path, flush_interval_s=0.1, clock=clock)
    disk = filling_disk(monkeypatch, writer, "room")
    writer.append(batch_of(rec, 0, 50))
    clock.now += 0.2
    disk[0] = "filling"
    writer.append(batch_of(rec, 50, 100))  # 17 bytes of it go out, then the disk is full
    assert writer.error is not None and "No space left" in writer.error
    assert str(tmp_path) not in writer.error  # the log's name, not the server's folders
    assert path.read_text().endswith("\n")  # the line it took part of is cut back off
    for start in range(100, 200, 10):
        clock.now += 0.2
        writer.append(batch_of(rec, start, start + 10))
        assert writer.error is not None
    disk[0] = "room"  # room again: the next retry writes everything, in order
    clock.now += 0.2
    writer.tick()
    assert writer.error is not None  # retries wait RETRY_S, not every flush
    clock.now += RETRY_S
    writer.tick()
    assert writer.error is None and writer.rows_dropped == 0
    writer.close()
    back = read_recording(path)
    np.testing.assert_array_equal(back.acc, rec.acc[:200])


def test_a_cut_line_that_cannot_be_cut_back_is_finished_not_written_twice(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import errno

    rec = board_units(walk(duration_s=2.0, rate_hz=50.0).recording)
    clock = Clock()
    path = tmp_path / "cut.tsv"
    writer = InemoLogWriter(path, flush_interval_s=0.1, clock=clock)
    disk = filling_disk(monkeypatch, writer, "filling")

    def no_truncate(fd: int, size: int) -> None:
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(os, "ftruncate", no_truncate)
    writer.append(batch_of(rec, 0, 50))
    clock.now += 0.2
    writer.tick()
    assert writer.error is not None
    disk[0] = "room"
    clock.now += RETRY_S
    writer.tick()
    writer.close()
    back = read_recording(path)
    np.testing.assert_array_equal(back.acc, rec.acc[:50])


def test_a_partial_last_line_is_tolerated(tmp_path: Path) -> None:
    rec = board_units(walk(duration_s=2.0, rate_hz=50.0).recording)
    path = tmp_path / "cut.tsv"
    write_inemo_log(rec, path)
    data = path.read_bytes()
    for cut in (1, 5, 17):
        path.write_bytes(data[:-cut])
        back = read_recording(path)
        assert len(back) in (len(rec), len(rec) - 1)
        np.testing.assert_array_equal(back.acc, rec.acc[:len(back)])


def test_writer_create_names_files_like_the_gui(tmp_path: Path) -> None:
    from datetime import datetime

    when = datetime(2014, 9, 2, 6, 18, 6)
    assert log_file_name(when) == "iNemo_02092014_061806.tsv"
    first = InemoLogWriter.create(tmp_path / "recordings", when=when)
    second = InemoLogWriter.create(tmp_path / "recordings", when=when)
    assert first.path.name == "iNemo_02092014_061806.tsv"
    assert second.path.name == "iNemo_02092014_061806_2.tsv"
    first.close()
    second.close()
    with pytest.raises(DeviceError, match="accelerometer first"):
        InemoLogWriter(tmp_path / "x.tsv", ("gyro",))


def test_pdr_analyze_reads_a_gui_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rec = board_units(walk(duration_s=30.0, rate_hz=50.0, turn_rate_dps=3.0,
                           noise=0.2).recording)
    path = tmp_path / "iNemo_01012011_120000.tsv"
    write_inemo_log(rec, path)
    assert cli.main(["analyze", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["recording"]["format"] == "inemo-log"
    assert out["summary"]["steps"] > 40


# --- fuzzing: only FormatError escapes --------------------------------------------------

PIECES = st.text(alphabet=st.sampled_from(list("0123456789.,;-+e \t\n#%[]()xyzAcGymgTs")),
                 max_size=8) | st.text(max_size=4)
SOURCES = [GUI.read_text(), HEADERLESS.read_text(), SEMICOLON.read_text()]


@st.composite
def mutated(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from(SOURCES))
    for _ in range(draw(st.integers(1, 6))):
        pos = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(("insert", "delete", "replace", "cut", "repeat")))
        if op == "insert":
            text = text[:pos] + draw(PIECES) + text[pos:]
        elif op == "delete":
            text = text[:pos] + text[pos + draw(st.integers(1, 40)):]
        elif op == "replace":
            text = text[:pos] + draw(PIECES) + text[pos + draw(st.integers(1, 6)):]
        elif op == "cut":
            text = text[:pos]
        else:
            lines = text.split("\n")
            i = pos % len(lines)
            lines[i:i] = [lines[i]] * draw(st.integers(1, 3))
            text = "\n".join(lines)
    return text


def read_or_pdr_error(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "log.tsv"
        path.write_bytes(data)
        for fmt in ("inemo-log", "auto"):
            try:
                rec = read_recording(path, fmt)
            except PdrError as exc:
                assert str(exc) and "\n" not in str(exc).strip()
            else:
                assert len(rec) >= 2 and np.all(np.diff(rec.t) > 0)
                assert np.isfinite(rec.acc).all()


@FUZZ
@given(mutated())
def test_mutated_logs_raise_only_pdr_errors(text: str) -> None:
    read_or_pdr_error(text.encode("utf-8"))


@FUZZ
@given(st.binary(max_size=800) | st.text(max_size=400).map(lambda s: s.encode("utf-8")))
def test_random_bytes_raise_only_pdr_errors(data: bytes) -> None:
    read_or_pdr_error(data)


def test_trailing_separators_are_tolerated(tmp_path: Path) -> None:
    lines = GUI.read_text().splitlines()
    path = tmp_path / "trailing.csv"
    path.write_text("\n".join(line + "," for line in lines) + "\n")
    rec = read_recording(path)
    np.testing.assert_array_equal(rec.acc, read_recording(GUI).acc)
    assert rec.meta["unmapped_columns"] == []


def rows_one_by_one(batch: SampleBatch) -> str:
    """The rows as the writer formatted them before it held them for the flush: one ``%``
    per row (the bytes the log must keep)."""
    table = [batch.t / 1e-3, WRITE_SCALES["acc"].from_si(batch.acc),
             WRITE_SCALES["gyro"].from_si(batch.gyro), WRITE_SCALES["mag"].from_si(batch.mag),
             WRITE_SCALES["pressure"].from_si(batch.channels["pressure_pa"]),
             WRITE_SCALES["temperature"].from_si(batch.channels["temperature_c"])]
    rows = np.hstack([np.asarray(block).reshape(len(batch), -1) for block in table])
    fmt = ",".join(["%.15g"] + ["%.12g"] * 11) + "\n"
    return "".join(fmt % tuple(row) for row in rows.tolist())


def odd_batch(n: int, seed: int = 3) -> SampleBatch:
    """Samples that are not whole board units: long decimals, tiny, huge, negative, NaN."""
    rng = np.random.default_rng(seed)
    values = rng.normal(0.0, 50.0, (n, 11)) * 10.0 ** rng.integers(-12, 12, (n, 11))
    values[::17, 3] = np.nan
    values[::23, 5] = -np.inf
    values[::7] = np.round(values[::7])
    return SampleBatch(t=np.cumsum(rng.uniform(0.001, 0.03, n)) + 1.6e9, acc=values[:, 0:3],
                       gyro=values[:, 3:6], mag=values[:, 6:9],
                       channels={"pressure_pa": values[:, 9], "temperature_c": values[:, 10]})


def cut(batch: SampleBatch, start: int, stop: int) -> SampleBatch:
    return SampleBatch(t=batch.t[start:stop], acc=batch.acc[start:stop],
                       gyro=None if batch.gyro is None else batch.gyro[start:stop],
                       mag=None if batch.mag is None else batch.mag[start:stop],
                       channels={k: v[start:stop] for k, v in batch.channels.items()})


def test_small_batches_write_the_same_bytes_as_one_big_batch(tmp_path: Path) -> None:
    whole = odd_batch(500)
    clock = Clock()
    one = InemoLogWriter(tmp_path / "one.tsv", clock=clock)
    one.append(whole)
    one.close()
    small = InemoLogWriter(tmp_path / "small.tsv", flush_interval_s=0.5, clock=clock)
    start, sizes = 0, [1, 2, 0, 2, 1, 1, 3]
    for i in itertools.count():
        if start >= len(whole):
            break
        stop = min(start + sizes[i % len(sizes)], len(whole))
        small.append(cut(whole, start, stop))
        start = stop
        clock.now += 0.02
    small.close()
    expected = (tmp_path / "one.tsv").read_bytes()
    assert (tmp_path / "small.tsv").read_bytes() == expected
    header = expected[:expected.index(b"\n") + 1]
    assert expected == header + rows_one_by_one(whole).encode("ascii")
    assert small.samples_written == 500


def test_what_was_appended_is_written_even_if_the_batch_changes_after(tmp_path: Path) -> None:
    batch = odd_batch(2)
    expected = rows_one_by_one(batch)
    writer = InemoLogWriter(tmp_path / "copy.tsv", clock=Clock())
    writer.append(batch)
    batch.acc[:] = 0.0  # a consumer reuses the arrays before the flush
    batch.t[:] = 0.0
    writer.close()
    assert (tmp_path / "copy.tsv").read_text().split("\n", 1)[1] == expected


def test_a_full_queue_drops_exactly_the_batches_beyond_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from pdr.inemo import recorder

    monkeypatch.setattr(recorder, "MAX_QUEUED_BYTES", 3000)
    whole = odd_batch(300)
    batches = [cut(whole, i, min(i + 1 + i % 2, 300)) for i in range(0, 300, 1)][::2]
    clock = Clock()
    writer = InemoLogWriter(tmp_path / "queue.tsv", flush_interval_s=0.1, clock=clock)
    disk = filling_disk(monkeypatch, writer, "full")
    queued, kept, dropped = 0, [], 0  # the rule: a batch arriving at a full queue is dropped
    for batch in batches:
        writer.append(batch)
        clock.now += 0.02
        if queued >= 3000:
            dropped += len(batch)
        else:
            rows = rows_one_by_one(batch)
            queued += len(rows)
            kept.append(rows)
    assert writer.error is not None
    assert writer.rows_dropped == dropped > 0
    assert writer.samples_written == sum(len(b) for b in batches) - dropped
    disk[0] = "room"
    with pytest.raises(DeviceError, match=f"{dropped} rows"):
        writer.close()
    assert (tmp_path / "queue.tsv").read_text().split("\n", 1)[1] == "".join(kept)


def test_a_log_cut_before_its_first_sample_says_so(tmp_path: Path) -> None:
    """Its header alone was "cannot tell the format of this file": it is a GUI log's, whose
    reader says it has no samples."""
    path = tmp_path / "iNemo_01012026_000000.tsv"
    path.write_text("Time[ms],AccX[mg],AccY[mg],AccZ[mg],GyroX[dps],GyroY[dps],GyroZ[dps]\n",
                    encoding="utf-8")
    with pytest.raises(FormatError, match="no numeric rows found"):
        read_recording(path)
    path.write_text("Speed,Colour\n", encoding="utf-8")  # a header of something else
    with pytest.raises(FormatError, match="cannot tell the format"):
        read_recording(path)
