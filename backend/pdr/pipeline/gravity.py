"""Where is up? A gravity estimate from the accelerometer, for tilt and vertical acceleration.

At rest the accelerometer measures only the reaction to gravity, ``‖a‖ = g`` (eq. 2.4),
pointing up. Two estimators, chosen by ``tilt.mode``:

- ``initial`` (thesis, section 2.2.3): the mean of the samples of the first ``initial_s``
  seconds, held fixed afterwards (a running mean until then, so it is causal).
- ``continuous``: a first-order low-pass of the acceleration with ``gravity_tau_s``,
  which follows a phone that changes its tilt during the walk.
"""

from __future__ import annotations

import numpy as np

from ..samples import FloatArray
from ..settings import Tilt
from .filters import first_order_low_pass


class GravityEstimate:
    """Running estimate of the up vector (m/s², body frame), resumable across chunks."""

    def __init__(self, tilt: Tilt, rate_hz: float) -> None:
        self._mode = tilt.mode
        self._initial_s = tilt.initial_s
        self._low_pass = first_order_low_pass(tilt.gravity_tau_s, rate_hz)
        self._t0: float | None = None
        self._sum = np.zeros(3)
        self._count = 0
        self._frozen: FloatArray | None = None

    def __call__(self, t: FloatArray, acc: FloatArray) -> FloatArray:
        """Gravity estimate at each sample of the chunk."""
        if self._mode == "continuous":
            return self._low_pass(acc)
        return self._initial_mean(t, acc)

    def _initial_mean(self, t: FloatArray, acc: FloatArray) -> FloatArray:
        if len(t) == 0:
            return np.empty((0, 3))
        if self._t0 is None:
            self._t0 = float(t[0])
        if self._frozen is not None:
            return np.broadcast_to(self._frozen, acc.shape).copy()
        within = t < self._t0 + self._initial_s
        n_in = int(np.argmin(within)) if not within.all() else len(t)
        sums = self._sum + np.cumsum(acc[:n_in], axis=0)
        counts = self._count + np.arange(1, n_in + 1)[:, None]
        out = np.empty_like(acc)
        out[:n_in] = sums / counts
        if n_in:
            self._sum, self._count = sums[-1], int(counts[-1, 0])
        if n_in < len(t):
            self._frozen = self._sum / max(self._count, 1) if self._count else acc[0].copy()
            out[n_in:] = self._frozen
        return out


def unit_up(gravity: FloatArray) -> FloatArray:
    """Unit up vectors from gravity estimates (rows); a zero estimate gives body z."""
    norm = np.sqrt(np.einsum("ij,ij->i", gravity, gravity))[:, None]
    if np.all(norm > 1e-9):
        up: FloatArray = gravity / norm
        return up
    up = gravity / np.where(norm > 1e-9, norm, 1.0)
    up[norm[:, 0] <= 1e-9] = (0.0, 0.0, 1.0)
    return up
