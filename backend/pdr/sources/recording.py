"""A recording as a source: fixed chunks, as fast as they are consumed, then the end.

The chunks lie on a fixed grid of ``chunk_samples`` samples (chunk ``j`` holds samples
``j·C .. (j+1)·C - 1``), whatever the consumer or a replay clock does with them, so that
the pipeline sees the same chunks on every run (the replay's seek relies on it).
"""

from __future__ import annotations

import math
from collections.abc import AsyncIterator

import numpy as np

from ..samples import Recording
from .base import EndOfStream, SampleBatch, SourceError, SourceEvent, SourceInfo

#: Default chunk length (s of samples).
CHUNK_S = 0.1


class RecordingSource:
    """Yields the recording in grid chunks, then :class:`EndOfStream`."""

    def __init__(self, recording: Recording, *, chunk_s: float = CHUNK_S,
                 name: str | None = None) -> None:
        if len(recording) < 2:
            raise SourceError("a recording source needs at least two samples")
        if not chunk_s > 0 or not math.isfinite(chunk_s):
            raise SourceError(f"chunk length must be a positive number of seconds, not "
                              f"{chunk_s}")
        self.recording = recording
        rate = recording.sample_rate_hz
        self.chunk_samples = max(1, round(chunk_s * rate))
        self.chunks = math.ceil(len(recording) / self.chunk_samples)
        mounting = recording.meta.get("mounting")
        self._info = SourceInfo(
            name=name or str(recording.meta.get("name") or recording.source or "recording"),
            rate_hz=rate, has_gyro=recording.gyro is not None,
            has_mag=recording.mag is not None,
            mounting=mounting if isinstance(mounting, str) else "unknown", kind="recording")
        #: Time of the last sample of each chunk, from the start of the recording (s).
        ends = np.minimum(np.arange(1, self.chunks + 1) * self.chunk_samples,
                          len(recording)) - 1
        self.chunk_end_s = recording.t[ends] - recording.t[0]

    @property
    def info(self) -> SourceInfo:
        return self._info

    @property
    def t0(self) -> float:
        """Time of the first sample (recording clock)."""
        return float(self.recording.t[0])

    @property
    def duration_s(self) -> float:
        return self.recording.duration_s

    def chunk(self, j: int, *, catch_up: bool = False) -> SampleBatch:
        """Chunk ``j`` of the grid."""
        if not 0 <= j < self.chunks:
            raise SourceError(f"chunk {j} is outside 0..{self.chunks - 1}")
        start = j * self.chunk_samples
        stop = min(start + self.chunk_samples, len(self.recording))
        return SampleBatch.of(self.recording, start, stop, catch_up=catch_up)

    def chunks_until(self, offset_s: float) -> int:
        """How many chunks end at or before ``offset_s`` seconds from the start."""
        return int(np.searchsorted(self.chunk_end_s, offset_s + 1e-9, side="right"))

    async def __aiter__(self) -> AsyncIterator[SourceEvent]:
        for j in range(self.chunks):
            yield self.chunk(j)
        yield EndOfStream("end of recording", t=float(self.recording.t[-1]))
