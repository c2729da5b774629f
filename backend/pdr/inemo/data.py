"""The sensor data frame payload for any sensor subset and the AHRS block (formats §1).

A data frame is ``40 LL 52`` + payload, all fields big-endian, disabled sensors left out:

1. u16 sample counter (reset by start/stop; the first frame carries 1);
2. accelerometer x, y, z: s16;  3. gyroscope x, y, z: s16;  4. magnetometer x, y, z: s16;
5. pressure: u16;  6. temperature: s16;
7. only if AHRS is on: roll, pitch, yaw (degrees), q0..q3 as 7 big-endian IEEE floats.

:class:`DataLayout` knows the payload of one output mode: its size, a numpy dtype to decode
many payloads at once, and a struct to encode or decode one :class:`SensorSample`.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from .errors import ProtocolError
from .output_mode import ALL_SENSORS, OutputMode, Sensor

Vector = tuple[int, int, int]

#: Field name, sensor bit, struct code, numpy dtype, count, in payload order (formats §1).
_FIELDS: tuple[tuple[str, Sensor | None, str, str, int], ...] = (
    ("acc", Sensor.ACC, "3h", ">i2", 3),
    ("gyro", Sensor.GYRO, "3h", ">i2", 3),
    ("mag", Sensor.MAG, "3h", ">i2", 3),
    ("pressure", Sensor.PRESSURE, "H", ">u2", 1),
    ("temperature", Sensor.TEMPERATURE, "h", ">i2", 1),
)
AHRS_FIELDS = ("roll", "pitch", "yaw", "q0", "q1", "q2", "q3")
AHRS_SIZE = 4 * len(AHRS_FIELDS)
COUNTER_SIZE = 2
S16 = (-0x8000, 0x7FFF)
U16 = (0, 0xFFFF)


@dataclass(frozen=True)
class Ahrs:
    """The AHRS block: angles in degrees, quaternion ``q0..q3`` (formats §1 item 7)."""

    roll: float
    pitch: float
    yaw: float
    quaternion: tuple[float, float, float, float]


@dataclass(frozen=True)
class SensorSample:
    """One data frame's payload in board units (counts); None for a disabled sensor."""

    counter: int
    acc: Vector | None = None
    gyro: Vector | None = None
    mag: Vector | None = None
    pressure: int | None = None
    temperature: int | None = None
    ahrs: Ahrs | None = None


@dataclass(frozen=True)
class DataLayout:
    """The payload layout of one sensor selection (with or without AHRS)."""

    sensors: Sensor
    ahrs: bool
    size: int
    dtype: np.dtype[np.void]
    codec: struct.Struct
    fields: tuple[str, ...]

    @property
    def frame_size(self) -> int:
        """Whole frame: control, length, id and payload."""
        return self.size + 3

    @property
    def length_byte(self) -> int:
        """The frame's ``length`` byte: payload + 1 (formats §1)."""
        return self.size + 1

    def decode(self, payload: bytes) -> SensorSample:
        """One payload to a :class:`SensorSample`."""
        if len(payload) != self.size:
            raise ProtocolError(f"a data payload for {self.describe()} is {self.size} bytes, "
                                f"not {len(payload)}")
        values = self.codec.unpack(payload)
        out: dict[str, object] = {"counter": values[0]}
        i = 1
        for name, _bit, _code, _dt, count in self._present():
            out[name] = values[i] if count == 1 else tuple(values[i:i + count])
            i += count
        if self.ahrs:
            a = values[i:i + 7]
            out["ahrs"] = Ahrs(a[0], a[1], a[2], (a[3], a[4], a[5], a[6]))
        return SensorSample(**out)  # type: ignore[arg-type]

    def decode_many(self, payloads: bytes) -> NDArray[np.void]:
        """Concatenated payloads to a structured array (fields :attr:`fields`)."""
        if len(payloads) % self.size:
            raise ProtocolError(f"{len(payloads)} bytes are not a whole number of "
                                f"{self.size}-byte payloads")
        return np.frombuffer(payloads, dtype=self.dtype)

    def encode(self, sample: SensorSample) -> bytes:
        """One :class:`SensorSample` to payload bytes; ProtocolError when a field is missing
        or out of its integer range."""
        values: list[float] = [_checked("counter", sample.counter, U16)]
        for name, _bit, code, _dt, count in self._present():
            value = getattr(sample, name)
            if value is None:
                raise ProtocolError(f"the output mode sends {name}, but the sample has none")
            limits = U16 if code == "H" else S16
            items = (value,) if count == 1 else tuple(value)
            if len(items) != count:
                raise ProtocolError(f"{name} needs {count} values, not {len(items)}")
            values.extend(_checked(name, v, limits) for v in items)
        if self.ahrs:
            if sample.ahrs is None:
                raise ProtocolError("the output mode sends AHRS, but the sample has none")
            a = sample.ahrs
            values.extend((a.roll, a.pitch, a.yaw, *a.quaternion))
        return self.codec.pack(*values)

    def describe(self) -> str:
        names = [name for name, *_ in self._present()] + (["ahrs"] if self.ahrs else [])
        return "+".join(names) or "counter only"

    def _present(self) -> list[tuple[str, Sensor | None, str, str, int]]:
        return [f for f in _FIELDS if f[1] is not None and f[1] in self.sensors]


@lru_cache(maxsize=256)
def layout(sensors: Sensor = ALL_SENSORS, ahrs: bool = False) -> DataLayout:
    """The payload layout for a sensor selection (cached: there are 64 of them)."""
    codes, dtypes, names = [">H"], [("counter", ">u2")], ["counter"]
    for name, bit, code, dt, count in _FIELDS:
        if bit is not None and bit in sensors:
            codes.append(code)
            dtypes.append((name, dt, (count,)) if count > 1 else (name, dt))  # type: ignore[arg-type]
            names.append(name)
    if ahrs:
        codes.append("7f")
        dtypes.append(("ahrs", ">f4", (7,)))  # type: ignore[arg-type]
        names.append("ahrs")
    codec = struct.Struct("".join(codes))
    dtype = np.dtype(dtypes)
    assert dtype.itemsize == codec.size
    return DataLayout(sensors, ahrs, codec.size, dtype, codec, tuple(names))


def layout_of(mode: OutputMode) -> DataLayout:
    """The payload layout an output mode produces."""
    return layout(mode.sensors, mode.ahrs)


def payload_sizes() -> frozenset[int]:
    """Every possible data payload size (for resynchronising without a known mode)."""
    sizes = set()
    for bits in range(32):
        for ahrs in (False, True):
            sizes.add(layout(Sensor(bits), ahrs).size)
    return frozenset(sizes)


def _checked(name: str, value: object, limits: tuple[int, int]) -> int:
    if not isinstance(value, int | np.integer) or isinstance(value, bool):
        raise ProtocolError(f"{name} must be an integer, not {value!r}")
    if not limits[0] <= int(value) <= limits[1]:
        raise ProtocolError(f"{name} value {int(value)} is outside {limits[0]}..{limits[1]}")
    return int(value)
