"""Replay: a recording source with a clock (speed, pause, resume, seek, loop).

The replay emits the chunks of a :class:`~.recording.RecordingSource` (a fixed grid), each
when the playback clock reaches the time of its last sample. The clock runs at ``speed``
times real time, 0.1× to 1000×, or :data:`AS_FAST_AS_POSSIBLE` (``math.inf``); while paused
it stands still. Control methods may be called from other tasks of the same event loop
while a consumer iterates.

Seek (``seek(offset_s)``, seconds from the start of the recording) keeps the pipeline exact:
afterwards, the consumer must have seen exactly the chunks an uninterrupted run would have
emitted by that time, in the same chunks. Forward, the chunks in between follow at once
with ``catch_up=True``; backward, a :class:`~.base.Rewind` comes first (drop all state), then
the chunks from the start, also marked ``catch_up``. A consumer that keeps snapshots (see
:class:`~.track.TrackerRunner`) can skip the catch-up chunks it has a snapshot for.

With ``loop`` the replay starts over at the end (a Rewind to the start, no catch-up);
otherwise it ends with :class:`~.base.EndOfStream`. ``close()`` ends it at once.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import math
import time
from collections.abc import AsyncIterator, Callable

from ..samples import Recording
from .base import EndOfStream, Rewind, SourceError, SourceEvent, SourceInfo
from .recording import CHUNK_S, RecordingSource

AS_FAST_AS_POSSIBLE = math.inf
MIN_SPEED, MAX_SPEED = 0.1, 1000.0


class Replay:
    """A replay of one recording; iterate it once (``async for event in replay``)."""

    def __init__(self, recording: Recording | RecordingSource, *, speed: float = 1.0,
                 loop: bool = False, chunk_s: float = CHUNK_S,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._source = recording if isinstance(recording, RecordingSource) else \
            RecordingSource(recording, chunk_s=chunk_s)
        self._clock = clock
        self._speed = _checked_speed(speed)
        self.loop = loop
        self._paused = False
        self._closed = False
        self._next = 0  # next chunk to emit
        self._catch_up_until = 0  # chunks below this index are emitted as catch-up
        self._rewind: Rewind | None = None
        self._base_position = 0.0  # playback position (s from start) at _base_wall
        self._base_wall = clock()
        self._changed = asyncio.Event()
        self._info = dataclasses.replace(self._source.info, kind="replay")

    # --- state ------------------------------------------------------------------------

    @property
    def info(self) -> SourceInfo:
        return self._info

    @property
    def source(self) -> RecordingSource:
        return self._source

    @property
    def speed(self) -> float:
        return self._speed

    @property
    def paused(self) -> bool:
        return self._paused

    @property
    def position_s(self) -> float:
        """Seconds from the start up to the last sample emitted (0 before the first)."""
        return float(self._source.chunk_end_s[self._next - 1]) if self._next else 0.0

    @property
    def duration_s(self) -> float:
        return self._source.duration_s

    # --- controls -----------------------------------------------------------------------

    def set_speed(self, speed: float) -> None:
        """0.1 to 1000 times real time, or ``math.inf`` for as fast as possible."""
        speed = _checked_speed(speed)
        self._rebase()
        self._speed = speed
        self._wake()

    def pause(self) -> None:
        if not self._paused:
            self._rebase()
            self._paused = True
            self._wake()

    def resume(self) -> None:
        if self._paused:
            self._base_wall = self._clock()
            self._paused = False
            self._wake()

    def seek(self, offset_s: float) -> bool:
        """Go to ``offset_s`` seconds from the start (clamped to the recording). Returns
        whether a Rewind is added to the stream (one still waiting stands for both)."""
        if not math.isfinite(offset_s):
            raise SourceError(f"cannot seek to {offset_s}")
        offset_s = min(max(offset_s, 0.0), self.duration_s)
        target = self._source.chunks_until(offset_s)
        added = False
        if target < self._next:
            added = self._rewind is None
            self._rewind = Rewind(self._source.t0 + offset_s)
            self._next = 0
        self._catch_up_until = max(target, self._next)
        self._base_position, self._base_wall = offset_s, self._clock()
        self._wake()
        return added

    def close(self) -> None:
        """End the stream (the iterator yields EndOfStream("closed"))."""
        self._closed = True
        self._wake()

    # --- iteration ----------------------------------------------------------------------

    async def __aiter__(self) -> AsyncIterator[SourceEvent]:
        self._base_wall = self._clock()
        while True:
            if self._closed:
                yield EndOfStream("closed", t=self._last_t())
                return
            if self._rewind is not None:
                rewind, self._rewind = self._rewind, None
                yield rewind
                continue
            if self._next < self._catch_up_until:
                self._next += 1
                yield self._source.chunk(self._next - 1, catch_up=True)
                continue
            if self._next >= self._source.chunks:
                if not self.loop:
                    yield EndOfStream("end of recording", t=self._last_t())
                    return
                self._restart()
                continue
            wait = self._wait_for(self._next)
            if wait > 0:
                await self._sleep(wait)
                continue
            self._next += 1
            yield self._source.chunk(self._next - 1)

    def _wait_for(self, j: int) -> float:
        """Wall seconds until chunk ``j`` is due (inf while paused, 0 when due)."""
        if self._paused:
            return math.inf
        if self._speed == AS_FAST_AS_POSSIBLE:
            return 0.0
        due = float(self._source.chunk_end_s[j])
        ahead = due - self._position()
        return max(ahead / self._speed, 0.0)

    async def _sleep(self, seconds: float) -> None:
        """Sleep until ``seconds`` pass or a control changes something."""
        self._changed.clear()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._changed.wait(),
                                   None if math.isinf(seconds) else seconds)

    def _position(self) -> float:
        if self._paused or self._speed == AS_FAST_AS_POSSIBLE:
            return self._base_position
        return self._base_position + (self._clock() - self._base_wall) * self._speed

    def _rebase(self) -> None:
        self._base_position = self._position() if self._speed != AS_FAST_AS_POSSIBLE \
            else self.position_s
        self._base_wall = self._clock()

    def _restart(self) -> None:
        """Loop: back to the start, as a rewind without catch-up."""
        self._rewind = Rewind(self._source.t0)
        self._next = self._catch_up_until = 0
        self._base_position, self._base_wall = 0.0, self._clock()

    def _last_t(self) -> float | None:
        return self._source.t0 + self.position_s if self._next else None

    def _wake(self) -> None:
        self._changed.set()


def _checked_speed(speed: float) -> float:
    if speed == AS_FAST_AS_POSSIBLE:
        return speed
    if not (isinstance(speed, int | float) and MIN_SPEED <= speed <= MAX_SPEED):
        raise SourceError(f"replay speed must be {MIN_SPEED:g} to {MAX_SPEED:g} times real "
                          f"time, or inf (as fast as possible), not {speed!r}")
    return float(speed)
