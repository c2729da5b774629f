import json
import re
from typing import Any

import pytest

from pdr import settings
from pdr.errors import SettingsError


def test_presets_differ_where_the_readme_says():
    thesis, default = settings.preset("thesis"), settings.preset("default")
    assert thesis.smoothing.signal == "body_z" and default.smoothing.signal == "gravity"
    assert thesis.tilt.mode == "initial" and thesis.tilt.method == "caruso"
    assert thesis.gyro.yaw == "body_z" and thesis.disturbance.gate == "rate"
    assert thesis.continuity.method == "thesis"


def test_unknown_key_is_an_error_naming_it():
    with pytest.raises(SettingsError, match=r"steps\.min_intervall_s"):
        settings.from_dict({"steps": {"min_intervall_s": 0.3}})


def test_out_of_range_value_names_field_and_bound():
    with pytest.raises(SettingsError, match=r"steps.min_interval_s.*less than or equal to 2"):
        settings.from_dict({"steps": {"min_interval_s": 5}})


@pytest.mark.parametrize(("changes", "says"), [
    ({"steps": {"min_amplitude": float("nan")}}, r"steps\.min_amplitude: Input should be a finite"),
    ({"compass": {"hard_iron_uT": [0.0, float("inf"), 0.0]}},
     r"compass\.hard_iron_uT\.1: .*finite"),
    ({"compass": {"soft_iron": [[1e308, 0, 0], [0, 1, 0], [0, 0, 1]]}},
     r"compass\.soft_iron\.0\.0: .*less than or equal to 100"),
    ({"mounting": {"preset": "matrix", "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 0]]}},
     r"mounting: .*rotation or reflection \(orthonormal rows, \|det\| = 1\)"),
    # a shear: |det| = 1, but body x would be device x + y, 1.4 times too long
    ({"mounting": {"preset": "matrix", "matrix": [[1, 1, 0], [0, 1, 0], [0, 0, 1]]}},
     r"mounting: .*rotation or reflection"),
    ({"mounting": {"preset": "matrix"}}, r"mounting: .*matrix is not set"),
    ({"compass": {"soft_iron": [[0, 0, 0], [0, 0, 0], [0, 0, 0]]}},
     r"soft_iron must be invertible"),
    ({"disturbance": {"m2_medium_uT": 20.0}}, r"m2_medium_uT \(20\) must not exceed m2_high_uT"),
    ({"steps": {"min_interval_s": 2.0, "max_duration_s": 0.2}},
     r"min_interval_s \(2 s\) must be shorter than max_duration_s"),
])
def test_values_no_stage_can_use_are_refused_naming_the_field(changes, says):
    with pytest.raises(SettingsError, match=says):
        settings.from_dict(changes)


def test_a_mounting_matrix_may_be_a_reflection():
    flu = [[1, 0, 0], [0, -1, 0], [0, 0, 1]]
    assert settings.from_dict({"mounting": {"preset": "matrix", "matrix": flu}}).mounting.matrix


def test_unknown_preset():
    with pytest.raises(SettingsError, match="unknown preset"):
        settings.preset("fastest")


def test_settings_are_frozen():
    s = settings.preset("default")
    with pytest.raises(Exception, match="frozen"):
        s.steps.min_interval_s = 0.1  # type: ignore[misc]


def test_json_round_trip(tmp_path):
    s = settings.with_changes(settings.preset("thesis"), {"step_length": {"k": 0.61}})
    path = tmp_path / "profile.json"
    settings.save(s, path)
    assert settings.load(path) == s


def test_partial_file_lies_over_its_preset(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"preset": "thesis", "kalman": {"r_deg2": 50}}))
    s = settings.load(path)
    assert s.kalman.r_deg2 == 50 and s.tilt.method == "caruso"


def test_bad_json_says_where(tmp_path):
    path = tmp_path / "p.json"
    path.write_text('{"kalman": ')
    with pytest.raises(SettingsError, match="line 1"):
        settings.load(path)


@pytest.mark.parametrize("name", [["thesis"], {"name": "thesis"}, 3])
def test_a_preset_that_is_not_a_name_is_refused(tmp_path, name):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"preset": name}))
    with pytest.raises(SettingsError, match="unknown preset"):
        settings.load(path)


@pytest.mark.parametrize(("tree", "where"), [
    ({"step_length": {"k": "0.5"}}, "step_length.k"),
    ({"step_length": {"k": True}}, "step_length.k"),
    ({"map_matching": {"enabled": "yes"}}, "map_matching.enabled"),
    ({"map_matching": {"enabled": 1}}, "map_matching.enabled"),
    ({"map_matching": {"particles": 300.0}}, "map_matching.particles"),
    ({"compass": {"hard_iron_uT": ["1", 0, 0]}}, "compass.hard_iron_uT.0"),
])
def test_a_value_of_the_wrong_json_type_is_refused_not_converted(tree: dict[str, Any],
                                                                  where: str) -> None:
    # "k": true was k = 1.0, "k": "0.5" was 0.5 and "enabled": "yes" was true, silently
    with pytest.raises(SettingsError, match=re.escape(where)):
        settings.from_dict(tree)


def test_json_numbers_and_arrays_are_what_they_say() -> None:
    s = settings.from_dict({"step_length": {"k": 1}, "compass": {"hard_iron_uT": [1, 2, 3]},
                            "mounting": {"preset": "matrix",
                                         "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}})
    assert s.step_length.k == 1.0 and isinstance(s.step_length.k, float)
    assert s.compass.hard_iron_uT == (1.0, 2.0, 3.0)
    assert settings.with_changes(s, {"kalman": {"r_deg2": 150}}).kalman.r_deg2 == 150.0
