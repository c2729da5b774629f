"""Tilt compensation of the magnetometer (section 2.2.3, eqs. 2.4-2.10).

Both methods return the field in a *levelled* frame whose first axis is the body's forward
direction projected on the horizontal plane and whose second is the body's right:

- ``caruso``: roll β and pitch α from the accelerometer (eqs. 2.5, 2.6), then the roll and
  pitch matrices (eqs. 2.7, 2.8), their product (eq. 2.9) and ``m_R = M_R m`` (eq. 2.10).
  The matrices' signs are written for this project's body frame (x forward, y right,
  z up), in which a positive roll lifts the right side; for a tilt about one axis the
  method is exact, for combined tilts it is Caruso's approximation.
- ``projection``: exact for any tilt: the field is read along the forward axis projected
  on the plane normal to gravity and along the horizontal right axis perpendicular to it.
"""

from __future__ import annotations

import numpy as np

from ..samples import FloatArray


def roll_pitch(gravity: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Roll β (eq. 2.5) and pitch α (eq. 2.6) in radians from gravity rows (body frame)."""
    norm = np.linalg.norm(gravity, axis=1)  # eq. 2.4
    norm = np.where(norm > 1e-9, norm, 1.0)
    beta = np.arcsin(np.clip(gravity[:, 1] / norm, -1.0, 1.0))  # eq. 2.5
    alpha = np.arcsin(np.clip(gravity[:, 0] / norm, -1.0, 1.0))  # eq. 2.6
    return beta, alpha


def level_caruso(mag: FloatArray, gravity: FloatArray) -> FloatArray:
    """Levelled field by eqs. 2.7-2.10 (rows of ``mag`` in body axes, µT)."""
    beta, alpha = roll_pitch(gravity)
    cb, sb, ca, sa = np.cos(beta), np.sin(beta), np.cos(alpha), np.sin(alpha)
    mx, my, mz = mag[:, 0], mag[:, 1], mag[:, 2]
    # M_r (eq. 2.7): rotation about x that takes the lifted right side back to level
    ry = cb * my - sb * mz
    rz = sb * my + cb * mz
    # M_p (eq. 2.8) applied after M_r, M_R = M_p · M_r (eq. 2.9), m_R = M_R m (eq. 2.10)
    px = ca * mx - sa * rz
    pz = sa * mx + ca * rz
    return np.column_stack((px, ry, pz))


def level_projection(mag: FloatArray, up: FloatArray) -> FloatArray:
    """Field along the levelled forward and right axes, by projection (exact for any tilt).

    With unit up ``u`` and body forward ``x̂``, the levelled forward axis is ``x̂ − u_x u`` and
    the levelled right axis is perpendicular to it and to ``u``. Along them the field reads
    ``m_f = (m_x − (m·u) u_x) / f`` and ``m_r = (m_y u_z − m_z u_y) / f`` with
    ``f = √(1 − u_x²)``: a triple product, well defined at any roll, even upside down; only
    a forward axis that points straight up or down has no heading. Returns rows
    ``(m_forward, m_right)``.
    """
    ux, uy, uz = up[:, 0], up[:, 1], up[:, 2]
    mx, my, mz = mag[:, 0], mag[:, 1], mag[:, 2]
    along_up = mx * ux + my * uy + mz * uz
    f = np.sqrt(np.maximum(1.0 - ux * ux, 1e-12))
    return np.column_stack(((mx - along_up * ux) / f, (my * uz - mz * uy) / f))
