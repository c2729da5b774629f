"""Step detection by zero crossings of the smoothed vertical acceleration (section 3.1.1).

After the moving average (eq. 3.1) and the offset removal, every negative-to-positive
crossing is a *candidate* start of a step. A step is the stretch from one accepted
crossing to the next. Candidates are narrowed by one named condition after another, and
each keeps the measured value that decided it, so a caller can see why it was rejected:

- ``too_soon``: the crossing came less than ``min_interval_s`` after the step began: the
  fast false crossing of figure 3.2, ignored (the step goes on);
- ``too_weak``: the stretch it closes swings by less than ``min_amplitude`` (Amax − Amin):
  the body was not walking, so the stretch is no step;
- ``step``: it closes a step (value: the step's Amax − Amin);
- ``start``: it opens the first stretch after a pause.

A stretch that no crossing closes within ``max_duration_s`` is closed by time-out there
(``timeout``), and the last open stretch is closed at the end of the data (``end``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..settings import StepDetection
from .buffer import SampleBuffer

#: Channel names the detector reads from the buffer.
SIGNAL, TIME = "signal", "t"
#: Time comparisons are this lenient (s): a threshold that falls on the sample grid (0.3 s
#: at 50 Hz) must not flip with the last digits of the time stamps.
TIME_TOLERANCE_S = 1e-6


@dataclass(frozen=True)
class Candidate:
    """One zero crossing (or time-out) and the verdict on it."""

    t: float
    verdict: str
    value: float


@dataclass(frozen=True)
class Segment:
    """An accepted step: samples ``start:stop`` (absolute indices) and its extremes."""

    start: int
    stop: int
    t_start: float
    t_end: float
    a_max: float
    a_min: float
    closed_by: str


class StepDetector:
    """Finds steps in the buffer's ``signal`` channel as new samples arrive."""

    def __init__(self, settings: StepDetection) -> None:
        self._s = settings
        self._open: int | None = None  # absolute index where the open stretch began
        self._scanned = 0  # absolute index of the next sample to scan for crossings

    @property
    def keep_from(self) -> int:
        """Earliest absolute index still needed (the open stretch, or the last sample)."""
        last = max(self._scanned - 1, 0)
        return last if self._open is None else min(self._open, last)

    def scan(self, buf: SampleBuffer) -> tuple[list[Segment], list[Candidate]]:
        """Examine samples that arrived since the last call."""
        steps: list[Segment] = []
        candidates: list[Candidate] = []
        first = max(self._scanned, buf.base + 1)
        signal = buf.get(SIGNAL, first - 1, buf.end)
        rising = np.flatnonzero((signal[:-1] < 0.0) & (signal[1:] >= 0.0)) + first
        for crossing in rising.tolist():
            self._time_out(buf, buf.at(TIME, crossing), steps, candidates)
            self._on_crossing(buf, crossing, steps, candidates)
        if buf.end > 0:
            self._time_out(buf, buf.at(TIME, buf.end - 1), steps, candidates)
        self._scanned = buf.end
        return steps, candidates

    def finish(self, buf: SampleBuffer) -> tuple[list[Segment], list[Candidate]]:
        """Close the open stretch at the end of the data."""
        steps: list[Segment] = []
        candidates: list[Candidate] = []
        if self._open is not None and buf.end - self._open >= 2:
            duration = buf.at(TIME, buf.end - 1) - buf.at(TIME, self._open)
            if duration >= self._s.min_interval_s - TIME_TOLERANCE_S:
                self._close(buf, buf.end, "end", steps, candidates)
        self._open = None
        return steps, candidates

    def _on_crossing(self, buf: SampleBuffer, crossing: int, steps: list[Segment],
                     candidates: list[Candidate]) -> None:
        t = buf.at(TIME, crossing)
        if self._open is None:
            self._open = crossing
            candidates.append(Candidate(t, "start", 0.0))
            return
        interval = t - buf.at(TIME, self._open)
        if interval < self._s.min_interval_s - TIME_TOLERANCE_S:
            candidates.append(Candidate(t, "too_soon", interval))
            return
        self._close(buf, crossing, "crossing", steps, candidates)
        self._open = crossing

    def _time_out(self, buf: SampleBuffer, t_now: float, steps: list[Segment],
                  candidates: list[Candidate]) -> None:
        if self._open is None:
            return
        deadline = buf.at(TIME, self._open) + self._s.max_duration_s - TIME_TOLERANCE_S
        if t_now < deadline:
            return
        stop = buf.first_index_at_or_after(TIME, deadline, self._open)
        self._close(buf, stop if stop is not None else buf.end, "timeout", steps, candidates)
        self._open = None

    def _close(self, buf: SampleBuffer, stop: int, how: str, steps: list[Segment],
               candidates: list[Candidate]) -> None:
        assert self._open is not None
        start = self._open
        stretch = buf.get(SIGNAL, start, stop)
        a_max, a_min = float(stretch.max()), float(stretch.min())
        t_end = buf.at(TIME, stop - 1) if how != "crossing" else buf.at(TIME, stop)
        amplitude = a_max - a_min
        if amplitude < self._s.min_amplitude:
            candidates.append(Candidate(t_end, "too_weak", amplitude))
            return
        verdict = "step" if how == "crossing" else how
        candidates.append(Candidate(t_end, verdict, amplitude))
        steps.append(Segment(start, stop, buf.at(TIME, start), t_end, a_max, a_min, how))
