"""The emulated board's protocol state machine (formats §1), without a pty or waiting."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from pdr.inemo import protocol as p
from pdr.inemo.board import EmulatedBoard, expected_counts
from pdr.inemo.data import layout, layout_of
from pdr.inemo.errors import EmulatorError
from pdr.inemo.output_mode import OutputMode, Sensor
from pdr.inemo.parser import FrameParser
from pdr.samples import Recording
from pdr.synthetic import walk

REC = walk(duration_s=2.0, rate_hz=50.0, turn_rate_dps=10.0).recording


def connected(**options: object) -> EmulatedBoard:
    board = EmulatedBoard(REC, **options)  # type: ignore[arg-type]
    assert board.handle(p.connect(), 0.0) == [p.ack(p.MessageId.CONNECT)]
    return board


def samples(board: EmulatedBoard, now: float) -> list[p.Frame]:
    parser = FrameParser(layout=layout_of(board.state.mode))
    return parser.feed(b"".join(board.due(now)))


def test_before_connect_everything_is_nacked_with_5() -> None:
    board = EmulatedBoard(REC)
    for frame in (p.start_acquisition(), p.get_firmware_version(), p.set_output_mode(OutputMode())):
        assert board.handle(frame, 0.0) == [p.nack(frame.msg_id, p.NackCode.NOT_CONNECTED)]


def test_unknown_wrong_syntax_out_of_range_not_executable() -> None:
    board = connected()
    assert board.handle(p.command(0x99), 0) == [p.nack(0x99, p.NackCode.UNSUPPORTED)]
    assert board.handle(p.command(p.MessageId.LED), 0) == \
        [p.nack(p.MessageId.LED, p.NackCode.WRONG_SYNTAX)]
    assert board.handle(p.command(p.MessageId.LED, b"\x02"), 0) == \
        [p.nack(p.MessageId.LED, p.NackCode.OUT_OF_RANGE)]
    bad_rate = p.command(p.MessageId.SET_OUTPUT_MODE, bytes.fromhex("1f380000"))
    assert board.handle(bad_rate, 0) == [p.nack(p.MessageId.SET_OUTPUT_MODE,
                                                 p.NackCode.OUT_OF_RANGE)]
    assert board.handle(p.enter_dfu(), 0) == [p.nack(p.MessageId.ENTER_DFU,
                                                     p.NackCode.NOT_EXECUTABLE)]


def test_identity_answers() -> None:
    board = connected()
    fw = board.handle(p.get_firmware_version(), 0)[0]
    assert fw.control == p.Control.ACK and "2.2" in p.decode_string(fw.payload)
    assert len(board.handle(p.get_mcu_id(), 0)[0].payload) == 12
    libraries = p.decode_libraries(board.handle(p.get_libraries(), 0)[0].payload)
    assert p.Library.AHRS in libraries
    assert board.handle(p.get_ahrs_library(), 0)[0].payload == b"\x01"
    assert board.handle(p.identify(), 0) == [p.ack(p.MessageId.IDENTIFY)]


def test_sensor_parameters_set_get_restore() -> None:
    board = connected()
    assert board.handle(p.set_sensor_parameter(p.SensorId.ACC, 3, b"\x07"), 0) == \
        [p.ack(p.MessageId.SET_SENSOR_PARAMETER)]
    got = board.handle(p.get_sensor_parameter(p.SensorId.ACC, 3), 0)[0]
    assert p.decode_sensor_parameter(got.payload) == p.SensorParameter(0, 3, b"\x07")
    board.handle(p.restore_default_parameter(p.SensorId.ACC, 3), 0)
    got = board.handle(p.get_sensor_parameter(p.SensorId.ACC, 3), 0)[0]
    assert got.payload == b"\x00\x03\x00"
    assert board.handle(p.get_sensor_parameter(9, 0), 0)[0].control == p.Control.NACK  # type: ignore[arg-type]


def test_output_mode_is_stored_and_ahrs_forces_50_hz() -> None:
    board = connected()
    mode = OutputMode(sensors=Sensor.ACC | Sensor.GYRO, ahrs=True, rate_hz=100)
    assert board.handle(p.set_output_mode(mode), 0) == [p.ack(p.MessageId.SET_OUTPUT_MODE)]
    answer = board.handle(p.get_output_mode(), 0)[0]
    assert OutputMode.decode(answer.payload) == OutputMode(Sensor.ACC | Sensor.GYRO, ahrs=True,
                                                           rate_hz=50)


def test_real_time_pacing_and_counter() -> None:
    board = connected()
    board.handle(p.set_output_mode(OutputMode(rate_hz=50)), 0.0)
    assert board.handle(p.start_acquisition(), 10.0) == [p.ack(p.MessageId.START_ACQUISITION)]
    assert board.due(10.0) == []
    frames = samples(board, 10.1)  # 5 frames due after 0.1 s at 50 Hz
    assert [layout().decode(f.payload).counter for f in frames] == [1, 2, 3, 4, 5]
    assert len(samples(board, 10.1)) == 0
    assert len(samples(board, 10.5)) == 20


def test_values_are_the_recording_in_board_units() -> None:
    board = connected(hold_mag=False)
    board.handle(p.start_acquisition(), 0.0)
    decoded = [layout().decode(f.payload) for f in samples(board, 1.0)]
    acc = expected_counts(REC, "acc")
    gyro = expected_counts(REC, "gyro")
    assert [s.acc for s in decoded] == [tuple(int(v) for v in row) for row in acc[:50]]
    assert [s.gyro for s in decoded] == [tuple(int(v) for v in row) for row in gyro[:50]]
    assert decoded[0].pressure == 10132 and decoded[0].temperature == 250


def test_magnetometer_is_held_at_30_hz() -> None:
    board = connected()
    board.handle(p.set_output_mode(OutputMode(rate_hz=100)), 0.0)
    board.handle(p.start_acquisition(), 0.0)
    mags = [layout().decode(f.payload).mag for f in samples(board, 1.0)]
    changes = sum(a != b for a, b in pairwise(mags))
    assert changes <= 30 and len(mags) == 100


def test_number_of_samples_then_stop() -> None:
    board = connected()
    board.handle(p.set_output_mode(OutputMode(samples=7)), 0.0)
    board.handle(p.start_acquisition(), 0.0)
    assert len(samples(board, 5.0)) == 7 and not board.state.acquiring
    assert board.handle(p.set_output_mode(OutputMode()), 0) == [p.ack(p.MessageId.SET_OUTPUT_MODE)]


def test_set_output_mode_while_acquiring_is_not_executable() -> None:
    board = connected()
    board.handle(p.start_acquisition(), 0.0)
    assert board.handle(p.set_output_mode(OutputMode()), 0)[0].payload == b"\x03"
    board.handle(p.stop_acquisition(), 0.0)
    assert board.due(3.0) == []


def test_end_of_recording_and_loop() -> None:
    board = connected()
    board.handle(p.start_acquisition(), 0.0)
    assert len(samples(board, 60.0)) == len(REC) and board.finished
    looped = connected(loop=True)
    looped.handle(p.start_acquisition(), 0.0)
    frames = samples(looped, 5.0)
    counters = [layout().decode(f.payload).counter for f in frames]
    assert counters == list(range(1, 251))  # 5 s at 50 Hz, the counter goes on
    first, again = (layout().decode(frames[i].payload).acc for i in (0, len(REC)))
    assert first == again


def test_every_sensor_subset_and_raw_mode_encodes() -> None:
    for bits in range(1, 32):
        board = connected()
        mode = OutputMode(sensors=Sensor(bits), raw=bool(bits % 2), rate_hz=25)
        board.handle(p.set_output_mode(mode), 0.0)
        board.handle(p.start_acquisition(), 0.0)
        frames = samples(board, 0.2)
        assert len(frames) == 5 and all(len(f.payload) == layout_of(mode).size for f in frames)


def test_ahrs_block_angles() -> None:
    flat = Recording(t=np.arange(10) / 50.0, acc=np.tile([0.0, 0.0, 9.81], (10, 1)),
                     mag=np.tile([20.0, 0.0, -40.0], (10, 1)))
    board = EmulatedBoard(flat)
    board.handle(p.connect(), 0)
    board.handle(p.set_output_mode(OutputMode(ahrs=True)), 0)
    board.handle(p.start_acquisition(), 0)
    ahrs = layout(ahrs=True).decode(samples(board, 0.1)[0].payload).ahrs
    assert ahrs is not None
    assert ahrs.roll == pytest.approx(0.0) and ahrs.pitch == pytest.approx(0.0)
    assert ahrs.yaw == pytest.approx(0.0, abs=1e-5)
    assert ahrs.quaternion[0] == pytest.approx(1.0)


def test_reset_returns_to_disconnected() -> None:
    board = connected()
    board.handle(p.reset_board(), 0)
    assert board.handle(p.get_output_mode(), 0)[0].payload == b"\x05"


def test_empty_recording_is_an_emulator_error() -> None:
    empty = Recording(t=np.empty(0), acc=np.empty((0, 3)))
    with pytest.raises(EmulatorError, match="no samples"):
        EmulatedBoard(empty)
