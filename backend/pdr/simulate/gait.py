"""The gait: how the pelvis and the left thigh move during each step.

Everything is a function of the step phase ``φ`` (``k + fraction`` in step ``k``, see
:mod:`.schedule`) and of the stride angle ``θ = π(φ − φ_L)``, which is 0 at every left
heel strike and so repeats once per stride (two steps):

- **Pelvis acceleration** (walking frame: forward, left, up) is a Fourier series of the
  stride. The vertical one has its fundamental at the step frequency, with the amplitude
  the person's pendulum gives for this step's length and cadence (:mod:`.person`), a
  second and third step harmonic that sharpen the peak after heel strike, and odd stride
  harmonics from the left/right asymmetry (the 0.9 Hz lines of the thesis's figure 3.1).
  Forward: braking after heel strike, propulsion before the next. Sideways: the sway
  towards the stance leg, once per stride.
- **Heel-strike shocks**: a short zero-mean pulse (a Ricker wavelet, ≈13 Hz) after each
  heel strike, per foot, scaled by the step's pace squared.
- **Pelvis rotation**: rotation (yaw) and obliquity (roll) once per stride, tilt (pitch)
  once per step, plus slow postural sway that also acts while standing.
- **Left hip**: flexion (the thigh swings forward and back by about ±13° at a normal
  pace), abduction and rotation, once per stride: what a phone in the left pocket feels.

Amplitudes fade in over the first half step and out over the last, so the walker starts
from and ends in stillness. Each person's harmonic amplitudes and phases carry a small
signature of their own (seeded by the person's name), so two walkers differ as the
thesis's figure 4.11 shows.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from ..samples import STANDARD_GRAVITY, FloatArray
from .noise import smooth_process
from .person import Person
from .schedule import StepPlan

#: Vertical harmonics: (stride harmonic n, relative amplitude, phase of the peak in steps).
#: n = 2 is the step fundamental.
VERTICAL = ((2, 1.0, 0.08), (4, 0.35, 0.07), (6, 0.12, 0.06), (1, 0.08, 0.10),
            (3, 0.05, 0.18))
#: Forward (braking/propulsion) harmonics, same layout.
FORWARD = ((2, 0.5, 0.55), (4, 0.2, 0.30), (1, 0.05, 0.0))
#: Sideways (sway) harmonics, same layout.
LATERAL = ((1, 0.42, 0.06), (3, 0.12, 0.15), (2, 0.08, 0.2))
#: Width (s) and delay after the heel strike (s) of the shock pulse.
SHOCK_WIDTH_S, SHOCK_DELAY_S = 0.012, 0.015
#: Postural sway of the pelvis (deg, s): present standing and walking.
SWAY_DEG, SWAY_TAU_S = 0.4, 3.0
#: Per-step random variation of the vertical amplitude, beyond that of length and cadence.
AMPLITUDE_CV = 0.04
#: Thigh swing amplitude over the leg angle of a step, asin(L / 2l). 0.6 makes a phone in a
#: front pocket turn as fast as a real one does (tyrex-pocket NoDist front pocket: principal
#: horizontal rate 45 °/s RMS at 1.55 steps/s; the simulator gives 46 °/s at that pace).
HIP_SWING = 0.6


@dataclass(frozen=True)
class Gait:
    """Gait signals on a time grid (SI units, angles in radians)."""

    phase: FloatArray  # step phase φ
    envelope: FloatArray  # pace, 0 while standing
    amplitude: FloatArray  # vertical fundamental amplitude (m/s²)
    acc_walk: FloatArray  # (N, 3) pelvis acceleration, walking frame forward/left/up (m/s²)
    pelvis: FloatArray  # (N, 3) yaw, roll, pitch (rad)
    hip: FloatArray  # (N, 3) left hip flexion, abduction, rotation (rad)
    shock_left: FloatArray  # (N,) heel-strike shocks of the left foot (m/s²)
    shock_right: FloatArray  # (N,) and of the right foot


def _signature(person: Person, count: int) -> FloatArray:
    """A person's own gait signature: ``count`` numbers in [-1, 1], fixed by their name."""
    rng = np.random.default_rng(zlib.crc32(person.name.encode()))
    return rng.uniform(-1.0, 1.0, count)


def _series(terms: tuple[tuple[int, float, float], ...], phase: FloatArray,
            stride: FloatArray, signature: FloatArray) -> FloatArray:
    """Σ a_n cos(n θ − ...) with each term peaking at its phase (in steps)."""
    out = np.zeros_like(phase)
    for i, (n, amplitude, peak) in enumerate(terms):
        a = amplitude * (1.0 + 0.15 * signature[2 * i])
        p = peak + 0.03 * signature[2 * i + 1]
        angle = n * stride - n * math.pi * p if n % 2 else n * math.pi * (phase - p)
        out += a * np.cos(angle)
    return out


def _step_knots(plan: StepPlan, values: FloatArray, t: FloatArray) -> FloatArray:
    """Per-step values joined linearly between step middles, fading to 0 at both ends."""
    middles = 0.5 * (plan.t[:-1] + plan.t[1:])
    knots_t = np.concatenate(([plan.t[0]], middles, [plan.t[-1]]))
    knots_v = np.concatenate(([0.0], values, [0.0]))
    result: FloatArray = np.interp(t, knots_t, knots_v, left=0.0, right=0.0)
    return result


def _shocks(plan: StepPlan, t: FloatArray, left: bool, gain: float) -> FloatArray:
    """Ricker pulses after the heel strikes of one foot."""
    out = np.zeros_like(t)
    dt = float(t[1] - t[0])
    half = int(5 * SHOCK_WIDTH_S / dt) + 1
    for k in np.flatnonzero(plan.left == left):
        centre = float(plan.t[k + 1]) + SHOCK_DELAY_S
        i = int(np.searchsorted(t, centre))
        lo, hi = max(i - half, 0), min(i + half, len(t))
        x = (t[lo:hi] - centre) / SHOCK_WIDTH_S
        out[lo:hi] += gain * plan.pace[k] ** 2 * (1.0 - x * x) * np.exp(-0.5 * x * x)
    return out


def gait_signals(plan: StepPlan, person: Person, t: FloatArray,
                 rng: np.random.Generator) -> Gait:
    """The gait signals of ``plan`` on the time grid ``t``."""
    phase = plan.phase(t)
    first_left = int(np.argmax(plan.left)) + 1 if plan.left.any() else 0
    stride = math.pi * (phase - first_left)
    durations = np.diff(plan.t)
    per_step = np.array([person.vertical_amplitude(length, 1.0 / d)
                         for length, d in zip(plan.lengths, durations, strict=True)])
    per_step *= 1.0 + AMPLITUDE_CV * rng.standard_normal(len(per_step))
    amplitude = _step_knots(plan, per_step, t)
    envelope = _step_knots(plan, plan.pace, t)
    sig = _signature(person, 40)
    acc = np.column_stack([amplitude * _series(terms, phase, stride, sig[o:])
                           for terms, o in ((FORWARD, 0), (LATERAL, 10), (VERTICAL, 20))])
    shock = person.impact_g * STANDARD_GRAVITY
    return Gait(phase=phase, envelope=envelope, amplitude=amplitude, acc_walk=acc,
                pelvis=_pelvis(person, envelope, phase, stride, t, rng),
                hip=_hip(person, envelope, stride, sig[30:]),
                shock_left=_shocks(plan, t, True, shock),
                shock_right=_shocks(plan, t, False, shock))


def _pelvis(person: Person, envelope: FloatArray, phase: FloatArray, stride: FloatArray,
            t: FloatArray, rng: np.random.Generator) -> FloatArray:
    """Pelvis yaw, roll and pitch (rad): gait oscillations plus postural sway."""
    rate = 1.0 / float(t[1] - t[0])
    sway = [smooth_process(rng, len(t), SWAY_TAU_S * rate, math.radians(SWAY_DEG))
            for _ in range(3)]
    yaw = math.radians(person.pelvis_yaw_deg) * envelope * np.cos(stride - 0.3)
    roll = math.radians(person.pelvis_roll_deg) * envelope * np.cos(stride + 1.2)
    pitch = math.radians(person.pelvis_pitch_deg) * envelope * np.cos(
        2.0 * math.pi * (phase - 0.3))
    return np.column_stack((yaw + sway[0], roll + sway[1], pitch + sway[2]))


def _hip(person: Person, envelope: FloatArray, stride: FloatArray,
         signature: FloatArray) -> FloatArray:
    """Left hip flexion, abduction and rotation (rad), zero while standing."""
    swing = np.arcsin(np.clip(person.step_length_m * envelope / (2.0 * person.leg_length_m),
                              0.0, 0.9))
    amplitude = HIP_SWING * swing * (1.0 + 0.1 * signature[0])
    flexion = 0.25 * amplitude + amplitude * (np.cos(stride + 0.35)
                                              + 0.15 * np.cos(2.0 * stride - 0.5))
    abduction = math.radians(3.0) * envelope * np.cos(stride + 2.0 + 0.2 * signature[1])
    rotation = math.radians(5.0) * envelope * np.cos(stride - 1.0 + 0.2 * signature[2])
    return np.column_stack((flexion, abduction, rotation))
