"""Scoring against independent ground truth.

:mod:`.groundtruth` reads each shared data set's truth (step times, walking bouts,
waypoints, optical poses) on the recording's own clock; :mod:`.metrics` holds the pure
scoring functions (Table 4.2 row, step matching, position and heading errors).
"""

from __future__ import annotations

from .groundtruth import (
    Bout,
    OpticalTrack,
    StepTruth,
    mobgap_bouts,
    mobgap_imu_for,
    msft_waypoints,
    oxford_stats,
    oxford_steps,
    tyrex_optical,
)
from .metrics import (
    StepMatch,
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

__all__ = [
    "Bout",
    "OpticalTrack",
    "StepMatch",
    "StepTruth",
    "error_stats",
    "heading_rmse_deg",
    "match_step_times",
    "mobgap_bouts",
    "mobgap_imu_for",
    "msft_waypoints",
    "oxford_stats",
    "oxford_steps",
    "path_length",
    "positions_at",
    "step_count_error",
    "table_row",
    "tyrex_optical",
    "walking_direction_deg",
    "waypoint_errors",
    "wrap_deg",
]
