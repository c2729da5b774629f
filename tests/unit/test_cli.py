"""The ``pdr`` command as a user runs it."""

import json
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


def test_a_bad_file_is_one_line_on_stderr_and_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,acc_x,acc_y,acc_z\n0.0,1,2\n")
    result = run("analyze", str(bad))
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("pdr: error:")
    assert "Traceback" not in result.stderr and "line 2" in result.stderr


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
