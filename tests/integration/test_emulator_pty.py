"""The real device session against the emulator on a real pseudo-terminal (no hardware).

Every test cleans up its emulator (thread, pty, link) and session through fixtures; the
waits are generous, and no check depends on tight timing.
"""

from __future__ import annotations

import asyncio
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from pdr import settings
from pdr.formats import read_recording
from pdr.formats.inemo_log import write_inemo_log
from pdr.inemo.board import expected_counts
from pdr.inemo.emulator import Emulator
from pdr.inemo.output_mode import OutputMode
from pdr.inemo.recorder import InemoLogWriter
from pdr.inemo.session import DeviceSession
from pdr.inemo.units import ACC_MG, GYRO_DPS, MAG_MGAUSS
from pdr.sources.base import EndOfStream, Problem, SampleBatch, SourceEvent, concat_batches
from pdr.sources.live import LiveSource
from pdr.sources.track import TrackerRunner
from pdr.synthetic import walk

REC = walk(duration_s=40.0, rate_hz=100.0, turn_rate_dps=6.0, noise=0.2).recording
ROLES = ("acc", "gyro", "mag", "pressure", "temperature")
ACQUIRE_S = 2.0


@pytest.fixture
def emulator(tmp_path: Path) -> Iterator[Emulator]:
    emu = Emulator(REC, link=tmp_path / "ttyINEMO0")
    emu.start()
    try:
        yield emu
    finally:
        emu.close()
    assert not (tmp_path / "ttyINEMO0").exists()


@pytest.fixture
def sessions() -> Iterator[list[DeviceSession]]:
    opened: list[DeviceSession] = []
    try:
        yield opened
    finally:
        for session in opened:
            session.close()


def acquire(session: DeviceSession, seconds: float) -> list[SourceEvent]:
    events: list[SourceEvent] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        events += session.poll(0.05)
    return events


def drain(session: DeviceSession) -> list[SourceEvent]:
    """After stop: read until the line is quiet."""
    events: list[SourceEvent] = []
    quiet_since = time.monotonic()
    while time.monotonic() - quiet_since < 0.3:
        got = session.poll(0.05)
        if got:
            quiet_since = time.monotonic()
        events += got
    return events


def joined(events: list[SourceEvent]) -> SampleBatch:
    return concat_batches([e for e in events if isinstance(e, SampleBatch)])


def kinds(events: list[SourceEvent]) -> list[str]:
    return [e.kind for e in events if isinstance(e, Problem)]


def expected_frames(rate: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Independent expectation: frame k is the recording's sample at k / rate (held), the
    magnetometer held at its 30 Hz updates; in board units, then SI."""
    k = np.arange(n)
    index = np.floor(k / rate * 100.0 + 1e-6).astype(int)
    mag_index = np.floor(np.floor(k / rate * 30.0) / 30.0 * 100.0 + 1e-6).astype(int)
    return (ACC_MG.to_si(expected_counts(REC, "acc")[index]),
            GYRO_DPS.to_si(expected_counts(REC, "gyro")[index]),
            MAG_MGAUSS.to_si(expected_counts(REC, "mag")[mag_index]))


@pytest.mark.parametrize("rate", [50, 100])
def test_acquire_every_frame_in_order_and_the_log_reads_back_identical(
        rate: int, emulator: Emulator, sessions: list[DeviceSession], tmp_path: Path) -> None:
    recorder = InemoLogWriter.create(tmp_path / "recordings", ROLES)
    session = DeviceSession(emulator.path, OutputMode(rate_hz=rate), recorder=recorder)
    sessions.append(session)
    info = session.open()
    assert info.firmware is not None and "emulator" in info.firmware
    session.start()
    events = acquire(session, ACQUIRE_S)
    session.stop()
    events += drain(session)
    batch = joined(events)
    n = len(batch)
    assert n >= int(0.8 * ACQUIRE_S * rate)
    assert emulator.frames_dropped == 0 and n == emulator.frames_sent
    assert not [k for k in kinds(events) if k != "discarded_bytes"] and \
        "discarded_bytes" not in kinds(events)
    np.testing.assert_array_equal(batch.channels["counter"], np.arange(1, n + 1))  # in order
    np.testing.assert_allclose(batch.t, np.arange(n) / rate, rtol=0, atol=1e-9)
    acc, gyro, mag = expected_frames(rate, n)
    np.testing.assert_array_equal(batch.acc, acc)
    np.testing.assert_array_equal(batch.gyro, gyro)
    np.testing.assert_array_equal(batch.mag, mag)
    session.close()
    log = read_recording(recorder.path)
    assert log.format == "inemo-log" and len(log) == n
    np.testing.assert_array_equal(log.acc, batch.acc)
    np.testing.assert_array_equal(log.gyro, batch.gyro)
    np.testing.assert_array_equal(log.mag, batch.mag)
    np.testing.assert_allclose(log.t, batch.t, rtol=0, atol=1e-9)
    assert log.meta["pressure_pa_median"] == pytest.approx(101320.0)


def test_unplug_and_plug_back_mid_acquisition(emulator: Emulator,
                                              sessions: list[DeviceSession],
                                              tmp_path: Path) -> None:
    recorder = InemoLogWriter.create(tmp_path / "recordings", ROLES)
    session = DeviceSession(emulator.path, OutputMode(rate_hz=100), recorder=recorder,
                            reconnect_interval_s=0.1)
    sessions.append(session)
    session.open()
    session.start()
    before = acquire(session, 1.0)
    emulator.unplug()
    during = acquire(session, 0.8)
    assert "disconnected" in kinds(during) and session.state == "reconnecting"
    emulator.plug()
    after: list[SourceEvent] = []
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and (session.state != "acquiring" or
                                           len([e for e in after if
                                                isinstance(e, SampleBatch)]) < 5):
        after += session.poll(0.05)
    after += acquire(session, 0.5)
    assert "reconnected" in kinds(after) and session.reconnections == 1
    gap = next(e for e in after if isinstance(e, Problem) and e.kind == "reconnected")
    assert gap.gap_s is not None and gap.gap_s >= 0.7
    kept = joined(before + during)
    resumed = joined(after)
    assert len(kept) >= 80 and len(resumed) >= 40
    assert resumed.t[0] - kept.t[-1] >= 0.7  # the gap shows in the time stamps
    np.testing.assert_array_equal(kept.channels["counter"], np.arange(1, len(kept) + 1))
    session.close()
    log = read_recording(recorder.path)  # one file for the whole session
    whole = concat_batches([kept, resumed])
    assert len(log) == len(whole)
    np.testing.assert_array_equal(log.acc, whole.acc)
    assert any("gap" in note for note in log.notes)


def test_live_source_runs_the_pipeline(emulator: Emulator, tmp_path: Path) -> None:
    async def scenario() -> tuple[TrackerRunner, list[SourceEvent], LiveSource]:
        live = LiveSource.open(emulator.path, OutputMode(rate_hz=50),
                               record_to=tmp_path / "recordings")
        runner = TrackerRunner(live.info, settings.preset("default"))
        events: list[SourceEvent] = []
        started = time.monotonic()
        async for event in live:
            events.append(event)
            runner.apply(event)
            if time.monotonic() - started > 1.5:
                live.close()
        return runner, events, live

    runner, events, live = asyncio.run(scenario())
    assert isinstance(events[-1], EndOfStream) and events[-1].reason == "closed"
    assert live.info.kind == "live" and live.info.mounting == "inemo-waist"
    assert sum(len(e) for e in events if isinstance(e, SampleBatch)) >= 50
    assert live.session.state == "closed" and live.log_path is not None
    assert len(read_recording(live.log_path)) >= 50
    assert runner.ended is not None


def run_cli(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "pdr.inemo.cli", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.parametrize("use_link", [True, False])
def test_pdr_emulate_prints_the_tty_then_serves_until_interrupted(tmp_path: Path,
                                                                  use_link: bool) -> None:
    recording = tmp_path / "walk.tsv"
    write_inemo_log(REC.slice(0, 1000), recording)
    link = tmp_path / "ttyEMU"
    process = run_cli([str(recording), "--loop", *(["--link", str(link)] if use_link else [])],
                      tmp_path)
    try:
        assert process.stdout is not None
        path = process.stdout.readline().strip()
        assert path == (str(link) if use_link else path) and path.startswith(
            str(link) if use_link else "/dev/")
        session = DeviceSession(path, OutputMode(rate_hz=100))
        try:
            session.open()
            session.start()
            events = acquire(session, 1.0)
            assert len(joined(events)) >= 50
        finally:
            session.close()
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=10)
        assert process.returncode == 0, err
        assert "emulating" in err
        assert not link.exists()
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()


def test_pdr_emulate_sigterm_and_bad_recording(tmp_path: Path) -> None:
    recording = tmp_path / "walk.tsv"
    write_inemo_log(REC.slice(0, 200), recording)
    process = run_cli([str(recording)], tmp_path)
    try:
        assert process.stdout is not None and process.stdout.readline().startswith("/dev/")
        process.send_signal(signal.SIGTERM)
        process.communicate(timeout=10)
        assert process.returncode == 0
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    bad = run_cli([str(tmp_path / "missing.tsv")], tmp_path)
    out, err = bad.communicate(timeout=30)
    assert bad.returncode == 2 and out == "" and "no such file" in err


def test_emulator_serves_a_second_connection_after_the_host_closes(
        emulator: Emulator, sessions: list[DeviceSession]) -> None:
    for rate in (25, 100):
        session = DeviceSession(emulator.path, OutputMode(rate_hz=rate))
        sessions.append(session)
        session.open()
        session.start()
        batch = joined(acquire(session, 0.6))
        assert batch.channels["counter"][0] == 1 and len(batch) >= math.floor(0.3 * rate)
        session.close()
