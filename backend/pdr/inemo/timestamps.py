"""Host time stamps for data frames, which carry none (formats §1: "the host time-stamps
frames"; the SDK's ``SampleTimeStamp`` is milliseconds from start).

Arrival times on a USB serial line come in bursts, so a sample's time is computed from its
place in the stream instead: ``t = anchor + k / rate``, where ``k`` counts the frames of the
current acquisition from its first (counter 1, formats §1), lost frames included (their
counter values are skipped), and ``anchor`` is the session time of the acquisition's first
frame. The first acquisition of a session starts at ``t = 0``; a later one (after a restart
or a reconnection) is anchored at the host time of its first arrival, and never before the
previous sample. Arrival times (``host_t``, same origin) are kept beside.

A counter gap is believed only as far as the host clock allows (:meth:`FrameClock.stamp`):
one corrupted counter byte on the line would otherwise claim 65 536 lost frames and move
every later sample 22 minutes (at 50 Hz) into the future.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..samples import FloatArray

#: How far a loss may run ahead of the host clock (s): arrivals on a USB serial line come
#: in bursts, so the frames around a real loss can arrive together.
LOSS_SLACK_S = 1.0
#: How far a board's clock may run ahead of the host's (a share of the session's time).
CLOCK_DRIFT = 0.01


@dataclass
class _Acquisition:
    anchor: float  # session time of frame k = 0
    k: int  # index of the last frame seen (0 = counter 1)


class FrameClock:
    """Session times for the data frames of one device session."""

    def __init__(self) -> None:
        self._origin: float | None = None  # host clock value at session time 0
        self._acq: _Acquisition | None = None
        self._rate = 0.0
        self.last_t: float | None = None

    def new_acquisition(self, rate_hz: float) -> None:
        """Start/stop or a reconnection: the next frame's counter restarts at 1."""
        self._acq = None
        self._rate = float(rate_hz)

    @property
    def started(self) -> bool:
        """Whether an acquisition was started (frames before any cannot be stamped)."""
        return self._rate > 0

    def gap_before_next(self, host_now: float) -> float | None:
        """How long since the last sample (for a reconnection message), if known."""
        if self._origin is None or self.last_t is None:
            return None
        return host_now - self._origin - self.last_t

    def stamp(self, counters: FloatArray, lost_before: FloatArray,
              host_times: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Session times (s) of consecutive data frames of the current acquisition, and the
        frame losses believed.

        ``counters`` are the frames' sample counters, ``lost_before`` the frames the parser
        says were lost before each, ``host_times`` their arrival on the host clock. A loss
        is believed only if the host clock bears it out: a frame the loss would stamp later
        than its own arrival (plus :data:`LOSS_SLACK_S` and :data:`CLOCK_DRIFT` of the
        session's time) was corrupted on the line, and follows the frame before it.
        """
        if len(counters) == 0:
            return np.empty(0), lost_before
        if self._rate <= 0:
            raise ValueError("FrameClock.new_acquisition(rate) was not called")
        starts = self._acq is None
        if starts:
            self._acq = _Acquisition(self._anchor(int(counters[0]), float(host_times[0])),
                                     int(counters[0]) - 1)
        acq = self._acq
        assert acq is not None
        if not np.count_nonzero(lost_before):  # the usual case: no loss claimed, k steps by 1
            first = acq.k if starts else acq.k + 1
            return self._at(np.arange(first, first + len(counters), dtype=np.int64)), \
                lost_before.astype(np.float64)
        steps = 1 + lost_before.astype(np.int64)
        if starts:
            steps[0] = 0
        arrival = self.session_time(host_times)
        latest = arrival * (1.0 + CLOCK_DRIFT) + LOSS_SLACK_S
        believed = lost_before.astype(np.float64).copy()
        for i in np.flatnonzero(steps > 1):  # rare: in order, as each refusal moves the rest
            k_i = acq.k + int(steps[: i + 1].sum())
            if acq.anchor + k_i / self._rate > latest[i]:
                steps[i], believed[i] = 1, 0.0
        return self._at(acq.k + np.cumsum(steps)), believed

    def _at(self, k: np.ndarray) -> FloatArray:
        """The times of frame numbers ``k`` of the acquisition, the last becoming its k."""
        assert self._acq is not None
        self._acq.k = int(k[-1])
        t = self._acq.anchor + k / self._rate
        self.last_t = float(t[-1])
        return np.asarray(t, dtype=np.float64)

    def session_time(self, host_times: FloatArray) -> FloatArray:
        """Host clock readings on the session's time axis (after the first frame)."""
        return host_times - (0.0 if self._origin is None else self._origin)

    def _anchor(self, counter: int, host_time: float) -> float:
        """Session time of frame k = 0 of a new acquisition whose first frame is here."""
        k = counter - 1
        if self._origin is None:
            self._origin = host_time - k / self._rate
            return 0.0
        anchor = host_time - self._origin - k / self._rate
        if self.last_t is not None:
            anchor = max(anchor, self.last_t + 1.0 / self._rate - k / self._rate)
        return anchor
