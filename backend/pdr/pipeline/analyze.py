"""Whole-recording analysis: the streaming tracker fed the recording in large chunks, and its
summary.

``analyze`` is what ``pdr analyze`` prints; :func:`to_json` gives the documented JSON.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import PipelineError, SettingsError
from ..samples import FloatArray, Recording
from ..settings import Settings
from .mounting import mounting_matrix
from .step_detection import Candidate
from .tracker import (
    DisturbanceEvent,
    Event,
    FixEvent,
    HeadingSeries,
    SignalSeries,
    StepEvent,
    Tracker,
)

#: A whole recording is fed to the tracker in chunks of this many samples (11 minutes at
#: 100 Hz): as fast as one chunk, with a fraction of the temporary arrays.
CHUNK_SAMPLES = 65536


@dataclass(frozen=True)
class Analysis:
    """Steps, the candidates behind them, and what could not be computed."""

    recording: Recording
    settings: Settings
    steps: list[StepEvent]
    disturbances: list[DisturbanceEvent]
    candidates: list[Candidate]
    headings: HeadingSeries
    signal: SignalSeries
    start: tuple[float, float]
    notes: tuple[str, ...]
    smoothed: FloatArray | None = None  # map-matched positions with hindsight, per step
    fixes: tuple[FixEvent, ...] = ()  # the known positions taken, in order

    @property
    def distance_m(self) -> float:
        return float(sum(s.length_m for s in self.steps))

    def hindsight(self) -> Analysis | None:
        """This analysis with each step at its smoothed map-matched position, if any."""
        if self.smoothed is None:
            return None
        steps = [dataclasses.replace(s, x=float(x), y=float(y))
                 for s, (x, y) in zip(self.steps, self.smoothed, strict=True)]
        return dataclasses.replace(self, steps=steps)


def make_tracker(recording: Recording, settings: Settings, *,
                 start: tuple[float, float] = (0.0, 0.0),
                 heading_deg: float | None = None, walls: FloatArray | None = None,
                 history: bool = False) -> Tracker:
    """A tracker set up for ``recording``'s sensors, rate and declared mounting; ``walls``
    (rows ``x0, y0, x1, y1`` in map metres) turn on map matching, ``history`` its
    smoothing."""
    if len(recording) < 2:
        raise PipelineError("the recording has fewer than two samples")
    declared = recording.meta.get("mounting")
    try:
        matrix = mounting_matrix(settings.mounting,
                                 declared if isinstance(declared, str) else None)
    except SettingsError as error:
        if settings.mounting.preset != "auto" or not recording.source:
            raise
        # its name only: a server's recording lies in the server's own folders
        raise SettingsError(f"{Path(recording.source).name}: {error}") from None
    return Tracker(settings, recording.sample_rate_hz, matrix,
                   has_gyro=recording.gyro is not None, has_mag=recording.mag is not None,
                   start=start, heading_deg=heading_deg, walls=walls, history=history)


def analyze(recording: Recording, settings: Settings, *, start: tuple[float, float] = (0.0, 0.0),
            heading_deg: float | None = None, walls: FloatArray | None = None,
            fixes: Sequence[tuple[float, float, float]] = (),
            mounting_from: str = "the settings") -> Analysis:
    """Run the pipeline over a whole recording (matched to ``walls`` when given; ``fixes``
    are known positions ``(t, x, y)``, see :meth:`Tracker.fix`). ``mounting_from`` names
    what chose the mounting, for the note when it is not the one the recording declares."""
    tracker = make_tracker(recording, settings, start=start, heading_deg=heading_deg,
                           walls=walls, history=True)
    for t, x, y in fixes:
        tracker.fix(t, x, y)
    events: list[Event] = []
    for begin in range(0, len(recording), CHUNK_SAMPLES):
        part = recording.slice(begin, begin + CHUNK_SAMPLES)
        events += tracker.feed(part.t, part.acc, part.gyro, part.mag)
    events += tracker.finish()
    steps = [e for e in events if isinstance(e, StepEvent)]
    disturbances = [e for e in events if isinstance(e, DisturbanceEvent)]
    headings = join_headings([e for e in events if isinstance(e, HeadingSeries)],
                             recording.gyro is not None, recording.mag is not None)
    signals = [e for e in events if isinstance(e, SignalSeries)]
    signal = SignalSeries([v for p in signals for v in p.t],
                          [v for p in signals for v in p.vertical_acc])
    return Analysis(recording, settings, steps, disturbances, tracker.candidates, headings,
                    signal, start,
                    _notes(recording, settings, heading_deg, tracker.dropped_samples,
                           mounting_from),
                    tracker.smoothed_positions(),
                    tuple(e for e in events if isinstance(e, FixEvent)))


def join_headings(parts: list[HeadingSeries], has_gyro: bool, has_mag: bool) -> HeadingSeries:
    """One series from the pieces the tracker emitted chunk by chunk."""
    def column(name: str, present: bool) -> list[float] | None:
        if not present:
            return None
        return [v for p in parts for v in (getattr(p, name) or [])]

    return HeadingSeries([v for p in parts for v in p.t], [v for p in parts for v in
                                                           p.heading_deg],
                         column("compass_deg", has_mag), column("gyro_deg", has_gyro))


def _notes(recording: Recording, settings: Settings, heading_deg: float | None,
           dropped: int, mounting_from: str) -> tuple[str, ...]:
    notes = list(recording.notes)
    declared = recording.meta.get("mounting")
    preset = settings.mounting.preset
    if preset not in ("auto", declared):  # the reader's note named the declared one
        chosen = "a matrix" if preset == "matrix" else repr(preset)
        instead = f", not the recording's {declared!r}" if isinstance(declared, str) else ""
        notes.append(f"Mounting: {chosen} from {mounting_from}{instead}.")
    if recording.mag is None and recording.gyro is None:
        notes.append("no magnetometer and no gyroscope: steps and distance only; the track "
                     "runs straight along the initial heading")
    elif recording.mag is None:
        notes.append("no magnetometer: no compass heading and no disturbance detection; the "
                     "heading is the integrated gyro from the initial heading")
    elif recording.gyro is None:
        notes.append("no gyroscope: the heading is the compass alone; the angular-rate "
                     "disturbance detector cannot run")
    if heading_deg is None and recording.mag is None:
        notes.append("no initial heading given and no compass: the walk starts along the "
                     "map's +y axis")
    if dropped:
        notes.append(f"{dropped} {'sample' if dropped == 1 else 'samples'} with non-finite "
                     f"values or out-of-order time stamps {'was' if dropped == 1 else 'were'} "
                     "dropped")
    return tuple(notes)


def summary(analysis: Analysis) -> dict[str, Any]:
    """Totals over the walk."""
    steps = analysis.steps
    # the time spent in steps: pauses and gaps in the data between them do not count
    duration = float(sum(s.t - s.t_start for s in steps))
    rejected: dict[str, int] = {}
    for c in analysis.candidates:
        if c.verdict in ("too_soon", "too_weak"):
            rejected[c.verdict] = rejected.get(c.verdict, 0) + 1
    last = steps[-1] if steps else None
    return {
        "steps": len(steps),
        "distance_m": analysis.distance_m,
        "walking_time_s": duration,
        "cadence_steps_per_min": 60.0 * len(steps) / duration if duration > 0 else 0.0,
        "mean_step_length_m": analysis.distance_m / len(steps) if steps else 0.0,
        "disturbed_steps": sum(1 for s in steps if s.disturbed),
        "levels": {lv: sum(1 for s in steps if s.disturbance_level == lv)
                   for lv in ("low", "medium", "high")},
        "rejected_candidates": rejected,
        "end": [last.x, last.y] if last else list(analysis.start),
        "notes": list(analysis.notes),
    }


def json_safe(value: Any) -> Any:
    """NaN and infinities as null (in nested dicts and lists too), so output is strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_safe(v) for v in value]
    return value


def step_json(step: StepEvent) -> dict[str, Any]:
    """One step as the JSON contract names it (plus the reasoning fields)."""
    return {k: json_safe(v) for k, v in dataclasses.asdict(step).items() if k != "type"}


def to_json(analysis: Analysis) -> dict[str, Any]:
    """The object printed by ``pdr analyze --json``."""
    rec = analysis.recording
    return {
        "recording": {"format": rec.format, "source": rec.source, "t0": float(rec.t[0]),
                      "duration_s": rec.duration_s, "sample_rate_hz": rec.sample_rate_hz,
                      "sensors": rec.sensors, "samples": len(rec)},
        "settings": analysis.settings.model_dump(mode="json"),
        "summary": summary(analysis),
        "steps": [step_json(s) for s in analysis.steps],
        "candidates": [{"t": c.t, "verdict": c.verdict, "value": c.value}
                       for c in analysis.candidates],
        "start": list(analysis.start),
        "fixes": [{k: v for k, v in dataclasses.asdict(f).items() if k != "type"}
                  for f in analysis.fixes],
        "smoothed_track": None if analysis.smoothed is None else analysis.smoothed.tolist(),
        "signals": {"t": analysis.signal.t, "vertical_acc": analysis.signal.vertical_acc},
        "headings": {"t": analysis.headings.t, "heading_deg": analysis.headings.heading_deg,
                     "compass_deg": analysis.headings.compass_deg,
                     "gyro_deg": analysis.headings.gyro_deg},
    }
