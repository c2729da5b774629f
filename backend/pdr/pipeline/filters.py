"""Linear filters that carry their state from one chunk of samples to the next.

A filter is started on its first input value (steady state, so there is no start-up
transient) and then runs the same difference equation whatever the chunking, which is
what makes the streaming tracker and the batch analysis agree sample for sample (to
rounding: scipy's inner loop may order its additions differently at chunk edges).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.signal import lfilter, lfilter_zi

from ..samples import FloatArray

#: The compiled loop ``lfilter`` runs for an IIR filter (``len(a) > 1``), after checks and
#: conversions that cost more than the loop on a live chunk of a sample or two; None where
#: scipy has it no more (then ``lfilter`` itself).
_linear_filter: Callable[..., Any] | None
try:
    from scipy.signal._sigtools import _linear_filter as _compiled_loop
    _linear_filter = _compiled_loop
except ImportError:  # pragma: no cover - a scipy that moved it
    _linear_filter = None


class ChunkedFilter:
    """``y = lfilter(b, a, x)`` along axis 0, resumable across chunks."""

    def __init__(self, b: FloatArray, a: FloatArray, *, steady_start: bool = True) -> None:
        self._b = np.asarray(b, dtype=float)
        self._a = np.asarray(a, dtype=float)
        self._order = max(len(self._a), len(self._b)) - 1
        if self._order == 0:
            self._zi_unit = np.zeros(0)
        else:
            self._zi_unit = lfilter_zi(self._b, self._a) if steady_start \
                else np.zeros(self._order)
        self._state: FloatArray | None = None

    def __call__(self, x: FloatArray) -> FloatArray:
        """Filter one chunk (1-D, or 2-D with samples along axis 0)."""
        if len(x) == 0:
            return np.asarray(x, dtype=float).copy()
        if self._order == 0:
            scaled: FloatArray = np.asarray(x, dtype=float) * (self._b[0] / self._a[0])
            return scaled
        if self._state is None:
            first = x[0]
            self._state = np.multiply.outer(self._zi_unit, first)
        if _linear_filter is not None and len(self._a) > 1:  # what lfilter calls, the same
            y, self._state = _linear_filter(self._b, self._a, np.asarray(x), 0, self._state)
        else:
            y, self._state = lfilter(self._b, self._a, x, axis=0, zi=self._state)
        return np.asarray(y, dtype=float)


def moving_average(samples: int) -> ChunkedFilter:
    """Causal mean of the last ``samples`` samples (eq. 3.1)."""
    n = max(1, int(samples))
    return ChunkedFilter(np.full(n, 1.0 / n), np.array([1.0]))


def first_order_low_pass(tau_s: float, rate_hz: float) -> ChunkedFilter:
    """Exponential running mean with time constant ``tau_s``: y += α (x − y)."""
    alpha = smoothing_factor(tau_s, rate_hz)
    return ChunkedFilter(np.array([alpha]), np.array([1.0, alpha - 1.0]))


def smoothing_factor(tau_s: float, rate_hz: float) -> float:
    """α of the running mean ``y += α (x − y)`` with time constant ``tau_s``."""
    return float(1.0 - np.exp(-1.0 / (max(tau_s, 1e-9) * rate_hz)))


def moving_average_minus_running_mean(samples: int, tau_s: float,
                                      rate_hz: float) -> ChunkedFilter:
    """The moving average (eq. 3.1) less its exponential running mean, as one filter.

    With the running mean ``L(z) = α / (1 − (1 − α) z⁻¹)``, ``(1 − L) = (1 − α)(1 − z⁻¹) /
    (1 − (1 − α) z⁻¹)``; applied after the moving average ``M(z)`` this is one IIR filter,
    cheaper on the small chunks of a live stream than two.
    """
    n = max(1, int(samples))
    alpha = smoothing_factor(tau_s, rate_hz)
    b = (1.0 - alpha) * np.convolve(np.full(n, 1.0 / n), [1.0, -1.0])
    return ChunkedFilter(b, np.array([1.0, alpha - 1.0]))


class Integrator:
    """Running sum ``y[n] = y[n-1] + x[n]`` from zero; the same additions whatever the chunks."""

    def __init__(self) -> None:
        self._total = 0.0

    def __call__(self, x: FloatArray) -> FloatArray:
        if len(x) == 0:
            return np.empty(0)
        sums: FloatArray = np.add.accumulate(np.concatenate(([self._total], x)))[1:]
        self._total = float(sums[-1])
        return sums
