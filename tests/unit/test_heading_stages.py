import math

import numpy as np
import pytest

from pdr.pipeline import continuity, disturbance, kalman
from pdr.pipeline.tracking import advance, compass_to_map
from pdr.settings import Continuity, Disturbance

THESIS = Continuity(method="thesis")
CIRCULAR = Continuity(method="circular")


def test_step1_thesis_lifts_values_near_zero_when_the_step_wraps():
    samples = np.array([6.2, 6.25, 0.05, 0.1])  # walking north, jumping over 0/2π
    assert continuity.step_heading(samples, THESIS) == pytest.approx(
        np.mean([6.2, 6.25, 0.05 + 2 * math.pi, 0.1 + 2 * math.pi]))


def test_step1_thesis_leaves_a_quiet_step_alone():
    samples = np.array([1.0, 1.1, 1.2])
    assert continuity.step_heading(samples, THESIS) == pytest.approx(1.1)


def test_step1_circular_mean_across_north():
    samples = np.array([2 * math.pi - 0.1, 0.1])
    assert continuity.step_heading(samples, CIRCULAR) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("settings", [THESIS, CIRCULAR])
def test_step2_removes_jumps_between_steps(settings):
    between = continuity.BetweenSteps(settings)
    headings = [6.1, 6.2, 0.02, 0.1, 6.25]
    adjusted = [between(h) for h in headings]
    two_pi = 2 * math.pi
    assert np.diff(adjusted) == pytest.approx([0.1, 0.02 + two_pi - 6.2, 0.08,
                                               6.25 - 0.1 - two_pi], abs=1e-9)


def test_step2_thesis_keeps_a_real_turn():
    between = continuity.BetweenSteps(THESIS)
    assert [between(h) for h in (0.5, 2.0)] == [0.5, 2.0]


def test_step3_follows_the_gyro_beyond_a_full_turn():
    assert continuity.follow(0.3, 4 * math.pi + 0.2) == pytest.approx(4 * math.pi + 0.3)
    assert continuity.follow(6.0, -0.1) == pytest.approx(6.0 - 2 * math.pi)


def test_rate_detector_eq_2_17():
    assert disturbance.compass_rate(1.0, 0.5, 0.5) == 1.0
    # compass turned 30° in 0.5 s while the gyro turned 5°: 50 °/s apart
    diff = disturbance.rate_difference_dps(math.radians(30), math.radians(5), 0.5)
    assert diff == pytest.approx(50.0)


def test_rate_detector_compares_each_step_with_the_one_before():
    detect = disturbance.RateDetector(Disturbance(rate_threshold_dps=30.0))
    assert detect(0.0, 0.0, 0.0) == (None, False)
    diff, flag = detect(0.5, math.radians(30.0), math.radians(5.0))  # 50 °/s apart
    assert diff == pytest.approx(50.0) and flag
    diff, flag = detect(1.0, math.radians(40.0), math.radians(15.0))  # both turned 10°
    assert diff == pytest.approx(0.0, abs=1e-9) and not flag


def test_posture_detector_flags_a_tilt_that_turns_faster_than_the_threshold():
    detect = disturbance.PostureDetector(Disturbance(posture_rate_dps=8.0))
    assert detect(0.0, (0.0, 0.0, 2.0)) == (None, False)  # first step: nothing to compare
    rate, flag = detect(0.5, (0.0, 0.0, 1.0))  # same direction, any length
    assert rate == pytest.approx(0.0, abs=1e-6) and not flag
    tilted = (0.0, math.sin(math.radians(10.0)), math.cos(math.radians(10.0)))
    rate, flag = detect(1.0, tilted)  # 10° in 0.5 s
    assert rate == pytest.approx(20.0) and flag
    rate, flag = detect(2.0, tilted)
    assert rate == pytest.approx(0.0, abs=1e-6) and not flag
    assert detect(2.5, (0.0, 0.0, 0.0)) == (None, False)  # no direction, and none to follow
    assert detect(3.0, (0.0, 0.0, 1.0)) == (None, False)


def test_posture_detector_is_off_at_zero():
    detect = disturbance.PostureDetector(Disturbance(posture_rate_dps=0.0))
    detect(0.0, (0.0, 0.0, 1.0))
    rate, flag = detect(0.5, (0.0, 1.0, 0.0))  # 90° in 0.5 s
    assert rate == pytest.approx(180.0) and not flag


def test_m2_levels():
    s = Disturbance(m2_medium_uT=5.0, m2_high_uT=10.0)
    assert [disturbance.m2_level(d, s) for d in (0.0, 4.9, 5.0, 9.9, 10.0)] == \
        ["low", "low", "medium", "medium", "high"]


def test_magnitude_reference_is_the_median_of_past_steps():
    ref = disturbance.MagnitudeReference(Disturbance())
    deviations = [ref.deviation(m) for m in (50.0, 52.0, 48.0, 70.0)]
    assert deviations == [0.0, 2.0, 3.0, 20.0]


def test_gate_choices():
    d = disturbance.judge(True, 12.0, Disturbance(gate="rate"))
    assert d.rate_flag and d.level == "high" and d.disturbed
    assert not disturbance.judge(False, 12.0, Disturbance(gate="rate")).disturbed
    assert not disturbance.judge(True, 0.0, Disturbance(gate="m2")).disturbed
    assert disturbance.judge(False, 12.0, Disturbance(gate="either")).disturbed
    assert not disturbance.judge(True, 99.0, Disturbance(gate="none")).disturbed


def test_kalman_equations_2_22_to_2_26():
    x, p = kalman.predict(1.0, 2.0, 0.5, 1.0)
    assert (x, p) == (1.5, 3.0)
    x, p, k = kalman.update(x, p, 2.5, 1.0)
    assert k == pytest.approx(0.75) and x == pytest.approx(2.25) and p == pytest.approx(0.75)


def test_kalman_object_agrees_with_the_functions():
    rng = np.random.default_rng(0)
    f = kalman.HeadingFilter(0.0, 1.0)
    x, p = 0.0, 1.0
    for u, z in rng.normal(size=(50, 2)):
        f.predict(u, 0.01)
        f.update(z, 0.2)
        x, p = kalman.predict(x, p, u, 0.01)
        x, p, _ = kalman.update(x, p, z, 0.2)
    assert f.x == pytest.approx(x, abs=1e-12) and f.p == pytest.approx(p, abs=1e-12)


def test_tracking_moves_along_the_heading():
    assert advance(0.0, 0.0, 1.0, 0.0) == pytest.approx((0.0, 1.0))
    assert advance(1.0, 1.0, 2.0, math.pi / 2) == pytest.approx((3.0, 1.0))
    assert compass_to_map(0.0, -5.0, 90.0) == pytest.approx(math.radians(85.0))
