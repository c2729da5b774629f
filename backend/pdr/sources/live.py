"""A live board as a source: a :class:`~pdr.inemo.session.DeviceSession` polled in a thread.

:meth:`LiveSource.open` sets up the usual case: a session on a serial path with an output
mode, recorded as it arrives to a GUI log in ``recordings/`` (formats §2, via
:class:`~pdr.inemo.recorder.InemoLogWriter`), acquisition started. Iterating yields the
session's events (samples of one poll joined into one batch, problems as they come);
:meth:`close` stops the board, closes the port and the log, and ends the stream. A port that
does not come back within the session's ``reconnect_timeout_s`` ends the stream with a
``device_error`` problem.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from pathlib import Path

from ..inemo.errors import DeviceError
from ..inemo.output_mode import OutputMode, Sensor
from ..inemo.recorder import InemoLogWriter, roles_for
from ..inemo.session import DeviceSession
from .base import EndOfStream, Problem, SampleBatch, SourceEvent, SourceInfo, concat_batches

POLL_S = 0.1
RECORDINGS = Path("recordings")


class LiveSource:
    """Events of one device session; the session must be open (and usually acquiring)."""

    def __init__(self, session: DeviceSession, *, name: str | None = None,
                 poll_s: float = POLL_S) -> None:
        self.session = session
        self.poll_s = poll_s
        mode = session.mode
        self._info = SourceInfo(name=name or session.path, rate_hz=mode.effective_rate_hz,
                                has_gyro=Sensor.GYRO in mode.sensors,
                                has_mag=Sensor.MAG in mode.sensors, mounting="inemo-waist",
                                kind="live")
        self._closed = False

    @classmethod
    def open(cls, port: str, mode: OutputMode | None = None, *,
             record_to: str | Path | None = RECORDINGS, **session_options: object) -> LiveSource:
        """Open a session on ``port``, record it to a new log in ``record_to`` (None: do not
        record), start acquisition. A board that cannot be opened leaves no log behind
        (unless samples came before it failed)."""
        mode = mode or OutputMode()
        recorder = None
        if record_to is not None:
            recorder = InemoLogWriter.create(record_to, roles_for(mode))
        session = DeviceSession(port, mode, recorder=recorder,
                                **session_options)  # type: ignore[arg-type]
        try:
            session.open()
            session.start()
        except BaseException:
            try:
                session.close()
            finally:
                if recorder is not None and not recorder.samples_written:
                    recorder.path.unlink(missing_ok=True)
            raise
        return cls(session)

    @property
    def info(self) -> SourceInfo:
        return self._info

    @property
    def log_path(self) -> Path | None:
        recorder = self.session.recorder
        return None if recorder is None else recorder.path

    def close(self) -> None:
        """Stop after the current poll; the iterator then yields EndOfStream("closed")."""
        self._closed = True

    async def __aiter__(self) -> AsyncIterator[SourceEvent]:
        try:
            while not self._closed:
                try:
                    events = await asyncio.to_thread(self.session.poll, self.poll_s)
                except DeviceError as exc:
                    yield Problem("device_error", str(exc))
                    yield EndOfStream("device lost")
                    return
                for event in _joined(events):
                    yield event
            await asyncio.to_thread(self.session.close)
            yield EndOfStream("closed")
        finally:
            if self.session.state != "closed":
                self.session.close()


def _joined(events: list[SourceEvent]) -> list[SourceEvent]:
    """Consecutive sample batches of one poll as one batch; other events in place."""
    out: list[SourceEvent] = []
    run: list[SampleBatch] = []
    for event in events:
        if isinstance(event, SampleBatch):
            run.append(event)
            continue
        if run:
            out.append(concat_batches(run) if len(run) > 1 else run[0])
            run = []
        out.append(event)
    if run:
        out.append(concat_batches(run) if len(run) > 1 else run[0])
    return out
