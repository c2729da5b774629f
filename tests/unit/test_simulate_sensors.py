"""The iNEMO model (rates, LSBs, ranges, clocks, iron) and the site's magnetic field."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pdr.maps import CircleZone
from pdr.samples import STANDARD_GRAVITY
from pdr.simulate.campus import campus_map
from pdr.simulate.kinematics import Motion
from pdr.simulate.magnetic import (
    BACKGROUND_UT,
    REFERENCE_HEIGHT_M,
    Dipoles,
    deflection_deg,
    earth_vector,
    site_field,
)
from pdr.simulate.sensors import (
    ACC_RANGE_MG,
    DEMO_BOARD,
    board_ticks,
    host_stamps,
    make_board,
    measure,
)


def still_motion(duration=4.0, force=(0.0, 0.0, 9.81), rate=(0.0, 0.0, 0.0), spin_dps=0.0):
    t = np.arange(0.0, duration, 0.005)
    attitude = Rotation.from_euler("z", np.radians(spin_dps) * t[:, None])
    n = len(t)
    return Motion(t=t, position=np.tile([0.0, 0.0, 1.0], (n, 1)), attitude=attitude,
                  specific_force=np.tile(force, (n, 1)), rate=np.tile(rate, (n, 1)),
                  walker_xy=np.zeros((n, 2)), heading=np.zeros(n))


def uniform_field(_positions, field=(15.0, 5.0, -48.0)):
    return np.tile(field, (len(_positions), 1))


def test_boards_are_fixed_by_their_serial_number():
    a, b, c = make_board(DEMO_BOARD), make_board(DEMO_BOARD), make_board("iNEMO-V2-0002")
    assert np.array_equal(a.hard_iron_uT, b.hard_iron_uT)
    assert not np.array_equal(a.hard_iron_uT, c.hard_iron_uT)
    assert 1.0 < np.linalg.norm(a.hard_iron_uT) < 20.0
    assert np.allclose(a.soft_iron, a.soft_iron.T)


def test_values_are_whole_inemo_units():
    samples = measure(still_motion(rate=(0.3, -0.2, 0.1)), uniform_field, make_board(),
                      np.random.default_rng(1))
    mg = samples.acc * 1000.0 / STANDARD_GRAVITY
    dps = np.degrees(samples.gyro)
    mgauss = samples.mag * 10.0
    for values in (mg, dps, mgauss):
        assert np.allclose(values, np.round(values), atol=1e-9)
    assert np.degrees(0.3) == pytest.approx(dps[:, 0].mean(), abs=1.5)


def test_the_accelerometer_clips_at_two_g():
    samples = measure(still_motion(force=(0.0, 0.0, 30.0)), uniform_field, make_board(),
                      np.random.default_rng(1))
    assert samples.acc[:, 2].max() == pytest.approx(ACC_RANGE_MG[1] * STANDARD_GRAVITY / 1000)


def test_rates_clock_and_host_stamps():
    board = make_board()
    samples = measure(still_motion(duration=10.0), uniform_field, board,
                      np.random.default_rng(2))
    steps_ms = np.diff(samples.t) * 1000.0
    assert np.allclose(steps_ms, np.round(steps_ms)) and np.all(steps_ms > 0)
    assert np.median(steps_ms) == pytest.approx(20.0)
    assert 17 <= steps_ms.min() <= steps_ms.max() <= 23
    assert np.all(samples.t - samples.t_true > 0) and np.all(samples.t - samples.t_true < 0.004)
    assert samples.counter[0] == 1
    # the magnetometer updates at 30 Hz and is held in between at the 50 Hz output
    changes = np.count_nonzero(np.any(np.diff(samples.mag, axis=0) != 0, axis=1))
    assert changes / 10.0 == pytest.approx(30.0, rel=0.05)
    ticks = board_ticks(100.0, board, 50.0)
    assert len(ticks) == pytest.approx(5000, abs=1)
    stamps = host_stamps(np.array([0.0, 0.0005, 0.02]), np.random.default_rng(0))
    assert np.all(np.diff(stamps) >= 0)


def test_a_level_turn_shows_the_hard_iron_as_the_circles_centre():
    board = make_board()
    samples = measure(still_motion(duration=12.5, spin_dps=30.0), uniform_field, board,
                      np.random.default_rng(3))
    mag = samples.mag
    centre = 0.5 * (mag.max(axis=0) + mag.min(axis=0))
    assert centre[:2] == pytest.approx(board.hard_iron_uT[:2], abs=1.5)


def test_the_earth_field_points_to_magnetic_north_and_dips():
    b = earth_vector(50.0, 72.0, 2.6, 20.0)
    assert np.linalg.norm(b) == pytest.approx(50.0)
    assert math.degrees(math.atan2(-b[2], math.hypot(b[0], b[1]))) == pytest.approx(72.0)
    assert math.degrees(math.atan2(b[0], b[1])) == pytest.approx(22.6)


def test_a_dipole_on_its_axis_and_beside_it():
    dipole = Dipoles(np.zeros((1, 3)), np.array([[0.0, 0.0, 2.0]]))
    field = dipole.field(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]))
    assert field[0] == pytest.approx([0.0, 0.0, 4.0])  # 2m / r³
    assert field[1] == pytest.approx([0.0, 0.0, -2.0])  # −m / r³


def test_the_site_field_is_the_maps_own_and_has_the_zone_strengths():
    map_ = campus_map()
    a, b = site_field(map_), site_field(map_)
    assert np.array_equal(a.zones.moments, b.zones.moments)
    column = next(z for z in map_.disturbance_zones if isinstance(z, CircleZone)
                  and z.id == "C-column-1")
    angles = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    ring = np.column_stack((column.center[0] + column.radius_m * np.cos(angles),
                            column.center[1] + column.radius_m * np.sin(angles),
                            np.full(24, REFERENCE_HEIGHT_M)))
    near = np.linalg.norm(a.anomaly(ring), axis=1).mean()
    assert near == pytest.approx(column.strength_uT, rel=0.25)  # plus neighbours, background
    # a corridor of building A is quiet: only the background steel
    corridor = np.column_stack((np.linspace(5, 60, 200), np.full(200, 8.0), np.full(200, 1.0)))
    quiet = np.linalg.norm(a.anomaly(corridor), axis=1)
    assert quiet.max() < 5.0 and np.sqrt(np.mean(quiet**2)) == pytest.approx(BACKGROUND_UT,
                                                                             rel=0.6)


def test_deflection_is_clockwise_positive():
    earth = np.array([0.0, 16.0, -48.0])
    turned = Rotation.from_euler("z", -10.0, degrees=True).apply(earth)  # clockwise from above
    assert deflection_deg(turned[None, :], earth)[0] == pytest.approx(10.0)
