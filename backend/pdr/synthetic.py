"""A small synthetic walk with known truth, for tests and the benchmark.

Not the walk simulator (that models gait, placement and magnetic disturbances in full);
this makes a device worn flat on the waist ("flu" mounting: x forward, y left, z up) that
walks at a steady cadence along a heading profile, with a vertical acceleration of a
fundamental and its first harmonic, a yaw gyro and Earth's field, plus optional noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .samples import FloatArray, Recording

#: Earth's field used for the synthetic device (µT): horizontal and downward components.
FIELD_HORIZONTAL_UT, FIELD_DOWN_UT = 17.0, 48.0


@dataclass(frozen=True)
class SyntheticWalk:
    recording: Recording
    heading_rad: FloatArray  # true heading per sample, clockwise from north
    step_times: FloatArray  # true start time of each step


def walk(duration_s: float = 60.0, rate_hz: float = 50.0, cadence_hz: float = 1.9,
         amplitude: float = 2.5, turn_rate_dps: float = 0.0, noise: float = 0.0,
         seed: int = 0, field_bump_uT: float = 0.0, bump_s: float = 4.0) -> SyntheticWalk:
    """Steady walk; ``turn_rate_dps`` turns right at a constant rate; ``field_bump_uT`` adds a
    disturbance that pulls the compass sideways for ``bump_s`` seconds mid-walk."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / rate_hz)
    phase = 2 * np.pi * cadence_hz * t
    a_up = 9.80665 + amplitude * np.sin(phase) + 0.3 * amplitude * np.sin(2 * phase + 0.5)
    acc = np.column_stack((0.4 * np.sin(phase / 2), 0.2 * np.cos(phase / 2), a_up))
    heading = np.radians(turn_rate_dps) * t
    gyro = np.column_stack((np.zeros_like(t), np.zeros_like(t),
                            -np.radians(turn_rate_dps) * np.ones_like(t)))
    north = np.column_stack((np.cos(heading), np.sin(heading)))  # forward, left components
    mag = np.column_stack((FIELD_HORIZONTAL_UT * north, -FIELD_DOWN_UT * np.ones_like(t)))
    if field_bump_uT:
        begin = (duration_s - bump_s) / 2
        middle = (t > begin) & (t < begin + bump_s)
        mag[middle, 1] += field_bump_uT * np.sin(np.pi * (t[middle] - begin) / bump_s)
    if noise:
        acc = acc + rng.normal(0.0, noise, acc.shape)
        gyro = gyro + rng.normal(0.0, noise * 0.01, gyro.shape)
        mag = mag + rng.normal(0.0, noise * 0.5, mag.shape)
    # steps start where the fundamental crosses zero upwards
    step_times = np.arange(0.0, duration_s, 1.0 / cadence_hz)
    rec = Recording(t=t, acc=acc, gyro=gyro, mag=mag, format="synthetic", source="synthetic",
                    meta={"mounting": "flu", "placement": "waist"})
    return SyntheticWalk(rec, heading, step_times)
