"""Magnetic disturbance detectors (sections 2.3 and 3.3), evaluated once per step.

- Angular-rate detector (eq. 2.17): the compass heading's rate between two steps is
  compared with the gyro's over the same interval; a difference above
  ``rate_threshold_dps`` means the compass is being pulled by a local field.
- m2 detector: the step's mean field magnitude is compared with the undisturbed
  magnitude; the deviation grades the step ``low``, ``medium`` or ``high``.
- Posture detector (beyond the thesis): how fast the device's tilt changes from step to
  step. While walking, a phone in a pocket or a hand keeps its tilt on average (the
  running gravity direction in its axes turns by 1-5 °/s); while it is being put away or
  re-gripped, it turns by 10-25 °/s, and the compass of those steps, taken before the
  gravity estimates have settled and often near the body, is not trusted.
"""

from __future__ import annotations

import math
from bisect import insort
from dataclasses import dataclass

from ..settings import Disturbance

LEVELS = ("low", "medium", "high")


def compass_rate(heading_now: float, heading_before: float, dt: float) -> float:
    """ω_compass = (ψ(t_k + Δt) − ψ(t_k)) / Δt (eq. 2.17), rad/s."""
    return (heading_now - heading_before) / dt if dt > 0 else 0.0


def rate_difference_dps(compass_delta: float, gyro_delta: float, dt: float) -> float:
    """|ω_compass − ω_gyro| in deg/s over an interval of ``dt`` seconds."""
    if dt <= 0:
        return 0.0
    return abs(math.degrees(compass_rate(compass_delta, 0.0, dt) - gyro_delta / dt))


def m2_level(deviation_uT: float, settings: Disturbance) -> str:
    """Grade a field-magnitude deviation (µT) as low, medium or high (section 3.3)."""
    if deviation_uT >= settings.m2_high_uT:
        return "high"
    if deviation_uT >= settings.m2_medium_uT:
        return "medium"
    return "low"


class MagnitudeReference:
    """Undisturbed field magnitude: the setting, or the median of the steps seen so far."""

    def __init__(self, settings: Disturbance) -> None:
        self._fixed = settings.m2_reference_uT
        self._seen: list[float] = []

    def deviation(self, magnitude: float) -> float:
        """|magnitude − reference| (µT); the magnitude then joins the history."""
        reference = self._fixed if self._fixed is not None else self._median(magnitude)
        if self._fixed is None:
            insort(self._seen, magnitude)
        return abs(magnitude - reference)

    def _median(self, fallback: float) -> float:
        n = len(self._seen)
        if n == 0:
            return fallback
        mid = n // 2
        return self._seen[mid] if n % 2 else 0.5 * (self._seen[mid - 1] + self._seen[mid])


class RateDetector:
    """The angular-rate detector of one walk (eq. 2.17), fed step by step with the compass
    heading and the integrated gyro (rad, both continuous) at the step's midpoint ``t``."""

    def __init__(self, settings: Disturbance) -> None:
        self._threshold = settings.rate_threshold_dps
        self._previous: tuple[float, float, float] | None = None  # t, compass, gyro

    def __call__(self, t: float, compass: float, gyro: float) -> tuple[float | None, bool]:
        """The step's rate difference (deg/s, None for the first step) and its flag."""
        diff = None
        if self._previous is not None:
            t0, c0, g0 = self._previous
            diff = rate_difference_dps(compass - c0, gyro - g0, t - t0)
        self._previous = (t, compass, gyro)
        return diff, diff is not None and diff > self._threshold


class PostureDetector:
    """How fast the device's tilt changes, fed step by step with the mean over the step of
    the unit up vector in device (body) axes and the step's midpoint ``t``."""

    def __init__(self, settings: Disturbance) -> None:
        self._threshold = settings.posture_rate_dps
        self._previous: tuple[float, tuple[float, float, float]] | None = None

    def __call__(self, t: float, up: tuple[float, float, float]) -> tuple[float | None, bool]:
        """The angle (deg/s) the up vector turned since the step before (None for the first
        step, or for a zero vector), and whether it exceeds ``posture_rate_dps`` (never
        with 0, off)."""
        norm = math.sqrt(sum(c * c for c in up))
        if not norm > 0:
            self._previous = None
            return None, False
        unit = (up[0] / norm, up[1] / norm, up[2] / norm)
        rate = None
        if self._previous is not None:
            t0, before = self._previous
            cosine = sum(a * b for a, b in zip(unit, before, strict=True))
            angle = math.degrees(math.acos(max(-1.0, min(1.0, cosine))))
            rate = angle / (t - t0) if t > t0 else 0.0
        self._previous = (t, unit)
        return rate, rate is not None and self._threshold > 0 and rate > self._threshold


@dataclass(frozen=True)
class Verdict:
    """Both detectors' findings for one step, and whether the compass is gated out."""

    rate_flag: bool
    level: str
    disturbed: bool


def judge(rate_flag: bool, deviation_uT: float, settings: Disturbance) -> Verdict:
    """Combine the rate detector's flag and the m2 level as ``settings.gate`` says."""
    level = m2_level(deviation_uT, settings)
    m2_flag = LEVELS.index(level) >= LEVELS.index(settings.m2_gate_level)
    gated = {"rate": rate_flag, "m2": m2_flag, "either": rate_flag or m2_flag,
             "none": False}[settings.gate]
    return Verdict(rate_flag, level, gated)
