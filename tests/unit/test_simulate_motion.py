"""The walker: persons, the path along a route, the step plan, the gait and the kinematics."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pdr.maps import polyline_length as route_length
from pdr.maps import wall_crossings
from pdr.simulate.campus import campus_map
from pdr.simulate.gait import gait_signals
from pdr.simulate.kinematics import (
    GRAVITY,
    body_rates,
    device_motion,
    second_difference,
    walking_rotation,
)
from pdr.simulate.noise import ou_process, smooth_process, stream
from pdr.simulate.person import PERSONS, PersonError, load_person, weinberg_k
from pdr.simulate.placement import PLACEMENTS, device_rotation, mounting_name
from pdr.simulate.route import RouteError, trace_path
from pdr.simulate.schedule import START_PACES, plan_steps

MAN, WOMAN = PERSONS["man"], PERSONS["woman"]
CORRIDOR = [(0.0, 0.0), (30.0, 0.0), (30.0, 10.0), (5.0, 10.0)]


@pytest.fixture(scope="module")
def path():
    return trace_path(CORRIDOR, MAN, stream(1, "path"))


@pytest.fixture(scope="module")
def plan(path):
    return plan_steps(path, MAN, stream(1, "steps"))


def test_weinberg_holds_for_each_person_when_pace_scales_length_and_cadence():
    for person in PERSONS.values():
        base = person.vertical_amplitude(person.step_length_m, person.cadence_hz)
        for pace in (0.6, 0.8, 1.2):
            scaled = person.vertical_amplitude(pace * person.step_length_m,
                                               pace * person.cadence_hz)
            assert scaled == pytest.approx(base * pace**4)
    # k of typical adults (0.4-0.55), and the two walkers differ
    assert 0.4 < weinberg_k(WOMAN) < weinberg_k(MAN) < 0.55


def test_person_presets_files_and_errors(tmp_path):
    assert load_person("woman") is WOMAN
    path = tmp_path / "p.json"
    path.write_text(MAN.model_copy(update={"name": "tall", "height_m": 1.95})
                    .model_dump_json(), encoding="utf-8")
    assert load_person(str(path)).height_m == 1.95
    with pytest.raises(PersonError, match="unknown person 'child'"):
        load_person("child")
    path.write_text('{"name": "x", "cadence_hz": 9}', encoding="utf-8")
    with pytest.raises(PersonError, match="cadence_hz"):
        load_person(str(path))
    # a few fields over a preset person
    path.write_text('{"base": "woman", "step_length_m": 0.8}', encoding="utf-8")
    tall = load_person(str(path))
    assert tall.step_length_m == 0.8 and tall.cadence_hz == WOMAN.cadence_hz
    path.write_text('{"base": "child"}', encoding="utf-8")
    with pytest.raises(PersonError, match="base 'child' is no person"):
        load_person(str(path))


def test_random_processes_have_their_spread_and_smoothness():
    rng = np.random.default_rng(0)
    rough = ou_process(rng, 200_000, 50.0, 2.0)
    smooth = smooth_process(rng, 200_000, 50.0, 2.0)
    assert np.std(rough) == pytest.approx(2.0, rel=0.1)
    assert np.std(smooth) == pytest.approx(2.0, rel=1e-9)
    assert np.std(np.diff(smooth, 2)) < 0.03 * np.std(np.diff(rough, 2))
    assert stream(3, "a").random() == stream(3, "a").random() != stream(3, "b").random()


def test_the_path_rounds_corners_and_ends_on_the_route(path):
    assert (path.x[0], path.y[0]) == (0.0, 0.0)
    assert math.dist((path.x[-1], path.y[-1]), CORRIDOR[-1]) < 0.02
    curvature = np.abs(np.diff(path.heading)) / np.diff(path.u)
    assert curvature.max() <= 1.0 / (0.6 * MAN.turn_radius_m) + 1e-9
    assert abs(path.length_m - route_length(CORRIDOR)) < 2.0
    # the walk turns right twice by 90°: headings 90° (east), 0° (north)... then 270°
    assert math.degrees(path.heading[-1]) % 360.0 == pytest.approx(270.0, abs=3.0)


def test_a_u_turn_swings_out_less_than_a_corridors_half_width():
    path = trace_path([(0.0, 0.0), (20.0, 0.0), (5.0, 0.0)], WOMAN, stream(2, "path"))
    assert np.abs(path.y).max() < 1.0
    assert math.degrees(path.heading[-1] - path.heading[0]) == pytest.approx(180.0, abs=5.0)


def test_a_route_too_short_is_an_error():
    with pytest.raises(RouteError, match="at least 1 m"):
        trace_path([(0.0, 0.0), (0.5, 0.0)], MAN, stream(0, "path"))


def test_the_walkers_path_on_every_campus_route_stays_off_the_walls():
    map_ = campus_map()
    for route in map_.routes:
        if route.name == "tour":
            continue
        for person in PERSONS.values():
            traced = trace_path(route.waypoints, person, stream(5, "path"))
            points = list(zip(traced.x[::20].tolist(), traced.y[::20].tolist(), strict=True))
            assert wall_crossings(map_, points) == [], (route.name, person.name)


def test_the_step_plan_covers_the_path(plan, path):
    assert plan.u[0] == 0.0 and plan.u[-1] == pytest.approx(path.length_m)
    lengths, durations = plan.lengths, np.diff(plan.t)
    assert np.all(lengths > 0.2) and np.all(durations > 0.3)
    steady = slice(3, -4)
    assert np.median(lengths[steady]) == pytest.approx(MAN.step_length_m, rel=0.06)
    assert np.median(1.0 / durations[steady]) == pytest.approx(MAN.cadence_hz, rel=0.06)
    assert plan.pace[0] < plan.pace[1] < np.median(plan.pace)  # gait initiation
    assert plan.pace[0] == pytest.approx(START_PACES[0], rel=0.1)
    assert plan.left[::2].all() != plan.left[1::2].any()  # feet alternate
    t = np.linspace(plan.t_begin, plan.t_end, 4000)
    distance = plan.distance(t)
    assert np.all(np.diff(distance) >= -1e-12) and distance[-1] == pytest.approx(plan.u[-1])


def test_steps_slow_down_in_turns(plan, path):
    turning = np.abs(path.turn_over(plan.u[:-1], MAN.step_length_m)) > math.radians(30)
    assert turning.any()
    assert plan.pace[3:-4][turning[3:-4]].mean() < plan.pace[3:-4][~turning[3:-4]].mean()


def test_the_plan_is_reproducible(path):
    a, b = plan_steps(path, MAN, stream(9, "steps")), plan_steps(path, MAN, stream(9, "steps"))
    c = plan_steps(path, MAN, stream(10, "steps"))
    assert np.array_equal(a.t, b.t) and not np.array_equal(a.t[:20], c.t[:20])


def test_the_gait_is_still_at_rest_and_bounces_at_the_cadence(plan):
    t = np.arange(0.0, plan.t_end, 0.005)
    gait = gait_signals(plan, MAN, t, stream(1, "gait"))
    rest = t < plan.t[0]
    assert np.all(gait.acc_walk[rest] == 0.0) and np.all(gait.hip[rest] == 0.0)
    walking = (t > plan.t[5]) & (t < plan.t[-6])
    vertical = gait.acc_walk[walking, 2]
    spectrum = np.abs(np.fft.rfft(vertical - vertical.mean()))
    freqs = np.fft.rfftfreq(len(vertical), 0.005)
    assert freqs[np.argmax(spectrum)] == pytest.approx(MAN.cadence_hz, rel=0.08)
    # heel-strike shocks are zero-mean pulses, one per step and foot
    assert abs(gait.shock_left.sum() * 0.005) < 0.01 * np.abs(gait.shock_left).max()
    swing = np.degrees(np.ptp(gait.hip[walking, 0]))
    assert 15.0 < swing < 40.0  # thigh flexion range of a normal walk


def test_frames_and_numerical_derivatives():
    east = walking_rotation(np.array([math.pi / 2.0]))
    assert np.allclose(east.apply([1.0, 0.0, 0.0]), [1.0, 0.0, 0.0], atol=1e-12)
    north = walking_rotation(np.array([0.0]))
    assert np.allclose(north.apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-12)
    dt = 0.005
    t = np.arange(0.0, 2.0, dt)
    circle = np.column_stack((np.cos(t), np.sin(t), np.zeros_like(t)))
    assert np.allclose(second_difference(circle, dt)[5:-5], -circle[5:-5], atol=1e-4)
    spin = Rotation.from_euler("z", t[:, None] * 1.5)
    assert np.allclose(body_rates(spin, dt), [0.0, 0.0, 1.5])


@pytest.mark.parametrize("placement", sorted(PLACEMENTS))
def test_an_ideal_device_feels_gravity_at_rest_and_turns_with_the_walker(plan, path,
                                                                        placement):
    place = PLACEMENTS[placement]
    t = np.arange(0.0, plan.t_end, 0.005)
    u = plan.distance(t)
    gait = gait_signals(plan, MAN, t, stream(1, "gait"))
    mount, _ = device_rotation(place, len(t), 200.0, stream(1, "placement"))
    motion = device_motion(t, path.position(u), path.heading_at(u), gait, place, mount, 0.95)
    rest = slice(10, int(plan.t[0] / 0.005) - 10)
    assert np.linalg.norm(motion.specific_force[rest], axis=1) == pytest.approx(GRAVITY,
                                                                                abs=0.02)
    assert np.abs(motion.rate[rest]).max() < 0.05  # postural sway: about a degree a second
    # the vertical rate integrates to the walker's heading change (clockwise = −z rate); on
    # the swinging thigh, coning adds a drift (real pocket phones: about 0.5 °/s)
    yaw = -np.cumsum(motion.attitude.apply(motion.rate)[:, 2]) * 0.005
    turned = motion.heading - motion.heading[0]
    tolerance = 3.0 if place.segment == "pelvis" else 0.7 * plan.t_end
    assert math.degrees(abs(yaw[-1] - turned[-1])) < tolerance


def test_mountings_are_the_pipelines():
    assert PLACEMENTS["waist"].mounting_name == "inemo-waist"
    assert mounting_name(PLACEMENTS["front-pocket"].pipeline_matrix) == "mobgap-lowerback"
    assert PLACEMENTS["side-pocket"].mounting_name is None
    for place in PLACEMENTS.values():
        assert np.linalg.det(place.matrix) == pytest.approx(1.0)  # a rotation
        assert np.linalg.det(place.pipeline_matrix) == pytest.approx(-1.0)  # into FRU
