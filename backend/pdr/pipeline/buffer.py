"""A window of recent per-sample channels, addressed by absolute sample index.

The step detector needs the samples since the current step began, whichever chunk they
arrived in; this buffer keeps exactly those and forgets the rest.
"""

from __future__ import annotations

import numpy as np

from ..samples import FloatArray


class SampleBuffer:
    """Named 1-D channels of equal length; indices are absolute (since the first sample)."""

    def __init__(self) -> None:
        self._channels: dict[str, FloatArray] = {}
        self._length = 0  # samples kept (every channel's length)
        self.base = 0  # absolute index of the first kept sample

    @property
    def names(self) -> set[str]:
        return set(self._channels)

    @property
    def end(self) -> int:
        """Absolute index one past the last sample."""
        return self.base + self._length

    def append(self, chunk: dict[str, FloatArray]) -> None:
        if not self._channels:
            self._channels = {name: np.asarray(v, dtype=float).copy() for name, v in
                              chunk.items()}
        else:
            for name, values in chunk.items():
                self._channels[name] = np.concatenate((self._channels[name], values))
        first = next(iter(self._channels.values()), None)
        self._length = 0 if first is None else len(first)

    def get(self, name: str, start: int, stop: int) -> FloatArray:
        """Samples ``start:stop`` (absolute) of one channel."""
        return self._channels[name][start - self.base:stop - self.base]

    def at(self, name: str, index: int) -> float:
        return float(self._channels[name][index - self.base])

    def first_index_at_or_after(self, name: str, value: float, start: int) -> int | None:
        """First absolute index ≥ ``start`` whose (non-decreasing) channel is ≥ ``value``."""
        values = self._channels[name][start - self.base:]
        pos = int(np.searchsorted(values, value, side="left"))
        return start + pos if pos < len(values) else None

    def means(self, name: str, spans: list[tuple[int, int]]) -> list[float]:
        """Mean of one channel over each ``(start, stop)`` span (ordered, not overlapping).

        One ``reduceat`` for all spans, so a scan that closes many steps costs as little as
        one that closes a single step; each span is summed on its own, so the result does
        not depend on which other spans share the call.
        """
        if not spans:
            return []
        values = np.append(self._channels[name], 0.0)
        edges = np.array(spans, dtype=np.intp).reshape(-1) - self.base
        sums = np.add.reduceat(values, edges)[::2]
        counts = np.array([stop - start for start, stop in spans], dtype=float)
        return (sums / counts).tolist()  # type: ignore[no-any-return]

    def drop_before(self, index: int) -> None:
        """Forget samples before absolute ``index``."""
        cut = index - self.base
        if cut <= 0:
            return
        self._channels = {name: v[cut:] for name, v in self._channels.items()}
        self._length = max(self._length - cut, 0)
        self.base = index
