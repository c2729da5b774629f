"""Scores of an estimated walk against ground truth: pure functions over numpy arrays.

Distances in metres, times in seconds (one clock for estimate and truth), angles in
degrees. Rates are fractions (0.055, not 5.5 %). Invalid arguments (wrong shapes,
negative tolerances, unsorted tracks) raise ValueError; statistics of nothing are NaN,
except the step-matching ratios, which are 0 when their denominator is 0.

The thesis's Table 4.2 (section 4.3) reports per walk: distance, estimated distance,
distance error rate, max position error and max position error rate; :func:`table_row`
gives those fields. Its "max error rate" is max error / true distance in all five rows;
its printed distance error rates are not all |est − true| / true (rows 1 and 3 match
division by the *estimated* distance, row 4 reads 0.04 % for 0.4 %), so this module uses
the true distance throughout, as its footnote's "distance" is the reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .groundtruth import OpticalTrack

FloatArray = NDArray[np.float64]

#: Displacement (m) below which the walking direction over a window is undefined.
MIN_DISPLACEMENT_M = 0.05


@dataclass(frozen=True)
class StepMatch:
    """Detected steps matched one-to-one to true steps."""

    precision: float  # matched / detected (0 when nothing was detected)
    recall: float  # matched / truth (0 when there is no true step)
    matched: int
    detected: int
    truth: int


def table_row(true_distance_m: float, estimated_distance_m: float,
              position_errors_m: ArrayLike) -> dict[str, float]:
    """The Table 4.2 fields of one walk.

    ``distance_error_rate`` = |est − true| / true and ``max_position_error_rate`` =
    max error / true. Raises ValueError when the true distance is not positive or there
    are no (or non-finite) position errors.
    """
    if not true_distance_m > 0:
        raise ValueError(f"the true distance must be positive, got {true_distance_m}")
    errors = _vector(position_errors_m, "position_errors_m")
    if errors.size == 0 or not np.isfinite(errors).all():
        raise ValueError("position_errors_m must hold at least one finite error")
    max_error = float(errors.max())
    return {
        "distance_m": float(true_distance_m),
        "estimated_distance_m": float(estimated_distance_m),
        "distance_error_rate": abs(estimated_distance_m - true_distance_m) / true_distance_m,
        "max_position_error_m": max_error,
        "max_position_error_rate": max_error / true_distance_m,
    }


def match_step_times(detected_s: ArrayLike, true_s: ArrayLike,
                     tolerance_s: float = 0.25) -> StepMatch:
    """Match detected to true step times one-to-one, greedily by nearest time.

    All pairs with |detected − true| <= ``tolerance_s`` are taken in order of increasing
    gap (ties: earlier detection, then earlier truth first); a pair is accepted when
    neither of its steps is matched yet. Empty inputs give 0 matches and ratios of 0.
    """
    if not tolerance_s >= 0:
        raise ValueError(f"tolerance_s must be >= 0, got {tolerance_s}")
    detected = np.sort(_finite_vector(detected_s, "detected_s"))
    truth = np.sort(_finite_vector(true_s, "true_s"))
    det_index, true_index = _candidate_pairs(detected, truth, tolerance_s)
    gaps = np.abs(detected[det_index] - truth[true_index])
    order = np.lexsort((true_index, det_index, gaps))
    used_det: set[int] = set()
    used_true: set[int] = set()
    for i, j in zip(det_index[order].tolist(), true_index[order].tolist(), strict=True):
        if i not in used_det and j not in used_true:
            used_det.add(i)
            used_true.add(j)
    matched = len(used_det)
    return StepMatch(precision=_ratio(matched, detected.size), recall=_ratio(matched, truth.size),
                     matched=matched, detected=int(detected.size), truth=int(truth.size))


def positions_at(times_s: ArrayLike, step_t: ArrayLike, step_x: ArrayLike, step_y: ArrayLike,
                 start_xy: ArrayLike, start_t: float) -> FloatArray:
    """Estimated (N, 2) positions at ``times_s`` from a step track.

    The track is the start ``start_xy`` at ``start_t`` followed by the step positions
    at their times, joined by straight lines: before ``start_t`` it is the start, between
    the start and the first step it is interpolated, after the last step it is the last
    position. Steps must be sorted in time and not before ``start_t``.
    """
    times = _vector(times_s, "times_s")
    t, x, y = (_vector(a, n) for a, n in ((step_t, "step_t"), (step_x, "step_x"),
                                          (step_y, "step_y")))
    start = np.asarray(start_xy, dtype=np.float64)
    if not (t.size == x.size == y.size) or start.shape != (2,):
        raise ValueError("step_t, step_x and step_y must have one length, start_xy 2 values")
    if np.any(np.diff(t) < 0) or (t.size and t[0] < start_t):
        raise ValueError("step times must be sorted and not before start_t")
    knots_t = np.concatenate([[start_t], t])
    return np.column_stack([np.interp(times, knots_t, np.concatenate([[start[0]], x])),
                            np.interp(times, knots_t, np.concatenate([[start[1]], y]))])


def waypoint_errors(waypoints: ArrayLike, step_t: ArrayLike, step_x: ArrayLike,
                    step_y: ArrayLike) -> FloatArray:
    """Distance (m) between the track and each waypoint row ``[t_s, x_m, y_m]``.

    The track is taken to start at the first waypoint (the pipeline was run with start =
    its x, y), so ``errors[0]`` is 0; positions come from :func:`positions_at` with
    ``start_t`` = the first waypoint's time, from the steps that end at it or later (a step
    counted before it, standing at the start, moves the positions after it). No waypoints
    give an empty array.
    """
    points = np.asarray(waypoints, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"waypoints must be (K, 3) rows [t, x, y], got shape {points.shape}")
    if points.shape[0] == 0:
        return np.empty(0)
    t = np.asarray(step_t, dtype=np.float64)
    after = t >= points[0, 0]
    estimate = positions_at(points[:, 0], t[after], np.asarray(step_x, dtype=np.float64)[after],
                            np.asarray(step_y, dtype=np.float64)[after], points[0, 1:3],
                            float(points[0, 0]))
    errors: FloatArray = np.hypot(*(estimate - points[:, 1:3]).T)
    return errors


def error_stats(errors: ArrayLike) -> dict[str, float]:
    """``mean``, ``p75`` (75th percentile, linear interpolation) and ``max`` of the errors.

    All three are NaN for no errors; NaN among the errors raises ValueError.
    """
    values = _finite_vector(errors, "errors")
    if values.size == 0:
        return {"mean": math.nan, "p75": math.nan, "max": math.nan}
    return {"mean": float(values.mean()), "p75": float(np.percentile(values, 75)),
            "max": float(values.max())}


def path_length(xy: ArrayLike) -> float:
    """Length (m) of the polyline through the (N, 2) points; 0 for fewer than 2 points."""
    points = np.asarray(xy, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"xy must be (N, 2), got shape {points.shape}")
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def step_count_error(detected: int, truth: int) -> float:
    """Signed relative error (detected − truth) / truth; ValueError unless truth > 0."""
    if truth <= 0:
        raise ValueError(f"the true step count must be positive, got {truth}")
    return (detected - truth) / truth


def wrap_deg(angle_deg: ArrayLike) -> FloatArray:
    """Angles wrapped to (−180, 180] degrees."""
    angles = np.asarray(angle_deg, dtype=np.float64)
    wrapped: FloatArray = 180.0 - np.mod(180.0 - angles, 360.0)
    return wrapped


def heading_rmse_deg(estimated_deg: ArrayLike, true_deg: ArrayLike,
                     remove_offset: bool = True) -> float:
    """Root mean square of the circular differences estimated − true (degrees).

    Differences are wrapped to (−180, 180]. With ``remove_offset`` their circular mean
    (a constant phone-to-body mounting offset) is subtracted first and the rest re-wrapped.
    Pairs where either angle is NaN are left out; NaN when no pair is left.
    """
    estimated = _vector(estimated_deg, "estimated_deg")
    true = _vector(true_deg, "true_deg")
    if estimated.shape != true.shape:
        raise ValueError(f"{estimated.size} estimated but {true.size} true headings")
    keep = ~(np.isnan(estimated) | np.isnan(true))
    diff = wrap_deg(estimated[keep] - true[keep])
    if diff.size == 0:
        return math.nan
    if remove_offset:
        rad = np.radians(diff)
        offset = math.degrees(math.atan2(float(np.sin(rad).mean()), float(np.cos(rad).mean())))
        diff = wrap_deg(diff - offset)
    return float(np.sqrt(np.mean(diff**2)))


def walking_direction_deg(track: OpticalTrack, times_s: ArrayLike, half_window_s: float = 0.6,
                          max_gap_s: float = 0.25) -> FloatArray:
    """Direction of horizontal motion of the optical track around each time (degrees).

    The displacement between the track's interpolated x, y at ``t − half_window_s`` and
    ``t + half_window_s``, as an angle **clockwise from the mocap +y axis towards +x**,
    seen from above (+z up), in [0, 360): +y is 0°, +x is 90°. NaN where a window end is
    outside the track, falls in an optical dropout longer than ``max_gap_s``, or the
    displacement is shorter than ``MIN_DISPLACEMENT_M`` (5 cm, standing still).
    """
    times = _vector(times_s, "times_s")
    start, start_ok = _track_xy_at(track, times - half_window_s, max_gap_s)
    end, end_ok = _track_xy_at(track, times + half_window_s, max_gap_s)
    delta = end - start
    direction = np.degrees(np.arctan2(delta[:, 0], delta[:, 1])) % 360.0
    direction = np.where(direction >= 360.0, 0.0, direction)  # -tiny % 360 rounds to 360
    valid = start_ok & end_ok & (np.hypot(delta[:, 0], delta[:, 1]) >= MIN_DISPLACEMENT_M)
    result: FloatArray = np.where(valid, direction, np.nan)
    return result


def best_axis_rmse_deg(rotation: ArrayLike, true_deg: ArrayLike,
                       directions: int = 4000) -> tuple[float, FloatArray]:
    """How well *any* phone-fixed direction, turned by the optical attitude, follows the
    walking direction: the least walking-heading RMSE (after the constant offset, as
    :func:`heading_rmse_deg`) over ``directions`` unit vectors spread over the sphere
    (Fibonacci lattice, about 3° apart), and the best vector (phone axes).

    ``rotation`` (N, 3, 3) maps phone axes to mocap axes (+z up), one per scored step (for
    example the mean over the step); ``true_deg`` the walking direction at those steps, as
    :func:`walking_direction_deg` gives it. A heading estimate that follows the phone's
    orientation exactly, as a perfect compass or gyro does, cannot score better than this
    on that walk; NaN when no step has both.
    """
    rotations = np.asarray(rotation, dtype=np.float64)
    true = _vector(true_deg, "true_deg")
    if rotations.shape != (true.size, 3, 3):
        raise ValueError(f"{rotations.shape} rotations for {true.size} headings")
    keep = np.isfinite(true) & np.isfinite(rotations).all(axis=(1, 2))
    if not keep.any():
        return math.nan, np.full(3, np.nan)
    k = np.arange(directions) + 0.5
    polar = np.arccos(1.0 - 2.0 * k / directions)
    azimuth = math.pi * (1.0 + math.sqrt(5.0)) * k
    axes = np.stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth),
                     np.cos(polar)])  # (3, directions)
    world = rotations[keep] @ axes  # (steps, 3, directions)
    heading = np.degrees(np.arctan2(world[:, 0], world[:, 1]))  # clockwise from +y
    rad = np.radians(wrap_deg(heading - true[keep][:, None]))
    offset = np.arctan2(np.sin(rad).mean(axis=0), np.cos(rad).mean(axis=0))
    rmse = np.sqrt(np.mean(wrap_deg(np.degrees(rad - offset)) ** 2, axis=0))
    best = int(np.argmin(rmse))
    best_axis: FloatArray = axes[:, best]
    return float(rmse[best]), best_axis


def _track_xy_at(track: OpticalTrack, times: FloatArray,
                 max_gap_s: float) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Interpolated x, y of the track and whether each time is on a well-sampled stretch."""
    t = track.t_phone_s
    xy = np.column_stack([np.interp(times, t, track.position_m[:, axis]) for axis in (0, 1)])
    if t.size == 0:
        return xy, np.zeros(times.shape, dtype=bool)
    after = np.clip(np.searchsorted(t, times, side="left"), 0, t.size - 1)
    before = np.clip(after - 1, 0, t.size - 1)
    on_sample = t[after] == times
    inside = (times >= t[0]) & (times <= t[-1])
    return xy, inside & (on_sample | (t[after] - t[before] <= max_gap_s))


def _candidate_pairs(detected: FloatArray, truth: FloatArray,
                     tolerance_s: float) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Index pairs (detection, truth) of sorted arrays whose times are within tolerance."""
    slack = 1e-9 * (tolerance_s + 1.0)  # widen the search against rounding; exact test below
    lo = np.searchsorted(truth, detected - tolerance_s - slack, side="left")
    hi = np.searchsorted(truth, detected + tolerance_s + slack, side="right")
    counts = hi - lo
    det_index = np.repeat(np.arange(detected.size), counts)
    first = np.repeat(lo - (np.cumsum(counts) - counts), counts)
    true_index = first + np.arange(det_index.size)
    keep = np.abs(detected[det_index] - truth[true_index]) <= tolerance_s
    return det_index[keep], true_index[keep]


def _ratio(numerator: int, denominator: int) -> float:
    """numerator / denominator, 0 when the denominator is 0."""
    return numerator / denominator if denominator else 0.0


def _vector(values: ArrayLike, name: str) -> FloatArray:
    """``values`` as a 1-D float array (ValueError otherwise)."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {array.shape}")
    return array


def _finite_vector(values: ArrayLike, name: str) -> FloatArray:
    """``values`` as a 1-D array of finite floats (ValueError otherwise)."""
    array = _vector(values, name)
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite")
    return array
