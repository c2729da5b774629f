"""The gyro's bias measured at rest (``gyro.rest_window_s``): found while still, left alone
while walking or turning slowly, equal for any chunking and to the Python source."""

from itertools import pairwise

import numpy as np
import pytest

from pdr.errors import PipelineError
from pdr.pipeline.rest_bias import RestBias, rest_bias_loop
from pdr.settings import Gyro

RATE = 50.0
BIAS = np.radians([0.3, -0.5, 0.45])
GRAVITY = np.array([0.0, 0.0, 9.81])
ONE_SECOND = Gyro(rest_window_s=1.0)  # a window of 50 samples


def still(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` samples of a board at rest: gravity and the bias, with the board's noise."""
    acc = GRAVITY + rng.normal(0.0, 0.04, (n, 3))
    return acc, BIAS + rng.normal(0.0, np.radians(0.15), (n, 3))


def walking(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` samples of walking: a 2 Hz bounce of 3 m/s² and rates of tens of deg/s."""
    t = np.arange(n) / RATE
    acc = GRAVITY + np.outer(3.0 * np.sin(2 * np.pi * 2.0 * t), [0.0, 0.0, 1.0])
    rates = BIAS + np.radians(30.0) * np.column_stack(
        [np.sin(2 * np.pi * 1.0 * t), np.cos(2 * np.pi * 1.0 * t), rng.normal(0, 0.3, n)])
    return acc, rates


def run(stage: RestBias, acc: np.ndarray, rates: np.ndarray) -> np.ndarray:
    return stage(np.full(len(acc), 1.0 / RATE), acc, rates)[0]


def test_a_still_board_reads_its_bias_and_it_is_taken_off():
    rng = np.random.default_rng(1)
    stage = RestBias(ONE_SECOND, RATE, 0.25)
    acc, rates = still(150, rng)
    out, read = stage(np.full(len(acc), 1.0 / RATE), acc, rates)
    assert np.allclose(stage.bias, BIAS, atol=np.radians(0.05))
    assert not read[:49].any() and read[49:].all()  # read from the first full window on
    # before the first full window the rates pass as they are; from it, less the bias
    assert np.array_equal(out[:49], rates[:49])
    assert np.abs(out[60:].mean(axis=0)).max() < np.radians(0.05)
    # the first window at rest brings all of its samples: the mean of the whole rest
    assert np.allclose(stage.bias, rates.mean(axis=0), atol=1e-12)


def test_walking_and_a_slow_turn_on_the_spot_leave_the_estimate_alone():
    rng = np.random.default_rng(2)
    stage = RestBias(ONE_SECOND, RATE, 0.25)
    run(stage, *walking(500, rng))
    assert np.array_equal(stage.bias, np.zeros(3))
    acc, rates = still(200, rng)
    rates[:, 2] += np.radians(5.0)  # turning at 5 °/s: over rest_max_rate_dps
    run(stage, acc, rates)
    assert np.array_equal(stage.bias, np.zeros(3))


def test_a_later_rest_follows_the_drift_within_the_memory():
    rng = np.random.default_rng(3)
    stage = RestBias(Gyro(rest_window_s=1.0, rest_memory_s=10.0), RATE, 0.25)
    run(stage, *still(1000, rng))
    run(stage, *walking(300, rng))
    acc, rates = still(1000, rng)
    drifted = np.radians([0.1, 0.1, 0.1])
    run(stage, acc, rates + drifted)
    # the 20 s of the second rest outlast the 10 s memory: the estimate is its bias
    assert np.allclose(stage.bias, BIAS + drifted, atol=np.radians(0.05))


def test_a_gap_starts_the_window_again():
    rng = np.random.default_rng(4)
    stage = RestBias(ONE_SECOND, RATE, 0.25)
    acc, rates = still(80, rng)
    dt = np.full(80, 1.0 / RATE)
    dt[40] = 5.0  # 40 samples, a gap, 40 samples: no full window on either side
    stage(dt, acc, rates)
    assert np.array_equal(stage.bias, np.zeros(3))


def test_any_chunking_gives_the_same_rates():
    rng = np.random.default_rng(5)
    parts = [still(120, rng), walking(200, rng), still(90, rng), walking(100, rng)]
    acc = np.vstack([p[0] for p in parts])
    rates = np.vstack([p[1] for p in parts])
    dt = np.full(len(acc), 1.0 / RATE)
    whole, read = RestBias(ONE_SECOND, RATE, 0.25)(dt, acc, rates)
    streamed = RestBias(ONE_SECOND, RATE, 0.25)
    cuts = [0, 1, 2, 49, 50, 51, 130, 300, 301, 455, len(acc)]
    chunks = [streamed(dt[a:b], acc[a:b], rates[a:b]) for a, b in pairwise(cuts)]
    assert np.array_equal(np.vstack([c[0] for c in chunks]), whole)
    assert np.array_equal(np.concatenate([c[1] for c in chunks]), read)


def test_the_compiled_loop_is_the_python_source():
    rng = np.random.default_rng(6)
    parts = [still(120, rng), walking(100, rng), still(70, rng)]
    acc = np.vstack([p[0] for p in parts])
    rates = np.vstack([p[1] for p in parts])
    dt = np.full(len(acc), 1.0 / RATE)
    dt[250] = 2.0
    compiled, read = RestBias(ONE_SECOND, RATE, 0.25)(dt, acc, rates)
    state, ring, plain, plain_read = np.zeros(7), np.zeros((50, 4)), np.empty_like(rates), \
        np.empty(len(rates))
    rest_bias_loop(state, ring, dt, acc, rates, 0.5, np.radians(3.0), 1500.0, 0.25, plain,
                   plain_read)
    assert np.allclose(plain, compiled, atol=1e-15)
    assert np.array_equal(plain_read, read)


def test_mismatched_lengths_are_refused():
    with pytest.raises(PipelineError, match="differ in length"):
        RestBias(ONE_SECOND, RATE, 0.25)(np.zeros(3), np.zeros((2, 3)), np.zeros((3, 3)))
