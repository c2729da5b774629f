"""Regression guard: the default preset on the shared real recordings must not get worse."""

import json
from pathlib import Path

import pytest

from pdr import settings
from pdr.evaluate import runner

BASELINE = json.loads((Path(__file__).with_name("accuracy_baseline.json")).read_text())


@pytest.fixture(scope="module")
def default_settings():
    return settings.preset("default")


def test_oxford_step_counts(datasets, default_settings):
    result = runner.evaluate_oxford(datasets / "oxford-step-counter", default_settings)
    assert result["mean_abs_count_error"] <= BASELINE["oxford_mean_abs_count_error_max"]
    assert result["mean_recall"] >= BASELINE["oxford_mean_recall_min"]


def test_lower_back_bouts(datasets, default_settings):
    result = runner.evaluate_mobgap(datasets / "mobgap-lowerback", default_settings)
    assert result["mean_abs_count_error"] <= BASELINE["mobgap_mean_abs_count_error_max"]
    assert result["mean_abs_distance_error"] <= BASELINE["mobgap_mean_abs_distance_error_max"]


def test_lower_back_turn_factor_keeps_the_distance_of_the_steps_a_lower_threshold_finds(
        datasets, default_settings):
    """The waist recipe of the README: ``steps.min_amplitude`` 0.5 finds half the missed
    slow turning steps; without the turn factor they take the distance error to 29 %."""
    lower = settings.with_changes(default_settings, {"steps": {"min_amplitude": 0.5}})
    turned = settings.with_changes(lower, {"step_length": {"turn_scale_deg": 40.0}})
    plain = runner.evaluate_mobgap(datasets / "mobgap-lowerback", lower)
    result = runner.evaluate_mobgap(datasets / "mobgap-lowerback", turned)
    assert result["mean_abs_count_error"] <= 0.101
    assert result["mean_abs_distance_error"] <= 0.173  # 0.172 at the default's k 0.413
    assert plain["mean_abs_distance_error"] > 0.25


def test_competition_waypoints(datasets, default_settings):
    result = runner.evaluate_msft(datasets / "msft-indoor-2020", default_settings)
    assert result["overall_mean"] <= BASELINE["msft_mean_waypoint_error_m_max"]
    assert result["overall_p75"] <= BASELINE["msft_p75_waypoint_error_m_max"]
    matched = result["map_matched"]["overall_mean"]
    assert matched <= BASELINE["msft_map_matched_mean_waypoint_error_m_max"]
    assert matched < result["overall_mean"]
    smoothed = result["map_matched"]["overall_smoothed_mean"]
    assert smoothed <= BASELINE["msft_map_matched_smoothed_mean_waypoint_error_m_max"]
    assert smoothed < matched  # hindsight helps


def test_competition_waypoints_with_each_walks_k_fitted_without_it(datasets, default_settings):
    """The waypoint error no walk's own length has informed (the shared k is fitted on
    the competition walks too)."""
    sets = {"msft-indoor-2020": runner.evaluate_msft(datasets / "msft-indoor-2020",
                                                     default_settings),
            "mobgap-lowerback": runner.evaluate_mobgap(datasets / "mobgap-lowerback",
                                                       default_settings)}
    loo = runner.leave_one_out_k(sets, default_settings.step_length.k)
    assert loo["walks"] == 21
    assert loo["msft_mean_waypoint_error_left_out"] <= \
        BASELINE["msft_left_out_k_mean_waypoint_error_m_max"]
    # the preset's k is the least-squares k of these walks (section 3.1.2), within about 1 %:
    # a change that moves the fit further should refit the preset's k
    assert abs(loo["k_all"] - default_settings.step_length.k) < 0.005


def test_pocket_walking_heading(datasets, default_settings):
    result = runner.evaluate_tyrex(datasets / "tyrex-pocket", default_settings)
    assert result["dist_filter_rmse_deg"] <= BASELINE["tyrex_dist_filter_rmse_deg_max"]
    assert result["nodist_filter_rmse_deg"] <= BASELINE["tyrex_nodist_filter_rmse_deg_max"]
    assert result["dist_gyro_rmse_deg"] <= BASELINE["tyrex_dist_gyro_rmse_deg_max"]
    assert result["nodist_gyro_rmse_deg"] <= BASELINE["tyrex_nodist_gyro_rmse_deg_max"]
    # the filter beats the compass alone, with and without disturbance
    assert result["dist_filter_rmse_deg"] < result["dist_compass_rmse_deg"]
    assert result["nodist_filter_rmse_deg"] < result["nodist_compass_rmse_deg"]


def test_streaming_equals_batch_on_a_real_walk(datasets, default_settings):
    """The live path over a real phone recording gives the batch result to 1e-9."""
    from pdr.formats import read_recording
    from pdr.pipeline.analyze import analyze, make_tracker
    from pdr.pipeline.tracker import StepEvent

    path = next((datasets / "msft-indoor-2020" / "site1-F1" / "path_data_files").glob("*.txt"))
    rec = read_recording(path)
    batch = analyze(rec, default_settings).steps
    tracker = make_tracker(rec, default_settings)
    live = []
    for begin in range(0, len(rec), 10):
        stop = begin + 10
        live += tracker.feed(rec.t[begin:stop], rec.acc[begin:stop], rec.gyro[begin:stop],
                             rec.mag[begin:stop])
    live = [e for e in live + tracker.finish() if isinstance(e, StepEvent)]
    assert len(live) == len(batch) > 20
    for a, b in zip(batch, live, strict=True):
        assert (a.x, a.y, a.heading_deg, a.length_m) == pytest.approx(
            (b.x, b.y, b.heading_deg, b.length_m), abs=1e-9)
