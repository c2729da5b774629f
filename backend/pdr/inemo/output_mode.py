"""The output mode: which sensors, calibrated or raw, AHRS, rate, sample count (formats §1).

Set output mode is ``20 05 50 S F Nh Nl``; Get output mode returns the same four bytes.

* ``S`` output select bits: 7 AHRS, 6 reserved, 5 raw (1) / calibrated (0), 4 accelerometer,
  3 gyroscope, 2 magnetometer, 1 pressure, 0 temperature. Default ``0x1F``.
* ``F`` = ``00 FQ2 FQ1 FQ0 OT2 OT1 OT0``: FQ the rate code (:data:`RATE_CODES`), OT the
  output type, which must be 0 (USB). AHRS on forces 50 Hz.
* ``Nh Nl`` number of samples, big-endian; 0 = continuous.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from .errors import ProtocolError


class Sensor(enum.IntFlag):
    """Sensor bits of the output select byte ``S`` (formats §1), in data frame order."""

    ACC = 0x10
    GYRO = 0x08
    MAG = 0x04
    PRESSURE = 0x02
    TEMPERATURE = 0x01


ALL_SENSORS = Sensor.ACC | Sensor.GYRO | Sensor.MAG | Sensor.PRESSURE | Sensor.TEMPERATURE
AHRS_BIT = 0x80
RESERVED_BIT = 0x40
RAW_BIT = 0x20

#: FQ code -> rate (Hz). Codes 0-3 documented by UM1017; 4-6 accepted by firmware 2.2.
RATE_CODES: dict[int, int] = {0: 1, 1: 10, 2: 25, 3: 50, 4: 30, 5: 100, 6: 400}
RATES_HZ: tuple[int, ...] = tuple(sorted(RATE_CODES.values()))
_CODE_OF_RATE = {hz: code for code, hz in RATE_CODES.items()}
#: The rate AHRS forces (formats §1).
AHRS_RATE_HZ = 50
#: Output type USB, the only one allowed.
OUTPUT_USB = 0


@dataclass(frozen=True)
class OutputMode:
    """One output mode; the defaults are the board's (``0x1F``, 50 Hz, continuous)."""

    sensors: Sensor = ALL_SENSORS
    raw: bool = False
    ahrs: bool = False
    rate_hz: int = 50
    samples: int = 0  # 0 = continuous

    def __post_init__(self) -> None:
        if self.rate_hz not in _CODE_OF_RATE:
            raise ProtocolError(f"unsupported output rate {self.rate_hz} Hz; the board offers "
                                f"{', '.join(map(str, RATES_HZ))} Hz")
        if not 0 <= self.samples <= 0xFFFF:
            raise ProtocolError(f"number of samples must be 0 (continuous) to 65535, "
                                f"not {self.samples}")
        if self.sensors & ~ALL_SENSORS:
            raise ProtocolError(f"unknown sensor bits {int(self.sensors):#04x}")

    @property
    def effective_rate_hz(self) -> int:
        """The rate the board really uses: AHRS on forces 50 Hz (formats §1)."""
        return AHRS_RATE_HZ if self.ahrs else self.rate_hz

    @property
    def select_byte(self) -> int:
        """``S``."""
        return int(self.sensors) | (AHRS_BIT if self.ahrs else 0) | (RAW_BIT if self.raw else 0)

    def encode(self) -> bytes:
        """The four payload bytes ``S F Nh Nl``."""
        frequency = _CODE_OF_RATE[self.rate_hz] << 3 | OUTPUT_USB
        return bytes((self.select_byte, frequency)) + self.samples.to_bytes(2, "big")

    @classmethod
    def decode(cls, payload: bytes) -> OutputMode:
        """Parse ``S F Nh Nl``; ProtocolError names the offending field."""
        if len(payload) != 4:
            raise ProtocolError(f"an output mode is 4 bytes (S F Nh Nl), not {len(payload)}")
        select, frequency = payload[0], payload[1]
        if select & RESERVED_BIT:
            raise ProtocolError(f"output select byte {select:#04x} sets the reserved bit 6")
        if frequency & 0xC0:
            raise ProtocolError(f"frequency byte {frequency:#04x} sets bits 7-6, which are 0")
        if frequency & 0x07 != OUTPUT_USB:
            raise ProtocolError(f"output type {frequency & 0x07} is not 0 (USB)")
        code = frequency >> 3
        if code not in RATE_CODES:
            raise ProtocolError(f"unknown rate code {code} (known: 0-6)")
        return cls(sensors=Sensor(select & int(ALL_SENSORS)), raw=bool(select & RAW_BIT),
                   ahrs=bool(select & AHRS_BIT), rate_hz=RATE_CODES[code],
                   samples=int.from_bytes(payload[2:4], "big"))

    def describe(self) -> str:
        """A short human summary, e.g. ``acc+gyro+mag+pressure+temperature, calibrated, 50 Hz``."""
        names = [s.name.lower() for s in Sensor if s in self.sensors and s.name]
        parts = ["+".join(names) or "no sensors", "raw" if self.raw else "calibrated"]
        if self.ahrs:
            parts.append("AHRS")
        parts.append(f"{self.effective_rate_hz} Hz")
        if self.samples:
            parts.append(f"{self.samples} samples")
        return ", ".join(parts)
