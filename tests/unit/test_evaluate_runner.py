"""Pieces of ``pdr evaluate`` that need no real data."""

import json
import math

import pytest

from pdr.evaluate import runner
from pdr.evaluate.report import write_report
from pdr.settings import preset


def msft_rows(pairs):
    return {"msft-indoor-2020": {"rows": [
        {"walk": f"w{i}", "estimated_distance_m": est, "distance_m": true}
        for i, (est, true) in enumerate(pairs)]}}


def test_leave_one_out_k_recovers_a_consistent_constant():
    # every walk over-estimated by 10 %: the fitted k is k / 1.1 and errors vanish
    sets = msft_rows([(11.0, 10.0), (22.0, 20.0), (33.0, 30.0)])
    loo = runner.leave_one_out_k(sets, 0.5)
    assert loo["k_all"] == pytest.approx(0.5 / 1.1)
    assert loo["mean_abs_distance_error_left_out"] == pytest.approx(0.0, abs=1e-12)


def test_leave_one_out_is_worse_than_fitted_when_walks_disagree():
    sets = msft_rows([(10.0, 10.0), (10.0, 12.0), (10.0, 8.0), (10.0, 11.0)])
    loo = runner.leave_one_out_k(sets, 0.5)
    assert loo["mean_abs_distance_error_left_out"] > loo["mean_abs_distance_error_fitted"]
    assert loo["k_min"] < loo["k_all"] < loo["k_max"]


def test_competition_waypoints_are_scored_with_each_walks_left_out_k():
    """Straight walks east from (2, 3), all over-estimated by 10 %: the k fitted without
    any one of them is k / 1.1, which puts every step back on its waypoint."""
    def walk(i, metres):
        waypoints = [[0.0, 2.0, 3.0], [10.0, 2.0 + metres, 3.0]]
        track = [[t, 2.0 + 1.1 * metres * t / 10.0, 3.0] for t in range(1, 11)]
        return {"walk": f"w{i}", "estimated_distance_m": 1.1 * metres, "distance_m": metres,
                "detail": {"track": track, "waypoints": waypoints}}

    sets = {"msft-indoor-2020": {"rows": [walk(0, 10.0), walk(1, 20.0), walk(2, 15.0)]}}
    loo = runner.leave_one_out_k(sets, 0.5)
    assert loo["msft_mean_waypoint_error_left_out"] == pytest.approx(0.0, abs=1e-9)
    # a walk that the k given fits as it is pulls the other walks' left-out k off theirs
    sets["msft-indoor-2020"]["rows"][2]["estimated_distance_m"] = 15.0
    shifted = runner.leave_one_out_k(sets, 0.5)["msft_mean_waypoint_error_left_out"]
    assert shifted > 0.1


def test_leave_one_out_needs_two_walks():
    assert runner.leave_one_out_k(msft_rows([(1.0, 1.0)]), 0.5) == {"walks": 1}


def test_mobgap_bouts_without_length_are_left_out():
    sets = {"mobgap-lowerback": {"rows": [
        {"recording": "a", "bout": [1.0, 2.0], "distance_m": 3.0, "true_distance_m": math.nan},
        {"recording": "a", "bout": [5.0, 9.0], "distance_m": 3.0, "true_distance_m": 3.3}]}}
    assert runner.leave_one_out_k(sets, 0.5) == {"walks": 1}


def test_without_detail_drops_tracks():
    report = {"sets": {"x": {"rows": [{"a": 1, "detail": {"track": [1, 2]}}]}}}
    assert runner.without_detail(report) == {"sets": {"x": {"rows": [{"a": 1}]}}}


def test_report_is_one_self_contained_page(tmp_path):
    site = tmp_path / "data" / "msft-indoor-2020" / "site1-F1"
    site.mkdir(parents=True)
    (site / "floor_info.json").write_text(json.dumps({"map_info": {"width": 10, "height": 5}}))
    (site / "floor_image.png").write_bytes(b"\x89PNG fake")
    row = {"walk": "w1", "mean": 1.0, "max_position_error_m": 2.0,
           "detail": {"track": [[0, 1, 1], [1, 2, 2]], "waypoints": [[0, 1, 1], [1, 3, 2]]}}
    tyrex = {"walk": "p1", "filter_rmse_deg": 5.0, "compass_rmse_deg": 9.0,
             "gyro_rmse_deg": 7.0, "attitude_floor_rmse_deg": 4.0,
             "detail": {"t": [0.0, 1.0], "truth": [10.0, math.nan],
                        "filter": [11.0, 12.0], "compass": [9.0, 8.0], "gyro": [10.0, 10.5]}}
    report = {"preset": "default", "missing": [],
              "sets": {"msft-indoor-2020": {"rows": [row], "overall_mean": 1.0,
                                            "overall_p75": 1.0, "overall_max": 2.0},
                       "tyrex-pocket": {"rows": [tyrex], **{
                           f"{k}_{s}_rmse_deg": 1.0 for k in ("dist", "nodist")
                           for s in ("filter", "compass", "gyro", "attitude_floor")}}}}
    row.update(distance_m=4.0, estimated_distance_m=4.2, distance_error_rate=0.05,
               p75=1.0, max_position_error_rate=0.5, end_error_rate=0.1)
    tyrex.update(scored_steps=2)
    page = write_report(report, tmp_path / "data", tmp_path / "out")
    text = page.read_text()
    assert text.startswith("<!doctype html>") and text.count("data:image/png;base64,") == 1
    assert text.count('<use href="#floor"') == 1 and "p1: RMSE filter 5.0°" in text
    assert "http" not in text.replace("http-equiv", "")


def test_report_draws_the_hindsight_track_when_there_is_one(tmp_path):
    site = tmp_path / "data" / "msft-indoor-2020" / "site1-F1"
    site.mkdir(parents=True)
    (site / "floor_info.json").write_text(json.dumps({"map_info": {"width": 10, "height": 5}}))
    (site / "floor_image.png").write_bytes(b"\x89PNG fake")
    detail = {"track": [[0, 1, 1], [1, 2, 2]], "waypoints": [[0, 1, 1], [1, 3, 2]]}
    row = {"walk": "w1", "mean": 1.0, "max_position_error_m": 2.0, "distance_m": 4.0,
           "estimated_distance_m": 4.2, "distance_error_rate": 0.05, "p75": 1.0,
           "max_position_error_rate": 0.5, "end_error_rate": 0.1, "detail": detail}
    matched = {"walk": "w1", "mean": 0.8, "p75": 0.9, "max": 1.0, "smoothed_mean": 0.6,
               "detail": {**detail, "smoothed": [[0, 1, 1.5], [1, 2.5, 2]]}}
    report = {"preset": "default", "missing": [],
              "sets": {"msft-indoor-2020": {
                  "rows": [row], "overall_mean": 1.0, "overall_p75": 1.0, "overall_max": 2.0,
                  "map_matched": {"rows": [matched], "overall_mean": 0.8, "overall_p75": 0.9,
                                  "overall_max": 1.0, "overall_smoothed_mean": 0.6,
                                  "overall_smoothed_p75": 0.7, "overall_smoothed_max": 0.9}}}}
    text = write_report(report, tmp_path / "data", tmp_path / "out").read_text()
    assert text.count("stroke-dasharray") == 1 and "with hindsight, mean 0.60 m" in text
    assert "smoothed with hindsight: mean 0.60 m" in text  # the printed summary too


def test_a_set_folder_with_nothing_to_score_is_skipped_or_refused(tmp_path):
    (tmp_path / "oxford-step-counter" / "data").mkdir(parents=True)
    (tmp_path / "tyrex-pocket").mkdir()
    with pytest.raises(runner.PdrError, match=r"no data set could be scored: .*nothing to score"):
        runner.evaluate(tmp_path, preset("default"))


@pytest.mark.parametrize("kept", [0, 1])
def test_a_competition_walk_without_waypoints_to_score_it_is_named(tmp_path, kept):
    """A walk with fewer than two waypoints (the ground truth) was an IndexError or a
    ValueError traceback from the scoring."""
    from pathlib import Path

    tiny = Path(__file__).resolve().parents[1] / "data" / "formats" / "msft" / "tiny_path.txt"
    lines = tiny.read_text(encoding="utf-8").splitlines()
    waypoints = [line for line in lines if "TYPE_WAYPOINT" in line]
    walks = tmp_path / "msft-indoor-2020" / "site1-F1" / "path_data_files"
    walks.mkdir(parents=True)
    walk = walks / "walk.txt"
    walk.write_text("\n".join(line for line in lines if line not in waypoints[kept:]) + "\n",
                    encoding="utf-8")
    with pytest.raises(runner.PdrError, match=rf"walk.txt: {kept} waypoints; scoring a walk "
                       "needs at least 2"):
        runner.evaluate(tmp_path, preset("default"))
