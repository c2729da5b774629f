"""Scoring functions on tiny hand-made arrays with exact expected values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pdr.evaluate.groundtruth import OpticalTrack
from pdr.evaluate.metrics import (
    StepMatch,
    best_axis_rmse_deg,
    error_stats,
    heading_rmse_deg,
    match_step_times,
    path_length,
    positions_at,
    step_count_error,
    table_row,
    walking_direction_deg,
    waypoint_errors,
    wrap_deg,
)

# --- table_row ---------------------------------------------------------------------------


def test_table_row_fields() -> None:
    row = table_row(10.0, 12.0, np.array([0.0, 1.0, 2.0]))
    assert row == {"distance_m": 10.0, "estimated_distance_m": 12.0,
                   "distance_error_rate": 0.2, "max_position_error_m": 2.0,
                   "max_position_error_rate": 0.2}


def test_table_row_reproduces_thesis_experiment_5() -> None:
    # Table 4.2, exp. 5: 193 m walked, 204.8 m estimated, 13 m max error -> 6.1 %, 6.7 %
    row = table_row(193.0, 204.8, np.array([0.0, 4.0, 13.0]))
    assert round(row["distance_error_rate"] * 100, 1) == 6.1
    assert round(row["max_position_error_rate"] * 100, 1) == 6.7


def test_table_row_underestimate_is_positive_rate() -> None:
    assert table_row(100.0, 90.0, [1.0])["distance_error_rate"] == pytest.approx(0.1)


@pytest.mark.parametrize("distance", [0.0, -1.0, math.nan])
def test_table_row_needs_positive_distance(distance: float) -> None:
    with pytest.raises(ValueError, match="positive"):
        table_row(distance, 1.0, [1.0])


def test_table_row_empty_errors() -> None:
    with pytest.raises(ValueError, match="at least one"):
        table_row(10.0, 10.0, np.empty(0))


# --- match_step_times ----------------------------------------------------------------------


def test_match_exact() -> None:
    assert match_step_times([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]) == StepMatch(1.0, 1.0, 3, 3, 3)


def test_match_unsorted_inputs() -> None:
    assert match_step_times([3.0, 1.0, 2.0], [2.1, 0.9, 3.2]) == StepMatch(1.0, 1.0, 3, 3, 3)


def test_empty() -> None:
    assert match_step_times([], []) == StepMatch(0.0, 0.0, 0, 0, 0)


def test_no_detection() -> None:
    assert match_step_times([], [1.0, 2.0]) == StepMatch(0.0, 0.0, 0, 0, 2)


def test_no_truth() -> None:
    assert match_step_times([1.0], []) == StepMatch(0.0, 0.0, 0, 1, 0)


def test_one_truth_matches_one_detection() -> None:
    # two detections near one true step: one is a false positive
    assert match_step_times([1.0, 1.125], [1.0625]) == StepMatch(0.5, 1.0, 1, 2, 1)


def test_tolerance_is_inclusive() -> None:
    assert match_step_times([1.0], [1.25]).matched == 1
    assert match_step_times([1.0], [1.2500001]).matched == 0
    assert match_step_times([1.0], [1.5], tolerance_s=0.5).matched == 1


def test_greedy_takes_nearest_pair_first() -> None:
    # 1.25<->1.1875 (gap 0.0625) is taken first; then 1.0's only partner (1.1875) and
    # 1.4375's only partner (1.25) are used, so one match, where a time-ordered matcher
    # (1.0<->1.1875, 1.25<->1.4375) would have found two.
    assert match_step_times([1.0, 1.25], [1.1875, 1.4375]) == StepMatch(0.5, 0.5, 1, 2, 2)


def test_ties_go_to_the_earlier_detection() -> None:
    # 1.0 and 1.25 are both 0.125 from 1.125: the earlier takes it, 1.25 then pairs 1.5
    assert match_step_times([1.0, 1.25], [1.125, 1.5]) == StepMatch(1.0, 1.0, 2, 2, 2)


def test_extra_detections_lower_precision_only() -> None:
    m = match_step_times([0.0, 0.5, 1.0, 1.5], [0.0, 1.0])
    assert (m.precision, m.recall, m.matched) == (0.5, 1.0, 2)


def test_match_rejects_bad_input() -> None:
    with pytest.raises(ValueError):
        match_step_times([1.0], [1.0], tolerance_s=-0.1)
    with pytest.raises(ValueError):
        match_step_times([math.nan], [1.0])
    with pytest.raises(ValueError):
        match_step_times(np.zeros((2, 2)), [1.0])


# --- positions_at / waypoint_errors ------------------------------------------------------


def test_positions_at_interpolates_and_holds_the_ends() -> None:
    xy = positions_at([-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 5.0], step_t=[1.0, 2.0],
                      step_x=[1.0, 1.0], step_y=[0.0, 1.0], start_xy=[0.0, 0.0], start_t=0.0)
    expected = np.array([[0, 0], [0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1], [1, 1]])
    assert np.array_equal(xy, expected)


def test_positions_at_without_steps_is_the_start() -> None:
    xy = positions_at([0.0, 10.0], [], [], [], start_xy=[3.0, 4.0], start_t=1.0)
    assert np.array_equal(xy, [[3, 4], [3, 4]])


def test_positions_at_empty_times() -> None:
    assert positions_at([], [1.0], [1.0], [1.0], [0.0, 0.0], 0.0).shape == (0, 2)


@pytest.mark.parametrize(("step_t", "step_x", "start_t"), [
    ([2.0, 1.0], [0.0, 0.0], 0.0),  # unsorted
    ([1.0, 2.0], [0.0, 0.0], 1.5),  # a step before the start
    ([1.0, 2.0], [0.0], 0.0),  # lengths differ
])
def test_positions_at_rejects_bad_tracks(step_t: list[float], step_x: list[float],
                                         start_t: float) -> None:
    with pytest.raises(ValueError):
        positions_at([0.0], step_t, step_x, [0.0, 0.0], [0.0, 0.0], start_t)


def test_waypoint_errors() -> None:
    waypoints = np.array([[10.0, 5.0, 5.0], [11.0, 6.0, 5.0], [12.0, 6.0, 6.0]])
    # the track starts at the first waypoint (5, 5) at t = 10
    errors = waypoint_errors(waypoints, step_t=[11.0, 12.0], step_x=[6.0, 7.0],
                             step_y=[5.0, 6.0])
    assert np.array_equal(errors, [0.0, 0.0, 1.0])


def test_waypoint_errors_first_is_zero_between_steps() -> None:
    waypoints = np.array([[0.5, 0.0, 0.0], [1.0, 3.0, 4.0]])
    errors = waypoint_errors(waypoints, step_t=[1.5], step_x=[10.0], step_y=[0.0])
    # at t = 1.0 the track is halfway from (0, 0) to (10, 0): (5, 0), 2√5 from (3, 4)
    assert errors[0] == 0.0
    assert errors[1] == pytest.approx(math.hypot(2.0, 4.0), abs=1e-12)


def test_waypoint_errors_leave_out_steps_before_the_first_waypoint() -> None:
    """Steps counted while standing at the start (a low threshold) are no error: the
    positions after the start go from the first waypoint to the first step after it."""
    waypoints = np.array([[10.0, 5.0, 5.0], [11.0, 6.0, 5.0], [12.0, 6.0, 6.0]])
    errors = waypoint_errors(waypoints, step_t=[2.0, 9.0, 11.0, 12.0],
                             step_x=[5.1, 5.2, 6.0, 7.0], step_y=[5.0, 5.0, 5.0, 6.0])
    assert np.array_equal(errors, [0.0, 0.0, 1.0])


def test_waypoint_errors_empty() -> None:
    assert waypoint_errors(np.empty((0, 3)), [], [], []).shape == (0,)


def test_waypoint_errors_shape() -> None:
    with pytest.raises(ValueError, match="K, 3"):
        waypoint_errors(np.zeros((2, 2)), [], [], [])


# --- error_stats / path_length / step_count_error ------------------------------------------


def test_error_stats() -> None:
    assert error_stats([4.0, 1.0, 3.0, 2.0]) == {"mean": 2.5, "p75": 3.25, "max": 4.0}


def test_error_stats_empty() -> None:
    assert all(math.isnan(v) for v in error_stats([]).values())


def test_error_stats_nan() -> None:
    with pytest.raises(ValueError, match="finite"):
        error_stats([1.0, math.nan])


def test_path_length() -> None:
    assert path_length([[0.0, 0.0], [3.0, 4.0], [3.0, 0.0]]) == 9.0


def test_path_length_of_one_point_and_none() -> None:
    assert path_length([[1.0, 2.0]]) == 0.0
    assert path_length(np.empty((0, 2))) == 0.0


def test_path_length_shape() -> None:
    with pytest.raises(ValueError):
        path_length([1.0, 2.0])


def test_step_count_error() -> None:
    assert step_count_error(110, 100) == 0.1
    assert step_count_error(90, 100) == -0.1
    assert step_count_error(0, 4) == -1.0


def test_step_count_error_zero_truth() -> None:
    with pytest.raises(ValueError, match="positive"):
        step_count_error(3, 0)


# --- headings ------------------------------------------------------------------------------


def test_wrap_deg_range_is_half_open_at_minus_180() -> None:
    wrapped = wrap_deg([180.0, -180.0, 190.0, -190.0, 540.0, 0.0, 360.0, -360.0])
    assert np.array_equal(wrapped, [180, 180, -170, 170, 180, 0, 0, 0])


def test_wraparound() -> None:
    assert heading_rmse_deg([359.0, 1.0], [1.0, 359.0], remove_offset=False) == 2.0


def test_offset_removed() -> None:
    assert heading_rmse_deg([10.0, 20.0], [0.0, 0.0]) == pytest.approx(5.0, abs=1e-12)
    assert heading_rmse_deg([10.0, 20.0], [0.0, 0.0], remove_offset=False) == math.sqrt(250.0)


def test_constant_offset_across_north_is_zero() -> None:
    est, true = [350.0, 10.0, 30.0], [0.0, 20.0, 40.0]
    assert heading_rmse_deg(est, true) == pytest.approx(0.0, abs=1e-12)
    assert heading_rmse_deg(est, true, remove_offset=False) == pytest.approx(10.0, abs=1e-12)


def test_offset_near_180_wraps() -> None:
    # differences 179 and -179 (= 181): circular mean 180, residuals -1 and +1
    assert heading_rmse_deg([179.0, 181.0], [0.0, 0.0]) == pytest.approx(1.0, abs=1e-9)


def test_heading_nan_pairs_left_out() -> None:
    assert heading_rmse_deg([math.nan, 10.0], [0.0, 0.0], remove_offset=False) == 10.0
    assert math.isnan(heading_rmse_deg([math.nan], [0.0]))
    assert math.isnan(heading_rmse_deg([], []))


def test_heading_length_mismatch() -> None:
    with pytest.raises(ValueError):
        heading_rmse_deg([1.0, 2.0], [1.0])


# --- walking_direction_deg -------------------------------------------------------------------


def _track(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> OpticalTrack:
    position = np.column_stack([x, y, np.full(t.size, 1.0)])
    return OpticalTrack(t, position, np.broadcast_to(np.eye(3), (t.size, 3, 3)).copy())


T = np.arange(31) / 10.0  # 0.0 .. 3.0 s


@pytest.mark.parametrize(("vx", "vy", "expected"), [
    (0.0, 1.0, 0.0), (1.0, 0.0, 90.0), (0.0, -1.0, 180.0), (-1.0, 0.0, 270.0),
    (1.0, 1.0, 45.0), (-1.0, 1.0, 315.0),
])
def test_direction_clockwise_from_plus_y(vx: float, vy: float, expected: float) -> None:
    direction = walking_direction_deg(_track(T, vx * T, vy * T), [1.5])
    assert direction[0] == pytest.approx(expected, abs=1e-9)


def test_direction_signal_edges() -> None:
    # windows of ±0.6 s leave the 0-3 s track before 0.6 s and after 2.4 s
    direction = walking_direction_deg(_track(T, T, 0 * T), [0.5, 0.6, 2.4, 2.5])
    assert np.isnan(direction[[0, 3]]).all()
    assert np.allclose(direction[[1, 2]], 90.0)


def test_direction_standing_still() -> None:
    creep = 0.04 / 1.2  # 4 cm over the 1.2 s window: below 5 cm
    direction = walking_direction_deg(_track(T, creep * T, 0 * T), [1.5])
    assert np.isnan(direction[0])


def test_direction_across_a_dropout() -> None:
    keep = (T <= 1.0) | (T >= 1.6)  # 0.6 s without samples
    track = _track(T[keep], T[keep], 0 * T[keep])
    direction = walking_direction_deg(track, [0.6, 1.0, 1.3])
    # 0.6: ends 0.0 and 1.2, inside the gap -> NaN; 1.0: ends 0.4 and 1.6 on samples;
    # 1.3: ends 0.7 and 1.9 are both sampled, the window may span the gap
    assert np.isnan(direction[0])
    assert direction[1] == pytest.approx(90.0)
    assert direction[2] == pytest.approx(90.0)
    assert walking_direction_deg(track, [0.6], max_gap_s=1.0)[0] == pytest.approx(90.0)


def test_direction_empty_times() -> None:
    assert walking_direction_deg(_track(T, T, T), []).shape == (0,)


def _yaw_rotations(heading_deg: np.ndarray) -> np.ndarray:
    """Phone x axis at ``heading_deg`` clockwise from +y (mocap z up), level."""
    a = np.radians(90.0 - heading_deg)  # counter-clockwise from +x
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((len(a), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    return out


def test_the_attitude_floor_is_zero_for_a_phone_that_turns_with_the_walk() -> None:
    walking = np.linspace(0.0, 720.0, 200) % 360.0
    floor, axis = best_axis_rmse_deg(_yaw_rotations(walking + 35.0), walking)
    assert floor < 1e-6
    assert abs(axis[2]) < 0.999  # any horizontal-ish axis does; not the vertical one


def test_the_attitude_floor_is_the_sway_no_phone_axis_can_follow() -> None:
    walking = np.linspace(0.0, 360.0, 400) % 360.0
    sway = 20.0 * np.sin(np.arange(400) * math.pi / 2 + math.pi / 4)  # ±20°, per step
    floor, _ = best_axis_rmse_deg(_yaw_rotations(walking + sway), walking)
    assert floor == pytest.approx(20.0 / math.sqrt(2.0), rel=0.02)
    nan_heading = walking.copy()
    nan_heading[:5] = np.nan  # steps without a walking direction are left out
    assert best_axis_rmse_deg(_yaw_rotations(walking + sway), nan_heading)[0] == \
        pytest.approx(floor, rel=0.02)
    with pytest.raises(ValueError):
        best_axis_rmse_deg(np.zeros((3, 3, 3)), walking)
