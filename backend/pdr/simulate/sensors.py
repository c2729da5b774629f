"""The iNEMO V2 board as a measuring instrument: rates, ranges, noise, errors and LSBs.

What the board sends in its default mode (``../shared/reference/inemo-formats.md``):
calibrated values at 50 Hz, acceleration in whole mg (LSM303DLH, ±2 g), angular rate in
whole degrees per second (LPR430AL pitch/roll 4.13 LSB/dps, LY330ALH yaw 4.62 LSB/dps on
a 12-bit ADC, ±300 dps), magnetic field in whole mGauss (LSM303DLH, raw × 1000/1055 for
x, y and × 1000/950 for z), with the magnetometer updated at 30 Hz and held between
updates. The board sends no time stamps; the host stamps each frame on arrival, in whole
milliseconds, a little late and not always by the same amount.

Errors modelled, per board (fixed by its serial number) and per recording:

- accelerometer: zero-g offset (σ 20 mg), sensitivity and cross-axis errors (σ 1.5 %,
  0.5 %), white noise 4 mg, digital low-pass before sampling, clipping at ±2 g;
- gyroscopes: residual bias after the GUI's zero-rate calibration at power-on (σ 0.3
  dps), bias drift as the board warms (Gauss-Markov, σ 0.2 dps, τ 200 s), sensitivity
  errors (σ 2 %), white noise 0.15 dps, analogue low-pass, clipping at ±300 dps, two roundings (ADC
  counts, then whole dps);
- magnetometer: hard iron (the board's own parts; a few µT), soft iron (a matrix near
  the identity), white noise 0.3 µT, two roundings (counts, then whole mGauss);
- clocks: the board's crystal off by tens of ppm; host stamps 1-3 ms late.

The host's and the board's clocks are what a real log has; the simulator's own clock
(``Motion.t``) is the truth's, and the recording's time stamps are within a few ms of it.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfiltfilt
from scipy.spatial.transform import Slerp

from ..samples import STANDARD_GRAVITY, FloatArray, resample_onto
from .kinematics import Motion
from .noise import ou_process

OUTPUT_HZ, MAG_HZ = 50.0, 30.0
ACC_RANGE_MG = (-2048, 2047)
GYRO_RANGE_DPS = 300.0
GYRO_LSB_PER_DPS = (4.13, 4.13, 4.62)
MAG_LSB_PER_GAUSS = (1055.0, 1055.0, 950.0)
ACC_CUTOFF_HZ, GYRO_CUTOFF_HZ = 20.0, 40.0
ACC_NOISE_MG, GYRO_NOISE_DPS, MAG_NOISE_UT = 4.0, 0.15, 0.3
GYRO_BIAS_DPS, GYRO_DRIFT_DPS, GYRO_DRIFT_TAU_S = 0.3, 0.2, 200.0
#: The serial number of the board every demo recording was made with.
DEMO_BOARD = "iNEMO-V2-0001"


@dataclass(frozen=True)
class Board:
    """One board's fixed errors (device frame)."""

    serial: str
    acc_offset_mg: FloatArray  # (3,)
    acc_gain: FloatArray  # (3, 3) sensitivity and cross-axis
    gyro_gain: FloatArray  # (3, 3)
    hard_iron_uT: FloatArray  # (3,)
    soft_iron: FloatArray  # (3, 3): measured = soft_iron @ true + hard_iron
    clock_ppm: float


def make_board(serial: str = DEMO_BOARD) -> Board:
    """The board with this serial number (its errors are drawn from a seed of it)."""
    rng = np.random.default_rng(zlib.crc32(f"board:{serial}".encode()))
    return Board(
        serial=serial,
        acc_offset_mg=rng.normal(0.0, 20.0, 3),
        acc_gain=np.eye(3) + np.diag(rng.normal(0.0, 0.015, 3)) + _off_diagonal(rng, 0.005),
        gyro_gain=np.eye(3) + np.diag(rng.normal(0.0, 0.02, 3)) + _off_diagonal(rng, 0.005),
        hard_iron_uT=rng.normal(0.0, 4.0, 3) + np.array([3.0, -2.0, 4.0]),
        soft_iron=np.eye(3) + np.diag(rng.normal(0.0, 0.04, 3)) + _symmetric(rng, 0.02),
        clock_ppm=float(rng.normal(0.0, 30.0)))


def _off_diagonal(rng: np.random.Generator, sd: float) -> FloatArray:
    m = rng.normal(0.0, sd, (3, 3))
    np.fill_diagonal(m, 0.0)
    return m


def _symmetric(rng: np.random.Generator, sd: float) -> FloatArray:
    m = _off_diagonal(rng, sd)
    result: FloatArray = 0.5 * (m + m.T)
    return result


@dataclass(frozen=True)
class Samples:
    """What the host logged: time stamps (s) and SI values, as exact iNEMO LSB multiples."""

    t: FloatArray
    acc: FloatArray
    gyro: FloatArray
    mag: FloatArray
    counter: np.ndarray  # the board's 16-bit sample counter (1 for the first frame)
    t_true: FloatArray  # the sampling instants on the simulator's clock (s)


def _low_pass(values: FloatArray, cutoff_hz: float, rate_hz: float) -> FloatArray:
    sos = butter(2, cutoff_hz / (0.5 * rate_hz), output="sos")
    result: FloatArray = sosfiltfilt(sos, values, axis=0)
    return result


def sample_accelerometer(motion: Motion, t: FloatArray, board: Board,
                         rng: np.random.Generator) -> FloatArray:
    """Accelerometer readings at ``t`` (m/s², whole mg, clipped at ±2 g)."""
    rate = 1.0 / float(motion.t[1] - motion.t[0])
    force = _low_pass(motion.specific_force, ACC_CUTOFF_HZ, rate)
    force_mg = resample_onto(t, motion.t, force) * (1000.0 / STANDARD_GRAVITY)
    measured = force_mg @ board.acc_gain.T + board.acc_offset_mg
    measured += rng.normal(0.0, ACC_NOISE_MG, measured.shape)
    counts = np.clip(np.round(measured), *ACC_RANGE_MG)
    result: FloatArray = counts * (STANDARD_GRAVITY / 1000.0) + 0.0  # no negative zeros
    return result


def sample_gyroscope(motion: Motion, t: FloatArray, board: Board,
                     rng: np.random.Generator) -> FloatArray:
    """Gyroscope readings at ``t`` (rad/s, whole dps after the ADC's own rounding)."""
    rate = 1.0 / float(motion.t[1] - motion.t[0])
    dps = np.degrees(resample_onto(t, motion.t, _low_pass(motion.rate, GYRO_CUTOFF_HZ, rate)))
    tau = GYRO_DRIFT_TAU_S * OUTPUT_HZ
    bias = rng.normal(0.0, GYRO_BIAS_DPS, 3) + np.column_stack(
        [ou_process(rng, len(t), tau, GYRO_DRIFT_DPS) for _ in range(3)])
    measured = dps @ board.gyro_gain.T + bias + rng.normal(0.0, GYRO_NOISE_DPS, dps.shape)
    measured = np.clip(measured, -GYRO_RANGE_DPS, GYRO_RANGE_DPS)
    lsb = np.array(GYRO_LSB_PER_DPS)
    whole_dps = np.round(np.round(measured * lsb) / lsb)
    result: FloatArray = np.radians(whole_dps) + 0.0
    return result


def sample_magnetometer(motion: Motion, field_nav: FloatArray, t_mag: FloatArray,
                        t: FloatArray, board: Board, rng: np.random.Generator) -> FloatArray:
    """Magnetometer readings (µT, whole mGauss), updated at ``t_mag`` and held until ``t``.

    ``field_nav`` is the field (µT, map frame) at the device at the times ``t_mag``.
    """
    attitude = Slerp(motion.t, motion.attitude)(np.clip(t_mag, motion.t[0], motion.t[-1]))
    true_device = attitude.inv().apply(field_nav)
    measured = true_device @ board.soft_iron.T + board.hard_iron_uT
    measured += rng.normal(0.0, MAG_NOISE_UT, measured.shape)
    gain = np.array(MAG_LSB_PER_GAUSS) / 1000.0  # counts per mGauss
    m_gauss = np.round(np.round(measured * 10.0 * gain) / gain)
    held = np.clip(np.searchsorted(t_mag, t, side="right") - 1, 0, len(t_mag) - 1)
    result: FloatArray = m_gauss[held] * 0.1 + 0.0
    return result


def board_ticks(duration_s: float, board: Board, rate_hz: float) -> FloatArray:
    """Sampling instants of the board's ``rate_hz`` clock on the simulator's clock (s)."""
    period = 1.0 / (rate_hz * (1.0 + board.clock_ppm * 1e-6))
    return np.arange(0.0, duration_s, period)


def host_stamps(t_true: FloatArray, rng: np.random.Generator) -> FloatArray:
    """Host arrival stamps (s, whole ms): 1-3 ms after sampling, never out of order."""
    ms = np.floor(t_true * 1000.0) + rng.integers(1, 4, len(t_true))
    ms = np.maximum.accumulate(ms)
    stamps: FloatArray = ms / 1000.0
    return stamps


def measure(motion: Motion, field_at: Callable[[FloatArray], FloatArray], board: Board,
            rng: np.random.Generator) -> Samples:
    """Everything the host logs while the board undergoes ``motion``."""
    duration = float(motion.t[-1])
    t = board_ticks(duration, board, OUTPUT_HZ)
    t_mag = board_ticks(duration, board, MAG_HZ)
    field = field_at(resample_onto(t_mag, motion.t, motion.position))
    counter = (np.arange(len(t)) + 1) % 65536
    return Samples(t=host_stamps(t, rng), acc=sample_accelerometer(motion, t, board, rng),
                   gyro=sample_gyroscope(motion, t, board, rng),
                   mag=sample_magnetometer(motion, field, t_mag, t, board, rng),
                   counter=counter, t_true=t)
