"""Replay sessions: a recording played by the replay clock, through the pipeline, to one client.

The clock is :class:`pdr.sources.replay.Replay` (speed, pause, seek on a fixed chunk grid),
so seeking is exact: after a seek the pipeline has seen exactly the chunks an uninterrupted
run would have seen. The session feeds those chunks to a tracker set up as
:func:`pdr.pipeline.analyze.make_tracker` sets it up for ``pdr analyze``, so the steps of
a replay are the steps of the analysis.

The client's controls (:data:`~.messages.ClientMessage`): ``play``, ``pause``, ``seek``
(recording clock, s), ``speed`` (0: as fast as possible, else 0.1 to 1000) and
``settings`` (a partial tree over the current run's). A settings change starts a new *run*:
a ``run`` message, then the new track from the start to the current position as catch-up
events, then on as before; the previous run's track stays valid for comparison. A seek back
sends ``rewind`` (drop this run's track) and the catch-up from the start.

As fast as possible, the session is paced by its client: it waits while the client's queue
is more than half full (a stalled client is disconnected by the endpoint).
"""

from __future__ import annotations

import asyncio
import dataclasses
import math
import time
from collections import deque
from collections.abc import Callable
from typing import Literal

from ..analysis_inputs import Inputs
from ..errors import PdrError
from ..pipeline.analyze import make_tracker
from ..pipeline.tracker import Event, Tracker
from ..samples import Recording
from ..settings import Settings, with_changes
from ..sources.base import (
    EndOfStream,
    Rewind,
    SampleBatch,
    SourceError,
    SourceEvent,
    concat_batches,
)
from ..sources.recording import RecordingSource
from ..sources.replay import AS_FAST_AS_POSSIBLE, Replay
from .events import track_messages
from .hub import ClientQueue, Envelope
from .messages import (
    ClientMessage,
    PauseControl,
    PlayControl,
    ProblemMessage,
    RecordingSummary,
    RewindMessage,
    RunMessage,
    SeekControl,
    SessionMessage,
    SettingsControl,
    SpeedControl,
    StatusMessage,
)
from .problems import ApiError
from .settings_input import parse_settings

#: Chunk grid of the replay clock (s of samples).
CHUNK_S = 0.1
#: Most samples fed to the pipeline at once when chunks are joined.
MAX_JOIN_SAMPLES = 20_000
#: Batches at least this large run in a worker thread, so the event loop stays responsive.
THREAD_SAMPLES = 2_000
#: Least wall time between two status messages while playing (s).
STATUS_INTERVAL_S = 0.25


class _Inbox:
    """Source events waiting for the session, bounded (the pump waits when it is full)."""

    def __init__(self, maxsize: int = 256) -> None:
        self._items: deque[SourceEvent] = deque()
        self._maxsize = maxsize
        self._ready = asyncio.Event()
        self._room = asyncio.Event()
        self._room.set()

    async def put(self, event: SourceEvent) -> None:
        await self._room.wait()
        self._items.append(event)
        self._ready.set()
        if len(self._items) >= self._maxsize:
            self._room.clear()

    async def get(self) -> SourceEvent:
        while not self._items:
            self._ready.clear()
            await self._ready.wait()
        return self.take()

    def take(self) -> SourceEvent:
        event = self._items.popleft()
        self._room.set()
        return event

    def peek(self) -> SourceEvent | None:
        return self._items[0] if self._items else None


class _Run:
    """One run of the pipeline: its number, settings and tracker."""

    def __init__(self, number: int, settings: Settings, tracker: Tracker) -> None:
        self.number, self.settings, self.tracker = number, settings, tracker


class ReplaySession:
    """One client's replay of one recording."""

    def __init__(self, recording: Recording, summary: RecordingSummary, inputs: Inputs,
                 queue: ClientQueue, *, speed: float = 1.0, autoplay: bool = False,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.recording = recording
        self.summary = summary
        self.inputs = inputs
        self.queue = queue
        self.start = inputs.start
        self._source = RecordingSource(recording, chunk_s=CHUNK_S)
        self._speed = speed
        self._playing = autoplay
        self._clock = clock
        self.run = _Run(1, inputs.settings, self._tracker(inputs.settings))
        self._pending_settings: Settings | None = None
        self._replay: Replay | None = None
        self._inbox = _Inbox()
        self._pump: asyncio.Task[None] | None = None
        self._ended = False  # the end of the recording was processed
        self._exhausted = False  # the clock has yielded its EndOfStream
        self._deferred: list[Callable[[], None]] = []  # controls waiting for the end, in order
        self._catch_up_to: float = recording.t[0].item()  # where the client last asked to be
        self._rewinds_due = 0  # Rewinds the clock has still to deliver
        self._fed = False  # a batch was fed since the run (re)started
        self.t: float = recording.t[0].item()  # time of the last sample fed
        self._last_status = -math.inf

    # --- life -------------------------------------------------------------------------------

    def open(self) -> None:
        """Send the session and its first run and start the clock, once. Before the client's
        first control: one taken before found no clock (a seek was lost) and was answered
        before the session."""
        if self._replay is not None:
            return
        self._send(SessionMessage(
            recording=self.summary, run=self.run.number,
            settings=self.run.settings.model_dump(mode="json"), start=self.start,
            heading_deg=self.inputs.heading_deg), droppable=False)
        self._send(RunMessage(run=self.run.number, previous=None,
                              settings=self.run.settings.model_dump(mode="json"), t=self.t),
                   droppable=False)
        self._start_replay(0.0)
        self._status(force=True)

    async def serve(self) -> None:
        """Run until cancelled: open (if not yet), then stream events as the clock says."""
        self.open()
        try:
            while True:
                event = await self._inbox.get()
                await self._handle(self._joined(event))
        finally:
            self.close()

    def close(self) -> None:
        if self._replay is not None:
            self._replay.close()
        if self._pump is not None:
            self._pump.cancel()

    # --- controls ---------------------------------------------------------------------------

    def control(self, message: ClientMessage) -> None:
        """Apply a client's control; a bad value is answered with a ``problem`` message."""
        try:
            if isinstance(message, PlayControl):
                self._play()
            elif isinstance(message, PauseControl):
                self._pause()
            elif isinstance(message, SeekControl):
                self._seek(message.t)
            elif isinstance(message, SpeedControl):
                self._set_speed(message.value)
            elif isinstance(message, SettingsControl):
                self._change_settings(message.settings)
        except ApiError as error:
            self._send(ProblemMessage(kind="bad_message", message=error.problem.detail,
                                      field=error.problem.field), droppable=False)
        except (SourceError, PdrError) as error:
            self._send(ProblemMessage(kind="bad_message", message=str(error)), droppable=False)
        self._status(force=True)

    def _after_end(self, action: Callable[[], None]) -> bool:
        """Whether the clock has ended; then ``action`` runs once the end is processed, after
        the controls that came before it."""
        if self._exhausted and not self._ended:
            self._deferred.append(action)
            return True
        return False

    def _play(self) -> None:
        if self._after_end(self._play):
            return
        self._playing = True
        if self._ended:
            self._restart(0.0, None)
        elif self._replay is not None:
            self._replay.resume()

    def _pause(self) -> None:
        if self._deferred and self._after_end(self._pause):
            return  # after the controls that wait for the end (a play among them)
        self._playing = False
        if self._replay is not None:
            self._replay.pause()

    def _seek(self, t: float) -> None:
        if self._after_end(lambda: self._seek(t)):
            return
        offset = min(max(t - self._source.t0, 0.0), self._source.duration_s)
        self._catch_up_to = self._source.t0 + offset
        if self._ended:
            self._restart(offset, None)
        elif self._replay is not None:
            self._rewinds_due += self._replay.seek(offset)

    def _set_speed(self, value: float) -> None:
        speed = AS_FAST_AS_POSSIBLE if value == 0 else value
        if not (speed == AS_FAST_AS_POSSIBLE or 0.1 <= speed <= 1000):
            # checked here, in the protocol's terms (0, not the source's inf), while playing too
            raise SourceError(f"replay speed must be 0 (as fast as possible) or 0.1 to 1000, "
                              f"not {value:g}")
        if self._replay is not None and not self._ended:
            self._replay.set_speed(speed)
        self._speed = speed

    def _change_settings(self, changes: dict[str, object]) -> None:
        settings = parse_settings(changes, self.run.settings)
        if self.inputs.site:  # the map's north and the truth's mounting hold, as in analysis
            settings = with_changes(settings, self.inputs.site)
        self._tracker(settings)  # a mounting the recording cannot use fails here, not later
        if self._after_end(lambda: self._change_settings(changes)):
            return
        offset = self._position() - self._source.t0
        self._catch_up_to = self._source.t0 + offset
        if self._ended:
            self._restart(offset, settings, ended=True)
        elif not self._fed:
            self._new_run(settings)
        else:
            assert self._replay is not None
            self._pending_settings = settings
            self._rewinds_due += self._replay.seek(0.0)  # a Rewind first ...
            self._replay.seek(offset)  # ... then catch-up to where the client is

    def _position(self) -> float:
        """Where the client is: the place a seek or a new run is caught up to until the
        samples fed reach it, then the last sample fed. While a Rewind is still to come,
        the samples fed are from before the seek."""
        if self._rewinds_due:
            return self._catch_up_to
        return max(self.t, self._catch_up_to)

    # --- the clock --------------------------------------------------------------------------

    def _start_replay(self, offset: float) -> None:
        speed = self._speed
        replay = Replay(self._source, speed=speed)
        if not self._playing:
            replay.pause()
        if offset > 0:
            replay.seek(offset)
        self._replay = replay
        self._ended = self._exhausted = False
        self._rewinds_due = 0
        self._pump = asyncio.get_running_loop().create_task(self._pump_events(replay))

    async def _pump_events(self, replay: Replay) -> None:
        async for event in replay:
            if isinstance(event, EndOfStream):
                self._exhausted = True
            await self._inbox.put(event)

    def _restart(self, offset: float, settings: Settings | None, *, ended: bool = False) -> None:
        """After the end: a fresh clock from the start, caught up to ``offset``."""
        if settings is not None:
            self._new_run(settings)
        else:
            self._rewind_run()
        self.t = self._source.t0  # as after a Rewind: nothing of the new clock is fed yet
        self._playing = self._playing and not ended
        self._start_replay(offset)

    def _new_run(self, settings: Settings) -> None:
        previous = self.run.number
        self.run = _Run(previous + 1, settings, self._tracker(settings))
        self._fed = False
        self._send(RunMessage(run=self.run.number, previous=previous,
                              settings=settings.model_dump(mode="json"), t=self._catch_up_to),
                   droppable=False)

    def _rewind_run(self) -> None:
        self.run.tracker = self._tracker(self.run.settings)
        self._fed = False
        self._send(RewindMessage(run=self.run.number, t=self._catch_up_to), droppable=False)

    def _tracker(self, settings: Settings) -> Tracker:
        """A tracker for a run: as the analysis makes it, with the recording's fixes."""
        tracker = make_tracker(self.recording, settings, start=self.start,
                               heading_deg=self.inputs.heading_deg, walls=self.inputs.walls)
        for fix in self.inputs.fixes:
            tracker.fix(*fix)
        return tracker

    # --- events -----------------------------------------------------------------------------

    def _joined(self, event: SourceEvent) -> SourceEvent:
        """Join the sample batches already waiting behind ``event`` (same catch-up kind)."""
        if not isinstance(event, SampleBatch):
            return event
        batches = [event]
        size = len(event)
        while size < MAX_JOIN_SAMPLES:
            following = self._inbox.peek()
            if not isinstance(following, SampleBatch) or following.catch_up != event.catch_up:
                break
            batches.append(following)
            self._inbox.take()
            size += len(following)
        if len(batches) == 1:
            return event
        return dataclasses.replace(concat_batches(batches), catch_up=event.catch_up)

    async def _handle(self, event: SourceEvent) -> None:
        if isinstance(event, SampleBatch):
            await self._feed(event)
        elif isinstance(event, Rewind):
            self.t = self._source.t0  # nothing of the new start is fed yet
            self._rewinds_due = max(self._rewinds_due - 1, 0)
            if self._pending_settings is not None:
                settings, self._pending_settings = self._pending_settings, None
                self._new_run(settings)
            else:
                self._rewind_run()
                if self._catch_up_to <= self._source.t0:
                    # back to the start: no catch-up status will confirm the seek
                    self._status(force=True)
        elif isinstance(event, EndOfStream):
            if event.reason == "closed":
                return
            self._publish(self.run.tracker.finish(), catch_up=False)
            self._ended = True
            self._playing = False
            self._status(force=True)
            deferred, self._deferred = self._deferred, []
            for action in deferred:
                action()
            if deferred:
                self._status(force=True)

    async def _feed(self, batch: SampleBatch) -> None:
        run = self.run
        self._fed = True
        if len(batch) >= THREAD_SAMPLES:
            envelopes = await asyncio.to_thread(self._process, run, batch)
        else:
            envelopes = self._process(run, batch)
        if run is not self.run:
            return  # superseded while the worker ran (cannot happen: one consumer)
        for envelope in envelopes:
            self.queue.put(envelope)
        self.t = batch.t_end
        # during a catch-up every status counts (the last one confirms a seek, also while
        # paused); statuses coalesce in the client's queue, so this costs little
        self._status(force=batch.catch_up)
        if self._speed == AS_FAST_AS_POSSIBLE or batch.catch_up:
            await self.queue.wait_for_room()

    def _process(self, run: _Run, batch: SampleBatch) -> list[Envelope]:
        events = run.tracker.feed(batch.t, batch.acc, batch.gyro, batch.mag)
        return self._envelopes(events, run.number, batch.catch_up)

    def _publish(self, events: list[Event], *, catch_up: bool) -> None:
        for envelope in self._envelopes(events, self.run.number, catch_up):
            self.queue.put(envelope)

    @staticmethod
    def _envelopes(events: list[Event], run: int, catch_up: bool) -> list[Envelope]:
        return [Envelope.of(m, droppable=m.type in ("heading", "signal"))
                for m in track_messages(events, run=run, catch_up=catch_up)]

    # --- messages ---------------------------------------------------------------------------

    def state(self) -> Literal["playing", "paused", "ended"]:
        if self._ended:
            return "ended"
        return "playing" if self._playing else "paused"

    def _status(self, *, force: bool = False) -> None:
        now = self._clock()
        if not force and now - self._last_status < STATUS_INTERVAL_S:
            return
        self._last_status = now
        speed = 0.0 if self._speed == AS_FAST_AS_POSSIBLE else self._speed
        self._send(StatusMessage(state=self.state(), t=self.t,
                                 t0=self._source.t0,
                                 t_end=self._source.t0 + self._source.duration_s,
                                 speed=speed, run=self.run.number,
                                 dropped=self.queue.stats.dropped), key="status")

    def _send(self, message: StatusMessage | SessionMessage | RunMessage | RewindMessage
              | ProblemMessage, *, key: str | None = None, droppable: bool = True) -> None:
        self.queue.put(Envelope.of(message, key=key, droppable=droppable))
