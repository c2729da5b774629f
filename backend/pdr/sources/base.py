"""The one source interface: an async iterator of typed events (architecture: "Sources").

Live boards, the emulator, recordings and replays all look the same to what follows: a
:class:`Source` has :attr:`~Source.info` (what its samples will hold, known before the
first one) and yields :data:`SourceEvent` objects:

* :class:`SampleBatch` time-stamped samples in SI units, device frame (as
  :class:`~pdr.samples.Recording`: s, m/s², rad/s, µT);
* :class:`Problem` something the consumer should know: lost frames, discarded bytes,
  a disconnection, a reconnection, a refused command;
* :class:`Rewind` the stream restarts from its beginning (a replay seeked): drop all state;
  the :class:`SampleBatch` events that follow with ``catch_up=True`` replay the history, in
  the same chunks as before, up to the new position, as fast as they can be consumed;
* :class:`EndOfStream` the last event.

The consumer never needs to know which kind of source it has.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Mapping
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from ..errors import PdrError
from ..samples import FloatArray, Recording

ProblemKind = Literal["lost_frames", "counter_jump", "discarded_bytes", "disconnected",
                      "reconnected", "device_error", "source_error", "recording_failed",
                      "recording_resumed"]


class SourceError(PdrError):
    """A source was used wrongly (a bad speed, seek target or a closed source)."""


@dataclass(frozen=True)
class SourceInfo:
    """What a source's samples hold, known before the first batch (to set up a tracker)."""

    name: str
    rate_hz: float
    has_gyro: bool
    has_mag: bool
    mounting: str = "unknown"
    kind: str = "recording"  # "recording", "replay", "live"


@dataclass(frozen=True, eq=False)
class SampleBatch:
    """Consecutive samples: ``t`` (N,) seconds; ``acc`` (N, 3) m/s²; ``gyro`` rad/s and
    ``mag`` µT (N, 3) or None. ``channels`` holds extra per-sample arrays (for a live board:
    ``counter``, ``lost_before`` (frames lost just before each), ``host_t`` (arrival, s,
    same origin as ``t``), ``pressure_pa``, ``temperature_c``). ``index`` is the
    position of the first sample in the stream (samples since its beginning)."""

    t: FloatArray
    acc: FloatArray
    gyro: FloatArray | None = None
    mag: FloatArray | None = None
    channels: Mapping[str, FloatArray] = field(default_factory=dict)
    index: int = 0
    catch_up: bool = False
    type: Literal["samples"] = field(default="samples", init=False)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    @classmethod
    def of(cls, recording: Recording, start: int, stop: int, *,
           catch_up: bool = False) -> SampleBatch:
        """Samples ``start:stop`` of a recording."""
        return cls(t=recording.t[start:stop], acc=recording.acc[start:stop],
                   gyro=None if recording.gyro is None else recording.gyro[start:stop],
                   mag=None if recording.mag is None else recording.mag[start:stop],
                   index=start, catch_up=catch_up)


@dataclass(frozen=True)
class Problem:
    """Something went wrong but the stream goes on. ``t`` is the stream time (s) when known,
    ``count`` how many frames or bytes, ``gap_s`` the length of a gap in the samples."""

    kind: ProblemKind
    message: str
    t: float | None = None
    count: int = 0
    gap_s: float | None = None
    type: Literal["problem"] = field(default="problem", init=False)


@dataclass(frozen=True)
class Rewind:
    """The stream starts again from its beginning; catch-up batches up to ``t`` follow."""

    t: float
    type: Literal["rewind"] = field(default="rewind", init=False)


@dataclass(frozen=True)
class EndOfStream:
    """No more events. ``reason``: e.g. ``"end of recording"``, ``"closed"``."""

    reason: str
    t: float | None = None
    type: Literal["end"] = field(default="end", init=False)


SourceEvent = SampleBatch | Problem | Rewind | EndOfStream


class Source(Protocol):
    """Anything that yields :data:`SourceEvent` objects (live board, recording, replay)."""

    @property
    def info(self) -> SourceInfo: ...

    def __aiter__(self) -> AsyncIterator[SourceEvent]: ...


def concat_batches(batches: list[SampleBatch]) -> SampleBatch:
    """Several consecutive batches as one (for tests and for recorders)."""
    if not batches:
        raise SourceError("no batches to join")
    first = batches[0]

    def join(name: str) -> FloatArray | None:
        arrays = [getattr(b, name) for b in batches]
        return None if arrays[0] is None else np.concatenate(arrays)

    acc = join("acc")
    assert acc is not None
    names = set(first.channels).intersection(*(b.channels for b in batches))
    channels = {n: np.concatenate([b.channels[n] for b in batches]) for n in sorted(names)}
    return SampleBatch(t=np.concatenate([b.t for b in batches]), acc=acc, gyro=join("gyro"),
                       mag=join("mag"), channels=channels, index=first.index)
