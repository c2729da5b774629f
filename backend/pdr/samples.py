"""Recordings in SI units on one time base: the currency between readers and the pipeline.

Every reader returns a :class:`Recording`: time stamps in seconds of the recording's own
clock (not shifted to zero), accelerometer in m/s², gyroscope in rad/s, magnetometer in µT,
each an ``(N, 3)`` array in the *device* frame, or ``None`` when the sensor is absent.
Sensors sampled at other rates are interpolated onto the accelerometer's time stamps by
the reader (:func:`resample_onto`). ``meta`` records where the data came from and every
assumption the reader made.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import FormatError

FloatArray = NDArray[np.float64]

#: Standard gravity (m/s²), used by readers that convert from g.
STANDARD_GRAVITY = 9.80665


@dataclass(frozen=True)
class Recording:
    """One walk: time-aligned sensor samples plus what is known about them."""

    t: FloatArray
    acc: FloatArray
    gyro: FloatArray | None = None
    mag: FloatArray | None = None
    format: str = "unknown"
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.t)
        if self.t.ndim != 1:
            raise FormatError("time stamps must be one-dimensional")
        for name in ("acc", "gyro", "mag"):
            arr = getattr(self, name)
            if arr is not None and arr.shape != (n, 3):
                raise FormatError(f"{name} has shape {arr.shape}, expected ({n}, 3)")

    @property
    def sensors(self) -> list[str]:
        """Names of the sensors present, in a fixed order."""
        names = ["accelerometer"]
        if self.gyro is not None:
            names.append("gyroscope")
        if self.mag is not None:
            names.append("magnetometer")
        return names

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0

    @cached_property
    def sample_rate_hz(self) -> float:
        """Median sample rate; robust to the jitter of phone time stamps, and to 9
        significant digits (the same rate whatever the clock's origin). Computed once (a
        replay asks at every settings change)."""
        if len(self.t) < 2:
            return 0.0
        return float(f"{1.0 / np.median(np.diff(self.t)):.9g}")

    def __len__(self) -> int:
        return len(self.t)

    def slice(self, start: int, stop: int) -> Recording:
        """Samples ``start:stop`` as a recording of their own (same metadata)."""
        return Recording(
            t=self.t[start:stop], acc=self.acc[start:stop],
            gyro=None if self.gyro is None else self.gyro[start:stop],
            mag=None if self.mag is None else self.mag[start:stop],
            format=self.format, source=self.source, meta=self.meta, notes=self.notes)


def resample_onto(t_target: FloatArray, t_src: FloatArray, values: FloatArray) -> FloatArray:
    """Linearly interpolate ``values`` (N, 3) sampled at ``t_src`` onto ``t_target``.

    Outside the source's time span the nearest value is held, as Android and the iNEMO
    hold a slow sensor's last reading between updates.
    """
    if len(t_src) == 0:
        raise FormatError("a sensor stream has no samples")
    out = np.empty((len(t_target), values.shape[1]))
    for axis in range(values.shape[1]):
        out[:, axis] = np.interp(t_target, t_src, values[:, axis])
    return out
