"""Running the pipeline on any source: the consumer side of the source interface.

:class:`TrackerRunner` applies source events to a :class:`~pdr.pipeline.tracker.Tracker`:
sample batches are fed, a :class:`~.base.Rewind` starts over, :class:`~.base.EndOfStream`
closes the last step; problems are collected. It knows nothing of the source's kind.

Snapshots make a backward seek cheap without giving up exactness: every
``snapshot_every_s`` seconds of stream the runner keeps a copy of the tracker (pickled,
which is ten times faster than ``copy.deepcopy``) and how many events it had. On a Rewind to
``t`` it restores the latest snapshot taken at or before ``t`` and skips the catch-up
batches that snapshot already covers; the chunks after it are fed as before, so the state
is the one an uninterrupted run has. At most :data:`MAX_SNAPSHOTS` are kept: beyond that
every second one is dropped and the interval doubles. (Measured on one hour at 100 Hz: a
seek back to 50 min takes 0.3 s with snapshots, 9 s re-running from the start.)
"""

from __future__ import annotations

import copy
import pickle
from collections.abc import AsyncIterable
from dataclasses import dataclass

from ..pipeline.mounting import mounting_matrix
from ..pipeline.tracker import Event, Tracker
from ..settings import Settings
from .base import EndOfStream, Problem, Rewind, SampleBatch, SourceEvent, SourceInfo

SNAPSHOT_EVERY_S = 30.0
MAX_SNAPSHOTS = 64


@dataclass(frozen=True)
class _Snapshot:
    end_index: int  # samples fed
    t_end: float  # time of the last sample fed
    events: int  # events emitted so far
    tracker: bytes | Tracker  # pickled, or a deep copy


def make_tracker(info: SourceInfo, settings: Settings, *,
                 start: tuple[float, float] = (0.0, 0.0),
                 heading_deg: float | None = None) -> Tracker:
    """A tracker for a source's sensors, rate and declared mounting."""
    matrix = mounting_matrix(settings.mounting, info.mounting)
    return Tracker(settings, info.rate_hz, matrix, has_gyro=info.has_gyro,
                   has_mag=info.has_mag, start=start, heading_deg=heading_deg)


class TrackerRunner:
    """Feeds one source's events to a tracker; ``events`` holds the pipeline's output."""

    def __init__(self, info: SourceInfo, settings: Settings, *,
                 snapshot_every_s: float | None = SNAPSHOT_EVERY_S,
                 start: tuple[float, float] = (0.0, 0.0),
                 heading_deg: float | None = None) -> None:
        self._info, self._settings = info, settings
        self._start, self._heading = start, heading_deg
        self._every = snapshot_every_s
        self.tracker = self._new()
        self.events: list[Event] = []
        self.problems: list[Problem] = []
        self.ended: EndOfStream | None = None
        self._snapshots: list[_Snapshot] = []
        self._fed = 0  # samples fed since the (last) start
        self._skip_until = 0  # catch-up batches below this sample index are covered
        self.rewinds = 0
        self._t_first: float | None = None

    def apply(self, event: SourceEvent) -> list[Event]:
        """One source event; returns the pipeline events it produced."""
        if isinstance(event, SampleBatch):
            return self._feed(event)
        if isinstance(event, Rewind):
            self._rewind(event.t)
            return []
        if isinstance(event, Problem):
            self.problems.append(event)
            return []
        self.ended = event
        out = self.tracker.finish()
        self.events.extend(out)
        return out

    def _feed(self, batch: SampleBatch) -> list[Event]:
        if batch.catch_up and batch.index < self._skip_until:
            return []
        out = self.tracker.feed(batch.t, batch.acc, batch.gyro, batch.mag)
        self.events.extend(out)
        self._fed = batch.index + len(batch)
        self._maybe_snapshot(batch)
        return out

    def _maybe_snapshot(self, batch: SampleBatch) -> None:
        if self._every is None or not len(batch):
            return
        if self._t_first is None:
            self._t_first = float(batch.t[0])
        last = self._snapshots[-1].t_end if self._snapshots else self._t_first
        if batch.t_end - last >= self._every and \
                (not self._snapshots or self._snapshots[-1].end_index < self._fed):
            self._snapshots.append(_Snapshot(self._fed, batch.t_end, len(self.events),
                                             _freeze(self.tracker)))
            if len(self._snapshots) > MAX_SNAPSHOTS:
                del self._snapshots[1::2]
                self._every *= 2

    def _rewind(self, t: float) -> None:
        self.rewinds += 1
        usable = [s for s in self._snapshots if s.t_end <= t]
        if not usable:
            self.tracker, self._fed, self._skip_until = self._new(), 0, 0
            del self.events[:]
            return
        snap = usable[-1]
        self.tracker = _thaw(snap.tracker)
        del self.events[snap.events:]
        self._fed = self._skip_until = snap.end_index

    def _new(self) -> Tracker:
        return make_tracker(self._info, self._settings, start=self._start,
                            heading_deg=self._heading)


def _freeze(tracker: Tracker) -> bytes | Tracker:
    """The tracker's whole state: pickled, or a deep copy if it cannot be pickled."""
    try:
        return pickle.dumps(tracker, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return copy.deepcopy(tracker)


def _thaw(frozen: bytes | Tracker) -> Tracker:
    """A fresh tracker from a snapshot (which stays untouched)."""
    tracker = pickle.loads(frozen) if isinstance(frozen, bytes) else copy.deepcopy(frozen)
    assert isinstance(tracker, Tracker)
    return tracker


async def run(source: AsyncIterable[SourceEvent], info: SourceInfo, settings: Settings, *,
              snapshot_every_s: float | None = SNAPSHOT_EVERY_S) -> TrackerRunner:
    """Consume a whole source through a :class:`TrackerRunner` (tests, batch tools)."""
    runner = TrackerRunner(info, settings, snapshot_every_s=snapshot_every_s)
    async for event in source:
        runner.apply(event)
        if isinstance(event, EndOfStream):
            break
    return runner
