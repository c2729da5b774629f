"""The gyro's heading of the body's forward axis, from the attitude it carries (``gyro.yaw =
forward``, beyond the thesis).

The thesis integrates one yaw gyro (eq. 3.2's control input); the ``gravity`` mode
integrates the 3-axis rate projected on the up vector. Both are the rate of the heading
only while the device is level. A phone in a trouser pocket swings with the thigh; when
its pitch and roll oscillate out of phase, the vertical component of the rate rectifies
into a steady turn that the forward axis does not make (coning). On the simulated pocket
walks the projected rate of an ideal gyro, on the true up vector, drifts by 16-18° from
the device's heading over 90 s, while the forward axis's heading stays within 0.6° (RMS).

So this stage carries a horizontal reference direction, fixed in the world, in the body
frame: the gyro turns it, the up vector of the tilt estimate keeps it horizontal. The
heading is the angle from the reference to the forward axis's horizontal projection,
unwrapped; it turns the same way as the integral of the projected rate. While the forward
axis points within 30° of the vertical (``DEGENERATE_SIN``) its projection swings round
with every tilt, and the projected rate carries the heading instead. (Weighting in the
right axis by how horizontal it is made the shared pocket walks worse: a phone's long axis
along the thigh keeps a fifth of the weight at every swing, and its projection swings by
tens of degrees.) After a gap in the samples the reference is kept (no rate over the gap)
and the heading goes on from its value; a tilt that changed during the gap (the up vector
restarts from the accelerometer) turns the forward axis's projection, and that turn stays
in the heading.

The heading is only as good as the up vector: a tilt error of δ moves the projection of
a forward axis pitched by θ by up to about δ·tan θ. It is meant for ``tilt.mode = gyro``,
whose estimate follows the swing; with the low-pass estimates (``continuous``) the shared
pocket walks did better with ``gyro.yaw = gravity``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import PipelineError
from ..samples import FloatArray
from .compiled import as_floats, compile_loop, run_loop

#: Below this horizontal share of the forward axis (cos 60°: the axis within 30° of the
#: vertical) its projection swings round with every tilt: the projected rate turns instead.
DEGENERATE_SIN = 0.5

class ForwardHeading:
    """Running heading (rad) of the body's x axis, resumable across chunks."""

    def __init__(self, max_dt: float) -> None:
        self._max_dt = max_dt
        # reference direction (body frame), heading so far, previous angle, started
        self._state = np.zeros(6)

    def __call__(self, dt: FloatArray, rates: FloatArray, up: FloatArray) -> FloatArray:
        """The heading at each sample; ``up`` unit up vectors, ``rates`` body rad/s."""
        if len(dt) == 0:
            return np.empty(0)
        if rates.shape != (len(dt), 3) or up.shape != (len(dt), 3):
            raise PipelineError("forward heading: intervals, rates and up vectors differ "
                                "in length")  # the compiled loop does not check bounds
        out = np.empty(len(dt))
        run_loop(_compiled_recurrence, self._state, *as_floats(rates, up, dt), self._max_dt,
                 out)
        return out


def forward_heading_recurrence(state: FloatArray, rates: FloatArray, up: FloatArray,
                               dt: FloatArray, max_dt: float, out: FloatArray) -> None:
    """The heading of ``x = (1, 0, 0)`` about ``up``, from and back into ``state``.

    The reference ``r`` turns as gravity does in :mod:`.gravity` (Rodrigues, the world seen
    from the body), then loses its part along ``u``: ``r ← (r − (r·u) u) / ‖·‖``. With
    ``e = u × r``, the forward axis's angle is ``atan2(x·e, x·r) = atan2(e_x, r_x)``; its
    change from the sample before, wrapped to ±π, is added to the heading. Where the
    horizontal share of ``x`` is under ``DEGENERATE_SIN``, or the reference had to be
    chosen again, the change is ``(ω · u) Δt`` instead.
    """
    rx, ry, rz = state[0], state[1], state[2]
    heading, previous, started = state[3], state[4], state[5]
    for k in range(rates.shape[0]):
        ux, uy, uz = up[k, 0], up[k, 1], up[k, 2]
        if started == 0.0:
            rx, ry, rz = _first_reference(ux, uy, uz)
        elif dt[k] <= max_dt:
            wx, wy, wz = rates[k, 0] * dt[k], rates[k, 1] * dt[k], rates[k, 2] * dt[k]
            theta2 = wx * wx + wy * wy + wz * wz
            if theta2 > 1e-12:
                theta = np.sqrt(theta2)
                sin_over, cos_over = np.sin(theta) / theta, (1.0 - np.cos(theta)) / theta2
            else:
                sin_over, cos_over = 1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0
            cos_theta = 1.0 - cos_over * theta2
            along = (wx * rx + wy * ry + wz * rz) * cos_over
            cx, cy, cz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
            rx = rx * cos_theta - cx * sin_over + wx * along
            ry = ry * cos_theta - cy * sin_over + wy * along
            rz = rz * cos_theta - cz * sin_over + wz * along
        dot = rx * ux + ry * uy + rz * uz
        rx, ry, rz = rx - dot * ux, ry - dot * uy, rz - dot * uz
        norm = np.sqrt(rx * rx + ry * ry + rz * rz)
        reseeded = norm < 1e-9
        if reseeded:  # the reference turned vertical: start again from the up vector
            rx, ry, rz = _first_reference(ux, uy, uz)
        else:
            rx, ry, rz = rx / norm, ry / norm, rz / norm
        angle = np.arctan2(uy * rz - uz * ry, rx)  # (u × r)_x, r_x
        if started == 0.0:
            started = 1.0
        elif not reseeded and 1.0 - ux * ux > DEGENERATE_SIN * DEGENERATE_SIN:  # |x_h|²
            heading += _wrapped(angle - previous)
        elif dt[k] <= max_dt:
            heading += (rates[k, 0] * ux + rates[k, 1] * uy + rates[k, 2] * uz) * dt[k]
        previous = angle
        out[k] = heading
    state[0], state[1], state[2] = rx, ry, rz
    state[3], state[4], state[5] = heading, previous, started


def _wrapped(angle: float) -> float:
    """``angle`` (rad) wrapped to [−π, π)."""
    turns = math.floor((angle + math.pi) / (2.0 * math.pi))
    return angle - 2.0 * math.pi * turns


def _first_reference(ux: float, uy: float, uz: float) -> tuple[float, float, float]:
    """A horizontal reference: the forward axis's projection, or the right axis's where the
    forward axis is within about 45° of the vertical."""
    if ux * ux < 0.5:
        rx, ry, rz = 1.0 - ux * ux, -ux * uy, -ux * uz
    else:
        rx, ry, rz = -uy * ux, 1.0 - uy * uy, -uy * uz
    norm = np.sqrt(rx * rx + ry * ry + rz * rz)
    return rx / norm, ry / norm, rz / norm


_wrapped = compile_loop(_wrapped)
_first_reference = compile_loop(_first_reference)
_compiled_recurrence = compile_loop(forward_heading_recurrence)
