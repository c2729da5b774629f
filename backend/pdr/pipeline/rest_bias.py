"""The gyro's bias measured whenever the board is at rest (a zero-rate update; beyond the
thesis).

The thesis integrates the yaw gyro from the iNEMO GUI's zero-rate calibration at power-on
(eq. 3.2's control input); what is left of the bias, and what the board's warming adds,
turns the heading by the same angle every second. On the simulated walks a residual of
0.2-0.5 °/s moved the track by 2-3 % of the distance walked, more than any other error
source (README, the ablation of the demo walks).

A walker standing still holds the board still too, and a still board turns at 0 °/s:
whatever the gyro reads then is its bias. This stage keeps the last ``rest_window_s`` of
rates and acceleration magnitudes. A window is at rest when the magnitude spans less than
``rest_acc_range`` (no step, no jolt) and no rate on any axis exceeds ``rest_max_rate_dps``
(no slow turn on the spot, which the accelerometer does not see). The bias is the mean
rate of every sample at rest (the first window at rest brings all its samples, each window
after it its newest), over up to the latest ``rest_memory_s`` of rest, so a later stop
follows the bias's drift; the estimate is subtracted from every rate from then on, before
anything integrates them. A gap in the samples starts the window again.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import PipelineError
from ..samples import FloatArray
from ..settings import Gyro
from .compiled import as_floats, compile_loop, run_loop

#: Slots of the loop's state array after the bias (x, y, z).
_HEAD, _FILLED, _COUNT, _AT_REST = 3, 4, 5, 6


class RestBias:
    """Rates (rad/s, body frame) in, rates less the bias measured at rest out."""

    def __init__(self, settings: Gyro, rate_hz: float, max_dt: float) -> None:
        self._size = max(2, round(settings.rest_window_s * rate_hz))
        self._ring = np.zeros((self._size, 4))  # rates x, y, z and the acceleration's magnitude
        # bias x, y, z; ring head; samples in the ring; samples averaged; window at rest
        self._state = np.zeros(7)
        self._acc_range = settings.rest_acc_range
        self._max_rate = math.radians(settings.rest_max_rate_dps)
        self._memory = max(1.0, round(settings.rest_memory_s * rate_hz))
        self._max_dt = max_dt

    def __call__(self, dt: FloatArray, acc: FloatArray, rates: FloatArray
                 ) -> tuple[FloatArray, FloatArray]:
        """The chunk's rates with the bias taken off, and per sample 1 once a bias has been
        read (0 before the first rest); ``dt`` is each sample's interval since the one
        before, ``acc`` the accelerations (m/s²)."""
        if acc.shape != (len(dt), 3) or rates.shape != (len(dt), 3):
            raise PipelineError("rest bias: intervals, accelerations and rates differ in "
                                "length")  # the compiled loop does not check bounds
        out, read = np.empty((len(dt), 3)), np.empty(len(dt))
        if len(dt):
            run_loop(_compiled_loop, self._state, self._ring, *as_floats(dt, acc, rates),
                     self._acc_range, self._max_rate, self._memory, self._max_dt, out, read)
        return out, read

    @property
    def bias(self) -> FloatArray:
        """The bias estimated so far (body rad/s); zeros before the first rest."""
        return self._state[:3].copy()


def rest_bias_loop(state: FloatArray, ring: FloatArray, dt: FloatArray, acc: FloatArray,
                   rates: FloatArray, acc_range: float, max_rate: float, memory: float,
                   max_dt: float, out: FloatArray, read: FloatArray) -> None:
    """Per sample: push the rate and ``‖a‖`` into the ring; when the full ring is at rest,
    average its samples into the bias (all of them when the window before was not at rest,
    else the newest), with the count capped at ``memory``; write the rate less the bias into
    ``out``, and into ``read`` whether any rest has been averaged. Everything persists in
    ``state`` and ``ring``."""
    size = ring.shape[0]
    bx, by, bz = state[0], state[1], state[2]
    head, filled, count = int(state[_HEAD]), int(state[_FILLED]), state[_COUNT]
    at_rest = state[_AT_REST] > 0.0
    for k in range(acc.shape[0]):
        if dt[k] > max_dt:  # a gap: the samples before it are no window of this one's
            filled, at_rest = 0, False
        ring[head, 0], ring[head, 1], ring[head, 2] = rates[k, 0], rates[k, 1], rates[k, 2]
        ring[head, 3] = np.sqrt(acc[k, 0] ** 2 + acc[k, 1] ** 2 + acc[k, 2] ** 2)
        head = (head + 1) % size
        filled = min(filled + 1, size)
        still = False
        if filled == size:
            low, high, fastest = ring[0, 3], ring[0, 3], 0.0
            sx, sy, sz = 0.0, 0.0, 0.0
            for i in range(size):
                low, high = min(low, ring[i, 3]), max(high, ring[i, 3])
                fastest = max(fastest, abs(ring[i, 0]), abs(ring[i, 1]), abs(ring[i, 2]))
                sx, sy, sz = sx + ring[i, 0], sy + ring[i, 1], sz + ring[i, 2]
            still = high - low < acc_range and fastest < max_rate
            if still:
                added = 1.0
                if not at_rest:
                    added = float(size)
                else:
                    sx, sy, sz = rates[k, 0], rates[k, 1], rates[k, 2]
                count = min(count + added, memory)
                # the mean of the samples so far, added to it; past the memory, the newest
                # ``added`` of ``memory`` samples replace as many of the mean's
                bx += (sx - added * bx) / count
                by += (sy - added * by) / count
                bz += (sz - added * bz) / count
        at_rest = still
        out[k, 0], out[k, 1], out[k, 2] = rates[k, 0] - bx, rates[k, 1] - by, rates[k, 2] - bz
        read[k] = 1.0 if count > 0.0 else 0.0
    state[0], state[1], state[2] = bx, by, bz
    state[_HEAD], state[_FILLED], state[_COUNT] = head, filled, count
    state[_AT_REST] = 1.0 if at_rest else 0.0


_compiled_loop = compile_loop(rest_bias_loop)
