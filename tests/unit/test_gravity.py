"""Gravity estimates: the gyro-aided one (tilt mode 'gyro') against a sample-by-sample
reference, across chunkings, and against the plain low-pass on a swinging device."""

from itertools import pairwise

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pdr.errors import PipelineError
from pdr.pipeline.filters import smoothing_factor
from pdr.pipeline.gravity import (
    MAX_GAP_S,
    GravityEstimate,
    GyroAidedGravity,
    complementary_recurrence,
    unit_up,
)
from pdr.settings import Tilt

RATE = 100.0


def intervals(t: np.ndarray) -> np.ndarray:
    """Each sample's interval since the one before (0 for the first), as the tracker gives."""
    return np.diff(t, prepend=t[0])


def test_gyro_aided_gravity_is_the_complementary_recurrence():
    """g_k = (1 − α) ΔR_kᵀ g_{k−1} + α a_k, sample by sample, for any chunking."""
    rng = np.random.default_rng(1)
    n, tau = 3000, 1.5
    t = np.arange(n) / RATE
    rates = rng.normal(0.0, 1.0, (n, 3))
    acc = rng.normal(0.0, 1.0, (n, 3)) + np.array([0.0, 0.0, 9.81])
    dt = intervals(t)
    whole = GyroAidedGravity(tau, 0.0, RATE)(dt, acc, rates)
    alpha = 1.0 - np.exp(-1.0 / (tau * RATE))
    expected = np.empty_like(acc)
    expected[0] = acc[0]
    for k in range(1, n):
        turn = Rotation.from_rotvec(rates[k] / RATE).as_matrix()
        expected[k] = (1.0 - alpha) * turn.T @ expected[k - 1] + alpha * acc[k]
    assert np.abs(whole - expected).max() < 1e-9
    streamed = GyroAidedGravity(tau, 0.0, RATE)
    cuts = [0, 1, 2, 40, 41, 1000, 2999, n]
    parts = [streamed(dt[a:b], acc[a:b], rates[a:b]) for a, b in pairwise(cuts)]
    assert np.array_equal(np.vstack(parts), whole)  # one loop: the same additions


@pytest.mark.parametrize("bias_tau", [0.0, 5.0])
def test_the_compiled_loop_is_the_python_source(bias_tau):
    rng = np.random.default_rng(2)
    acc, rates = rng.normal(size=(500, 3)), rng.normal(size=(500, 3))
    dt = np.full(500, 0.01)
    dt[::7] = 0.0  # repeated time stamps: no rotation, the tiny-angle branch
    dt[300] = 1.0  # a gap
    dt[0] = 0.0  # the first sample has no interval before it
    tau = 1.0
    plain = np.empty((500, 3))
    gain = 0.0 if bias_tau == 0 else 1.0 / bias_tau**2
    complementary_recurrence(np.concatenate((acc[0], np.zeros(3))), acc, rates, dt,
                             smoothing_factor(tau, RATE), gain, MAX_GAP_S, plain)
    compiled = GyroAidedGravity(tau, bias_tau, RATE)(dt, acc, rates)
    assert np.allclose(compiled, plain, rtol=0.0, atol=1e-12)
    assert np.array_equal(plain[300], acc[300])  # restarted from the accelerometer


def test_after_a_gap_the_estimate_starts_again_from_the_accelerometer():
    """A 5 s gap (a board unplugged) on a swinging device: the rate before the gap must
    not be integrated over it."""
    t = np.concatenate((np.arange(0.0, 20.0, 0.01), np.arange(25.0, 40.0, 0.01)))
    angle = np.radians(15.0) * np.sin(2.0 * np.pi * t)
    rate = np.radians(15.0) * 2.0 * np.pi * np.cos(2.0 * np.pi * t)
    rates = np.column_stack((rate, np.zeros_like(t), np.zeros_like(t)))
    true_up = np.column_stack((np.zeros_like(t), np.sin(angle), np.cos(angle)))
    estimate = unit_up(GyroAidedGravity(8.0, 0.0, RATE)(intervals(t), 9.81 * true_up, rates))
    after = t >= 25.0
    error = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", estimate, true_up), -1, 1)))
    assert error[after].max() < 1.0


def test_mismatched_lengths_are_refused_before_the_compiled_loop():
    with pytest.raises(PipelineError, match="differ in length"):
        GyroAidedGravity(8.0, 0.0, RATE)(np.full(5, 0.01), np.ones((5, 3)), np.ones((4, 3)))


def test_gyro_aided_gravity_follows_a_swinging_thigh():
    """A device swinging ±15° at 1 Hz: the low-pass lags by degrees, the gyro-aided
    estimate stays within one (the rate is integrated by rectangles)."""
    t = np.arange(0.0, 30.0, 1.0 / RATE)
    angle = np.radians(15.0) * np.sin(2.0 * np.pi * t)
    rate = np.radians(15.0) * 2.0 * np.pi * np.cos(2.0 * np.pi * t)
    rates = np.column_stack((rate, np.zeros_like(t), np.zeros_like(t)))  # about body x
    # a world-fixed up vector seen from the device rolled by `angle` about x
    true_up = np.column_stack((np.zeros_like(t), np.sin(angle), np.cos(angle)))
    acc = 9.81 * true_up
    late = t > 20.0

    def worst_deg(estimate: np.ndarray) -> float:
        cosine = np.einsum("ij,ij->i", unit_up(estimate), true_up)[late]
        return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))).max())

    aided = GyroAidedGravity(8.0, 0.0, RATE)(intervals(t), acc, rates)
    low_pass = GravityEstimate(Tilt(mode="continuous", gravity_tau_s=2.0), RATE)(t, acc)
    assert worst_deg(aided) < 1.0
    assert worst_deg(low_pass) > 10.0


def test_gyro_mode_leaves_the_vertical_signal_and_the_projected_yaw_rate():
    """Mode 'gyro' levels the magnetometer with the gyro-aided estimate; the vertical
    signal and the projected yaw rate (gyro.yaw 'gravity') keep the plain low-pass,
    exactly as mode 'continuous'."""
    from pdr import settings
    from pdr.pipeline.analyze import analyze
    from pdr.synthetic import walk

    recording = walk(duration_s=30.0, rate_hz=100.0, turn_rate_dps=10.0, noise=0.3).recording
    runs = {mode: analyze(recording, settings.with_changes(settings.preset("default"),
                                                           {"tilt": {"mode": mode},
                                                            "gyro": {"yaw": "gravity"}}))
            for mode in ("continuous", "gyro")}
    plain, aided = runs["continuous"].steps, runs["gyro"].steps
    assert [s.t for s in plain] == [s.t for s in aided]
    def turned(steps):  # the gyro's turn since the first step (its start is the compass's)
        return [s.gyro_deg - steps[0].gyro_deg for s in steps]

    assert np.allclose(turned(plain), turned(aided), rtol=0.0, atol=1e-9)
    assert [s.a_max for s in plain] == [s.a_max for s in aided]
    assert any(abs(p.compass_deg - a.compass_deg) > 1e-6 for p, a in zip(plain, aided, strict=True))


def test_the_bias_estimate_learns_a_constant_horizontal_gyro_bias():
    """A still device whose gyro reads 0.5 °/s about x and −0.3 °/s about y: without the
    estimate gravity is pulled off by about b·τ; with it the bias is learnt and the tilt
    error vanishes."""
    t = np.arange(0.0, 300.0, 1.0 / RATE)
    bias = np.radians([0.5, -0.3, 0.0])
    rates = np.tile(bias, (len(t), 1))
    acc = np.tile((0.0, 0.0, 9.81), (len(t), 1))

    def tilt_deg(estimate: np.ndarray) -> float:
        return float(np.degrees(np.arccos(unit_up(estimate)[-1, 2])))

    plain = GyroAidedGravity(8.0, 0.0, RATE)
    assert tilt_deg(plain(intervals(t), acc, rates)) > 3.0
    learning = GyroAidedGravity(8.0, 10.0, RATE)
    assert tilt_deg(learning(intervals(t), acc, rates)) < 0.05
    assert np.allclose(learning.bias[:2], bias[:2], atol=np.radians(0.01))


def test_the_bias_estimate_is_not_leant_by_accelerations_correlated_within_a_stride():
    """Walking shakes the accelerometer vertically and forward in phase (3 and 2 m/s² at
    2 Hz): their mean is gravity, but the mean of a / |a| leans forward by about
    3·2/(2g²) rad ≈ 1.8°. The bias term, fed the accelerometer as measured, still learns
    the true bias and leaves the mean tilt within a tenth of a degree."""
    t = np.arange(0.0, 300.0, 1.0 / RATE)
    wave = np.sin(2.0 * np.pi * 2.0 * t)
    acc = np.column_stack((2.0 * wave, np.zeros_like(t), 9.81 + 3.0 * wave))
    bias = np.radians([0.0, -0.4, 0.0])
    rates = np.tile(bias, (len(t), 1))
    learning = GyroAidedGravity(8.0, 8.0, RATE)
    estimate = unit_up(learning(intervals(t), acc, rates))
    mean_up = unit_up(estimate[t > 200.0].mean(axis=0, keepdims=True))[0]
    assert np.degrees(np.arccos(mean_up[2])) < 0.1  # the normalised form: about 1.8°
    assert learning.bias[1] == pytest.approx(bias[1], abs=np.radians(0.02))

