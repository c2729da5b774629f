"""Ground-truth readers on the real shared recordings (skipped when ``../shared`` is absent).

Sources: Oxford step counter (CC BY 4.0), Mobilise-D mobgap example data (Apache-2.0),
Microsoft Indoor Location Competition 2020 (MIT), Tyrex attitude benchmark (CeCILL 2.1).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pdr.evaluate.groundtruth import (
    MOBGAP_SYSTEMS,
    mobgap_bouts,
    mobgap_imu_for,
    msft_waypoints,
    oxford_stats,
    oxford_steps,
    tyrex_optical,
)
from pdr.evaluate.metrics import walking_direction_deg

DATASETS = Path(__file__).resolve().parents[2].parent / "shared" / "datasets"
TYREX_WALKS = ("Guillaume_Nexus5_Dist_FrontPocket", "Guillaume_Nexus5_NoDist_FrontPocket",
               "Jakob_Nexus5_Dist_BackPocket", "Jakob_Nexus5_NoDist_BackPocket")


def _set(name: str) -> Path:
    """A data set folder, or a skip saying why it is missing."""
    folder = DATASETS / name
    if not folder.is_dir():
        pytest.skip(f"{folder} is absent (a clone without ../shared/datasets): real-data "
                    "ground-truth test skipped")
    return folder


# --- Oxford ----------------------------------------------------------------------------------


def test_oxford_edge_counts_equal_stats_for_all_walks() -> None:
    root = _set("oxford-step-counter")
    stats = oxford_stats(root / "stats.csv")
    walks = sorted(p for p in (root / "data").iterdir() if p.is_dir())
    assert len(walks) == 13 and {w.name for w in walks} == set(stats)
    counts = {w.name: oxford_steps(w).count for w in walks}
    assert counts == stats


def test_oxford_steps_on_the_accelerometer_clock() -> None:
    root = _set("oxford-step-counter")
    for walk in sorted((root / "data").iterdir()):
        lines = (walk / "accelerometer.csv").read_text().split()
        first, last = (int(lines[i].split(",")[0]) / 1e9 for i in (0, -1))
        steps = oxford_steps(walk)
        assert first <= steps.times_s[0] and steps.times_s[-1] <= last, walk.name
        assert np.all(np.diff(steps.times_s) > 0), walk.name


# --- Mobilise-D ------------------------------------------------------------------------------


def _references() -> list[Path]:
    return sorted(_set("mobgap-lowerback").glob("*_reference.json"))


@pytest.mark.parametrize("system", MOBGAP_SYSTEMS)
def test_mobgap_bouts_within_imu_time_range(system: str) -> None:
    total = 0
    for reference in _references():
        imu = mobgap_imu_for(reference)
        t = np.loadtxt(imu, delimiter=",", skiprows=1, usecols=0)
        for bout in mobgap_bouts(reference, system):
            contacts = bout.known_contacts_s
            assert t[0] <= bout.start_s < bout.end_s <= t[-1], reference.name
            assert bout.start_s <= contacts[0] and contacts[-1] <= bout.end_s, reference.name
            total += 1
    assert total >= 8


def test_mobgap_stereophoto_step_lengths_pair_the_contacts() -> None:
    for reference in _references():
        for bout in mobgap_bouts(reference, "Stereophoto"):
            if bout.step_lengths_m.size:
                assert bout.step_lengths_m.size == bout.initial_contacts_s.size - 1


def test_mobgap_length_and_nan_contacts() -> None:
    (reference,) = [r for r in _references() if r.name.startswith("HA_001_TimeMeasure1_Test5_"
                                                                  "Trial1")]
    (bout,) = mobgap_bouts(reference, "INDIP")
    assert bout.length_m == pytest.approx(5.0123235091487235)
    test11 = [r for r in _references() if "Test11" in r.name]
    contacts = np.concatenate([b.initial_contacts_s for r in test11 for b in mobgap_bouts(r)])
    assert np.isnan(contacts).any()  # the files hold NaN contacts, kept in place


# --- MSFT ------------------------------------------------------------------------------------


def test_msft_ten_walks_have_waypoints_on_the_map() -> None:
    site = _set("msft-indoor-2020") / "site1-F1"
    info = json.loads((site / "floor_info.json").read_text())["map_info"]
    files = sorted((site / "path_data_files").glob("*.txt"))
    assert len(files) == 10
    for file in files:
        waypoints = msft_waypoints(file)
        assert waypoints.shape[0] >= 2 and waypoints.shape[1] == 3, file.name
        assert np.all(np.diff(waypoints[:, 0]) > 0), file.name
        assert np.all((waypoints[:, 1] >= 0) & (waypoints[:, 1] <= info["width"])), file.name
        assert np.all((waypoints[:, 2] >= 0) & (waypoints[:, 2] <= info["height"])), file.name
        start = next(int(line.split(":")[1]) for line in file.read_text().splitlines()
                     if "startTime:" in line) / 1000
        assert 0 <= waypoints[0, 0] - start < 1, file.name  # seconds = unix_ms / 1000


# --- Tyrex -----------------------------------------------------------------------------------


@pytest.mark.parametrize("walk", TYREX_WALKS)
def test_tyrex_rotations_orthonormal_and_alignment_applied(walk: str) -> None:
    folder = _set("tyrex-pocket") / walk
    track = tyrex_optical(folder)
    rotation = track.rotation
    assert np.abs(rotation @ rotation.transpose(0, 2, 1) - np.eye(3)).max() < 1e-5
    assert np.allclose(np.linalg.det(rotation), 1.0, atol=1e-5)
    raw = np.genfromtxt(folder / "mocap.csv", delimiter=",", skip_header=1)
    alignment = float((folder / "timeAlignment.txt").read_text())
    complete = np.isfinite(raw).all(axis=1)
    assert track.dropped_rows == np.count_nonzero(~complete)
    assert np.array_equal(track.t_phone_s, raw[complete, 0] - alignment)
    # the file's roll/pitch/yaw are intrinsic x-y-z angles of the column-by-column matrix
    from_angles = Rotation.from_euler("XYZ", raw[complete, 13:16], degrees=True).as_matrix()
    assert np.abs(from_angles - rotation).max() < 1e-4


def test_tyrex_jakob_recordings_have_dropouts() -> None:
    root = _set("tyrex-pocket")
    dropped = {w: tyrex_optical(root / w).dropped_rows for w in TYREX_WALKS}
    assert dropped == {TYREX_WALKS[0]: 0, TYREX_WALKS[1]: 0, TYREX_WALKS[2]: 108,
                       TYREX_WALKS[3]: 43}


@pytest.mark.parametrize("walk", TYREX_WALKS)
def test_tyrex_mocap_up_is_the_accelerometers_gravity_axis(walk: str) -> None:
    folder = _set("tyrex-pocket") / walk
    track = tyrex_optical(folder)
    acc = np.loadtxt(folder / "accelerometer.txt")
    # 1-s means of the accelerometer ≈ the reaction to gravity, pointing up
    edges = np.arange(track.t_phone_s[0], track.t_phone_s[-1] - 1.0, 1.0)
    bins = np.searchsorted(acc[:, 0], edges)
    mean = np.add.reduceat(acc[:, 1:4], bins)[:-1] / np.diff(bins)[:, None]
    at = np.searchsorted(track.t_phone_s, edges[:-1] + 0.5)
    up_in_phone = track.rotation[at, 2, :]  # Rᵀ e_z: mocap +z seen in phone axes
    cosine = np.sum(mean * up_in_phone, axis=1) / np.linalg.norm(mean, axis=1)
    assert np.median(np.degrees(np.arccos(np.clip(cosine, -1, 1)))) < 12
    spread = track.position_m.std(axis=0)  # z is vertical: nearly constant pocket height
    assert spread[2] < 0.05 and min(spread[0], spread[1]) > 0.5


def test_tyrex_walking_direction_defined_while_walking() -> None:
    track = tyrex_optical(_set("tyrex-pocket") / TYREX_WALKS[0])
    times = np.arange(track.t_phone_s[0] + 5, track.t_phone_s[-1] - 5, 0.5)
    direction = walking_direction_deg(track, times)
    assert np.mean(np.isnan(direction)) < 0.05
    finite = direction[np.isfinite(direction)]
    assert np.all((finite >= 0) & (finite < 360))
