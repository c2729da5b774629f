"""Recording source, replay clock (speed, pause, resume, seek, loop) and the tracker runner.

The key property: after any seek the pipeline's output is exactly (==, not approximately)
what an uninterrupted run gives, with the ``thesis`` preset whose results depend on chunk
boundaries, so the test also proves that chunks stay on their grid.
"""

from __future__ import annotations

import asyncio
import math
import time

import numpy as np
import pytest

from pdr import settings
from pdr.pipeline.tracker import DisturbanceEvent, StepEvent
from pdr.sources.base import EndOfStream, Rewind, SampleBatch, SourceError, SourceEvent
from pdr.sources.recording import RecordingSource
from pdr.sources.replay import AS_FAST_AS_POSSIBLE, Replay
from pdr.sources.track import TrackerRunner, run
from pdr.synthetic import walk

REC = walk(duration_s=60.0, rate_hz=50.0, turn_rate_dps=9.0, noise=0.3, seed=2,
           field_bump_uT=25.0).recording
THESIS = settings.preset("thesis")


def steps(runner: TrackerRunner) -> list[object]:
    return [e for e in runner.events if isinstance(e, StepEvent | DisturbanceEvent)]


def uninterrupted() -> TrackerRunner:
    source = RecordingSource(REC)
    return asyncio.run(run(source, source.info, THESIS))


REFERENCE = uninterrupted()


async def drain(replay: Replay, runner: TrackerRunner | None = None,
                controls: dict[int, object] | None = None) -> list[SourceEvent]:
    """Consume a replay; ``controls`` maps an event number to a callable run before it."""
    events: list[SourceEvent] = []
    async for event in replay:
        events.append(event)
        if runner is not None:
            runner.apply(event)
        action = (controls or {}).get(len(events))
        if callable(action):
            action()
        if isinstance(event, EndOfStream):
            break
    return events


def test_recording_source_chunks_on_a_grid() -> None:
    source = RecordingSource(REC, chunk_s=0.1)
    assert source.chunk_samples == 5 and source.chunks == 600
    events = asyncio.run(drain(Replay(source, speed=AS_FAST_AS_POSSIBLE)))
    batches = [e for e in events if isinstance(e, SampleBatch)]
    assert [b.index for b in batches] == list(range(0, 3000, 5))
    np.testing.assert_array_equal(np.concatenate([b.t for b in batches]), REC.t)
    assert isinstance(events[-1], EndOfStream) and events[-1].reason == "end of recording"
    assert source.info.rate_hz == pytest.approx(50.0) and source.info.has_mag


def test_the_reference_run_counts_steps() -> None:
    assert len([e for e in steps(REFERENCE) if isinstance(e, StepEvent)]) > 80


def test_speed_paces_the_stream() -> None:
    short = REC.slice(0, 100)  # 2 s
    started = time.monotonic()
    asyncio.run(drain(Replay(short, speed=20.0)))
    elapsed = time.monotonic() - started
    assert 0.08 <= elapsed < 2.0  # 2 s at 20× is 0.1 s (generous upper bound for CI)


def test_speed_limits() -> None:
    for bad in (0.05, 2000.0, -1.0, math.nan):
        with pytest.raises(SourceError, match=r"0\.1 to 1000 times real time"):
            Replay(REC, speed=bad)
    replay = Replay(REC, speed=0.1)
    replay.set_speed(1000.0)
    replay.set_speed(AS_FAST_AS_POSSIBLE)
    assert replay.speed == math.inf


def test_pause_and_resume() -> None:
    async def scenario() -> tuple[float, int, list[SourceEvent]]:
        replay = Replay(REC.slice(0, 200), speed=AS_FAST_AS_POSSIBLE)
        got: list[SourceEvent] = []

        async def consume() -> None:
            async for event in replay:
                got.append(event)
                if len(got) == 3:
                    replay.pause()
                if isinstance(event, EndOfStream):
                    return

        task = asyncio.create_task(consume())
        await asyncio.sleep(0.2)
        held = len(got)
        position = replay.position_s
        replay.resume()
        await asyncio.wait_for(task, 5.0)
        return position, held, got

    position, held, got = asyncio.run(scenario())
    assert held == 3 and position == pytest.approx(0.28)
    assert isinstance(got[-1], EndOfStream) and len(got) == 41


@pytest.mark.parametrize("targets", [[30.0], [45.0, 12.3], [59.9, 0.0], [20.0, 40.0, 5.5]])
def test_seek_gives_exactly_the_uninterrupted_pipeline(targets: list[float]) -> None:
    source = RecordingSource(REC)
    replay = Replay(source, speed=AS_FAST_AS_POSSIBLE)
    runner = TrackerRunner(source.info, THESIS, snapshot_every_s=10.0)
    seeks = {40 + 25 * i: (lambda t=t: replay.seek(t)) for i, t in enumerate(targets)}
    events = asyncio.run(drain(replay, runner, seeks))
    assert any(isinstance(e, Rewind) for e in events) == any(
        t < (40 + 25 * i) * 0.1 for i, t in enumerate(targets))
    assert steps(runner) == steps(REFERENCE)
    assert runner.events == REFERENCE.events  # heading series too


def test_seek_state_equals_the_state_of_a_run_stopped_there() -> None:
    """The runner's step list right after a seek is a prefix of the reference."""
    source = RecordingSource(REC)
    replay = Replay(source, speed=AS_FAST_AS_POSSIBLE)
    runner = TrackerRunner(source.info, THESIS, snapshot_every_s=None)  # re-run from start
    states: list[list[object]] = []

    async def scenario() -> None:
        async for event in replay:
            runner.apply(event)
            if isinstance(event, SampleBatch) and event.index == 2000:
                replay.seek(25.0)
            if isinstance(event, SampleBatch) and event.catch_up and \
                    event.index + len(event) == source.chunks_until(25.0) * 5:
                states.append(steps(runner))
                replay.close()

    asyncio.run(scenario())
    assert runner.rewinds == 1 and states
    cut = [e for e in steps(REFERENCE) if getattr(e, "t", 0) <= REC.t[1249]]
    assert states[0] == cut


def test_snapshots_skip_catch_up_work() -> None:
    source = RecordingSource(REC)
    runner = TrackerRunner(source.info, THESIS, snapshot_every_s=10.0)
    replay = Replay(source, speed=AS_FAST_AS_POSSIBLE)
    fed: list[int] = []

    async def scenario() -> None:
        async for event in replay:
            runner.apply(event)
            if isinstance(event, SampleBatch) and event.catch_up and \
                    runner._fed == event.index + len(event):
                fed.append(event.index)
            if isinstance(event, SampleBatch) and event.index == 2500 and not runner.rewinds:
                replay.seek(35.0)
            if isinstance(event, EndOfStream):
                return

    asyncio.run(scenario())
    assert runner.rewinds == 1 and len(runner._snapshots) >= 5
    assert fed and min(fed) >= 1500  # fed from the snapshot at about 30 s, not from 0
    assert steps(runner) == steps(REFERENCE)


def test_loop_rewinds_to_the_start() -> None:
    short = REC.slice(0, 20)
    replay = Replay(short, speed=AS_FAST_AS_POSSIBLE, loop=True)
    events = asyncio.run(drain(replay, controls={15: replay.close}))
    kinds = [e.type for e in events]
    assert kinds[:5] == ["samples"] * 4 + ["rewind"]
    assert kinds[-1] == "end" and isinstance(events[4], Rewind) and events[4].t == short.t[0]
    assert [e.index for e in events[5:9] if isinstance(e, SampleBatch)] == [0, 5, 10, 15]


def test_seek_clamps_and_rejects_nonsense() -> None:
    replay = Replay(REC)
    replay.seek(-5.0)
    replay.seek(1e9)
    with pytest.raises(SourceError, match="cannot seek to nan"):
        replay.seek(math.nan)


def test_a_recording_source_needs_two_samples() -> None:
    with pytest.raises(SourceError, match="at least two samples"):
        RecordingSource(REC.slice(0, 1))
    with pytest.raises(SourceError, match="positive number of seconds"):
        RecordingSource(REC, chunk_s=0.0)
