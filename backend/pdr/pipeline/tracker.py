"""The streaming tracker: samples in, step/heading/disturbance events out.

One object holds the whole pipeline's state. ``feed`` takes a chunk of samples (one or
many) and returns the events it completed; ``finish`` closes the last step. The batch
analysis (:mod:`.analyze`) is this same tracker fed the whole recording in large chunks, so
the two cannot disagree in their math.
"""

from __future__ import annotations

import math
from bisect import insort
from dataclasses import dataclass, field

import numpy as np

from ..errors import PipelineError
from ..samples import FloatArray
from ..settings import Settings
from . import compass, continuity, disturbance, step_length, tracking
from .buffer import SampleBuffer
from .filters import Integrator
from .forward_heading import ForwardHeading
from .gravity import GravityEstimate, GyroAidedGravity, gap_limit_s, unit_up
from .kalman import HeadingFilter
from .map_matching import MapMatcher
from .mounting import rate_sign, rates_to_body, to_body
from .rest_bias import RestBias
from .smoothing import VerticalSignal
from .step_detection import SIGNAL, TIME, TIME_TOLERANCE_S, Candidate, Segment, StepDetector
from .tilt import level_caruso, level_projection


@dataclass(frozen=True)
class StepEvent:
    """A step and the pipeline's reasoning about it (headings in map degrees)."""

    index: int
    t: float
    t_start: float
    x: float
    y: float
    dr_x: float
    dr_y: float
    length_m: float
    heading_deg: float
    compass_deg: float | None
    gyro_deg: float | None
    a_max: float
    a_min: float
    closed_by: str
    rate_difference_dps: float | None
    m2_uT: float | None
    m2_deviation_uT: float | None
    disturbance_level: str
    rate_flag: bool
    disturbed: bool
    kalman_gain: float

    type: str = field(default="step", init=False)


@dataclass(frozen=True)
class DisturbanceEvent:
    """The compass gate opened or closed at step ``index``."""

    t: float
    index: int
    disturbed: bool
    level: str

    type: str = field(default="disturbance", init=False)


@dataclass(frozen=True)
class FixEvent:
    """A known position (a beacon crossed, an operator's word) taken at step ``index``.

    The fix holds at time ``t``; the first step that ends after ``t`` (by more than
    ``TIME_TOLERANCE_S``) starts from it, so a live tracker told at the latest sample and a
    batch run given the same ``t`` agree.
    ``moved_m`` is how far the track was from it: the drift the fix removed.
    """

    t: float
    index: int
    x: float
    y: float
    moved_m: float

    type: str = field(default="fix", init=False)


@dataclass(frozen=True)
class HeadingSeries:
    """Headings (map degrees) at a decimated rate, columnar, for plotting.

    ``heading_deg`` is the filter's heading carried forward by the gyro between steps; a
    column is None when its sensor is missing.
    """

    t: list[float]
    heading_deg: list[float]
    compass_deg: list[float] | None
    gyro_deg: list[float] | None

    type: str = field(default="heading", init=False)


@dataclass(frozen=True)
class SignalSeries:
    """The smoothed, offset-free vertical acceleration (m/s²) the step detector saw,
    decimated for plotting."""

    t: list[float]
    vertical_acc: list[float]

    type: str = field(default="signal", init=False)


Event = StepEvent | DisturbanceEvent | FixEvent | HeadingSeries | SignalSeries


class _Decimator:
    """Picks the first sample of each ``interval_s`` bin, counted from the first sample ever,
    so any chunking picks the same samples."""

    def __init__(self, interval_s: float) -> None:
        self._interval = interval_s
        self._t0: float | None = None
        self._last_bin = -1

    def pick(self, t: FloatArray) -> np.ndarray:
        """Indices into ``t`` (the new samples, in order) that start a bin."""
        if len(t) == 0 or self._interval <= 0:
            return np.empty(0, dtype=np.intp)
        if self._t0 is None:
            self._t0 = float(t[0])
        if len(t) == 1 and t.dtype == np.float64:  # a live chunk: the same arithmetic
            return self._pick_one(float(t[0]))
        # a hair over the bin edge, so that samples on a regular grid never fall a bin short
        bins = np.floor((t - self._t0) / self._interval + 1e-6).astype(np.int64)
        previous = np.concatenate(([self._last_bin], bins[:-1]))
        self._last_bin = int(bins[-1])
        return np.flatnonzero(bins != previous)

    def _pick_one(self, t: float) -> np.ndarray:
        """:meth:`pick` of a single sample."""
        assert self._t0 is not None
        bin_ = math.floor((t - self._t0) / self._interval + 1e-6)
        new = bin_ != self._last_bin
        self._last_bin = bin_
        return np.zeros(1 if new else 0, dtype=np.intp)


@dataclass(frozen=True)
class _HeadingState:
    """The filter's heading after a step, and the gyro integral it refers to."""

    t_end: float
    heading: float
    gyro: float


def _series(t: FloatArray, columns: tuple[FloatArray, FloatArray | None, FloatArray | None]
            ) -> HeadingSeries:
    def degrees(values: FloatArray | None) -> list[float] | None:
        return None if values is None else np.degrees(values).tolist()

    filtered = degrees(columns[0])
    assert filtered is not None
    return HeadingSeries(t.tolist(), filtered, degrees(columns[1]), degrees(columns[2]))


def _deg2_to_rad2(variance_deg2: float) -> float:
    return variance_deg2 * (math.pi / 180.0) ** 2


class _SampleStage:
    """Per-sample math: mounting, gravity, vertical signal, compass and gyro headings."""

    def __init__(self, settings: Settings, rate_hz: float, mounting: FloatArray) -> None:
        self._s = settings
        self._mounting = mounting
        self._rate_sign = rate_sign(mounting)  # the matrix is the tracker's for good
        self._mag_calibrated = not compass.is_identity(settings.compass)
        self._gravity = GravityEstimate(settings.tilt, rate_hz)
        self._tilt_gravity = GyroAidedGravity(
            settings.tilt.gyro_tau_s, settings.tilt.gyro_bias_tau_s, rate_hz) \
            if settings.tilt.mode == "gyro" else None
        self._vertical = VerticalSignal(settings.smoothing, rate_hz)
        self._yaw_integral = Integrator()
        self._max_dt = gap_limit_s(rate_hz)
        self._forward = ForwardHeading(self._max_dt) if settings.gyro.yaw == "forward" \
            else None
        self._posture = settings.disturbance.posture_rate_dps > 0
        self._rest = RestBias(settings.gyro, rate_hz, self._max_dt) \
            if settings.gyro.rest_window_s > 0 else None
        self._last_t: float | None = None

    def __call__(self, t: FloatArray, acc: FloatArray, gyro: FloatArray | None,
                 mag: FloatArray | None) -> dict[str, FloatArray]:
        acc_b = to_body(acc, self._mounting)
        gyro_b = None if gyro is None else rates_to_body(gyro, self._mounting,
                                                         self._rate_sign)
        dt = None if gyro_b is None else self._intervals(t)
        bias_read = None
        if self._rest is not None and gyro_b is not None and dt is not None:
            gyro_b, bias_read = self._rest(dt, acc_b, gyro_b)
        gravity = self._gravity(t, acc_b)
        up = unit_up(gravity)
        out = {TIME: t, SIGNAL: self._vertical(acc_b, up)}
        if bias_read is not None:  # which q the heading filter takes (kalman settings)
            out["bias_read"] = bias_read
        tilt = self._tilt(gravity, acc_b, gyro_b, dt) \
            if mag is not None or self._forward is not None else gravity
        tilt_up = unit_up(tilt) if tilt is not gravity else up
        if mag is not None:
            calibrated = compass.calibrate(mag, self._s.compass) if self._mag_calibrated \
                else mag
            mag_b = to_body(calibrated, self._mounting)
            levelled = (level_caruso(mag_b, tilt) if self._s.tilt.method == "caruso"
                        else level_projection(mag_b, tilt_up))
            heading = compass.heading(levelled)
            out["compass_sin"], out["compass_cos"] = np.sin(heading), np.cos(heading)
            if self._s.continuity.method == "thesis":
                out["compass"] = heading
            out["field"] = np.sqrt(np.einsum("ij,ij->i", mag_b, mag_b))
            if self._posture:  # the posture detector's input: the running up vector
                out["up_x"], out["up_y"], out["up_z"] = up[:, 0], up[:, 1], up[:, 2]
        if gyro_b is not None and dt is not None:
            if self._forward is not None:
                out["gyro"] = self._forward(dt, gyro_b, tilt_up)
            else:
                yaw = gyro_b[:, 2] if self._s.gyro.yaw == "body_z" else \
                    np.einsum("ij,ij->i", gyro_b, up)
                # no rate over a gap in the samples (as the forward heading): one rate
                # times minutes of missing data would turn the heading anywhere
                out["gyro"] = self._yaw_integral(np.where(dt <= self._max_dt, yaw * dt, 0.0))
        return out

    def _tilt(self, gravity: FloatArray, acc_b: FloatArray, gyro_b: FloatArray | None,
              dt: FloatArray | None) -> FloatArray:
        """The gravity estimate of the tilt compensation: the gyro-aided one in mode
        ``gyro`` (with a gyro), else the running one."""
        if self._tilt_gravity is None or gyro_b is None or dt is None:
            return gravity
        return self._tilt_gravity(dt, acc_b, gyro_b)

    def _intervals(self, t: FloatArray) -> FloatArray:
        previous = t[0] if self._last_t is None else self._last_t
        dt = np.empty_like(t)  # np.diff(t, prepend=previous), without its overhead
        dt[0] = t[0] - previous
        np.subtract(t[1:], t[:-1], out=dt[1:])
        self._last_t = float(t[-1])
        return dt


class _StepStage:
    """Per-step math: length, heading continuity, detectors, Kalman filter, position."""

    def __init__(self, settings: Settings, start: tuple[float, float],
                 heading_deg: float | None, has_gyro: bool, has_mag: bool,
                 walls: FloatArray | None, history: bool) -> None:
        self._s = settings
        self._x, self._y = start
        self.matcher = MapMatcher(settings.map_matching, walls, start, history=history) \
            if walls is not None and len(walls) and settings.map_matching.enabled else None
        self._given = None if heading_deg is None else math.radians(heading_deg)
        self._has_gyro, self._has_mag = has_gyro, has_mag
        self._between = continuity.BetweenSteps(settings.continuity)
        self._magnitude = disturbance.MagnitudeReference(settings.disturbance)
        self._rate = disturbance.RateDetector(settings.disturbance)
        self._posture = disturbance.PostureDetector(settings.disturbance)
        self._filter: HeadingFilter | None = None
        self._offset = 0.0
        self._heading0 = self._gyro0 = self._gyro_prev = 0.0
        self._t_prev: float | None = None
        self._turn_from: float | None = None  # the gyro heading (mean) of the step before
        self._disturbed = False
        self._fixes: list[tuple[float, float, float]] = []  # pending (t, x, y), by time
        self._reported = start  # the position the last step reported
        self.count = 0
        self.states: list[_HeadingState] = []  # one per step, taken by the tracker

    def __call__(self, seg: Segment, means: dict[str, float], buf: SampleBuffer) -> list[Event]:
        """One step, given the means of the per-sample channels over it."""
        s = self._s
        t_mid = 0.5 * (seg.t_start + seg.t_end)
        gyro = means.get("gyro", 0.0)
        length = step_length.weinberg(s.step_length.k, seg.a_max, seg.a_min) * \
            step_length.turn_factor(self._turn(gyro), s.step_length.turn_scale_deg)
        magnetic = self._compass_heading(seg, means, buf)
        field_uT = means.get("field")
        deviation = self._magnitude.deviation(field_uT) if field_uT is not None else None
        measured = None
        if magnetic is not None:
            measured = tracking.compass_to_map(magnetic, s.compass.declination_deg,
                                               s.tracking.north_deg)
        heading_filter = self._heading_filter(measured, gyro)
        rate_diff, rate_flag = self._rate(t_mid, measured, gyro) \
            if measured is not None and self._has_gyro else (None, False)
        verdict = disturbance.judge(rate_flag, deviation or 0.0, s.disturbance)
        # the phone changing its posture keeps the compass out too, but is no magnetic
        # disturbance: the step shows it as a Kalman gain of 0 without ``disturbed``
        _, posture_flag = self._posture(t_mid, (means["up_x"], means["up_y"], means["up_z"])) \
            if "up_x" in means else (None, False)
        # every sample of the step after a rest that read the gyro's bias: the smaller q
        q = s.kalman.q_bias_read_deg2_per_s if means.get("bias_read", 0.0) >= 1.0 \
            else s.kalman.q_deg2_per_s
        compass_map = self._filter_step(heading_filter, measured, gyro, t_mid, q,
                                        verdict.disturbed or posture_flag)
        events: list[Event] = []
        fixed = self._take_fix(seg.t_end)
        if fixed is not None:
            events.append(fixed)
        self._x, self._y = tracking.advance(self._x, self._y, length, heading_filter.x)
        x, y = (self._x, self._y) if self.matcher is None else \
            self.matcher.step(length, heading_filter.x)
        self._reported = (x, y)
        if verdict.disturbed != self._disturbed:
            self._disturbed = verdict.disturbed
            events.append(DisturbanceEvent(seg.t_end, self.count, verdict.disturbed,
                                           verdict.level))
        events.insert(1 if fixed is not None else 0, StepEvent(
            index=self.count, t=seg.t_end, t_start=seg.t_start, x=x, y=y, dr_x=self._x,
            dr_y=self._y,
            length_m=length, heading_deg=math.degrees(heading_filter.x),
            compass_deg=None if compass_map is None else math.degrees(compass_map),
            gyro_deg=math.degrees(self._gyro_only(gyro)) if self._has_gyro else None,
            a_max=seg.a_max, a_min=seg.a_min, closed_by=seg.closed_by,
            rate_difference_dps=rate_diff, m2_uT=field_uT, m2_deviation_uT=deviation,
            disturbance_level=verdict.level if field_uT is not None else "low",
            rate_flag=verdict.rate_flag, disturbed=verdict.disturbed,
            kalman_gain=heading_filter.gain))
        self.states.append(_HeadingState(seg.t_end, heading_filter.x, gyro))
        self.count += 1
        return events

    def _turn(self, gyro: float) -> float:
        """The gyro heading's turn (rad) from the step before to this one, step means (which
        average out the sway within a step); 0 for the first step and without a gyro."""
        turn = 0.0 if self._turn_from is None or not self._has_gyro else gyro - self._turn_from
        self._turn_from = gyro
        return turn

    def fix(self, t: float, x: float, y: float) -> None:
        """Hold ``(x, y)`` as the position at time ``t``, from the first step ending after
        ``t`` (a later fix before that step wins; of two at the same time, the one told
        last)."""
        insort(self._fixes, (t, x, y), key=lambda fix: fix[0])

    def _take_fix(self, t_end: float) -> FixEvent | None:
        """The latest pending fix before ``t_end``, made the start of this step (a step that
        ends at the fix's own sample, as a log's rounded clock may read it, does not)."""
        due = [f for f in self._fixes if f[0] < t_end - TIME_TOLERANCE_S]
        if not due:
            return None
        del self._fixes[:len(due)]
        t, x, y = due[-1]
        moved = math.hypot(self._reported[0] - x, self._reported[1] - y)
        self._x, self._y = x, y
        if self.matcher is not None:
            self.matcher.relocate(x, y)
        return FixEvent(t, self.count, x, y, moved)

    def headings_at(self, after_step: FloatArray, gyro_at_step: FloatArray,
                    gyro: FloatArray | None, magnetic: FloatArray | None
                    ) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
        """Filter, compass and gyro-only headings (rad) at samples.

        ``after_step`` is the filter's heading after the last step before each sample and
        ``gyro_at_step`` the integrated yaw it refers to; ``gyro`` is the integrated yaw and
        ``magnetic`` the compass heading at the samples.
        """
        filtered = after_step.copy()
        if gyro is not None:
            filtered += gyro - gyro_at_step
        gyro_only = None if gyro is None else self._heading0 + (gyro - self._gyro0)
        compass_map = None
        if magnetic is not None:
            s = self._s
            raw = tracking.compass_to_map(0.0, s.compass.declination_deg, s.tracking.north_deg)
            unwrapped = magnetic + raw + self._offset
            compass_map = unwrapped + np.round((filtered - unwrapped) / continuity.TWO_PI) \
                * continuity.TWO_PI  # step 3, per sample
        return filtered, compass_map, gyro_only

    def _compass_heading(self, seg: Segment, means: dict[str, float],
                         buf: SampleBuffer) -> float | None:
        if not self._has_mag:
            return None
        if self._s.continuity.method == "thesis":
            raw = continuity.step_heading(buf.get("compass", seg.start, seg.stop),
                                          self._s.continuity)  # step 1
        else:
            raw = continuity.circular_mean(means["compass_sin"], means["compass_cos"])  # step 1
        return self._between(raw)  # step 2

    def _heading_filter(self, measured: float | None, gyro: float) -> HeadingFilter:
        if self._filter is None:
            # a given heading holds at the first sample; the gyro has turned since then
            given = None if self._given is None else self._given + gyro
            start = given if given is not None else (measured or 0.0)
            if given is not None and measured is not None and \
                    self._s.tracking.align_compass_to_start:
                self._offset = given - measured
            self._heading0, self._gyro0, self._gyro_prev = start, gyro, gyro
            # a given heading is as sure as the setting says; one from the compass, as one
            # compass measurement (R)
            variance = self._s.kalman.initial_variance_deg2 if given is not None \
                else self._s.kalman.r_deg2
            self._filter = HeadingFilter(start, _deg2_to_rad2(variance))
        return self._filter

    def _filter_step(self, kf: HeadingFilter, measured: float | None, gyro: float,
                     t_mid: float, q_deg2_per_s: float, disturbed: bool) -> float | None:
        k = self._s.kalman
        if self._t_prev is not None:
            q = _deg2_to_rad2(q_deg2_per_s * max(t_mid - self._t_prev, 0.0))
            kf.predict(gyro - self._gyro_prev, q)  # eq. 3.2
        self._gyro_prev, self._t_prev = gyro, t_mid
        if measured is None:
            return None
        z = continuity.follow(measured + self._offset, kf.x)  # step 3
        if not disturbed:
            kf.update(z, _deg2_to_rad2(k.r_deg2))  # eq. 3.3
        else:
            kf.gain = 0.0
        return z

    def _gyro_only(self, gyro: float) -> float:
        """Heading from the gyro alone: the initial heading plus the integrated rate."""
        return self._heading0 + (gyro - self._gyro0)


class Tracker:
    """The whole pipeline for one device, fed chunk by chunk."""

    def __init__(self, settings: Settings, rate_hz: float, mounting: FloatArray, *,
                 has_gyro: bool, has_mag: bool, start: tuple[float, float] = (0.0, 0.0),
                 heading_deg: float | None = None, heading_interval_s: float = 0.1,
                 signal_interval_s: float = 0.02, walls: FloatArray | None = None,
                 history: bool = False) -> None:
        """``walls`` turn on map matching; ``history`` keeps what :meth:`smoothed_positions`
        needs (memory grows with the walk: for offline analysis, not live handsets)."""
        if not rate_hz > 0 or not math.isfinite(rate_hz):
            raise PipelineError(f"sample rate must be a positive number, not {rate_hz}")
        self.settings = settings
        self.has_gyro, self.has_mag = has_gyro, has_mag
        self._samples = _SampleStage(settings, rate_hz, mounting)
        self._steps = _StepStage(settings, start, heading_deg, has_gyro, has_mag, walls,
                                 history)
        self._buffer = SampleBuffer()
        self._detector = StepDetector(settings.steps)
        self._last_t = -math.inf
        self.candidates: list[Candidate] = []
        self.dropped_samples = 0
        self._heading_picks = _Decimator(heading_interval_s)
        self._signal_picks = _Decimator(signal_interval_s)
        self._state: _HeadingState | None = None

    def feed(self, t: FloatArray, acc: FloatArray, gyro: FloatArray | None = None,
             mag: FloatArray | None = None) -> list[Event]:
        """Process a chunk of samples (device frame, SI units); returns completed events."""
        t, acc, gyro, mag = self._admit(t, acc, gyro, mag)
        if len(t) == 0:
            return []
        first_new = self._buffer.end
        self._buffer.append(self._samples(t, acc, gyro, mag))
        segments, candidates = self._detector.scan(self._buffer)
        return self._emit(segments, candidates, first_new)

    def fix(self, t: float, x: float, y: float) -> None:
        """A known position: the walker was at ``(x, y)`` (map metres) at time ``t`` (the
        recording's clock). The first step ending after ``t`` starts there; the map
        matcher's particles are gathered around it."""
        if not all(math.isfinite(v) for v in (t, x, y)):
            raise PipelineError(f"a position fix needs finite numbers, not {(t, x, y)}")
        self._steps.fix(float(t), float(x), float(y))

    def finish(self) -> list[Event]:
        """Close the last step at the end of the data."""
        if self._buffer.end == 0:
            return []
        segments, candidates = self._detector.finish(self._buffer)
        return self._emit(segments, candidates, self._buffer.end)

    def smoothed_positions(self) -> FloatArray | None:
        """Map-matched positions of every step so far, smoothed with hindsight (rows
        ``x, y``); None without map matching or without ``history``."""
        matcher = self._steps.matcher
        if matcher is None or not matcher.keeps_history:
            return None
        return matcher.smoothed()

    def _emit(self, segments: list[Segment], candidates: list[Candidate],
              first_new: int) -> list[Event]:
        self.candidates.extend(candidates)
        events: list[Event] = []
        if segments:  # most chunks of a live handset close no step
            events += self._steps_of(segments)
        series = self._heading_series(first_new)
        if series is not None:
            events.append(series)
        signal = self._signal_series(first_new)
        if signal is not None:
            events.append(signal)
        self._buffer.drop_before(self._detector.keep_from)
        return events

    def _steps_of(self, segments: list[Segment]) -> list[Event]:
        """The events of the steps that ``segments`` closed."""
        spans = [(seg.start, seg.stop) for seg in segments]
        names = self._buffer.names
        channels = [n for n in ("gyro", "field", "compass_sin", "compass_cos", "up_x", "up_y",
                                "up_z", "bias_read") if n in names]
        columns = {name: self._buffer.means(name, spans) for name in channels}
        events: list[Event] = []
        for i, seg in enumerate(segments):
            events.extend(self._steps(seg, {n: columns[n][i] for n in channels}, self._buffer))
        return events

    def _heading_series(self, first_new: int) -> HeadingSeries | None:
        """Headings at the first sample of each ``heading_interval_s`` among the new samples.

        A sample takes the state of the last step that ended strictly before it, which every
        chunking has processed by then, so live and batch series agree.
        """
        states, self._steps.states = self._steps.states, []
        t = self._buffer.get(TIME, first_new, self._buffer.end)
        picked = self._heading_picks.pick(t)
        if len(picked) == 0:  # most chunks of a live handset: no heading is due
            if states:
                self._state = states[-1]
            return None
        ends = np.array([st.t_end for st in states])
        which = np.searchsorted(ends, t[picked], side="left")  # 0: the state before the chunk
        known = [self._state, *states]
        if states:
            self._state = states[-1]
        if known[0] is None:
            picked, which = picked[which > 0], which[which > 0]
        if len(picked) == 0:
            return None
        after_step = np.array([st.heading if st else 0.0 for st in known])[which]
        gyro_at_step = np.array([st.gyro if st else 0.0 for st in known])[which]
        columns = self._steps.headings_at(after_step, gyro_at_step,
                                          *self._channels_at(picked + first_new))
        return _series(t[picked], columns)

    def _signal_series(self, first_new: int) -> SignalSeries | None:
        """The detector's input signal at the first sample of each ``signal_interval_s``."""
        t = self._buffer.get(TIME, first_new, self._buffer.end)
        picked = self._signal_picks.pick(t)
        if len(picked) == 0:
            return None
        signal = self._buffer.get(SIGNAL, first_new, self._buffer.end)
        return SignalSeries(t[picked].tolist(), signal[picked].tolist())

    def _channels_at(self, index: np.ndarray) -> tuple[FloatArray | None, FloatArray | None]:
        base = self._buffer.base
        gyro = self._buffer.get("gyro", base, self._buffer.end)[index - base] \
            if self.has_gyro else None
        magnetic = None
        if self.has_mag:
            sin = self._buffer.get("compass_sin", base, self._buffer.end)[index - base]
            cos = self._buffer.get("compass_cos", base, self._buffer.end)[index - base]
            magnetic = np.arctan2(sin, cos)
        return gyro, magnetic

    def _admit(self, t: FloatArray, acc: FloatArray, gyro: FloatArray | None,
               mag: FloatArray | None) -> tuple[FloatArray, FloatArray, FloatArray | None,
                                                FloatArray | None]:
        """Keep rows that are finite and later than everything before (counts the rest)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        arrays = [np.asarray(a, dtype=float).reshape(len(t), 3) if a is not None else None
                  for a in (acc, gyro, mag)]
        if (gyro is None) == self.has_gyro or (mag is None) == self.has_mag:
            raise PipelineError("the chunk's sensors differ from those the tracker was "
                                "started with")
        present = [a for a in arrays if a is not None]
        if len(t) and t[0] > self._last_t and bool((t[1:] > t[:-1]).all()) and all(
                np.isfinite(a.sum()) for a in present) and np.isfinite(t[-1]):
            self._last_t = float(t[-1])
            return t, present[0], arrays[1], arrays[2]
        ok = np.isfinite(t)
        for a in arrays:
            if a is not None:
                ok &= np.isfinite(a).all(axis=1)
        later = np.maximum.accumulate(np.where(ok, t, -np.inf))
        ok &= t > np.concatenate(([self._last_t], later[:-1])).clip(min=self._last_t)
        self.dropped_samples += int(len(t) - ok.sum())
        if ok.any():
            self._last_t = float(t[ok][-1])
        acc_ok = arrays[0]
        assert acc_ok is not None
        return (t[ok], acc_ok[ok], None if arrays[1] is None else arrays[1][ok],
                None if arrays[2] is None else arrays[2][ok])
