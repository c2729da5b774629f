"""Where is up? A gravity estimate from the accelerometer, for tilt and vertical acceleration.

At rest the accelerometer measures only the reaction to gravity, ``‖a‖ = g`` (eq. 2.4),
pointing up. Estimators, chosen by ``tilt.mode``:

- ``initial`` (thesis, section 2.2.3): the mean of the samples of the first ``initial_s``
  seconds, held fixed afterwards (a running mean until then, so it is causal).
- ``continuous``: a first-order low-pass of the acceleration with ``gravity_tau_s``,
  which follows a phone that changes its tilt during the walk.
- ``gyro`` (beyond the thesis), :class:`GyroAidedGravity`, for the tilt compensation and
  the forward axis's heading (:mod:`.forward_heading`): a complementary filter. The 3-axis
  gyro carries the estimate through fast rotations (a thigh swings ±15° at every stride)
  and the accelerometer corrects it slowly: ``g_k = (1 − α) ΔR_kᵀ g_{k−1} + α a_k``, with
  ``ΔR_k`` the rotation the gyro measured over the sample interval and ``α`` the running
  mean's factor for ``gyro_tau_s``. A gyro bias ``b`` tilts the estimate by about
  ``b · τ``. The vertical signal and the projected yaw rate (``gyro.yaw = gravity``) keep the
  ``continuous`` estimate: on the shared recordings the gyro-aided one helped the compass
  but not those two. After a gap in the samples (more than ``MAX_GAP_S`` or five sample
  intervals) the estimate restarts from the accelerometer: one rate integrated over the
  whole gap would turn it anywhere. The recurrence is a loop over samples, compiled by
  numba (:mod:`.compiled`). It starts from the first sample as it is: starting from the
  mean of the first second instead was principled, but took the competition walks from 2.64
  to 2.80 m (their first compass headings moved by enough to turn two walks by a metre).
"""

from __future__ import annotations

import numpy as np

from ..errors import PipelineError
from ..samples import FloatArray
from ..settings import Tilt
from .compiled import as_floats, compile_loop, run_loop
from .filters import first_order_low_pass, smoothing_factor


class GravityEstimate:
    """Running estimate of the up vector (m/s², body frame), resumable across chunks:
    ``initial`` or ``continuous`` (which mode ``gyro`` uses for the vertical signal and
    the projected yaw rate)."""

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
        if self._mode == "initial":
            return self._initial_mean(t, acc)
        return self._low_pass(acc)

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
    if (norm > 1e-9).all():  # the method: np.all adds a Python call per chunk
        up: FloatArray = gravity / norm
        return up
    up = gravity / np.where(norm > 1e-9, norm, 1.0)
    up[norm[:, 0] <= 1e-9] = (0.0, 0.0, 1.0)
    return up


MAX_GAP_S = 0.25


def gap_limit_s(rate_hz: float) -> float:
    """The longest interval (s) a per-sample recurrence integrates a rate over: longer is a
    gap, after which it starts again (``MAX_GAP_S``, or five sample intervals)."""
    return max(MAX_GAP_S, 5.0 / rate_hz)


class GyroAidedGravity:
    """Gravity carried by the 3-axis gyro, corrected by the accelerometer (mode ``gyro``),
    with, when ``bias_tau_s > 0``, the gyro's bias about the horizontal axes estimated on
    the way. The bias loop is ``s² + s/τ + 1/τ_b²``: damped by ``ζ ≈ τ_b / (2τ)``, so
    ``τ_b`` near ``τ`` or above (``gyro_tau_s`` 8 s with 10 s: ζ ≈ 0.6) settles without
    ringing."""

    def __init__(self, tau_s: float, bias_tau_s: float, rate_hz: float) -> None:
        self._alpha = smoothing_factor(tau_s, rate_hz)
        self._max_dt = gap_limit_s(rate_hz)
        self._bias_gain = 0.0 if bias_tau_s <= 0 else 1.0 / (bias_tau_s * bias_tau_s)
        self._state = np.zeros(6)  # gravity (m/s²), then the bias (rad/s)
        self._started = False

    def __call__(self, dt: FloatArray, acc: FloatArray, rates: FloatArray) -> FloatArray:
        """The estimate at each sample of the chunk; ``dt`` is each sample's interval since
        the one before (0 for the very first), ``rates`` the body rates (rad/s)."""
        if len(dt) == 0:
            return np.empty((0, 3))
        if acc.shape != (len(dt), 3) or rates.shape != (len(dt), 3):
            raise PipelineError("gravity: intervals, accelerations and rates differ in "
                                "length")  # the compiled loop does not check bounds
        if not self._started:
            self._state[:3], self._started = acc[0], True
        out = np.empty((len(dt), 3))
        run_loop(_compiled_recurrence, self._state, *as_floats(acc, rates, dt), self._alpha,
                 self._bias_gain, self._max_dt, out)
        return out

    @property
    def bias(self) -> FloatArray:
        """The gyro bias estimated so far (body rad/s)."""
        return self._state[3:].copy()


def complementary_recurrence(state: FloatArray, acc: FloatArray, rates: FloatArray,
                             dt: FloatArray, alpha: float, bias_gain: float, max_dt: float,
                             out: FloatArray) -> None:
    """``out_k = (1 − α) ΔR_kᵀ out_{k−1} + α a_k``, from and back into ``state``; after an
    interval over ``max_dt``, ``out_k = a_k``.

    ``ΔR_k`` turns by ``θ = (ω_k − b) Δt_k`` (Rodrigues); a vector fixed in the world, seen
    from the body, turns the other way: ``v' = v cos θ − (n × v) sin θ + n (n · v)(1 − cos θ)``.
    The bias ``b`` integrates the disagreement of the measured and estimated gravity,
    ``ḃ = −k_I (a × g) / ‖g‖²`` (Mahony's complementary filter on SO(3), with the
    measurement not normalised: while walking, the vertical and forward accelerations are
    correlated within each stride, so the mean of ``a / ‖a‖`` leans by degrees where the
    mean of ``a`` is gravity; on the simulated walks the normalised form left 2.1-2.8° of
    tilt error, this one 1.3-1.6°). The bias about the vertical is not observable this way
    and stays as it is.
    """
    gx, gy, gz = state[0], state[1], state[2]
    bx, by, bz = state[3], state[4], state[5]
    for k in range(acc.shape[0]):
        if dt[k] > max_dt:  # a gap: start again from the accelerometer
            gx, gy, gz = acc[k, 0], acc[k, 1], acc[k, 2]
            out[k, 0], out[k, 1], out[k, 2] = gx, gy, gz
            continue
        wx, wy, wz = (rates[k, 0] - bx) * dt[k], (rates[k, 1] - by) * dt[k], \
            (rates[k, 2] - bz) * dt[k]
        theta2 = wx * wx + wy * wy + wz * wz
        if theta2 > 1e-12:
            theta = np.sqrt(theta2)
            sin_over, cos_over = np.sin(theta) / theta, (1.0 - np.cos(theta)) / theta2
        else:  # the series, to well below rounding
            sin_over, cos_over = 1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0
        cos_theta = 1.0 - cos_over * theta2
        along = (wx * gx + wy * gy + wz * gz) * cos_over
        cx, cy, cz = wy * gz - wz * gy, wz * gx - wx * gz, wx * gy - wy * gx  # θ × g
        ax, ay, az = acc[k, 0], acc[k, 1], acc[k, 2]
        gx = (1.0 - alpha) * (gx * cos_theta - cx * sin_over + wx * along) + alpha * ax
        gy = (1.0 - alpha) * (gy * cos_theta - cy * sin_over + wy * along) + alpha * ay
        gz = (1.0 - alpha) * (gz * cos_theta - cz * sin_over + wz * along) + alpha * az
        squared = gx * gx + gy * gy + gz * gz
        if bias_gain > 0.0 and squared > 0.0:
            step = bias_gain * dt[k] / squared
            bx -= step * (ay * gz - az * gy)
            by -= step * (az * gx - ax * gz)
            bz -= step * (ax * gy - ay * gx)
        out[k, 0], out[k, 1], out[k, 2] = gx, gy, gz
    state[0], state[1], state[2], state[3], state[4], state[5] = gx, gy, gz, bx, by, bz


_compiled_recurrence = compile_loop(complementary_recurrence)

