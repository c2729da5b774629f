"""LiveSource over a device session (the in-memory line of test_inemo_session): events,
joined batches, the end when the port does not come back, and close."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
from test_inemo_session import Line, acquiring

from pdr.inemo.errors import DeviceError
from pdr.sources.base import EndOfStream, Problem, SampleBatch, SourceEvent
from pdr.sources.live import LiveSource, _joined


def test_live_source_yields_batches_and_ends_when_closed() -> None:
    line = Line()
    session = acquiring(line)
    live = LiveSource(session, name="board-1")
    assert live.info.name == "board-1" and live.info.rate_hz == 50 and live.info.has_mag

    async def scenario() -> list[SourceEvent]:
        events: list[SourceEvent] = []
        async for event in live:
            events.append(event)
            if line.now > 1.0:
                live.close()
        return events

    events = asyncio.run(scenario())
    assert isinstance(events[-1], EndOfStream) and events[-1].reason == "closed"
    samples = [e for e in events if isinstance(e, SampleBatch)]
    assert sum(len(b) for b in samples) >= 45
    assert session.state == "closed" and not line.board.state.connected


def test_live_source_ends_when_the_port_does_not_come_back() -> None:
    line = Line()
    session = acquiring(line, reconnect_timeout_s=0.5)
    live = LiveSource(session)

    async def scenario() -> list[SourceEvent]:
        events: list[SourceEvent] = []
        async for event in live:
            events.append(event)
            if line.now > 0.3:
                line.plugged = False
        return events

    events = asyncio.run(scenario())
    problems = [e.kind for e in events if isinstance(e, Problem)]
    assert problems == ["disconnected", "device_error"]
    assert isinstance(events[-1], EndOfStream) and events[-1].reason == "device lost"


def test_a_board_that_cannot_be_opened_leaves_no_log(tmp_path: Path) -> None:
    # each failed connect left a log with a header only, which every server start then
    # tried (and failed) to keep as a recording, for ever
    def opener(path: str) -> object:
        raise OSError(2, "No such file or directory")

    for _ in range(2):
        with pytest.raises(DeviceError, match="cannot open the serial port"):
            LiveSource.open("/dev/ttyACM9", record_to=tmp_path / "live", opener=opener)
    assert list((tmp_path / "live").iterdir()) == []


def test_batches_of_one_poll_are_joined() -> None:
    import numpy as np

    def batch(i: int) -> SampleBatch:
        return SampleBatch(t=np.array([i / 50]), acc=np.zeros((1, 3)), index=i)

    problem = Problem("lost_frames", "lost", count=1)
    joined = _joined([batch(0), batch(1), problem, batch(2)])
    assert [type(e).__name__ for e in joined] == ["SampleBatch", "Problem", "SampleBatch"]
    first = joined[0]
    assert isinstance(first, SampleBatch) and len(first) == 2 and first.index == 0
