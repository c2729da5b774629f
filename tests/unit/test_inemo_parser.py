"""The byte-stream parser: what a USB serial line does to frames (formats §1)."""

from __future__ import annotations

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdr.inemo import protocol as p
from pdr.inemo.board import EmulatedBoard
from pdr.inemo.data import SensorSample, layout
from pdr.inemo.errors import ProtocolError
from pdr.inemo.output_mode import ALL_SENSORS, OutputMode, Sensor
from pdr.inemo.parser import FrameParser
from pdr.synthetic import walk

CODEC = layout(ALL_SENSORS)
REC_SHORT = walk(duration_s=2.0).recording
PROPERTY = settings(max_examples=150, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def data(counter: int, value: int = 0) -> bytes:
    sample = SensorSample(counter=counter & 0xFFFF, acc=(value, -value, 1000), gyro=(1, 2, 3),
                          mag=(170, 0, -480), pressure=10132, temperature=250)
    return p.data_frame(CODEC.encode(sample)).encode()


def counters(frames: list[p.Frame]) -> list[int]:
    return [(f.payload[0] << 8) | f.payload[1] for f in frames if f.control == p.Control.DATA]


def feed_all(parser: FrameParser, chunks: list[bytes]) -> list[p.Frame]:
    return [frame for chunk in chunks for frame in parser.feed(chunk)]


def test_one_frame_per_read() -> None:
    parser = FrameParser(layout=CODEC)
    frames = feed_all(parser, [data(1), data(2)])
    assert counters(frames) == [1, 2]
    assert frames[0].payload == data(1)[3:] and frames[0].lost_before == 0
    assert parser.stats.discarded_bytes == 0 and parser.pending == 0


def test_frames_split_across_reads_and_several_in_one_read() -> None:
    stream = b"".join(data(i) for i in range(1, 11)) + p.ack(p.MessageId.STOP_ACQUISITION).encode()
    pieces = [stream[:5], stream[5:6], stream[6:100], stream[100:]]
    parser = FrameParser(layout=CODEC)
    frames = feed_all(parser, pieces)
    assert counters(frames) == list(range(1, 11))
    assert frames[-1] == p.ack(p.MessageId.STOP_ACQUISITION)


def test_garbage_between_frames_is_discarded_and_counted() -> None:
    stream = b"\x00\x13\xff" + data(1) + b"hello" + data(2) + b"\x07" + data(3)
    parser = FrameParser(layout=CODEC)
    frames = parser.feed(stream)
    assert counters(frames) == [1, 2, 3]
    assert parser.stats.discarded_bytes == 3 + 5 + 1


def test_truncated_frame_at_unplug_is_counted_on_close() -> None:
    parser = FrameParser(layout=CODEC)
    assert counters(parser.feed(data(1) + data(2)[:10])) == [1]
    assert parser.pending == 10
    assert parser.close() == 10
    assert parser.stats.truncated_frames == 1 and parser.stats.discarded_bytes == 10
    assert counters(parser.feed(data(3))) == [3]


def test_truncated_frame_mid_stream_does_not_swallow_the_next() -> None:
    stream = data(1) + data(2)[:12] + data(3) + data(4)
    parser = FrameParser(layout=CODEC)
    frames = parser.feed(stream)
    assert counters(frames) == [1, 3, 4]
    assert frames[1].lost_before == 1 and parser.stats.lost_frames == 1
    assert parser.stats.truncated_frames == 1 and parser.stats.discarded_bytes == 12


def test_lost_frames_from_counter_gaps_with_wrap_around() -> None:
    parser = FrameParser(layout=CODEC)
    frames = parser.feed(data(65533) + data(65534) + data(65535) + data(0) + data(3) + data(4))
    assert [f.lost_before for f in frames] == [0, 0, 0, 0, 2, 0]
    assert parser.stats.lost_frames == 2


def test_counter_back_to_one_is_a_restart_not_a_loss() -> None:
    parser = FrameParser(layout=CODEC)
    frames = parser.feed(data(1) + data(2) + data(3) + data(1) + data(2))
    assert sum(f.lost_before for f in frames) == 0 and parser.stats.restarts == 1
    parser.new_acquisition()
    assert parser.feed(data(5))[0].lost_before == 0  # no counter to compare with yet


def test_unknown_mode_accepts_any_data_length() -> None:
    small = layout(Sensor.ACC)
    frame = p.data_frame(small.encode(SensorSample(counter=7, acc=(1, 2, 3)))).encode()
    assert FrameParser().feed(frame)[0].payload == frame[3:]
    # but a parser told the default layout treats it as garbage
    told = FrameParser(layout=CODEC)
    assert told.feed(frame) == [] and told.stats.discarded_bytes > 0


def test_answers_of_fixed_size_must_have_it() -> None:
    parser = FrameParser(layout=CODEC)
    good = p.ack(p.MessageId.GET_OUTPUT_MODE, bytes.fromhex("1f180000")).encode()
    bad = p.ack(p.MessageId.GET_OUTPUT_MODE, b"\x1f").encode()  # Get output mode answers 4
    nack = p.nack(p.MessageId.SET_OUTPUT_MODE, 2).encode()
    frames = parser.feed(bad + good + nack)
    assert frames == [p.Frame(0x80, 0x51, bytes.fromhex("1f180000")), p.Frame(0xC0, 0x50, b"\x02")]


def test_trace_frames_are_frames() -> None:
    frames = FrameParser().feed(p.trace_frame("hello").encode() + data(1))
    assert frames[0].control == p.Control.TRACE and frames[0].payload == b"hello"


def test_device_role_parses_commands_only() -> None:
    parser = FrameParser("device")
    stream = data(1) + p.connect().encode() + p.command(0x99, b"\x01").encode()
    frames = parser.feed(stream)
    # the data frame's bytes hold 0x20 ... which looks like an unknown command of 39 bytes
    assert frames == [] and parser.pending > 0
    frames = parser.drain()  # the line went idle: that was garbage
    assert frames == [p.connect(), p.command(0x99, b"\x01")] and parser.pending == 0
    assert parser.stats.discarded_bytes == len(data(1))


# --- properties: random and mutated byte streams ------------------------------------------

def clean_stream(n: int, seed: int) -> tuple[bytes, list[int]]:
    rng = random.Random(seed)
    parts, expected = [], []
    for i in range(1, n + 1):
        parts.append(data(i, rng.randrange(-3000, 3000)))
        expected.append(i)
        if rng.random() < 0.1:
            parts.append(p.ack(p.MessageId.LED).encode())
    return b"".join(parts), expected


@PROPERTY
@given(st.binary(max_size=2000), st.lists(st.integers(1, 300), max_size=20))
def test_random_bytes_never_raise(stream: bytes, cuts: list[int]) -> None:
    for parser in (FrameParser(), FrameParser(layout=CODEC), FrameParser("device")):
        pos = 0
        frames: list[p.Frame] = []
        for size in [*cuts, len(stream)]:
            frames += parser.feed(stream[pos:pos + size])
            pos += size
        parser.close()
        stats = parser.stats
        assert stats.bytes_in == len(stream)
        consumed = sum(len(f.payload) + 3 for f in frames)
        assert consumed + stats.discarded_bytes == len(stream)
        for frame in frames:
            assert len(frame.payload) + 3 <= p.MAX_FRAME_SIZE


@PROPERTY
@given(st.integers(1, 60), st.integers(0, 10_000), st.lists(st.integers(1, 64), max_size=30))
def test_clean_stream_split_anywhere_gives_every_frame(n: int, seed: int,
                                                       cuts: list[int]) -> None:
    stream, expected = clean_stream(n, seed)
    parser = FrameParser(layout=CODEC)
    pos, frames = 0, []
    for size in [*cuts, len(stream)]:
        frames += parser.feed(stream[pos:pos + size])
        pos += size
    assert counters(frames) == expected
    assert parser.stats.discarded_bytes == 0 and parser.stats.lost_frames == 0


NOT_CONTROL = st.integers(0, 255).filter(lambda b: b not in (0x20, 0x40, 0x41, 0x80, 0xC0))


@PROPERTY
@given(st.integers(5, 40), st.integers(0, 1000),
       st.lists(st.tuples(st.integers(0, 10_000), st.lists(NOT_CONTROL, min_size=1,
                                                           max_size=8)), max_size=6))
def test_garbage_between_frames_loses_no_frame(n: int, seed: int,
                                               junk: list[tuple[int, list[int]]]) -> None:
    stream, expected = clean_stream(n, seed)
    boundaries = [0]
    parser = FrameParser(layout=CODEC)
    for frame in parser.feed(stream):
        boundaries.append(boundaries[-1] + len(frame.payload) + 3)
    mutated = bytearray(stream)
    cuts = sorted(((boundaries[where % len(boundaries)], bytes(garbage))
                   for where, garbage in junk), reverse=True)
    for cut, garbage in cuts:
        mutated[cut:cut] = garbage
    fresh = FrameParser(layout=CODEC)
    assert counters(fresh.feed(bytes(mutated))) == expected
    fresh.close()  # garbage at the very end is held until the stream ends
    assert fresh.stats.discarded_bytes == sum(len(g) for _, g in junk)


@PROPERTY
@given(st.integers(5, 40), st.integers(0, 1000), st.data())
def test_mutated_stream_resynchronises(n: int, seed: int, draw: st.DataObject) -> None:
    """Random edits (cut, insert, flip): frames after the last edit all come through."""
    stream, _ = clean_stream(n, seed)
    mutated = bytearray(stream)
    last_edit = 0
    for _ in range(draw.draw(st.integers(1, 4))):
        pos = draw.draw(st.integers(0, max(len(mutated) - 60, 0)))
        op = draw.draw(st.sampled_from(("cut", "insert", "flip")))
        if op == "cut":
            del mutated[pos:pos + draw.draw(st.integers(1, 30))]
        elif op == "insert":
            mutated[pos:pos] = draw.draw(st.binary(min_size=1, max_size=30))
        else:
            mutated[pos] ^= draw.draw(st.integers(1, 255))
        last_edit = max(last_edit, pos + 30)
    parser = FrameParser(layout=CODEC)
    frames = parser.feed(bytes(mutated))
    # the last two frames of the clean stream are intact after any edit well before them
    if last_edit < len(mutated) - 4 * 27:
        assert counters(frames)[-2:] == counters(FrameParser(layout=CODEC).feed(stream))[-2:]


def decode_any(frame: p.Frame) -> None:
    """Decode a frame as the session would; only ProtocolError may escape."""
    if frame.control == p.Control.DATA:
        CODEC.decode(frame.payload)
    elif frame.control == p.Control.NACK:
        p.nack_meaning(p.nack_code(frame))
    elif frame.msg_id == p.MessageId.GET_OUTPUT_MODE:
        OutputMode.decode(frame.payload)
    elif frame.msg_id == p.MessageId.GET_MCU_ID:
        p.decode_mcu_id(frame.payload)
    elif frame.msg_id == p.MessageId.GET_LIBRARIES:
        p.decode_libraries(frame.payload)
    elif frame.msg_id == p.MessageId.GET_SENSOR_PARAMETER:
        p.decode_sensor_parameter(frame.payload)
    else:
        p.decode_string(frame.payload)


@PROPERTY
@given(st.binary(max_size=1500))
def test_random_frames_decode_or_raise_protocol_errors(stream: bytes) -> None:
    for frame in FrameParser().feed(stream) + FrameParser(layout=CODEC).feed(stream):
        try:
            decode_any(frame)
        except ProtocolError as exc:
            assert str(exc)


@PROPERTY
@given(st.binary(max_size=1500))
def test_the_emulated_board_answers_any_bytes(stream: bytes) -> None:
    board = EmulatedBoard(REC_SHORT)
    parser = FrameParser("device")
    for now, frame in enumerate([*parser.feed(stream), *parser.drain()]):
        answers = board.handle(frame, float(now))
        assert answers and answers[0].control in (p.Control.ACK, p.Control.NACK)
        assert answers[0].msg_id == frame.msg_id
        b"".join(board.due(float(now) + 0.5))


COMMANDS = st.lists(st.tuples(st.sampled_from(sorted(p.KNOWN_IDS)) | st.integers(0, 255),
                              st.binary(max_size=6)), max_size=25)


@PROPERTY
@given(COMMANDS)
def test_the_emulated_board_answers_any_command_sequence(commands: list[tuple[int, bytes]]
                                                         ) -> None:
    board = EmulatedBoard(REC_SHORT, loop=True)
    parser = FrameParser("device")
    stream = p.connect().encode() + b"".join(p.command(i, b).encode() for i, b in commands)
    frames = [*parser.feed(stream), *parser.drain()]
    for now, frame in enumerate(frames):
        answers = board.handle(frame, now * 0.1)
        assert answers[0].control in (p.Control.ACK, p.Control.NACK)
        host = FrameParser(layout=layout(board.state.mode.sensors, board.state.mode.ahrs))
        due = board.due(now * 0.1 + 0.05)
        assert len(host.feed(b"".join(due))) == len(due)  # what it sends parses cleanly
