"""The ``pdr`` command as a user runs it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pdr import settings
from pdr.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "recordings" / "demo-synthetic-walk.csv"


def run(*args):
    return subprocess.run([sys.executable, "-m", "pdr.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, check=False)


def test_analyze_json_follows_the_contract(capsys):
    assert main(["analyze", str(DEMO), "--json", "--start", "1,2", "--heading", "90"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"recording", "settings", "summary", "steps"}
    assert data["recording"]["format"] == "pdr-csv"
    assert data["recording"]["sensors"] == ["accelerometer", "gyroscope", "magnetometer"]
    assert data["recording"]["t0"] == 0.0
    assert data["recording"]["sample_rate_hz"] == pytest.approx(50.0)
    assert data["settings"]["preset"] == "default"
    assert data["summary"]["steps"] == len(data["steps"]) > 100
    first = data["steps"][0]
    assert {"t", "x", "y", "length_m", "heading_deg", "disturbed",
            "disturbance_level"} <= set(first)
    assert first["disturbance_level"] in ("low", "medium", "high")
    assert first["x"] > 1.0 and first["y"] == pytest.approx(2.0, abs=0.2)


def test_analyze_prints_a_readable_summary(capsys):
    assert main(["analyze", str(DEMO), "--preset", "thesis"]) == 0
    out = capsys.readouterr().out
    assert "steps" in out and "distance" in out and "preset     thesis" in out


def test_a_walk_without_magnetometer_is_not_said_to_be_low_disturbance(capsys, tmp_path):
    """Every step of an accelerometer-only walk is 'low' for want of a field: the summary
    said 'm2 levels low 114' as if it had measured it."""
    text = DEMO.read_text(encoding="utf-8").splitlines()
    comments = [line for line in text if line.startswith("#")]
    header, *rows = [line for line in text if not line.startswith("#")]
    keep = [i for i, name in enumerate(header.split(",")) if name.startswith(("t", "acc"))]
    lines = comments + [",".join(line.split(",")[i] for i in keep) for line in [header, *rows]]
    walk_ = tmp_path / "acc-only.csv"
    walk_.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert main(["analyze", str(walk_)]) == 0
    out = capsys.readouterr().out
    assert "no magnetometer: no disturbance detection" in out and "m2 levels" not in out
    assert main(["analyze", str(DEMO)]) == 0
    assert "m2 levels low" in capsys.readouterr().out


def test_a_bad_file_is_one_line_on_stderr_and_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,acc_x,acc_y,acc_z\n0.0,1,2\n")
    result = run("analyze", str(bad))
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("pdr: error:")
    assert "Traceback" not in result.stderr and "line 2" in result.stderr


def test_truth_and_no_truth_together_are_refused():
    walk = ROOT / "recordings" / "exp1-building-b.txt"
    result = run("analyze", str(walk), "--truth", str(walk.with_suffix(".truth.json")),
                 "--no-truth")
    assert result.returncode == 2
    assert "not allowed with argument" in result.stderr and "Traceback" not in result.stderr


def test_missing_file(tmp_path):
    result = run("analyze", str(tmp_path / "nope.csv"))
    assert result.returncode == 2 and "no such file" in result.stderr


def test_invalid_settings_file_names_the_field(tmp_path, capsys):
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"steps": {"min_amplitude": -1}}))
    assert main(["analyze", str(DEMO), "--settings", str(path)]) == 2
    assert "steps.min_amplitude" in capsys.readouterr().err


def test_calibrate_fits_k_and_saves_a_profile(tmp_path, capsys):
    profile = tmp_path / "me.json"
    assert main(["analyze", str(DEMO), "--json"]) == 0
    walked = json.loads(capsys.readouterr().out)["summary"]["distance_m"]
    assert main(["calibrate", str(DEMO), "--distance", f"{walked * 1.1}",
                 "--profile", str(profile)]) == 0
    fitted = settings.load(profile).step_length.k
    assert fitted == pytest.approx(settings.preset("default").step_length.k * 1.1, rel=1e-6)


def test_calibrate_fits_k_with_the_turn_factor_on(tmp_path, capsys):
    profile = tmp_path / "me.json"
    settings.save(settings.with_changes(settings.preset("default"),
                                        {"step_length": {"turn_scale_deg": 20.0}}), profile)
    assert main(["analyze", str(DEMO), "--settings", str(profile), "--json"]) == 0
    walked = json.loads(capsys.readouterr().out)["summary"]["distance_m"]
    assert main(["calibrate", str(DEMO), "--distance", f"{walked * 1.1}",
                 "--profile", str(profile)]) == 0
    fitted = settings.load(profile).step_length.k
    assert fitted == pytest.approx(settings.preset("default").step_length.k * 1.1, rel=1e-6)


def test_calibrate_compass_from_a_turn(tmp_path, capsys):
    import numpy as np

    from pdr.formats import write_pdr_csv
    from pdr.samples import Recording

    t = np.arange(0, 20, 0.02)
    a = 2 * np.pi * t / 20
    mag = np.column_stack((8 + 20 * np.cos(a), -3 + 15 * np.sin(a), np.full(t.size, -40.0)))
    acc = np.tile([0.0, 0.0, 9.81], (t.size, 1))
    write_pdr_csv(Recording(t=t, acc=acc, mag=mag), tmp_path / "turn.csv")
    profile = tmp_path / "c.json"
    assert main(["calibrate", str(tmp_path / "turn.csv"), "--compass", "--method", "caruso",
                 "--profile", str(profile)]) == 0
    assert settings.load(profile).compass.hard_iron_uT[:2] == pytest.approx((8.0, -3.0),
                                                                           abs=0.05)


def test_evaluate_without_datasets_is_a_clear_error(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path)]) == 2
    assert "none of the data sets" in capsys.readouterr().err


def test_readme_settings_table_is_current():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert settings.markdown_table() in readme


def test_readme_names_the_commands_ci_runs():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "scripts/test.sh" in readme and "scripts/test.sh" in ci
    assert "scripts/demo.sh" in readme


def test_a_recording_with_waypoints_gets_a_table_4_2_row(tmp_path, capsys):
    """A walk that carries true waypoints starts at the first and is scored against them."""
    import numpy as np

    from pdr.synthetic import walk

    w = walk(duration_s=30.0, rate_hz=50.0)
    rec = w.recording
    lines = ["#\tstartTime:0"]
    for t, a, g, m in zip(rec.t, rec.acc, rec.gyro, rec.mag, strict=True):
        ms = round(1000 * (t + 1.0))
        # the synthetic board is x forward, y left, z up; the phone log is x right, y forward
        lines.append(f"{ms}\tTYPE_ACCELEROMETER\t{-a[1]}\t{a[0]}\t{a[2]}\t3")
        lines.append(f"{ms}\tTYPE_GYROSCOPE\t{-g[1]}\t{g[0]}\t{g[2]}\t3")
        lines.append(f"{ms}\tTYPE_MAGNETIC_FIELD\t{-m[1]}\t{m[0]}\t{m[2]}\t3")
    speed = 0.70 * 1.9  # metres per second of the synthetic walker, heading north
    for t in (1.0, 15.0, 29.0):
        lines.append(f"{int(1000 * (t + 0.5))}\tTYPE_WAYPOINT\t10.0\t{20.0 + speed * (t - 1.0)}")
    path = tmp_path / "walk.txt"
    path.write_text("\n".join(sorted(lines[1:], key=lambda s: int(s.split("\t")[0]))) + "\n")
    assert main(["analyze", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    row = data["table_4_2"]
    assert row["waypoints"] == 3
    assert row["distance_m"] == pytest.approx(speed * 28.0)
    walked = sum(s["length_m"] for s in data["steps"] if 1.5 <= s["t"] <= 29.5)
    assert row["estimated_distance_m"] == pytest.approx(walked)
    assert row["distance_error_rate"] == pytest.approx(abs(walked - row["distance_m"])
                                                       / row["distance_m"])
    assert 0.0 < row["max_position_error_m"] < 0.3 * row["distance_m"]
    assert data["steps"][0]["x"] == pytest.approx(10.0, abs=0.5)
    assert np.isfinite(row["mean"])
    assert not [n for n in data["summary"]["notes"] if "waypoints lie outside" in n]
    # a waypoint after the recording's end is scored, and said so
    late = [*lines[1:], f"{int(1000 * 45.0)}\tTYPE_WAYPOINT\t10.0\t60.0"]
    path.write_text("\n".join(sorted(late, key=lambda s: int(s.split("\t")[0]))) + "\n")
    assert main(["analyze", str(path), "--json"]) == 0
    notes = json.loads(capsys.readouterr().out)["summary"]["notes"]
    assert "1 of the 4 waypoints lie outside the recording's time" in " ".join(notes)


def test_a_demo_walk_is_scored_against_its_truth_and_the_map_helps(capsys):
    walk_ = str(ROOT / "recordings" / "exp1-building-b.txt")
    profile = str(ROOT / "recordings" / "profiles" / "man-waist.json")
    assert main(["analyze", walk_, "--settings", profile, "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main(["analyze", walk_, "--settings", profile, "--json", "--map",
                 str(ROOT / "maps" / "ascom-campus.json")]) == 0
    matched = json.loads(capsys.readouterr().out)
    row, matched_row = plain["truth"]["table_4_2"], matched["truth"]["table_4_2"]
    assert row["distance_error_rate"] < 0.03
    assert matched_row["max_position_error_m"] < row["max_position_error_m"]
    assert matched["settings"]["map_matching"]["enabled"]


def test_a_pipe_or_device_is_refused_not_half_read(tmp_path):
    fifo = tmp_path / "walk.fifo"
    os.mkfifo(fifo)  # nobody writes: reading it would hang
    for path in (str(fifo), "/dev/zero"):
        result = run("analyze", path, "--format", "pdr-csv")
        assert result.returncode == 2 and "not a regular file or folder" in result.stderr
    piped = subprocess.run([sys.executable, "-m", "pdr.cli", "analyze", "/dev/stdin"],
                           input=DEMO.read_bytes(), capture_output=True, cwd=ROOT, check=False)
    assert piped.returncode == 2 and b"save the stream to a file first" in piped.stderr


def test_numbers_given_on_the_command_line_must_be_finite():
    for args in (("analyze", str(DEMO), "--start", "nan,0"), ("analyze", str(DEMO), "--heading",
                                                                "inf"),
                 ("bench", "--hours", "nan"), ("bench", "--devices", "0"),
                 ("bench", "--chunk-s", "0"),
                 ("calibrate", str(DEMO), "--distance", "nan")):
        result = run(*args)
        assert result.returncode == 2 and "Traceback" not in result.stderr, args
        assert "expected" in result.stderr, args


def test_bench_streams_one_sample_at_a_time_as_live(capsys):
    assert main(["bench", "--hours", "0.01", "--devices", "2", "--chunk-s", "0.01"]) == 0
    lines = dict(line.split(None, 1) for line in capsys.readouterr().out.splitlines())
    assert lines["chunk_samples"].strip() == "1" and lines["samples"].strip() == "3600"
    assert float(lines["stream_ms_per_chunk"]) > 0.0


def test_two_walks_of_one_stem_have_truths_of_their_own(tmp_path, capsys):
    from pdr.simulate.truth import truth_path

    assert truth_path("walk.a.txt").name == "walk.a.truth.json"
    assert truth_path("x.truth.json").name == "x.truth.truth.json"  # never itself
    for route, out in (("exp1-building-b", "walk.a.txt"), ("straight-40m", "walk.b.txt")):
        assert main(["simulate", "--map", str(ROOT / "maps" / "ascom-campus.json"), "--route",
                     route, "--out", str(tmp_path / out), "--seed", "1"]) == 0
    capsys.readouterr()
    assert main(["analyze", str(tmp_path / "walk.a.txt"), "--json"]) == 0
    scored = json.loads(capsys.readouterr().out)["truth"]["table_4_2"]
    assert scored["distance_m"] > 60  # exp1's route, not the 40 m one


def test_a_truth_beside_a_recording_is_used_only_for_that_recording(tmp_path, capsys):
    copy = tmp_path / "renamed.txt"
    copy.write_bytes((ROOT / "recordings" / "exp1-building-b.txt").read_bytes())
    (tmp_path / "renamed.truth.json").write_bytes(
        (ROOT / "recordings" / "exp1-building-b.truth.json").read_bytes())
    assert main(["analyze", str(copy), "--json"]) == 0
    captured = capsys.readouterr()
    assert "truth" not in json.loads(captured.out)
    assert "is the truth of exp1-building-b.txt, not of renamed.txt" in captured.err
    # the bundled compass-calibration turn has a calibration truth: analysed without it
    assert main(["analyze", str(ROOT / "recordings" / "compass-calibration.txt")]) == 0


def test_outputs_that_cannot_be_written_are_one_line_errors(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    walk_ = ROOT / "recordings" / "calibration" / "k-man-waist.txt"
    for args in (("calibrate", str(walk_), "--distance", "40", "--profile",
                  str(blocker / "p.json")),
                 ("simulate", "--map", str(ROOT / "maps" / "ascom-campus.json"), "--route",
                  "straight-40m", "--out", str(blocker / "x.txt"))):
        result = run(*args)
        assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
        assert result.stderr.startswith("pdr: error:") and "cannot write" in result.stderr


def test_a_distance_the_steps_cannot_have_walked_is_refused_for_what_it_is(tmp_path):
    """A 40 m walk called 4 km needs k = 44: it was refused as 'invalid settings:
    step_length.k', settings the user never gave."""
    result = run("calibrate", str(ROOT / "recordings" / "calibration" / "k-man-waist.txt"),
                 "--distance", "4000", "--profile", str(tmp_path / "p.json"))
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert "cannot have walked 4000 m" in result.stderr and "settings" not in result.stderr
    assert not (tmp_path / "p.json").exists()


def test_a_compass_calibration_on_a_walk_that_did_not_turn_is_refused(tmp_path):
    result = run("calibrate", str(ROOT / "recordings" / "calibration" / "k-man-waist.txt"),
                 "--compass", "--profile", str(tmp_path / "p.json"))
    assert result.returncode == 2 and "not the Earth's" in result.stderr
    assert not (tmp_path / "p.json").exists()


def test_the_clock_origin_does_not_change_the_result(tmp_path, capsys):
    lines = DEMO.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("t_s"))
    shifted = lines[:header + 1] + [
        ",".join([f"{float(row.split(',')[0]) + 1000.0:.3f}", *row.split(",")[1:]])
        for row in lines[header + 1:]]
    later = tmp_path / "later.csv"
    later.write_text("\n".join(shifted) + "\n")
    results = []
    for path in (DEMO, later):
        assert main(["analyze", str(path), "--json"]) == 0
        results.append(json.loads(capsys.readouterr().out)["summary"])
    assert results[0]["steps"] == results[1]["steps"]
    assert results[0]["distance_m"] == pytest.approx(results[1]["distance_m"], abs=1e-6)


def test_a_compass_fit_on_a_walk_says_it_is_not_to_be_trusted(capsys):
    """A walk through the building fits an ellipsoid of a plausible 25 µT: the field that
    changed under it and its level orientations are said (the fit was printed as good)."""
    assert main(["calibrate", str(ROOT / "recordings" / "exp1-building-b.txt"),
                 "--compass"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in out[1:]] == ["warning", "warning"]
    assert "magnitude varies by 8.7 %" in out[1] and "orientations" in out[2]
    assert main(["calibrate", str(ROOT / "recordings" / "compass-calibration.txt"),
                 "--compass"]) == 0
    assert "warning" not in capsys.readouterr().out


def test_calibrate_keeps_a_partial_profile_partial(tmp_path, capsys):
    profile = tmp_path / "walker.json"
    profile.write_text(json.dumps({"tracking": {"north_deg": 20.0}}))
    assert main(["calibrate", str(DEMO), "--distance", "100", "--profile", str(profile)]) == 0
    saved = json.loads(profile.read_text())
    assert set(saved) == {"tracking", "step_length"} and saved["tracking"]["north_deg"] == 20.0
    assert main(["calibrate", str(DEMO), "--distance", "100", "--profile", str(profile),
                 "--preset", "thesis"]) == 2
    assert "lies over preset 'default', not 'thesis'" in capsys.readouterr().err


@pytest.mark.parametrize("option", ["--settings", "--map", "--truth"])
def test_a_json_number_too_long_to_convert_is_a_clear_error(tmp_path, capsys, option):
    """Python refuses to convert integers of more than 4300 digits (a ValueError that is
    not a JSONDecodeError); every JSON file the command line reads says so in one line."""
    path = tmp_path / "long.json"
    path.write_text('{"format": ' + "1" * 5000 + "}")
    assert main(["analyze", str(DEMO), option, str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pdr: error:") and str(path) in err and "digits" in err


@pytest.mark.parametrize("option", ["--settings", "--map", "--truth"])
def test_a_json_key_given_twice_is_refused_not_settled_silently(tmp_path, capsys, option):
    """Python's JSON keeps the last of two equal keys (other parsers the first); a settings
    file with two "steps" objects ran with the second only, saying nothing."""
    path = tmp_path / "twice.json"
    path.write_text('{"steps": {"min_amplitude": 0.5},\n "extra": {"a": 1, "a": 2}}')
    assert main(["analyze", str(DEMO), option, str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pdr: error:") and str(path) in err
    assert "the key 'a' is given twice in one object" in err


def test_a_person_file_with_a_number_too_long_is_a_clear_error(tmp_path, capsys):
    path = tmp_path / "long.json"
    path.write_text('{"height_m": ' + "1" * 5000 + "}")
    assert main(["simulate", "--map", "ascom-campus", "--route", "straight-40m", "--out",
                 str(tmp_path / "walk.txt"), "--person", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pdr: error:") and str(path) in err and "digits" in err


def test_a_person_file_nested_too_deeply_is_a_clear_error(tmp_path, capsys):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    assert main(["simulate", "--map", "ascom-campus", "--route", "straight-40m", "--out",
                 str(tmp_path / "walk.txt"), "--person", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pdr: error:") and str(path) in err and "nested too deeply" in err


@pytest.mark.parametrize("args", [("--start", "1.7e308,1.7e308"), ("--fix", "5,-1.7e308,1.7e308")])
def test_positions_given_on_the_command_line_must_be_within_the_servers_bounds(args):
    """A finite but huge start or fix overflowed the scoring against the truth (a traceback);
    the server refuses such positions (|x|, |y| over 1e6 m), so does the command line."""
    result = run("analyze", str(ROOT / "recordings" / "exp1-building-b.txt"), "--json", *args)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "expected" in result.stderr and "1e+06" in result.stderr


def test_a_fix_outside_the_recording_is_an_error_not_a_moved_start(capsys):
    walk = str(ROOT / "recordings" / "exp1-building-b.txt")
    assert main(["analyze", walk, "--fix=-5,2,3"]) == 2
    err = capsys.readouterr().err
    assert "fix 1 is at t = -5 s, outside the recording, which runs from" in err


def test_steps_counted_while_standing_at_the_start_are_scored_not_a_crash(tmp_path, capsys):
    """With no amplitude check the walker's standing sway before the truth's start counts
    steps; the Table 4.2 row is still made (it had raised from the scoring)."""
    settings_file = tmp_path / "loose.json"
    settings_file.write_text('{"steps": {"min_amplitude": 0}}', encoding="utf-8")
    code = main(["analyze", str(ROOT / "recordings" / "exp1-building-b.txt"),
                 "--settings", str(settings_file)])
    out = capsys.readouterr().out
    assert code == 0 and "table 4.2" in out


def test_a_north_the_truth_replaces_is_said(tmp_path, capsys):
    settings_file = tmp_path / "north.json"
    settings_file.write_text('{"tracking": {"north_deg": 45}}', encoding="utf-8")
    walk = str(ROOT / "recordings" / "exp1-building-b.txt")
    assert main(["analyze", walk, "--settings", str(settings_file)]) == 0
    assert "North 20° from the walk's ground truth, not the settings' 45°." in \
        capsys.readouterr().out
    # the preset's own value, not set by the caller: nothing to say
    assert main(["analyze", walk]) == 0
    assert "not the settings'" not in capsys.readouterr().out


def test_a_settings_file_and_preset_that_disagree_are_refused_and_errors_name_the_file(
        tmp_path, capsys):
    walk = str(ROOT / "recordings" / "demo-synthetic-walk.csv")
    full = tmp_path / "full.json"
    full.write_text(json.dumps(settings.preset("default").model_dump(mode="json")),
                    encoding="utf-8")
    assert main(["analyze", walk, "--settings", str(full), "--preset", "thesis"]) == 2
    assert f"{full} lies over preset 'default', not 'thesis'" in capsys.readouterr().err
    partial = tmp_path / "partial.json"
    partial.write_text('{"steps": {"min_amplitude": 1.5}}', encoding="utf-8")
    assert main(["analyze", walk, "--settings", str(partial), "--preset", "thesis"]) == 0
    assert "preset     thesis" in capsys.readouterr().out
    bad = tmp_path / "bad.json"
    bad.write_text('{"step_length": {"k": -1}}', encoding="utf-8")
    assert main(["analyze", walk, "--settings", str(bad)]) == 2
    assert f"{bad}: invalid settings: step_length.k" in capsys.readouterr().err


def test_a_distance_too_short_for_the_steps_is_refused(tmp_path):
    """A 40 m walk called 1 m gave k = 0.014 and wrote it."""
    result = run("calibrate", str(ROOT / "recordings" / "calibration" / "k-man-waist.txt"),
                 "--distance", "1", "--profile", str(tmp_path / "p.json"))
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert "52 steps over 1 m would be 0.019 m a step, under 0.1 m" in result.stderr
    assert not (tmp_path / "p.json").exists()


def test_a_fix_no_step_started_from_is_said(capsys):
    walk = str(ROOT / "recordings" / "exp1-building-b.txt")
    assert main(["analyze", walk, "--fix", "70,60,30", "--fix", "20,1,1", "--fix",
                 "20.1,2,2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [f["t"] for f in data["fixes"]] == [20.1]
    notes = data["summary"]["notes"]
    assert "The fix at t = 70 s (60, 30) m moved nothing: it comes after the last step " \
        "(which ends at 68.26 s)." in notes
    assert "The fix at t = 20 s (1, 1) m moved nothing: a later fix before the next step " \
        "replaced it." in notes


def test_every_option_of_every_command_says_what_it_is():
    from pdr.cli import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    missing = [f"{name} {action.option_strings or action.dest}"
               for name, command in commands.items() for action in command._actions
               if action.dest != "help" and not action.help]
    assert missing == []
    # and ends with its default where it has one
    assert "(default: 200)" in commands["bench"].format_help()


def test_evaluate_says_a_file_is_not_a_folder_before_running(capsys):
    readme = str(ROOT / "README.md")
    assert main(["evaluate", readme]) == 2
    assert "README.md: a file, not the folder holding the data sets" in capsys.readouterr().err
    assert main(["evaluate", str(ROOT), "--report", readme]) == 2
    assert "README.md: a file, not a folder for the report" in capsys.readouterr().err


def test_a_map_of_another_site_than_the_truths_is_said(tmp_path, capsys):
    import shutil

    doc = json.loads((ROOT / "maps" / "ascom-campus.json").read_text(encoding="utf-8"))
    shutil.copy(ROOT / "maps" / doc["image"], tmp_path / doc["image"])
    doc["name"] = "other-site"
    (tmp_path / "other-site.json").write_text(json.dumps(doc), encoding="utf-8")
    walk = str(ROOT / "recordings" / "exp1-building-b.txt")
    assert main(["analyze", walk, "--map", str(tmp_path / "other-site.json")]) == 0
    assert "The map 'other-site' is not the one the walk's ground truth was made on " \
        "('ascom-campus')" in capsys.readouterr().out
    assert main(["analyze", walk, "--map", str(ROOT / "maps" / "ascom-campus.json")]) == 0
    assert "is not the one" not in capsys.readouterr().out


def test_analyze_takes_a_bundled_maps_name_as_simulate_does(capsys):
    walk = str(ROOT / "recordings" / "exp1-building-b.txt")
    assert main(["analyze", walk, "--map", "ascom-campus", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["settings"]["tracking"]["north_deg"] == 20.0
    assert main(["analyze", walk, "--map", "nowhere"]) == 2
    assert "nowhere: no such map file, nor a bundled map (bundled: ascom-campus)" in \
        capsys.readouterr().err


def test_a_map_given_as_settings_and_a_failed_compass_fit_name_the_file(capsys):
    walk = str(ROOT / "recordings" / "demo-synthetic-walk.csv")
    campus = str(ROOT / "maps" / "ascom-campus.json")
    assert main(["analyze", walk, "--settings", campus]) == 2
    assert f"{campus}: a map (pdr-map), not settings; give it with --map" in \
        capsys.readouterr().err
    straight = str(ROOT / "recordings" / "calibration" / "k-man-waist.txt")
    assert main(["calibrate", straight, "--compass"]) == 2
    assert f"{straight}: the fitted field is" in capsys.readouterr().err


def test_an_unknown_mounting_a_recording_declares_names_the_recording(tmp_path, capsys):
    rows = "".join(f"{i * 0.02:.2f},0,0,9.8\n" for i in range(200))
    walk = tmp_path / "badmount.csv"
    walk.write_text(f"# mounting: nonsense\nt_s,acc_x,acc_y,acc_z\n{rows}", encoding="utf-8")
    assert main(["analyze", str(walk)]) == 2
    assert "badmount.csv: the recording declares an unknown mounting 'nonsense'" in \
        capsys.readouterr().err
