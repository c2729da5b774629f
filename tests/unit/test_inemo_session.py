"""The device session against the emulated board through an in-memory port (simulated time).

The pty integration tests (tests/integration/test_emulator_pty.py) run the same session on
a real pseudo-terminal; here a fake line gives exact control over time, losses and unplugs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import serial

from pdr.formats import read_recording
from pdr.inemo import protocol as p
from pdr.inemo.board import BoardIdentity, EmulatedBoard, expected_counts
from pdr.inemo.errors import DeviceError, DeviceTimeout, NackError, PortLost
from pdr.inemo.output_mode import OutputMode, Sensor
from pdr.inemo.parser import FrameParser
from pdr.inemo.recorder import InemoLogWriter
from pdr.inemo.session import DeviceSession
from pdr.inemo.units import ACC_MG, GYRO_DPS, MAG_MGAUSS
from pdr.sources.base import Problem, SampleBatch, SourceEvent, concat_batches
from pdr.synthetic import walk

REC = walk(duration_s=30.0, rate_hz=100.0, turn_rate_dps=10.0, noise=0.1).recording


class Line:
    """The board's end of the cable, on a simulated clock."""

    def __init__(self, board: EmulatedBoard | None = None) -> None:
        self.board = board or EmulatedBoard(REC, hold_mag=False)
        self.now = 0.0
        self.plugged = True
        self.parser = FrameParser("device")
        self.out = bytearray()
        self.drop: set[int] = set()  # data frame numbers (from 1) lost on the way
        self.flip: set[int] = set()  # data frames whose counter's top bit flips on the way
        self.garbage = b""
        self.mute = False
        self.sent = 0
        self.opened = 0
        self.pull_after_read = False  # the cable is pulled right after the next read

    def produce(self) -> None:
        for frame in self.board.due(self.now):
            self.sent += 1
            if self.sent in self.flip:
                frame = frame[:3] + bytes((frame[3] ^ 0x80,)) + frame[4:]
            if self.sent not in self.drop:
                self.out += frame
        if self.garbage:
            self.out += self.garbage
            self.garbage = b""

    def sleep(self, seconds: float) -> None:
        self.now += seconds

    def replug(self, identity: BoardIdentity | None = None) -> None:
        self.plugged, self.parser, self.out = True, FrameParser("device"), bytearray()
        self.board = EmulatedBoard(REC, hold_mag=False, identity=identity)
        self.sent = 0


class FakePort:
    def __init__(self, line: Line) -> None:
        self.line = line
        self.timeout: float | None = 0.0

    def _alive(self) -> None:
        if not self.line.plugged:
            raise serial.SerialException("device reports readiness to read but returned no data")

    @property
    def in_waiting(self) -> int:
        self._alive()
        self.line.produce()
        return len(self.line.out)

    def read(self, size: int = 1) -> bytes:
        self._alive()
        self.line.produce()
        if not self.line.out:
            self.line.now += self.timeout or 0.0
            self.line.produce()
        data = bytes(self.line.out[:size])
        del self.line.out[:size]
        if self.line.pull_after_read:
            self.line.plugged = False
        return data

    def write(self, data: bytes, /) -> int:
        self._alive()
        if not self.line.mute:
            for frame in self.line.parser.feed(data):
                for answer in self.line.board.handle(frame, self.line.now):
                    self.line.out += answer.encode()
        return len(data)

    def reset_input_buffer(self) -> None:
        self.line.out.clear()

    def close(self) -> None:
        pass


def session_on(line: Line, mode: OutputMode | None = None, **options: object) -> DeviceSession:
    def opener(path: str) -> FakePort:
        if not line.plugged:
            raise serial.SerialException(f"could not open port {path}: No such file")
        line.opened += 1
        return FakePort(line)

    return DeviceSession("/dev/fake0", mode, opener=opener, clock=lambda: line.now,
                         sleep=line.sleep, **options)  # type: ignore[arg-type]


def acquiring(line: Line, mode: OutputMode | None = None, **options: object) -> DeviceSession:
    """A session on ``line``, opened and acquiring."""
    session = session_on(line, mode, **options)
    session.open()
    session.start()
    return session


def collect(session: DeviceSession, seconds: float, line: Line) -> list[SourceEvent]:
    events: list[SourceEvent] = []
    end = line.now + seconds
    while line.now < end:
        events += session.poll(0.05)
    return events


def batches(events: list[SourceEvent]) -> SampleBatch:
    return concat_batches([e for e in events if isinstance(e, SampleBatch)])


def problems(events: list[SourceEvent], kind: str) -> list[Problem]:
    return [e for e in events if isinstance(e, Problem) and e.kind == kind]


def test_open_reads_identity_and_sets_the_mode() -> None:
    line = Line()
    session = session_on(line, OutputMode(rate_hz=100))
    info = session.open()
    assert info.firmware and "2.2" in info.firmware and info.mcu_id and len(info.mcu_id) == 24
    assert info.libraries is not None and p.Library.AHRS in info.libraries
    assert line.board.state.mode == OutputMode(rate_hz=100) and session.state == "idle"


def test_ahrs_mode_reads_back_50_hz() -> None:
    session = session_on(Line(), OutputMode(ahrs=True, rate_hz=400))
    session.open()
    assert session.mode.rate_hz == 50


@pytest.mark.parametrize("rate", [50, 100])
def test_acquisition_gives_every_frame_in_order_with_values_and_times(rate: int) -> None:
    line = Line()
    session = acquiring(line, OutputMode(rate_hz=rate))
    batch = batches(collect(session, 2.0, line))
    n = len(batch)
    assert n >= 2 * rate - 1
    np.testing.assert_array_equal(batch.channels["counter"], np.arange(1, n + 1))
    np.testing.assert_allclose(batch.t, np.arange(n) / rate, rtol=0, atol=1e-12)
    index = np.arange(n) * 100 // rate  # recording at 100 Hz
    np.testing.assert_array_equal(batch.acc, ACC_MG.to_si(expected_counts(REC, "acc")[index]))
    np.testing.assert_array_equal(batch.gyro, GYRO_DPS.to_si(expected_counts(REC, "gyro")[index]))
    np.testing.assert_array_equal(batch.mag, MAG_MGAUSS.to_si(expected_counts(REC, "mag")[index]))
    assert batch.channels["pressure_pa"][0] == pytest.approx(101320.0)
    assert np.all(np.diff(batch.channels["host_t"]) >= 0)
    session.stop()
    assert not line.board.state.acquiring


def test_a_board_a_dead_host_left_acquiring_is_taken_over(tmp_path: Path) -> None:
    # a server (or its live worker) that died left the board streaming: the next session
    # read its frames during the handshake, stamped them before any acquisition of its own
    # (a ValueError, which also left the log open), and the board refused the output mode
    # (NACK 3) until it was power-cycled
    line = Line()
    collect(acquiring(line), 1.0, line)  # never closed: its host died
    line.now += 0.5
    recorder = InemoLogWriter.create(tmp_path, ("acc", "gyro", "mag", "pressure",
                                                "temperature"))
    session = acquiring(line, recorder=recorder)
    events = collect(session, 1.0, line)
    batch = batches(events)
    assert len(batch) >= 45 and batch.channels["counter"][0] == 1 and batch.t[0] == 0.0
    np.testing.assert_array_equal(batch.channels["counter"], np.arange(1, len(batch) + 1))
    assert session.stale_frames > 0  # the old acquisition's, dropped
    session.close()
    assert recorder.closed and not line.board.state.acquiring


def test_the_log_is_closed_even_when_the_last_batch_fails(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    line = Line()
    recorder = InemoLogWriter.create(tmp_path, ("acc", "gyro", "mag", "pressure",
                                                "temperature"))
    session = acquiring(line, recorder=recorder)
    collect(session, 0.5, line)

    def broken() -> None:
        raise RuntimeError("a bug in the last batch")

    monkeypatch.setattr(session, "_flush_pending", broken)
    with pytest.raises(RuntimeError):
        session.close()
    assert recorder.closed and session.state == "closed"
    assert not line.board.state.acquiring


def test_lost_frames_are_reported_and_time_keeps_the_gap() -> None:
    line = Line()
    line.drop = {10, 11, 12, 40}
    session = acquiring(line)
    events = collect(session, 1.5, line)
    lost = problems(events, "lost_frames")
    assert sum(pr.count for pr in lost) == 4
    batch = batches(events)
    assert 10 not in batch.channels["counter"] and 13 in batch.channels["counter"]
    np.testing.assert_allclose(batch.t, (batch.channels["counter"] - 1) / 50, atol=1e-12)


def test_a_corrupted_counter_is_not_taken_for_lost_frames() -> None:
    line = Line()
    line.flip = {12}
    session = acquiring(line)
    events = collect(session, 1.5, line)
    batch = batches(events)
    # the flipped counter claims 32 767 frames lost, and the next one 32 767 more: the host
    # clock says a fiftieth of a second passed, so neither is believed
    assert not problems(events, "lost_frames")
    assert sum(pr.count for pr in problems(events, "counter_jump")) == 2
    np.testing.assert_allclose(np.diff(batch.t), 1 / 50, atol=1e-9)
    assert batch.t[-1] < 2.0


def test_another_board_at_the_lost_port_is_not_taken_over() -> None:
    line = Line()
    session = acquiring(line, reconnect_interval_s=0.2)
    collect(session, 0.5, line)
    line.plugged = False
    collect(session, 0.5, line)
    # the path comes back, but with another board behind it (a reused /dev/ttyACM0)
    line.replug(BoardIdentity(mcu_id=bytes(range(0x40, 0x4C))))
    during = collect(session, 1.5, line)
    assert session.state == "reconnecting" and not batches_in(during)
    other = [pr for pr in problems(during, "device_error") if "another board" in pr.message]
    assert len(other) == 1 and "404142" in other[0].message
    line.replug()  # the lost board is back
    after = collect(session, 1.0, line)
    assert session.state == "acquiring" and len(problems(after, "reconnected")) == 1
    assert batches_in(after)


def batches_in(events: list[SourceEvent]) -> list[SampleBatch]:
    return [e for e in events if isinstance(e, SampleBatch)]


def test_frames_lost_after_a_stall_are_counted_as_lost() -> None:
    line = Line()
    session = acquiring(line)
    events = collect(session, 1.0, line)
    # the host stops reading for 8 s; 200 frames of the backlog are lost on the way, and
    # the frames before and after that gap arrive together
    line.drop = set(range(line.sent + 100, line.sent + 300))
    line.now += 8.0
    events += collect(session, 0.5, line)
    assert sum(pr.count for pr in problems(events, "lost_frames")) == 200
    assert not problems(events, "counter_jump")
    batch = batches(events)
    assert abs(batch.t[-1] - batch.channels["host_t"][-1]) < 0.2  # on time, not 4 s early


def test_garbage_is_discarded_and_reported() -> None:
    line = Line()
    session = acquiring(line)
    collect(session, 0.2, line)
    line.garbage = b"\x01\x02\x03"
    events = collect(session, 0.3, line)
    assert sum(pr.count for pr in problems(events, "discarded_bytes")) == 3
    assert np.all(np.diff(batches(events).channels["counter"]) == 1)


def test_nack_is_a_clear_error() -> None:
    session = session_on(Line())
    session.open()
    with pytest.raises(NackError, match=r"refused Enter dfu \(0x03\): command not executable "
                                        r"now \(NACK code 3\)"):
        session.request(p.enter_dfu())


def test_no_answer_is_a_timeout() -> None:
    line = Line()
    line.mute = True
    session = session_on(line, answer_timeout_s=0.5)
    with pytest.raises(DeviceTimeout, match=r"no answer to Connect \(0x00\) within 0.5 s"):
        session.open()
    assert session.state == "closed"


def test_missing_port_is_a_device_error() -> None:
    line = Line()
    line.plugged = False
    with pytest.raises(DeviceError, match="cannot open the serial port /dev/fake0"):
        session_on(line).open()


def test_mode_without_accelerometer_is_refused() -> None:
    with pytest.raises(DeviceError, match="must include the accelerometer"):
        session_on(Line(), OutputMode(sensors=Sensor.GYRO))


def test_wrong_state_is_a_device_error() -> None:
    session = session_on(Line())
    session.open()
    with pytest.raises(DeviceError, match="is idle, not acquiring"):
        session.stop()
    session.start()
    with pytest.raises(DeviceError, match="is acquiring, not idle"):
        session.set_output_mode(OutputMode(rate_hz=10))


def test_unplug_keeps_frames_reports_gap_and_resumes_into_the_same_log(tmp_path: Path) -> None:
    line = Line()
    writer = InemoLogWriter(tmp_path / "live.tsv", ("acc", "gyro", "mag", "pressure",
                                                    "temperature"), clock=lambda: line.now)
    session = acquiring(line, recorder=writer, reconnect_interval_s=0.2)
    before = collect(session, 1.0, line)
    line.out += b"\x40\x19\x52\x00"  # a truncated frame on the line when it is pulled
    session.poll(0.01)
    line.plugged = False
    during = collect(session, 1.0, line)
    assert [e.kind for e in during if isinstance(e, Problem)][:2] == ["discarded_bytes",
                                                                      "disconnected"]
    assert session.state == "reconnecting"
    line.replug()
    after = collect(session, 1.0, line)
    back = problems(after, "reconnected")
    assert len(back) == 1 and back[0].gap_s is not None and back[0].gap_s > 0.9
    assert session.state == "acquiring" and session.reconnections == 1
    first, second = batches(before + during), batches(after)
    assert second.t[0] - first.t[-1] > 0.9  # the gap is in the time stamps
    session.close()
    log = read_recording(tmp_path / "live.tsv")
    both = concat_batches([first, second])
    np.testing.assert_array_equal(log.acc, both.acc)
    np.testing.assert_allclose(log.t, both.t, rtol=0, atol=1e-9)
    assert any("gap" in note.lower() for note in log.notes)


def test_a_board_still_acquiring_after_a_glitch_is_resumed() -> None:
    # a USB glitch that did not cut the board's power: the port comes back with the board
    # still acquiring, which refuses Set output mode (NACK 3) until stopped
    line = Line()
    session = acquiring(line, reconnect_interval_s=0.2, reconnect_timeout_s=3.0)
    before = collect(session, 1.0, line)
    line.plugged = False
    collect(session, 0.5, line)
    assert line.board.state.acquiring
    line.plugged, line.parser, line.out = True, FrameParser("device"), bytearray()
    after = collect(session, 1.0, line)
    assert session.state == "acquiring" and len(problems(after, "reconnected")) == 1
    second = batches(after)
    assert len(second) >= 30 and second.t[0] > batches(before).t[-1]
    np.testing.assert_array_equal(np.diff(second.t) > 0, True)
    session.close()


def test_port_that_does_not_come_back_ends_the_session() -> None:
    line = Line()
    session = acquiring(line, reconnect_timeout_s=1.0)
    collect(session, 0.2, line)
    line.plugged = False
    with pytest.raises(PortLost, match="did not come back within 1 s"):
        collect(session, 3.0, line)
    assert session.state == "closed"


def test_close_stops_and_disconnects() -> None:
    line = Line()
    with session_on(line) as session:
        session.start()
        collect(session, 0.1, line)
    assert not line.board.state.connected and session.state == "closed"


def test_a_silent_board_after_replug_is_retried_without_new_disconnections() -> None:
    line = Line()
    session = acquiring(line, answer_timeout_s=0.3, reconnect_interval_s=0.2)
    collect(session, 0.3, line)
    line.plugged = False
    events = collect(session, 0.5, line)
    line.replug()
    line.mute = True  # the port is back but the board does not answer yet
    events += collect(session, 2.0, line)
    assert session.state == "reconnecting" and line.opened >= 3
    line.mute = False
    events += collect(session, 1.0, line)
    assert kinds(events) == ["disconnected", "reconnected"]
    assert session.state == "acquiring"


def kinds(events: list[SourceEvent]) -> list[str]:
    return [e.kind for e in events if isinstance(e, Problem) and e.kind != "discarded_bytes"]


def test_frames_read_just_before_the_port_vanishes_are_kept() -> None:
    line = Line()
    session = acquiring(line, reconnect_interval_s=0.2)
    events = collect(session, 0.5, line)
    line.now += 0.2  # frames pile up on the line
    line.pull_after_read = True
    events += session.poll(0.05)
    assert "disconnected" in [e.kind for e in events if isinstance(e, Problem)]
    assert len(batches(events).t) == session.samples_received == line.sent


def test_junk_before_a_truncated_frame_is_reported_when_the_port_vanishes() -> None:
    line = Line()
    session = session_on(line, answer_timeout_s=0.3)
    session.open()
    # while the host waits for an answer, junk and the start of a frame arrive, and the
    # cable is pulled before the frame ends: both are reported, none of it is hidden
    line.mute = True
    line.out += b"\x01\x02\x03" + b"\x40\x19\x52\x00"
    line.pull_after_read = True
    with pytest.raises(DeviceError, match="vanished"):
        session.request(p.get_firmware_version())
    discarded = problems(session.poll(0.0), "discarded_bytes")
    assert sum(pr.count for pr in discarded) == session.parser_stats.discarded_bytes == 7
    assert [pr.count for pr in discarded if "truncated frame" in pr.message] == [4]


def test_time_stamps_of_small_batches_equal_those_of_one_batch_to_the_bit() -> None:
    from pdr.inemo.timestamps import FrameClock

    counters = np.arange(1, 401, dtype=np.float64)
    lost = np.zeros(400)
    lost[[57, 58, 230]] = [2.0, 1.0, 4.0]  # claimed losses: the full path, amid fast ones
    counters += np.cumsum(lost)
    host = np.arange(400) * 0.02 + 1000.0 + np.cumsum(lost) * 0.02
    whole = FrameClock()
    whole.new_acquisition(50.0)
    t_whole, lost_whole = whole.stamp(counters, lost, host)
    parts, believed, start = FrameClock(), [], 0
    parts.new_acquisition(50.0)
    pieces = []
    while start < 400:
        stop = min(start + 1 + start % 2, 400)
        t, b = parts.stamp(counters[start:stop], lost[start:stop], host[start:stop])
        pieces.append(t)
        believed.append(b)
        start = stop
    assert np.concatenate(pieces).tobytes() == t_whole.tobytes()
    assert np.concatenate(believed).tobytes() == lost_whole.tobytes()
    assert parts.last_t == whole.last_t
