import math

import pytest

from pdr.errors import PipelineError
from pdr.pipeline.step_length import fit_k, fit_k_to_sums, turn_factor, weinberg


def test_weinberg_eq_2_1():
    assert weinberg(0.5, 10.0, -6.0) == pytest.approx(1.0)  # 0.5 * 16^(1/4)


def test_fit_k_recovers_the_constant():
    amplitudes = [16.0, 16.0, 81.0]  # fourth roots 2, 2, 3
    assert fit_k([amplitudes], [0.5 * 7]) == pytest.approx(0.5)


def test_fit_k_least_squares_over_walks():
    # S = 2 and 4; D = 1 and 3 -> k = (2 + 12) / (4 + 16)
    assert fit_k([[16.0], [256.0]], [1.0, 3.0]) == pytest.approx(14 / 20)


def test_fit_k_without_steps_is_a_clear_error():
    with pytest.raises(PipelineError, match="no steps"):
        fit_k([[]], [10.0])


def test_turn_factor_halves_a_step_that_turned_by_the_scale_either_way():
    assert turn_factor(math.radians(40.0), 40.0) == pytest.approx(0.5)
    assert turn_factor(math.radians(-40.0), 40.0) == pytest.approx(0.5)
    assert turn_factor(math.radians(10.0), 40.0) == pytest.approx(0.8)
    assert turn_factor(0.0, 40.0) == 1.0


def test_turn_factor_off_leaves_weinberg_alone():
    assert turn_factor(math.radians(90.0), 0.0) == 1.0


def test_fit_k_to_sums_is_fit_k_on_the_fourth_roots():
    # S = 2 and 4; D = 1 and 3, as above
    assert fit_k_to_sums([2.0, 4.0], [1.0, 3.0]) == \
        pytest.approx(fit_k([[16.0], [256.0]], [1.0, 3.0]))
    with pytest.raises(PipelineError, match="no steps"):
        fit_k_to_sums([0.0], [10.0])
