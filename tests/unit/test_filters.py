import numpy as np

from pdr.pipeline.filters import (
    Integrator,
    first_order_low_pass,
    moving_average,
    moving_average_minus_running_mean,
)


def test_moving_average_eq_3_1_on_a_step():
    x = np.array([0.0, 0.0, 8.0, 8.0, 8.0, 8.0])
    # starts in steady state on the first value (0), then averages the last 4 samples
    assert np.allclose(moving_average(4)(x), [0, 0, 2, 4, 6, 8])


def test_moving_average_of_one_sample_is_identity():
    x = np.array([1.0, -2.0, 3.0])
    assert np.array_equal(moving_average(1)(x), x)


def test_steady_start_has_no_transient():
    x = np.full(10, 9.81)
    assert np.allclose(first_order_low_pass(1.0, 50.0)(x), 9.81)


def test_integrator_starts_from_zero():
    assert np.allclose(Integrator()(np.array([1.0, 2.0, 3.0])), [1, 3, 6])


def test_integrator_makes_the_same_additions_whatever_the_chunks():
    x = np.random.default_rng(2).normal(size=1000)
    chunked = Integrator()
    parts = np.concatenate([chunked(x[a:a + 33]) for a in range(0, 1000, 33)])
    assert np.array_equal(parts, Integrator()(x))


def test_combined_filter_is_the_average_less_its_running_mean():
    x = np.random.default_rng(5).normal(size=400) + 9.81
    averaged = moving_average(8)(x)
    expected = averaged - first_order_low_pass(1.0, 50.0)(averaged)
    assert np.allclose(moving_average_minus_running_mean(8, 1.0, 50.0)(x), expected,
                       rtol=0, atol=1e-9)


def test_chunked_equals_whole_to_rounding():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(500, 3))
    whole = moving_average(8)(x)
    chunked = moving_average(8)
    parts = [chunked(x[a:a + 37]) for a in range(0, 500, 37)]
    assert np.allclose(np.concatenate(parts), whole, rtol=0, atol=1e-12)


def test_empty_chunk():
    assert moving_average(8)(np.empty(0)).shape == (0,)


def test_chunked_filter_gives_lfilter_bits_sample_by_sample():
    """The IIR filters call scipy's compiled loop directly: the same numbers as lfilter."""
    from scipy.signal import lfilter, lfilter_zi

    x = np.random.default_rng(3).normal(size=(50, 3))
    for filt in (first_order_low_pass(0.3, 50.0), moving_average_minus_running_mean(9, 2.0, 50.0)):
        b, a = filt._b, filt._a
        state = np.multiply.outer(lfilter_zi(b, a), x[0])
        expected = []
        for row in x:
            y, state = lfilter(b, a, row[None, :], axis=0, zi=state)
            expected.append(y)
        got = [filt(row[None, :]) for row in x]
        assert np.array_equal(np.vstack(got), np.vstack(expected))
