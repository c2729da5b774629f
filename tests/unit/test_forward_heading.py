"""The forward axis's heading (gyro.yaw 'forward'): exact where the projected rate cones,
the same as the rate integral on a level device, resumable across chunks."""

import math
from itertools import pairwise

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pdr.errors import PipelineError
from pdr.pipeline.forward_heading import ForwardHeading, forward_heading_recurrence

RATE = 100.0
MAX_DT = 0.25


def body_rates(attitude: Rotation) -> np.ndarray:
    """Body rates (rad/s) of a sampled attitude, from each interval's rotation (held over
    the interval that ends at the sample, as a gyro's sample is)."""
    relative = (attitude[:-1].inv() * attitude[1:]).as_rotvec() * RATE
    return np.vstack((np.zeros(3), relative))


def seen_from_body(attitude: Rotation) -> np.ndarray:
    """The world's up as the body sees it."""
    return attitude.inv().apply(np.tile([0.0, 0.0, 1.0], (len(attitude), 1)))


def forward_heading_deg(attitude: Rotation) -> np.ndarray:
    """Heading (deg) of the body's x axis in the world, counter-clockwise, unwrapped."""
    x = attitude.apply(np.tile([1.0, 0.0, 0.0], (len(attitude), 1)))
    return np.degrees(np.unwrap(np.arctan2(x[:, 1], x[:, 0])))


def coning(t: np.ndarray, yaw_rate_dps: float = 0.0) -> Rotation:
    """A thigh-like swing: pitch ±25° and roll ±8° a quarter cycle apart, at 0.9 Hz, on a
    slow turn."""
    phase = 2.0 * math.pi * 0.9 * t
    yaw = np.radians(yaw_rate_dps) * t
    return Rotation.from_euler("ZYX", np.column_stack(
        (yaw, np.radians(25.0) * np.sin(phase), np.radians(8.0) * np.cos(phase))))


def run(attitude: Rotation) -> tuple[np.ndarray, np.ndarray]:
    dt = np.full(len(attitude), 1.0 / RATE)
    dt[0] = 0.0
    rates, up = body_rates(attitude), seen_from_body(attitude)
    return dt, ForwardHeading(MAX_DT)(dt, rates, up)


def test_a_coning_swing_turns_the_forward_axis_not_the_projected_rate():
    """No turn at all: the forward axis's heading stays put within a degree over 60 s,
    while the integral of the rate projected on the up vector drifts by degrees."""
    t = np.arange(0.0, 60.0, 1.0 / RATE)
    attitude = coning(t)
    dt, heading = run(attitude)
    truth = forward_heading_deg(attitude)
    error = np.degrees(heading) - (truth - truth[0])
    assert np.abs(error).max() < 1.0
    projected = np.cumsum(np.einsum("ij,ij->i", body_rates(attitude), seen_from_body(attitude))
                          * dt)
    assert abs(math.degrees(projected[-1])) > 5.0


def test_a_level_turn_is_the_integral_of_the_rate():
    """Level and turning at 20 °/s for 20 s: the heading is the rate's integral."""
    t = np.arange(0.0, 20.0, 1.0 / RATE)
    attitude = Rotation.from_euler("Z", (np.radians(20.0) * t)[:, None])
    _, heading = run(attitude)
    assert np.degrees(heading[-1]) == pytest.approx(20.0 * t[-1], abs=1e-6)


def test_the_swing_on_a_turn_keeps_the_turn():
    t = np.arange(0.0, 30.0, 1.0 / RATE)
    attitude = coning(t, yaw_rate_dps=12.0)
    _, heading = run(attitude)
    truth = forward_heading_deg(attitude)
    assert np.abs(np.degrees(heading) - (truth - truth[0])).max() < 1.0


@pytest.mark.parametrize("cuts", [(1,), (7, 300, 301), (2999,)])
def test_any_chunking_gives_the_whole_run(cuts):
    t = np.arange(0.0, 30.0, 1.0 / RATE)
    attitude = coning(t, yaw_rate_dps=12.0)
    dt = np.full(len(t), 1.0 / RATE)
    dt[0] = 0.0
    rates, up = body_rates(attitude), seen_from_body(attitude)
    whole = ForwardHeading(MAX_DT)(dt, rates, up)
    stage = ForwardHeading(MAX_DT)
    edges = (0, *cuts, len(t))
    parts = [stage(dt[a:b], rates[a:b], up[a:b]) for a, b in pairwise(edges)]
    assert np.array_equal(np.concatenate(parts), whole)


def test_the_compiled_loop_is_the_python_source():
    t = np.arange(0.0, 10.0, 1.0 / RATE)
    attitude = coning(t, yaw_rate_dps=30.0)
    dt = np.full(len(t), 1.0 / RATE)
    dt[0] = 0.0
    dt[500] = 1.0  # a gap
    rates, up = body_rates(attitude), seen_from_body(attitude)
    compiled = ForwardHeading(MAX_DT)(dt, rates, up)
    source = np.empty(len(t))
    forward_heading_recurrence(np.zeros(6), rates, up, dt, MAX_DT, source)
    assert np.allclose(compiled, source, rtol=0.0, atol=1e-12)


def test_a_gap_keeps_the_heading():
    """Over a gap the reference is kept: the heading goes on from where it was, not from
    one rate integrated over the whole gap."""
    t = np.arange(0.0, 4.0, 1.0 / RATE)
    attitude = Rotation.from_euler("Z", (np.radians(10.0) * t)[:, None])
    dt = np.full(len(t), 1.0 / RATE)
    dt[0], dt[200] = 0.0, 5.0
    heading = ForwardHeading(MAX_DT)(dt, body_rates(attitude) * 0.0 + np.radians([0, 0, 10.0]),
                                     seen_from_body(attitude))
    assert np.degrees(heading[200] - heading[199]) == pytest.approx(0.0, abs=1e-9)


def test_a_vertical_forward_axis_falls_back_to_the_projected_rate():
    """The forward axis pointing up (a device stood on its end) has no heading; the turn
    about the vertical is then the rate along the up vector."""
    t = np.arange(0.0, 10.0, 1.0 / RATE)
    on_end = Rotation.from_euler("Y", -90.0, degrees=True)  # body x to world up
    attitude = Rotation.from_euler("Z", (np.radians(15.0) * t)[:, None]) * on_end
    up = seen_from_body(attitude)
    assert np.allclose(up[:, 0], 1.0)
    _, heading = run(attitude)
    assert np.degrees(heading[-1]) == pytest.approx(15.0 * t[-1], abs=1e-6)


def test_mismatched_lengths_are_refused_before_the_compiled_loop():
    with pytest.raises(PipelineError, match="differ in length"):
        ForwardHeading(MAX_DT)(np.full(5, 0.01), np.ones((5, 3)), np.ones((4, 3)))


def test_a_forward_axis_circling_near_the_vertical_does_not_spin_the_heading():
    """The forward axis 10° from the vertical (a phone sideways in a pocket, a wrong
    mounting) and swinging through it: its projection flips round the up vector at every
    swing, which a per-sample angle would count as turns (about 100° in 30 s when only a
    6° cone round the vertical fell back). The projected rate carries the heading
    there instead, so it stays within the swing's own few degrees."""
    t = np.arange(0.0, 30.0, 1.0 / RATE)
    phase = 2.0 * math.pi * 0.9 * t
    swing = Rotation.from_euler("YX", np.column_stack(
        (np.radians(12.0) * np.sin(phase), np.radians(6.0) * np.sin(phase))))  # no coning
    nearly_up = Rotation.from_euler("Y", -80.0, degrees=True)  # body x 10° from the vertical
    attitude = swing * nearly_up
    _, heading = run(attitude)
    assert np.abs(np.degrees(heading)).max() < 20.0
