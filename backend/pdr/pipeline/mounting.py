"""Device-to-body mounting: which device axis points forward, right and up.

The body frame is the thesis's (section 2.2.2): x forward, y right, z up. Like the thesis's
North-East-Up navigation frame it is left-handed, while every real sensor is right-handed,
so a mounting matrix usually has determinant −1. Accelerations and fields are ordinary
vectors (``v_body = M v_device``); angular rates are axial vectors and pick up the
determinant (``ω_body = det(M) M ω_device``), which makes body-z rate the rate of turning
right, the sign of the heading in eq. 3.2.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import SettingsError
from ..samples import FloatArray

if TYPE_CHECKING:  # the settings name these mountings: they import this module
    from ..settings import Mounting

#: Named mountings: rows are the body's forward, right and up axes written in device axes.
#: Devices are right-handed (as every accelerometer/gyro/magnetometer triad is).
MOUNTINGS: dict[str, tuple[tuple[float, ...], ...]] = {
    # Device x forward, y left, z up: the iNEMO V2 board worn flat on the waist (thesis).
    "flu": ((1, 0, 0), (0, -1, 0), (0, 0, 1)),
    "inemo-waist": ((1, 0, 0), (0, -1, 0), (0, 0, 1)),
    # Android phone held flat in front, screen up, top forward: x right, y forward, z up.
    "android-flat": ((0, 1, 0), (1, 0, 0), (0, 0, 1)),
    # Mobilise-D lower-back unit: x up, y right, z forward.
    "mobgap-lowerback": ((0, 0, 1), (0, 1, 0), (1, 0, 0)),
    # Orientation not declared: taken as "flu"; the default settings estimate tilt from
    # gravity and align the compass to the start heading, so this matters little.
    "unknown": ((1, 0, 0), (0, -1, 0), (0, 0, 1)),
}


def mounting_matrix(mounting: Mounting, declared: str | None = None) -> FloatArray:
    """The device-to-body matrix chosen by the settings (or declared by the recording)."""
    if mounting.preset == "matrix":  # the settings checked it is set, with |det| = 1
        assert mounting.matrix is not None
        return np.array(mounting.matrix, dtype=float)
    name = (declared if mounting.preset == "auto" else mounting.preset) or "unknown"
    if name not in MOUNTINGS:
        where = "the recording declares" if mounting.preset == "auto" else "settings name"
        raise SettingsError(f"{where} an unknown mounting {name!r}; set mounting.preset to "
                            f"one of {sorted(MOUNTINGS)}, or to 'matrix' with "
                            "mounting.matrix")
    return np.array(MOUNTINGS[name], dtype=float)


def to_body(vectors: FloatArray, matrix: FloatArray) -> FloatArray:
    """Ordinary vectors (acceleration, field), rows of ``vectors``, into the body frame."""
    return vectors @ matrix.T


def rates_to_body(rates: FloatArray, matrix: FloatArray, sign: float | None = None
                  ) -> FloatArray:
    """Angular rates (axial vectors) into the body frame: ``det(M) · M · ω``; ``sign`` is
    :func:`rate_sign` of ``matrix`` when the caller keeps it (a tracker, chunk after chunk)."""
    return (rate_sign(matrix) if sign is None else sign) * (rates @ matrix.T)


def rate_sign(matrix: FloatArray) -> float:
    """The sign of ``det(M)``: an axial vector turns with a reflection."""
    return float(np.sign(np.linalg.det(matrix)))
