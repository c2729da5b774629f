"""Whole simulated walks: reproducible, consistent with their truth, written, read and scored."""

import argparse
import math

import numpy as np
import pytest

from pdr import settings
from pdr.errors import PdrError
from pdr.formats import read_recording
from pdr.maps import MapError
from pdr.pipeline import compass
from pdr.pipeline.analyze import analyze
from pdr.pipeline.step_length import fit_k
from pdr.simulate import PERSONS, load_truth, score, simulate, site_settings, start_of
from pdr.simulate.campus import campus_map
from pdr.simulate.cli import add_parser
from pdr.simulate.score import score_json, score_lines
from pdr.simulate.truth import TruthError, truth_path
from pdr.simulate.turn import simulate_turn
from pdr.simulate.writer import PDR_CSV, SUFFIXES, WriteError, available_formats, write_walk

ONE_FILE = {fmt for fmt, suffix in SUFFIXES.items() if suffix}

MAP = campus_map()


@pytest.fixture(scope="module")
def straight():
    return simulate(MAP, "straight-40m", PERSONS["man"], "waist", 3, name="straight")


def analysed(sim, k=None):
    changes = site_settings(sim.truth)
    if k is not None:
        changes["step_length"] = {"k": k}
    used = settings.with_changes(settings.preset("default"), changes)
    start, heading = start_of(sim.truth)
    return analyze(sim.recording, used, start=start, heading_deg=heading)


def test_a_walk_and_its_truth_agree(straight):
    rec, truth = straight.recording, straight.truth
    assert rec.meta["placement"] == "waist" and rec.meta["mounting"] == "inemo-waist"
    assert rec.sample_rate_hz == pytest.approx(50.0, rel=0.01)
    assert rec.duration_s == pytest.approx(truth.duration_s, abs=0.05)
    assert (truth.start.x, truth.start.y, truth.start.heading_deg) == (10.0, 8.0, 90.0)
    assert truth.walked_distance_m == pytest.approx(40.0, abs=0.2)
    assert sum(s.length_m for s in truth.steps) == pytest.approx(truth.walked_distance_m,
                                                                 abs=0.01)
    ends = [s.t_end for s in truth.steps]
    assert ends == sorted(ends) and truth.steps[0].t_start == truth.start.t
    assert math.dist((truth.steps[-1].x, truth.steps[-1].y), (50.0, 8.0)) < 0.1
    assert all(abs(s.heading_deg - 90.0) < 8.0 for s in truth.steps)
    assert truth.disturbed_steps == 0 and truth.device.mounting == "inemo-waist"
    assert {s.foot for s in truth.steps[:2]} == {"left", "right"}


def test_the_same_seed_gives_the_same_walk(straight):
    again = simulate(MAP, "straight-40m", PERSONS["man"], "waist", 3, name="straight")
    other = simulate(MAP, "straight-40m", PERSONS["man"], "waist", 4, name="straight")
    assert np.array_equal(again.recording.acc, straight.recording.acc)
    assert np.array_equal(again.recording.mag, straight.recording.mag)
    assert again.truth == straight.truth
    assert not np.array_equal(other.recording.acc[:500], straight.recording.acc[:500])


def test_the_pipeline_counts_the_steps_and_k_fits_the_walker(straight):
    result = analysed(straight)
    assert abs(len(result.steps) - len(straight.truth.steps)) <= 3
    k = fit_k([[s.a_max - s.a_min for s in result.steps]], [straight.truth.walked_distance_m])
    other = simulate(MAP, "straight-40m", PERSONS["man"], "waist", 8, name="again")
    assert analysed(other, k).distance_m == pytest.approx(other.truth.walked_distance_m,
                                                          rel=0.05)


def test_a_disturbed_walk_marks_its_disturbed_steps_near_the_zones():
    sim = simulate(MAP, "exp3-building-c", PERSONS["woman"], "waist", 1, name="c")
    disturbed = [s for s in sim.truth.steps if s.disturbed]
    assert len(disturbed) > 20
    assert all(s.zone and s.zone.startswith("C-column") for s in disturbed)
    assert all(s.deflection_deg >= 10.0 or s.magnitude_deviation_uT >= 5.0 for s in disturbed)
    clean = [s for s in sim.truth.steps if not s.disturbed]
    assert all(s.zone is None for s in clean)
    assert max(s.deflection_deg for s in disturbed) > 20.0


@pytest.mark.parametrize("suffix", [".rec", ".zip"])
def test_written_and_read_back(straight, tmp_path, suffix):
    """In every format; a ``.zip`` path zipped (it had made a folder named ``walk.zip``)."""
    for fmt in available_formats():
        out = tmp_path / f"walk-{fmt}{suffix}"
        path, truth_file, truth = write_walk(straight.recording, straight.truth, out, fmt)
        assert truth_file == tmp_path / f"walk-{fmt}.truth.json"
        assert load_truth(truth_file) == truth and truth.recording_format == fmt
        back = read_recording(path)
        assert back.format == fmt and path.is_file() == (suffix == ".zip" or fmt in ONE_FILE)
        exact = fmt != PDR_CSV
        for name in ("t", "acc", "gyro", "mag"):
            assert np.allclose(getattr(back, name), getattr(straight.recording, name),
                               atol=0.0 if exact else 1e-6, rtol=1e-12 if exact else 0.0), \
                (fmt, name)
    with pytest.raises(WriteError, match="cannot write format"):
        write_walk(straight.recording, straight.truth, tmp_path / "x", "wav")


def test_truth_files_are_checked(tmp_path):
    path = tmp_path / "x.truth.json"
    path.write_text('{"format": "something"}', encoding="utf-8")
    with pytest.raises(TruthError, match="not a simulator ground truth"):
        load_truth(path)
    assert truth_path(tmp_path / "walk.csv") == tmp_path / "walk.truth.json"


def test_a_score_has_table_4_2s_fields(straight):
    analysis = analysed(straight, k=0.55)  # about the man's k (the default is a phone's)
    result = score(analysis, straight.truth)
    row = result.table
    assert row["distance_m"] == straight.truth.walked_distance_m
    assert row["estimated_distance_m"] == analysis.distance_m
    # the compass is not calibrated here; the gyro-aided tilt costs this straight waist walk
    # (9.7 % with the plain low-pass, 11.1 % with it)
    assert 0.0 <= row["max_position_error_rate"] < 0.15
    assert result.rate.disturbed == 0 and math.isnan(result.rate.detection_rate)
    assert result.rate.clean + result.rate.after_disturbance == len(analysis.steps)
    text = "\n".join(score_lines(result))
    assert "table 4.2" in text and "rate det." in text
    assert score_json(result)["detectors"]["rate"]["detection_rate"] is None


def test_a_compass_calibration_turn_lets_the_ellipsoid_fit_find_the_iron():
    run = simulate_turn(MAP, 1)
    fitted = compass.fit_ellipsoid(run.recording.mag)
    assert fitted.hard_iron_uT == pytest.approx(run.truth.device.hard_iron_uT, abs=0.5)
    assert fitted.field_uT == pytest.approx(np.linalg.norm(run.truth.field_uT), rel=0.03)
    assert run.recording.duration_s > 40.0


def test_the_command(tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="pdr")
    add_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "walk.csv"
    args = parser.parse_args(["simulate", "--map", "ascom-campus", "--route", "straight-40m",
                              "--out", str(out), "--seed", "5", "--format", PDR_CSV,
                              "--person", "woman", "--placement", "side-pocket"])
    assert args.func(args) == 0
    assert out.exists() and (tmp_path / "walk.truth.json").exists()
    assert "steps" in capsys.readouterr().out
    truth = load_truth(tmp_path / "walk.truth.json")
    assert truth.device.mounting == "matrix" and truth.person.name == "woman"
    assert read_recording(out).meta["mounting_matrix"] == [list(r) for r in
                                                           truth.device.mounting_matrix]
    bad = parser.parse_args(["simulate", "--map", "ascom-campus", "--route", "nowhere",
                             "--out", str(out)])
    with pytest.raises(PdrError, match="no route 'nowhere'"):
        bad.func(bad)
    missing = parser.parse_args(["simulate", "--map", "atlantis", "--route", "x",
                                 "--out", str(out)])
    with pytest.raises(MapError, match="bundled: ascom-campus"):
        missing.func(missing)
