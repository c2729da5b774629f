import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pdr.cli import COMPASS_FITS
from pdr.errors import PipelineError
from pdr.pipeline import compass
from pdr.pipeline.tilt import level_caruso, level_projection, roll_pitch
from pdr.settings import Compass

# World frame for these tests: forward-right-up of a level walker heading magnetic north.
FIELD_WORLD = np.array([20.0, 0.0, -45.0])  # north, east(right), up: dips downwards


def body_view(heading_deg, roll_deg, pitch_deg):
    """Gravity reaction and field as a tilted FRU body sees them (built with scipy)."""
    # heading turns right about up; pitch lifts the nose (about right); roll lifts the right
    # side (about forward). FRU is left-handed, so build in FLU (right-handed) and flip y.
    flip = np.diag([1.0, -1.0, 1.0])
    r = Rotation.from_euler("ZYX", [-heading_deg, -pitch_deg, -roll_deg], degrees=True)
    world_to_body = r.inv().as_matrix()
    up = flip @ world_to_body @ np.array([0.0, 0.0, 9.81])
    field = flip @ world_to_body @ flip @ FIELD_WORLD
    return up[None, :], field[None, :]


@pytest.mark.parametrize("heading", [0.0, 45.0, 135.0, 270.0])
@pytest.mark.parametrize(("roll", "pitch"), [(0, 0), (20, 0), (0, -25), (15, 30), (-40, 10),
                                             (150, 0), (-120, 30), (90, 20), (180, -40)])
def test_projection_heading_is_exact_for_any_tilt(heading, roll, pitch):
    up, field = body_view(heading, roll, pitch)
    levelled = level_projection(field, up / np.linalg.norm(up))
    error = (math.degrees(compass.heading(levelled)[0]) - heading + 180.0) % 360.0 - 180.0
    assert error == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize(("roll", "pitch"), [(20, 0), (0, -25), (35, 0)])
def test_caruso_is_exact_for_single_axis_tilts(roll, pitch):
    up, field = body_view(60.0, roll, pitch)
    beta, alpha = roll_pitch(up)
    assert math.degrees(beta[0]) == pytest.approx(roll)
    assert math.degrees(alpha[0]) == pytest.approx(pitch)
    levelled = level_caruso(field, up)
    assert math.degrees(compass.heading(levelled)[0]) == pytest.approx(60.0, abs=1e-6)
    assert levelled[0, 2] == pytest.approx(-45.0)


def test_caruso_is_approximate_for_combined_tilts():
    up, field = body_view(60.0, 25.0, 25.0)
    error = math.degrees(compass.heading(level_caruso(field, up))[0]) - 60.0
    assert 0.01 < abs(error) < 15.0


def test_heading_is_clockwise_from_north():
    # forward/right components of the field: north ahead -> 0; north on the left -> 90°
    levelled = np.array([[1.0, 0.0], [0.0, -1.0], [-1.0, 0.0], [0.0, 1.0]])
    assert np.degrees(compass.heading(levelled)) == pytest.approx([0, 90, 180, 270])


def ring(center, scales, n=360):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack((center[0] + scales[0] * np.cos(a), center[1] + scales[1] * np.sin(a),
                            np.full(n, center[2])))


def test_caruso_fit_eqs_2_11_to_2_16():
    mag = ring((5.0, -3.0, 0.0), (20.0, 10.0))
    fit = compass.fit_caruso(mag)
    assert fit.hard_iron_uT[:2] == pytest.approx((5.0, -3.0))
    assert fit.soft_iron[0][0] == 1.0 and fit.soft_iron[1][1] == pytest.approx(2.0)
    calibrated = compass.calibrate(mag, Compass.model_validate_json(
        json.dumps(fit.as_settings())))
    radii = np.hypot(calibrated[:, 0], calibrated[:, 1])
    assert radii == pytest.approx(np.full(len(mag), 20.0))


def test_ellipsoid_fit_recovers_hard_and_soft_iron():
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(500, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    distortion = np.array([[1.2, 0.1, 0.0], [0.1, 0.9, 0.05], [0.0, 0.05, 1.05]])
    offset = np.array([10.0, -4.0, 7.0])
    mag = 50.0 * directions @ distortion.T + offset
    fit = compass.fit_ellipsoid(mag)
    assert fit.hard_iron_uT == pytest.approx(tuple(offset), abs=1e-6)
    calibrated = compass.calibrate(mag, Compass.model_validate_json(
        json.dumps(fit.as_settings())))
    norms = np.linalg.norm(calibrated, axis=1)
    assert norms.std() / norms.mean() < 1e-6


def test_ellipse_fit_undoes_a_soft_iron_turned_in_the_plane():
    # a level turn whose ellipse is stretched along 30°: Caruso's axis-aligned scale factors
    # cannot undo it, the least-squares ellipse can (z is left as it is)
    turn = np.radians(30.0)
    rotate = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    stretch = rotate @ np.diag([1.3, 0.8]) @ rotate.T
    a = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    horizontal = 20.0 * np.column_stack((np.cos(a), np.sin(a))) @ stretch.T + [4.0, -6.0]
    mag = np.column_stack((horizontal, np.full(len(a), -40.0)))
    fit = compass.fit_ellipse(mag)
    assert fit.method == "ellipse" and fit.hard_iron_uT == pytest.approx((4.0, -6.0, 0.0))
    calibrated = fit.apply(mag)
    radii = np.hypot(calibrated[:, 0], calibrated[:, 1])
    assert radii.std() / radii.mean() < 1e-9
    assert radii.mean() == pytest.approx(fit.field_uT)
    assert calibrated[:, 2] == pytest.approx(mag[:, 2])
    caruso = compass.fit_caruso(mag).apply(mag)
    assert np.hypot(caruso[:, 0], caruso[:, 1]).std() > 1.0
    assert tuple(sorted(compass.FITS)) == COMPASS_FITS  # pdr calibrate --method offers each
    with pytest.raises(PipelineError, match=r"horizontal field is 2\.0 µT"):
        compass.fit_ellipse(level_turn(360.0, field_uT=2.0))
    with pytest.raises(PipelineError, match="do not lie on an ellipse"):
        compass.fit_ellipse(np.column_stack((np.linspace(0, 50, 100), np.linspace(0, 20, 100),
                                             np.zeros(100))))


def test_a_device_that_did_not_turn_cannot_be_calibrated():
    with pytest.raises(PipelineError, match="did not turn"):
        compass.fit_caruso(np.tile([1.0, 2.0, 3.0], (50, 1)))


def level_turn(degrees: float, field_uT: float = 45.0, n: int = 400) -> np.ndarray:
    angle = np.radians(np.linspace(0.0, degrees, n))
    return np.column_stack((field_uT * np.cos(angle) + 7.0, field_uT * np.sin(angle) - 3.0,
                            np.full(n, -30.0)))


def test_a_calibration_that_did_not_go_round_is_refused():
    with pytest.raises(PipelineError, match=r"cover 190° of the circle"):
        compass.fit_caruso(level_turn(90.0))  # a quarter turn
    rng = np.random.default_rng(1)  # all elevations, but a third of the azimuths
    azimuth, elevation = np.radians(rng.uniform(0, 120, 3000)), np.arcsin(rng.uniform(-1, 1, 3000))
    part = 50 * np.column_stack((np.cos(elevation) * np.cos(azimuth),
                                 np.cos(elevation) * np.sin(azimuth), np.sin(elevation)))
    with pytest.raises(PipelineError, match=r"cover 120° of the circle, less than 270°"):
        compass.fit_ellipsoid(part)
    # a straight walk: the field wobbles by a few µT, which an ellipse also fits
    with pytest.raises(PipelineError, match=r"fitted horizontal field is [\d.]+ µT, not"):
        compass.fit_caruso(level_turn(360.0, field_uT=2.0))
    offset = np.array([5.0, 1.0, -2.0])
    tumble = Rotation.random(2000, random_state=3).apply([2.0, 0.0, 0.0]) + offset
    with pytest.raises(PipelineError, match=r"fitted field is 2\.0 µT"):
        compass.fit_ellipsoid(tumble)
    assert compass.fit_caruso(level_turn(360.0)).field_uT == pytest.approx(45.0, rel=1e-3)
    # Caruso sees the horizontal field only: 14 µT at 74° inclination is a good turn
    assert compass.fit_caruso(level_turn(360.0, field_uT=14.0)).field_uT == \
        pytest.approx(14.0, rel=1e-3)
    assert compass.fit_ellipsoid(tumble * 25.0).field_uT == pytest.approx(50.0, rel=1e-3)


def test_an_ellipsoid_over_a_changing_field_or_a_level_turn_is_warned_of():
    rng = np.random.default_rng(4)
    directions = rng.normal(size=(600, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    offset = np.array([6.0, -2.0, 9.0])
    steady = compass.fit_ellipsoid(48.0 * directions + offset)
    assert compass.fit_warnings(48.0 * directions + offset, steady) == []
    # the field's magnitude changing by ±15 % along the recording, as a walk past steel
    changing = 48.0 * directions * (1 + 0.15 * np.sin(np.arange(600) / 9.0))[:, None] + offset
    said = compass.fit_warnings(changing, compass.fit_ellipsoid(changing))
    assert len(said) == 1 and "magnitude varies by 10." in said[0]
    assert compass.fit_warnings(changing, compass.fit_caruso(changing)) == []  # not its
