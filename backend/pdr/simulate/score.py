"""Scoring ``pdr analyze`` against a simulated walk's ground truth.

Three steps, for a caller such as ``pdr analyze --truth``:

1. :func:`site_settings` gives the settings the truth *declares* (not tuning): the map's
   north and magnetic declination, and the device's mounting (an iNEMO log cannot say
   the board was in a pocket). Lay them over the user's settings with
   ``settings.with_changes``.
2. :func:`start_of` gives the known start position and heading (thesis, section 1.2).
3. :func:`score` compares the analysis with the truth: the Table 4.2 row
   (:func:`pdr.evaluate.metrics.table_row`, against the walked distance; errors are the
   distances between the estimated track and the true position at every true step end)
   and the disturbance detectors' detection and false-alarm rates.

For the detectors, each estimated step is labelled from the truth's 10 Hz track over its
own span (``t_start`` to ``t``) by the truth's rule (:mod:`.truth`): disturbed when the
field was turned by ``deflection_deg`` or its magnitude changed by
``magnitude_deviation_uT``. The angular-rate detector compares a step with the one before,
so its alarm on the first clean step after a disturbed stretch (the compass coming back) is
counted separately from false alarms on steps whose predecessor was clean too. Detection
is also given by how much the disturbance alone turned the compass since the previous
step: a rate detector cannot see a disturbance that does not change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np

from ..evaluate.metrics import table_row, waypoint_errors
from ..pipeline.analyze import Analysis
from ..pipeline.tracker import StepEvent
from ..samples import FloatArray
from .truth import GroundTruth

#: Bins (deg) of the disturbance's own change of the compass since the previous step.
CHANGE_BINS_DEG = (0.0, 10.0, 20.0, math.inf)


def site_settings(truth: GroundTruth) -> dict[str, Any]:
    """Settings changes the truth declares: the map's north and declination, and the
    device's mounting (as a matrix: an iNEMO log cannot declare a pocket mounting)."""
    return {"compass": {"declination_deg": truth.site.declination_deg},
            "tracking": {"north_deg": truth.site.north_deg},
            "mounting": {"preset": "matrix",
                         "matrix": [list(row) for row in truth.device.mounting_matrix]}}


def start_of(truth: GroundTruth) -> tuple[tuple[float, float], float]:
    """Start position (m) and initial heading (deg clockwise from the map's +y)."""
    return (truth.start.x, truth.start.y), truth.start.heading_deg


@dataclass(frozen=True)
class Rates:
    """One detector's verdicts against the truth's labels."""

    disturbed: int  # estimated steps the truth calls disturbed
    detected: int  # ... of which the detector flagged
    clean: int  # clean steps whose predecessor was clean
    false_alarms: int  # ... of which the detector flagged
    after_disturbance: int  # clean steps right after a disturbed one
    flagged_after: int  # ... of which the detector flagged
    by_change: tuple[tuple[str, int, int], ...]  # (bin, disturbed steps, detected)

    @property
    def detection_rate(self) -> float:
        return self.detected / self.disturbed if self.disturbed else math.nan

    @property
    def false_alarm_rate(self) -> float:
        return self.false_alarms / self.clean if self.clean else math.nan


@dataclass(frozen=True)
class Score:
    """How an analysis compares with the truth of its walk."""

    name: str
    table: dict[str, float]
    route_length_m: float
    true_steps: int
    estimated_steps: int
    rate: Rates
    m2: Rates
    hindsight: dict[str, float] | None = None  # Table 4.2 of the smoothed map-matched track


def _track(truth: GroundTruth) -> tuple[FloatArray, FloatArray, FloatArray]:
    track = truth.track
    return (np.asarray(track.t), np.abs(np.asarray(track.deflection_deg)),
            np.asarray(track.magnitude_deviation_uT))


def step_labels(steps: list[StepEvent], truth: GroundTruth) -> tuple[np.ndarray, FloatArray]:
    """Per estimated step: disturbed by the truth's rule, and the disturbance's own change
    of the compass since the previous step (deg)."""
    t, deflection, magnitude = _track(truth)
    signed = np.asarray(truth.track.deflection_deg)
    rule = truth.disturbed_rule
    labels = np.zeros(len(steps), dtype=bool)
    means = np.zeros(len(steps))
    for i, step in enumerate(steps):
        inside = (t >= step.t_start) & (t <= step.t)
        if not inside.any():
            inside = np.abs(t - step.t) == np.abs(t - step.t).min()
        labels[i] = bool(deflection[inside].max() >= rule["deflection_deg"]
                         or magnitude[inside].max() >= rule["magnitude_deviation_uT"])
        means[i] = float(signed[inside].mean())
    change = np.abs(np.diff(means, prepend=means[:1]))
    return labels, change


def _rates(flags: np.ndarray, labels: np.ndarray, change: FloatArray) -> Rates:
    after = np.zeros_like(labels)
    after[1:] = labels[:-1] & ~labels[1:]
    clean = ~labels & ~after
    bins = []
    for lo, hi in pairwise(CHANGE_BINS_DEG):
        inside = labels & (change >= lo) & (change < hi)
        name = f"{lo:g}-{hi:g}°" if math.isfinite(hi) else f"≥{lo:g}°"
        bins.append((name, int(inside.sum()), int((inside & flags).sum())))
    return Rates(disturbed=int(labels.sum()), detected=int((labels & flags).sum()),
                 clean=int(clean.sum()), false_alarms=int((clean & flags).sum()),
                 after_disturbance=int(after.sum()), flagged_after=int((after & flags).sum()),
                 by_change=tuple(bins))


def _table(analysis: Analysis, truth: GroundTruth) -> dict[str, float]:
    """Table 4.2's row of the analysis's track against the true step ends."""
    points = [[truth.start.t, truth.start.x, truth.start.y]]
    points += [[s.t_end, s.x, s.y] for s in truth.steps]
    steps = analysis.steps
    errors = waypoint_errors(np.array(points), [s.t for s in steps], [s.x for s in steps],
                             [s.y for s in steps])
    return table_row(truth.walked_distance_m, analysis.distance_m, errors)


def score(analysis: Analysis, truth: GroundTruth) -> Score:
    """The analysis of a simulated walk scored against its ground truth."""
    steps = analysis.steps
    smoothed = analysis.hindsight()
    labels, change = step_labels(steps, truth)
    rate_flags = np.array([s.rate_flag for s in steps], dtype=bool)
    m2_flags = np.array([s.disturbance_level != "low" for s in steps], dtype=bool)
    return Score(name=truth.name, table=_table(analysis, truth),
                 route_length_m=truth.route_length_m,
                 true_steps=len(truth.steps), estimated_steps=len(steps),
                 rate=_rates(rate_flags, labels, change), m2=_rates(m2_flags, labels, change),
                 hindsight=None if smoothed is None else _table(smoothed, truth))


def _percent(value: float) -> str:
    return "–" if math.isnan(value) else f"{100.0 * value:.1f} %"


def score_lines(result: Score) -> list[str]:
    """The score as lines for a terminal (Table 4.2's columns first)."""
    row = result.table
    lines = [
        f"truth      {result.name}: {result.true_steps} steps, walked "
        f"{row['distance_m']:.1f} m (route {result.route_length_m:.1f} m)",
        f"table 4.2  distance {row['distance_m']:.1f} m, estimated "
        f"{row['estimated_distance_m']:.1f} m, distance error "
        f"{_percent(row['distance_error_rate'])}, "
        f"max position error {row['max_position_error_m']:.1f} m "
        f"({_percent(row['max_position_error_rate'])})"]
    if result.hindsight is not None:
        lines.append(f"hindsight  map-matched track smoothed: max position error "
                     f"{result.hindsight['max_position_error_m']:.1f} m "
                     f"({_percent(result.hindsight['max_position_error_rate'])})")
    for name, rates in (("rate", result.rate), ("m2", result.m2)):
        lines.append(
            f"{name + ' det.':10s} {rates.detected}/{rates.disturbed} disturbed steps flagged "
            f"({_percent(rates.detection_rate)}), false alarms {rates.false_alarms}/"
            f"{rates.clean} clean steps ({_percent(rates.false_alarm_rate)}), "
            f"{rates.flagged_after}/{rates.after_disturbance} on the step after a disturbance")
    return lines


def score_json(result: Score) -> dict[str, Any]:
    """The score as a JSON-ready dict (NaN as None)."""
    def rates(r: Rates) -> dict[str, Any]:
        nan_free = {k: (None if isinstance(v, float) and math.isnan(v) else v)
                    for k, v in (("detection_rate", r.detection_rate),
                                 ("false_alarm_rate", r.false_alarm_rate))}
        return {"disturbed": r.disturbed, "detected": r.detected, "clean": r.clean,
                "false_alarms": r.false_alarms, "after_disturbance": r.after_disturbance,
                "flagged_after": r.flagged_after, **nan_free,
                "by_change": [{"change": b, "disturbed": n, "detected": d}
                              for b, n, d in r.by_change]}

    return {"name": result.name, "table_4_2": result.table,
            "route_length_m": result.route_length_m, "true_steps": result.true_steps,
            "estimated_steps": result.estimated_steps, "hindsight_table_4_2": result.hindsight,
            "detectors": {"rate": rates(result.rate), "m2": rates(result.m2)}}
