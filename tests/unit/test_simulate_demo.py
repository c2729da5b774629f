"""The bundled demo content: present, small, consistent with its truth, and regenerable."""

from pathlib import Path

import pytest

from pdr import settings
from pdr.formats import read_recording
from pdr.simulate import PERSONS, load_truth, simulate
from pdr.simulate.campus import EXPERIMENT_DISTANCES_M, campus_map
from pdr.simulate.demo import EXPERIMENTS, LONG_WALK, recording_file
from pdr.simulate.sensors import make_board
from pdr.simulate.truth import truth_path
from pdr.simulate.writer import write_walk

ROOT = Path(__file__).resolve().parents[2]
RECORDINGS = ROOT / "recordings"


def test_all_of_recordings_is_well_under_20_mb():
    total = sum(p.stat().st_size for p in RECORDINGS.rglob("*") if p.is_file())
    assert total < 10e6


@pytest.mark.parametrize("spec", [*EXPERIMENTS, LONG_WALK], ids=lambda s: s.name)
def test_each_walk_has_its_truth_and_reads(spec):
    path = recording_file(RECORDINGS, spec.name)
    truth = load_truth(truth_path(path))
    assert truth.recording == path.name and truth.seed == spec.seed
    assert truth.person.name == spec.person and truth.device.placement == spec.placement
    recording = read_recording(path)
    assert recording.duration_s == pytest.approx(truth.duration_s, abs=0.1)
    assert path.name in (RECORDINGS / "README.md").read_text(encoding="utf-8")


def test_the_readme_names_every_bundled_recording():
    readme = (RECORDINGS / "README.md").read_text(encoding="utf-8")
    bundled = [p for p in RECORDINGS.rglob("*") if p.suffix in (".txt", ".csv")]
    assert bundled
    for path in bundled:
        assert f"`{path.relative_to(RECORDINGS).as_posix()}`" in readme, path.name


def test_the_experiments_mirror_table_4_2_and_the_long_walk_is_long():
    lengths = [load_truth(truth_path(recording_file(RECORDINGS, s.name))).route_length_m
               for s in EXPERIMENTS]
    assert lengths == pytest.approx(list(EXPERIMENT_DISTANCES_M))
    assert {s.person for s in EXPERIMENTS} == {"man", "woman"}
    assert {s.placement for s in EXPERIMENTS} >= {"waist", "front-pocket"}
    long_walk = load_truth(truth_path(recording_file(RECORDINGS, LONG_WALK.name)))
    assert long_walk.duration_s >= 600.0


def test_the_calibration_recordings_and_profiles_are_there():
    assert recording_file(RECORDINGS, "compass-calibration").is_file()
    for spec in EXPERIMENTS:
        profile = settings.load(RECORDINGS / "profiles" / f"{spec.profile}.json")
        assert profile.step_length.k != settings.preset("default").step_length.k
        assert any(profile.compass.hard_iron_uT)
        assert recording_file(RECORDINGS / "calibration", f"k-{spec.profile}").is_file()


def test_a_committed_walk_is_regenerated_byte_for_byte(tmp_path):
    spec = EXPERIMENTS[0]
    committed = recording_file(RECORDINGS, spec.name)
    truth = load_truth(truth_path(committed))
    sim = simulate(campus_map(), spec.route, PERSONS[spec.person], spec.placement, spec.seed,
                   board=make_board(truth.device.board), name=spec.name,
                   map_file=truth.site.map_file, made_by=truth.made_by)
    path, truth_file, _ = write_walk(sim.recording, sim.truth, tmp_path / committed.name,
                                     truth.recording_format)
    assert path.read_bytes() == committed.read_bytes(), \
        "recordings/ is stale: run python -m pdr.simulate.demo"
    assert truth_file.read_bytes() == truth_path(committed).read_bytes()


def test_experiment_1_walked_again_without_the_disturbance_zones_is_scored():
    from pdr.simulate.demo import disturbance_free_table

    header, rule, row = disturbance_free_table(ROOT, EXPERIMENTS[:1])
    assert header.startswith("| exp. |") and rule.startswith("|---")
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[0] == "1" and cells[1].startswith("exp1-building-b")
    # the walk the zones disturbed least: within the 3 % without them
    assert float(cells[2].rstrip(" %")) <= 3.0 and float(cells[4].rstrip(" %")) <= 3.0
