"""The vertical acceleration, smoothed (eq. 3.1) and with its offset removed (section 3.1.1).

Which acceleration is vertical is a setting: the body z axis as in the thesis (the board
sat upright on the waist), the projection on the running gravity estimate (a phone at any
tilt), or the norm of the 3-axis vector. The 8-sample moving average of eq. 3.1 is set in
seconds (``window_s``; 8 samples at the thesis's 50 Hz) and converted to samples once. The
offset, which is g plus any sensor bias, is a slow running mean that is subtracted.
"""

from __future__ import annotations

import math

import numpy as np

from ..samples import FloatArray
from ..settings import Smoothing
from .filters import moving_average_minus_running_mean


def window_samples(window_s: float, rate_hz: float) -> int:
    """Moving-average length in samples (at least one). Half a sample rounds up, within
    :data:`TIE_SAMPLES`: 0.25 s at 50 Hz is 13 samples whatever the last digits of the rate
    estimate (50.000000000001 or 49.99999999997 Hz)."""
    return max(1, math.floor(window_s * rate_hz + 0.5 + TIE_SAMPLES))


#: Rounding tolerance of a length in samples: the jitter of a measured sample rate.
TIE_SAMPLES = 1e-4


def vertical(acc: FloatArray, up: FloatArray, signal: str) -> FloatArray:
    """The 'vertical' acceleration (m/s²) of body-frame rows, per ``Smoothing.signal``."""
    if signal == "body_z":
        return np.ascontiguousarray(acc[:, 2])
    result: FloatArray = np.einsum("ij,ij->i", acc, up) if signal == "gravity" \
        else np.linalg.norm(acc, axis=1)
    return result


class VerticalSignal:
    """Smoothed, offset-free vertical acceleration, resumable across chunks."""

    def __init__(self, settings: Smoothing, rate_hz: float) -> None:
        self._signal = settings.signal
        # eq. 3.1 followed by the offset removal, in one filter
        self._filter = moving_average_minus_running_mean(
            window_samples(settings.window_s, rate_hz), settings.offset_tau_s, rate_hz)

    def __call__(self, acc: FloatArray, up: FloatArray) -> FloatArray:
        return self._filter(vertical(acc, up, self._signal))
