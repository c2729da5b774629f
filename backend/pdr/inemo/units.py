"""The one place where iNEMO values become SI units, and back (formats §1, "Units").

Calibrated mode (formats §1): acceleration in mg, angular rate in integer degrees per second
(the driver has already negated axis y), magnetic field in mGauss, pressure in 0.1 mbar,
temperature in 0.1 °C. SI units (as :class:`~pdr.samples.Recording` wants them): m/s²,
rad/s, µT (1 mGauss = 0.1 µT), Pa (0.1 mbar = 10 Pa), °C.

Raw mode (formats §1: "unscaled register or ADC values") uses the sensitivities the document
gives for calibration (gyro roll/pitch 4.13 LSB/dps, yaw 4.62 LSB/dps; magnetometer x, y
1055 LSB/Gauss, z 950 LSB/Gauss) with zero offsets. Two figures are *assumptions*, listed in
:data:`RAW_ASSUMPTIONS`: the accelerometer at 1 mg/LSB (the ±2 g range of §1) and the axis
y of the gyro negated as in calibrated mode. Raw pressure and temperature have no documented
scale and are not converted (:data:`RAW_SCALES` has no entry for them).

Every conversion is ``si = value × factor`` (per axis) in float64, so that a value read
back from a text log and one decoded from a frame give bit-identical SI values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from ..samples import STANDARD_GRAVITY, FloatArray

#: 1 mg in m/s².
MG = STANDARD_GRAVITY / 1000.0
#: 1 degree in radians.
DEGREE = math.pi / 180.0
#: 1 mGauss in µT (1 Gauss = 100 µT).
MGAUSS = 0.1
#: 0.1 mbar in Pa (1 mbar = 100 Pa).
DECI_MBAR = 10.0
#: 0.1 °C in °C.
DECI_CELSIUS = 0.1
#: 1 ms in s (the GUI log's time column, formats §2).
MILLISECOND = 1e-3

#: Sensitivities of formats §1 used for raw mode.
GYRO_ROLL_PITCH_LSB_PER_DPS = 4.13
GYRO_YAW_LSB_PER_DPS = 4.62
MAG_XY_LSB_PER_GAUSS = 1055.0
MAG_Z_LSB_PER_GAUSS = 950.0

RAW_ASSUMPTIONS = (
    "raw accelerometer taken as 1 mg/LSB (±2 g range; formats §1 gives no raw scale)",
    "raw gyro axis y taken as negated by the driver as in calibrated mode",
    "raw offsets taken as 0 (formats §1: offsets default to 0)",
    "raw pressure and temperature have no documented scale and are not converted",
)


@dataclass(frozen=True)
class Scale:
    """How one quantity's board values map to SI: ``si = value × factors`` (per axis)."""

    quantity: str
    unit: str  # the board's (or file's) unit, for messages and headers
    si_unit: str
    factors: tuple[float, ...]

    @cached_property
    def si_factors(self) -> float | FloatArray:
        """What :meth:`to_si` multiplies by: the factor, or an array of them per axis."""
        return np.asarray(self.factors) if len(self.factors) > 1 else self.factors[0]

    def to_si(self, values: ArrayLike) -> FloatArray:
        """Board values (N, axes) or (N,) to SI, in float64."""
        arr = np.asarray(values, dtype=np.float64)
        return arr * self.si_factors

    def from_si(self, values: ArrayLike) -> FloatArray:
        """SI values back to board units (floats; round them for the wire)."""
        arr = np.asarray(values, dtype=np.float64)
        factors = np.asarray(self.factors) if len(self.factors) > 1 else self.factors[0]
        return arr / factors


ACC_MG = Scale("acceleration", "mg", "m/s²", (MG, MG, MG))
GYRO_DPS = Scale("angular rate", "dps", "rad/s", (DEGREE, DEGREE, DEGREE))
MAG_MGAUSS = Scale("magnetic field", "mGauss", "µT", (MGAUSS, MGAUSS, MGAUSS))
PRESSURE_DECI_MBAR = Scale("pressure", "0.1 mbar", "Pa", (DECI_MBAR,))
TEMPERATURE_DECI_C = Scale("temperature", "0.1 °C", "°C", (DECI_CELSIUS,))

#: Calibrated mode (formats §1), by sensor name.
CALIBRATED_SCALES: dict[str, Scale] = {
    "acc": ACC_MG, "gyro": GYRO_DPS, "mag": MAG_MGAUSS,
    "pressure": PRESSURE_DECI_MBAR, "temperature": TEMPERATURE_DECI_C,
}

_RP = DEGREE / GYRO_ROLL_PITCH_LSB_PER_DPS
_XY = MGAUSS * 1000.0 / MAG_XY_LSB_PER_GAUSS
_Z = MGAUSS * 1000.0 / MAG_Z_LSB_PER_GAUSS

#: Raw mode (formats §1 sensitivities; see :data:`RAW_ASSUMPTIONS`), by sensor name.
RAW_SCALES: dict[str, Scale] = {
    "acc": Scale("acceleration", "LSB (1 mg)", "m/s²", (MG, MG, MG)),
    "gyro": Scale("angular rate", "LSB", "rad/s", (_RP, _RP, DEGREE / GYRO_YAW_LSB_PER_DPS)),
    "mag": Scale("magnetic field", "LSB", "µT", (_XY, _XY, _Z)),
}


def scales(raw: bool) -> dict[str, Scale]:
    """The scales of one output mode (formats §1: bit 5 of the output select byte)."""
    return RAW_SCALES if raw else CALIBRATED_SCALES


#: Units a text log may declare (formats §2: "units must be explicit"): unit -> SI factor.
#: Keys are normalised by :func:`unit_key` (lower case; spaces, "°" and "/" removed).
ACC_UNITS: dict[str, float] = {"mg": MG, "g": STANDARD_GRAVITY, "ms2": 1.0, "ms^2": 1.0}
GYRO_UNITS: dict[str, float] = {"dps": DEGREE, "degs": DEGREE, "mdps": DEGREE / 1000.0,
                                "rads": 1.0}
MAG_UNITS: dict[str, float] = {"mgauss": MGAUSS, "mga": MGAUSS, "mg": MGAUSS,
                               "gauss": 1000.0 * MGAUSS, "ga": 1000.0 * MGAUSS, "ut": 1.0,
                               "µt": 1.0, "nt": 1e-3}
PRESSURE_UNITS: dict[str, float] = {"0.1mbar": DECI_MBAR, "mbar": 100.0, "hpa": 100.0,
                                    "pa": 1.0, "kpa": 1000.0}
TEMPERATURE_UNITS: dict[str, float] = {"0.1c": DECI_CELSIUS, "c": 1.0}
TIME_UNITS: dict[str, float] = {"ms": MILLISECOND, "s": 1.0, "us": 1e-6, "µs": 1e-6}
_UNIT_ALIASES = {"0.1degc": "0.1c", "degc": "c", "celsius": "c"}


def unit_key(text: str) -> str:
    """A unit as written in a header, normalised for the tables above (``"m/s²"`` -> ``"ms2"``,
    ``"°/s"`` -> ``"dps"``: without its "°" it would be the time unit "s")."""
    key = text.strip().lower().replace(" ", "").replace("²", "2").replace("°/s", "dps")
    key = key.replace("°", "").replace("/", "")
    return _UNIT_ALIASES.get(key, key)
