"""Compass: static hard/soft-iron calibration (section 2.2.4) and heading (eq. 2.3).

The calibration is stored as a hard-iron offset ``b`` and a soft-iron matrix ``W`` and
applied in the device frame: ``m_cal = W (m − b)``. Caruso's 2-D method (eqs. 2.11-2.16)
is one way to obtain them; a least-squares ellipse of a level turn, and a full ellipsoid of
a device turned through all orientations, are others (:data:`FITS`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import sqrtm

from ..errors import PipelineError
from ..samples import FloatArray
from ..settings import Compass


@dataclass(frozen=True)
class IronCalibration:
    """``m_cal = soft_iron @ (m − hard_iron)``; ``method`` says how it was fitted."""

    hard_iron_uT: tuple[float, float, float]
    soft_iron: tuple[tuple[float, float, float], tuple[float, float, float],
                     tuple[float, float, float]]
    method: str
    field_uT: float

    def apply(self, mag: FloatArray) -> FloatArray:
        """The calibrated field of the samples ``mag`` (rows)."""
        calibrated: FloatArray = (mag - np.array(self.hard_iron_uT)) @ np.array(self.soft_iron).T
        return calibrated

    def as_settings(self) -> dict[str, object]:
        """The ``compass`` part of a settings tree holding this calibration."""
        return {"hard_iron_uT": list(self.hard_iron_uT),
                "soft_iron": [list(row) for row in self.soft_iron]}


def is_identity(compass: Compass) -> bool:
    """Whether the stored calibration leaves the field as it is (no offset, unit matrix)."""
    offset = np.asarray(compass.hard_iron_uT, dtype=float)
    matrix = np.asarray(compass.soft_iron, dtype=float)
    return not offset.any() and np.array_equal(matrix, np.eye(3))


def calibrate(mag: FloatArray, compass: Compass) -> FloatArray:
    """Apply the stored calibration to device-frame field rows (eqs. 2.15-2.16 in 3-D)."""
    if is_identity(compass):
        return mag
    offset = np.asarray(compass.hard_iron_uT, dtype=float)
    matrix = np.asarray(compass.soft_iron, dtype=float)
    calibrated: FloatArray = (mag - offset) @ matrix.T
    return calibrated


def heading(levelled: FloatArray) -> FloatArray:
    """Magnetic heading of the body's forward axis, clockwise from north, in [0, 2π) (eq. 2.3).

    With the levelled field ``(m_f, m_r)`` along forward and right, north lies at
    ``m_f = B cos ψ`` and ``m_r = −B sin ψ``; the thesis writes eq. 2.3 as
    ``arctan(m_y / m_x)`` for its sensor's sign of y.
    """
    heading: FloatArray = np.mod(np.arctan2(-levelled[:, 1], levelled[:, 0]), 2.0 * np.pi)
    return heading


def fit_caruso(mag: FloatArray) -> IronCalibration:
    """Caruso's scale factors and offsets from a turn through 360° (eqs. 2.11-2.14)."""
    _require_turn(mag)
    x_max, x_min = float(mag[:, 0].max()), float(mag[:, 0].min())
    y_max, y_min = float(mag[:, 1].max()), float(mag[:, 1].min())
    x_sf = max(1.0, (y_max - y_min) / (x_max - x_min))  # eq. 2.11
    y_sf = max(1.0, (x_max - x_min) / (y_max - y_min))  # eq. 2.12
    x_off = ((x_max - x_min) / 2.0 - x_max) * x_sf  # eq. 2.13
    y_off = ((y_max - y_min) / 2.0 - y_max) * y_sf  # eq. 2.14
    # X_cal = X_sf m_x + X_off (eq. 2.15) = X_sf (m_x − b_x) with b_x = −X_off / X_sf
    hard = (-x_off / x_sf, -y_off / y_sf, 0.0)
    soft = ((x_sf, 0.0, 0.0), (0.0, y_sf, 0.0), (0.0, 0.0, 1.0))
    radius = float(np.median(np.hypot(x_sf * mag[:, 0] + x_off, y_sf * mag[:, 1] + y_off)))
    return _checked(mag, IronCalibration(hard, soft, "caruso", radius))


def fit_ellipsoid(mag: FloatArray) -> IronCalibration:
    """Least-squares ellipsoid ``(m − b)ᵀ M (m − b) = 1``; ``W = B·√M`` maps it to a sphere.

    The samples are centred and scaled before the algebraic fit (a raw phone magnetometer
    can sit hundreds of µT from zero), and the result is mapped back.
    """
    _require_turn(mag)
    mean = mag.mean(axis=0)
    scale = float(np.abs(mag - mean).max()) or 1.0
    x, y, z = ((mag - mean) / scale).T
    design = np.column_stack((x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z,
                              2 * x, 2 * y, 2 * z))
    coef, *_ = np.linalg.lstsq(design, np.ones(len(mag)), rcond=None)
    quad = np.array([[coef[0], coef[3], coef[4]], [coef[3], coef[1], coef[5]],
                     [coef[4], coef[5], coef[2]]])
    if np.any(np.linalg.eigvalsh(quad) <= 0):
        raise PipelineError("the magnetometer samples do not lie on an ellipsoid; turn the "
                            "device through all orientations for a full calibration")
    center_scaled = -np.linalg.solve(quad, coef[6:9])
    shape = quad / (1.0 + center_scaled @ quad @ center_scaled) / scale**2
    field = float(np.linalg.det(shape) ** (-1.0 / 6.0))
    soft = np.real(sqrtm(shape)) * field
    return _checked(mag, IronCalibration(_vec(mean + scale * center_scaled), _mat(soft),
                                         "ellipsoid", field))


def fit_ellipse(mag: FloatArray) -> IronCalibration:
    """Least-squares ellipse of a level turn in the device's x-y plane, the 2-D case of
    :func:`fit_ellipsoid`: the conic ``A x² + 2B xy + C y² + 2D x + 2E y = 1`` through the
    horizontal samples, mapped onto a circle by ``W = r·√M``; z is left as it is.

    Unlike Caruso's extremes (eqs. 2.11-2.14) it uses every sample, and a soft iron whose
    axes are not the device's (an ellipse turned in the plane) is undone too.
    """
    _require_turn(mag)
    mean = mag[:, :2].mean(axis=0)
    scale = float(np.abs(mag[:, :2] - mean).max()) or 1.0
    u, v = ((mag[:, :2] - mean) / scale).T
    design = np.column_stack((u * u, 2 * u * v, v * v, 2 * u, 2 * v))
    coef, *_ = np.linalg.lstsq(design, np.ones(len(mag)), rcond=None)
    quad = np.array([[coef[0], coef[1]], [coef[1], coef[2]]])
    if np.any(np.linalg.eigvalsh(quad) <= 0):
        raise PipelineError("the samples do not lie on an ellipse; turn the device through a "
                            "full circle, held level")
    center_scaled = -np.linalg.solve(quad, coef[3:5])
    shape = quad / (1.0 + center_scaled @ quad @ center_scaled) / scale**2
    radius = float(np.linalg.det(shape) ** -0.25)
    soft = np.eye(3)
    soft[:2, :2] = np.real(sqrtm(shape)) * radius
    hard = mean + scale * center_scaled
    return _checked(mag, IronCalibration((float(hard[0]), float(hard[1]), 0.0), _mat(soft),
                                         "ellipse", radius))


#: The fits by name (``pdr calibrate --method``, the server's compass fit).
FITS = {"caruso": fit_caruso, "ellipse": fit_ellipse, "ellipsoid": fit_ellipsoid}

#: A calibration turn must sweep this much of the circle, seen in the calibrated field.
MIN_TURN_DEG = 270.0
#: The calibrated field must come out in this range (µT): the Earth's is 22-67 µT. A level
#: turn (Caruso's, the ellipse) sees only its horizontal part, down to a few µT near the
#: magnetic poles.
FIELD_RANGE_UT = {"ellipsoid": (15.0, 150.0), "ellipse": (3.0, 150.0),
                  "caruso": (3.0, 150.0)}


def _checked(mag: FloatArray, fit: IronCalibration) -> IronCalibration:
    """``fit``, if the samples went round the circle and the field it gives is the Earth's
    (a straight walk fits an ellipse of a few µT that would wreck every heading)."""
    low, high = FIELD_RANGE_UT[fit.method]
    if not low <= fit.field_uT <= high:
        part = "field" if fit.method == "ellipsoid" else "horizontal field"
        raise PipelineError(f"the fitted {part} is {fit.field_uT:.1f} µT, not the Earth's "
                            f"({low:g}-{high:g} µT): the device did not turn through a full "
                            "circle, or sat next to iron")
    calibrated = fit.apply(mag)
    bins = np.floor((np.degrees(np.arctan2(calibrated[:, 1], calibrated[:, 0])) + 180.0)
                    / 10.0).astype(int) % 36
    swept = 10.0 * len(np.unique(bins))
    if swept < MIN_TURN_DEG:
        raise PipelineError(f"the samples cover {swept:.0f}° of the circle, less than "
                            f"{MIN_TURN_DEG:.0f}°: turn the device through a full circle")
    return fit


#: An ellipsoid fit is not to be trusted when the calibrated field's magnitude varies by
#: more than this (relative standard deviation): a turn in one place varies by 1-2 %; a
#: walk through a building, whose steel changes the field, by 9-11 % (the demo walks).
MAX_FIELD_SPREAD = 0.05
#: ... or when the calibrated field's directions span less than this in their narrowest
#: direction (the smallest eigenvalue of their covariance; a uniform sphere gives 1/3,
#: the demo's turn level, on its side and on its end 0.032, a walk 0.007-0.009, a level
#: turn about 0): the fit then guesses the axis the device never turned about.
MIN_DIRECTION_SPREAD = 0.01


def fit_warnings(mag: FloatArray, fit: IronCalibration) -> list[str]:
    """Why a fit that passed :func:`_checked` may still be wrong (empty: none). Only the
    ellipsoid's: Caruso's level turn sees the horizontal part of the field, which any tilt
    of the hand changes by far more than the iron does."""
    if fit.method != "ellipsoid":
        return []
    calibrated = fit.apply(mag)
    norms = np.linalg.norm(calibrated, axis=1)
    out = []
    spread = float(np.std(norms) / np.median(norms))
    if spread > MAX_FIELD_SPREAD:
        out.append(f"the calibrated field's magnitude varies by {100 * spread:.1f} % (a turn "
                   f"in one place: 1-2 %): the recording moved through changing fields (a "
                   "walk?) or turned near iron; the fit is not reliable")
    directions = calibrated / np.where(norms > 0, norms, 1.0)[:, None]
    narrowest = float(np.linalg.eigvalsh(np.cov(directions.T))[0])
    if narrowest < MIN_DIRECTION_SPREAD:
        out.append("the device was not turned through enough orientations for an ellipsoid "
                   "(level only?): turn it on its side and on its end too, or fit the level "
                   "turn with ellipse or caruso")
    return out


def _require_turn(mag: FloatArray) -> None:
    if len(mag) < 10:
        raise PipelineError("a compass calibration needs at least 10 magnetometer samples")
    spans = mag[:, :2].max(axis=0) - mag[:, :2].min(axis=0)
    if np.any(spans < 1e-6):
        raise PipelineError("the magnetometer did not turn during the calibration recording")


def _vec(v: FloatArray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _mat(m: FloatArray) -> tuple[tuple[float, float, float], tuple[float, float, float],
                                 tuple[float, float, float]]:
    return (_vec(m[0]), _vec(m[1]), _vec(m[2]))
