"""The simulator against real walks: it must not drift into fantasy.

Simulated walks are compared with the real recordings of ``../shared/datasets`` on the
statistics the pipeline lives on: the dominant gait frequency, its harmonics and the range
of the vertical acceleration (waist: Mobilise-D lower back, straight walks; pockets: Oxford and
Tyrex front pockets), the field magnitude and its disturbances (Tyrex, calibrated
magnetometer, with and without magnets by the path), and how fast a phone in a pocket
turns (Tyrex, gyroscope). The tolerances allow for the people, sites and devices
differing; a simulator producing a sine wave, a still thigh or a field of the wrong size
fails them.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt, welch

from pdr.formats import read_recording
from pdr.samples import Recording
from pdr.simulate import PERSONS, simulate
from pdr.simulate.campus import campus_map

MAP = campus_map()


def vertical(rec: Recording, margin_s: float) -> tuple[np.ndarray, float]:
    """Acceleration along the mean gravity, without ``margin_s`` at both ends."""
    keep = (rec.t - rec.t[0] >= margin_s) & (rec.t[-1] - rec.t >= margin_s)
    acc = rec.acc[keep]
    up = acc.mean(axis=0) / np.linalg.norm(acc.mean(axis=0))
    return acc @ up, rec.sample_rate_hz


def dominant_hz(values: np.ndarray, rate: float) -> float:
    f, power = welch(values - values.mean(), fs=rate, nperseg=min(len(values), int(10 * rate)))
    band = (f > 0.6) & (f < 3.5)
    return float(f[band][np.argmax(power[band])])


def harmonics(values: np.ndarray, rate: float) -> tuple[float, float]:
    """Amplitudes at twice and at half the dominant frequency, relative to it: the step's
    harmonic and the stride's (left/right) component of figure 3.1's spectrum."""
    f, power = welch(values - values.mean(), fs=rate, nperseg=min(len(values), int(10 * rate)))
    f0 = dominant_hz(values, rate)

    def amplitude(centre: float) -> float:
        return float(np.sqrt(power[(f > centre - 0.15) & (f < centre + 0.15)].max()))

    return amplitude(2 * f0) / amplitude(f0), amplitude(f0 / 2) / amplitude(f0)


def swing(values: np.ndarray) -> float:
    return float(np.percentile(values, 99) - np.percentile(values, 1))


def calibrated(sim) -> np.ndarray:
    """The simulated field with the board's true iron removed (as a good calibration does)."""
    device = sim.truth.device
    mag = (sim.recording.mag - np.array(device.hard_iron_uT)) @ np.linalg.inv(
        np.array(device.soft_iron)).T
    return np.linalg.norm(mag, axis=1)


def horizontal_rate(rec: Recording, margin_s: float) -> float:
    """RMS (°/s) of the rotation rate about the main horizontal axis (a thigh's swing)."""
    keep = (rec.t - rec.t[0] >= margin_s) & (rec.t[-1] - rec.t >= margin_s)
    sos = butter(2, 0.3 / (0.5 * rec.sample_rate_hz), output="sos")
    up = sosfiltfilt(sos, rec.acc[keep], axis=0)
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    rate = np.degrees(rec.gyro[keep])
    horizontal = rate - np.sum(rate * up, axis=1, keepdims=True) * up
    return float(np.sqrt(np.linalg.eigvalsh(np.cov(horizontal.T)).max()))


@pytest.fixture(scope="module")
def walks():
    """Steady simulated walks of both walkers at each placement (and a disturbed one)."""
    out = {(who, where): simulate(MAP, "straight-40m", PERSONS[who], where, 21)
           for who in PERSONS for where in ("waist", "front-pocket", "side-pocket")}
    out["disturbed"] = simulate(MAP, "exp3-building-c", PERSONS["woman"], "waist", 21)
    return out


def steady(sim) -> Recording:
    """The simulated recording from the third step to the third-last."""
    steps = sim.truth.steps
    rec = sim.recording
    keep = (rec.t >= steps[2].t_start) & (rec.t <= steps[-3].t_end)
    return replace(rec, t=rec.t[keep], acc=rec.acc[keep], gyro=rec.gyro[keep],
                   mag=rec.mag[keep])


def test_waist_gait_frequency_and_vertical_range_match_the_lower_back_recordings(datasets,
                                                                                walks):
    real = [vertical(read_recording(p), 1.0)
            for p in sorted((datasets / "mobgap-lowerback").glob("*Test5*_lowerback_imu.csv"))]
    freqs = [dominant_hz(v, fs) for v, fs in real]
    ranges = [swing(v) for v, _ in real]
    for who in PERSONS:
        v, fs = vertical(steady(walks[who, "waist"]), 0.0)
        assert min(freqs) - 0.35 <= dominant_hz(v, fs) <= max(freqs) + 0.35, who
        assert 1.7 <= dominant_hz(v, fs) <= 2.1  # thesis 3.1.1: "around 1.8 Hz"
        assert 0.75 * min(ranges) <= swing(v) <= 1.25 * max(ranges), who
    _same_harmonics([harmonics(v, fs) for v, fs in real],
                    [harmonics(*vertical(steady(walks[who, "waist"]), 0.0)) for who in PERSONS])


def _same_harmonics(real: list[tuple[float, float]], simulated: list[tuple[float, float]]):
    for kind in (0, 1):
        low, high = min(r[kind] for r in real), max(r[kind] for r in real)
        for sim in simulated:
            assert 0.5 * low <= sim[kind] <= 1.6 * high, ("step harmonic", "stride")[kind]


def test_pocket_gait_frequency_and_vertical_range_match_the_front_pocket_recordings(datasets,
                                                                                   walks):
    folders = sorted((datasets / "oxford-step-counter" / "data").glob("*FrontPocket*"))
    folders += sorted((datasets / "tyrex-pocket").glob("*_FrontPocket"))
    real = [vertical(read_recording(p), 10.0) for p in folders]
    freqs = [dominant_hz(v, fs) for v, fs in real]
    ranges = [swing(v) for v, _ in real]
    for who in PERSONS:
        for where in ("front-pocket", "side-pocket"):
            v, fs = vertical(steady(walks[who, where]), 0.0)
            assert min(freqs) - 0.35 <= dominant_hz(v, fs) <= max(freqs) + 0.35, (who, where)
            assert 0.75 * min(ranges) <= swing(v) <= 1.25 * max(ranges), (who, where)
    _same_harmonics([harmonics(v, fs) for v, fs in real],
                    [harmonics(*vertical(steady(walks[who, where]), 0.0))
                     for who in PERSONS for where in ("front-pocket", "side-pocket")])


def test_a_pocket_turns_as_fast_as_a_real_one_at_the_same_pace(datasets):
    real_folder = datasets / "tyrex-pocket" / "Guillaume_Nexus5_NoDist_FrontPocket"
    real = read_recording(real_folder)
    v, fs = vertical(real, 10.0)
    # a walker with this recording's cadence at a typical step length for it
    cadence = dominant_hz(v, fs)
    slow = PERSONS["woman"].model_copy(update={"name": "matched", "cadence_hz": cadence,
                                               "step_length_m": 0.55})
    sim = simulate(MAP, "straight-40m", slow, "front-pocket", 22)
    ratio = horizontal_rate(steady(sim), 0.0) / horizontal_rate(real, 10.0)
    assert 0.7 <= ratio <= 1.4


def test_field_magnitude_and_disturbances_match_the_pocket_recordings(datasets, walks):
    def magnitude(name: str) -> np.ndarray:
        rec = read_recording(datasets / "tyrex-pocket" / name)
        return np.linalg.norm(rec.mag, axis=1)

    clean_real = np.concatenate([magnitude("Guillaume_Nexus5_NoDist_FrontPocket"),
                                 magnitude("Jakob_Nexus5_NoDist_BackPocket")])
    disturbed_real = magnitude("Jakob_Nexus5_Dist_BackPocket")
    clean_sim = np.concatenate([calibrated(walks[who, "waist"]) for who in PERSONS])
    assert 0.8 <= np.median(clean_sim) / np.median(clean_real) <= 1.3
    spread_real = np.percentile(clean_real, 95) - np.percentile(clean_real, 5)
    spread_sim = np.percentile(clean_sim, 95) - np.percentile(clean_sim, 5)
    assert 0.1 * spread_real <= spread_sim <= 1.5 * spread_real
    # near steel the magnitude moves by more than the m2 detector's medium level (5 µT), and
    # by no more than real magnets by the path did
    dist_sim = np.abs(calibrated(walks["disturbed"]) - np.median(clean_sim))
    dist_real = np.abs(disturbed_real - np.median(clean_real))
    assert 5.0 <= np.percentile(dist_sim, 99) <= np.percentile(dist_real, 99)
