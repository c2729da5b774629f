"""Heading continuity: the three-step adjustment of section 3.2.2.

The compass gives headings in [0, 2π). The Kalman filter needs one continuous heading per
step that follows the gyro beyond ±360°:

1. within a step, samples that jump between 0 and 2π are made continuous before they are
   averaged (``step_heading``);
2. between neighbouring steps, a jump of about 2π is a discontinuity, removed from the
   rest of the signal (``BetweenSteps``);
3. the result is moved by whole turns to follow the trend of the integrated gyro
   (``follow``).

``method="thesis"`` uses the thesis's variance tests; ``method="circular"`` takes the
circular mean in step 1 and the nearest whole turn in step 2, which needs no thresholds.
"""

from __future__ import annotations

import math

import numpy as np

from ..samples import FloatArray
from ..settings import Continuity

TWO_PI = 2.0 * math.pi


def circular_mean(mean_sin: float, mean_cos: float) -> float:
    """Step 1 by the circular mean: the direction of the mean unit vector (rad)."""
    return math.atan2(mean_sin, mean_cos)


def step_heading(samples: FloatArray, settings: Continuity) -> float:
    """Step 1: one heading (rad) for the compass samples of a step."""
    if settings.method == "circular":
        return circular_mean(float(np.mean(np.sin(samples))), float(np.mean(np.cos(samples))))
    values = samples
    if float(np.var(values)) > settings.within_step_variance_rad2:
        # the step points north and wraps: lift the first-quadrant values near zero by 2π
        values = np.where(values < settings.closeness_rad, values + TWO_PI, values)
    return float(np.mean(values))


class BetweenSteps:
    """Step 2: removes 2π jumps between neighbouring step headings."""

    def __init__(self, settings: Continuity) -> None:
        self._s = settings
        self._previous: float | None = None
        self._offset = 0.0

    def __call__(self, heading: float) -> float:
        adjusted = heading + self._offset
        previous = self._previous
        if previous is not None:
            if self._s.method == "circular":
                turns = round((previous - adjusted) / TWO_PI)
                self._offset += turns * TWO_PI
                adjusted += turns * TWO_PI
            elif self._is_discontinuity(previous, adjusted):
                shift = -TWO_PI if adjusted > previous else TWO_PI
                self._offset += shift
                adjusted += shift
        self._previous = adjusted
        return adjusted

    def _is_discontinuity(self, previous: float, current: float) -> bool:
        # (a) large heading variance between the two steps: a jump to consider
        jump = float(np.var([previous, current])) > self._s.between_step_variance_rad2
        # (b) small variance of the sine: the jump leaves the direction unchanged
        same = float(np.var([math.sin(previous), math.sin(current)])) < \
            self._s.between_step_sine_variance
        return jump and same


def follow(heading: float, reference: float) -> float:
    """Step 3: ``heading`` moved by whole turns to lie within π of ``reference`` (rad)."""
    return heading + round((reference - heading) / TWO_PI) * TWO_PI
