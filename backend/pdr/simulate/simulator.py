"""One simulated walk, from a map's route to a Recording and its ground truth.

The stages, each its own module: the path the person walks (:mod:`.route`), their steps
along it (:mod:`.schedule`), the gait (:mod:`.gait`), the device's placement
(:mod:`.placement`) and motion (:mod:`.kinematics`), the site's magnetic field
(:mod:`.magnetic`) and the iNEMO's measurements (:mod:`.sensors`). Each stage draws from
its own random stream of the seed, so the same arguments give the same walk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..maps import Map, Route, zone_contains
from ..samples import FloatArray, Recording, resample_onto
from .gait import gait_signals
from .kinematics import Motion, device_motion
from .magnetic import SiteField, deflection_deg, site_field
from .noise import stream
from .person import Person
from .placement import PLACEMENTS, Placement, device_rotation
from .route import trace_path
from .schedule import StepPlan, plan_steps
from .sensors import Board, Samples, make_board, measure
from .truth import (
    DISTURBED_DEFLECTION_DEG,
    DISTURBED_MAGNITUDE_UT,
    Device,
    GroundTruth,
    Site,
    Start,
    Track,
    TruthStep,
)

#: Rate of the simulator's internal time grid (Hz).
FINE_HZ = 200.0
#: Rate of the magnetic truth used for the per-step anomaly (Hz); the track keeps half.
TRUTH_HZ = 20.0


@dataclass(frozen=True)
class Simulation:
    """A simulated walk: what the board logged, and what really happened."""

    recording: Recording
    truth: GroundTruth
    motion: Motion
    plan: StepPlan


def simulate(map_: Map, route: str | Route, person: Person, placement: str | Placement,
             seed: int, *, board: Board | None = None, name: str = "walk",
             map_file: str = "", made_by: str = "") -> Simulation:
    """Simulate ``person`` walking ``route`` of ``map_`` with the device at ``placement``."""
    route_ = map_.route(route) if isinstance(route, str) else route
    place = PLACEMENTS[placement] if isinstance(placement, str) else placement
    board_ = board or make_board()
    path = trace_path(route_.waypoints, person, stream(seed, "path"))
    plan = plan_steps(path, person, stream(seed, "steps"))
    t = np.arange(0.0, plan.t_end, 1.0 / FINE_HZ)
    u = plan.distance(t)
    gait = gait_signals(plan, person, t, stream(seed, "gait"))
    placement_rng = stream(seed, "placement")
    mount, tilt = device_rotation(place, len(t), FINE_HZ, placement_rng)
    motion = device_motion(t, path.position(u), path.heading_at(u), gait, place, mount,
                           person.leg_length_m)
    field = site_field(map_)
    samples = measure(motion, field.total, board_, stream(seed, "sensors"))
    recording = _recording(samples, name, place, person, route_.name, map_.name, seed,
                           board_)
    truth = _truth(map_, route_, person, place, seed, board_, motion, plan, field, name,
                   map_file, made_by, tilt)
    return Simulation(recording=recording, truth=truth, motion=motion, plan=plan)


def _recording(samples: Samples, name: str, place: Placement, person: Person, route: str,
               map_name: str, seed: int, board: Board) -> Recording:
    mounting = place.mounting_name
    meta = {"name": name, "placement": place.name, "mounting": mounting or "unknown",
            "simulated": True, "board": board.serial, "map": map_name, "route": route,
            "person": person.name, "seed": seed}
    if mounting is None:
        meta["mounting_matrix"] = place.pipeline_matrix.tolist()
    return Recording(t=samples.t, acc=samples.acc, gyro=samples.gyro, mag=samples.mag,
                     format="simulated", source=name, meta=meta)


class _Field(NamedTuple):
    """The field the device met, on the truth's regular grid."""

    grid: FloatArray  # s
    anomaly: FloatArray  # |B − B_earth| (µT)
    magnitude: FloatArray  # ||B| − |B_earth|| (µT)
    deflection: FloatArray  # turn of the horizontal field (deg)


def _field_met(motion: Motion, field: SiteField) -> _Field:
    grid = np.arange(0.0, float(motion.t[-1]), 1.0 / TRUTH_HZ)
    total = field.total(resample_onto(grid, motion.t, motion.position))
    return _Field(grid=grid, anomaly=np.linalg.norm(total - field.earth, axis=1),
                  magnitude=np.abs(np.linalg.norm(total, axis=1) - np.linalg.norm(field.earth)),
                  deflection=deflection_deg(total, field.earth))


def _track(motion: Motion, met: _Field) -> Track:
    """The walk at half the truth's rate, as columns."""
    grid = met.grid
    xy = resample_onto(grid, motion.t, motion.walker_xy)
    heading = np.degrees(np.interp(grid, motion.t, motion.heading)) % 360.0
    return Track(rate_hz=TRUTH_HZ / 2, t=_r(grid[::2], 2), x=_r(xy[::2, 0], 3),
                 y=_r(xy[::2, 1], 3), heading_deg=_r(heading[::2], 2),
                 magnitude_deviation_uT=_r(met.magnitude[::2], 2),
                 deflection_deg=_r(met.deflection[::2], 2))


def _device(place: Placement, board: Board, tilt_rad: FloatArray) -> Device:
    return Device(board=board.serial, placement=place.name,
                  mounting=place.mounting_name or "matrix",
                  mounting_matrix=_matrix(place.pipeline_matrix),
                  tilt_deg=_vector(np.degrees(tilt_rad)),
                  hard_iron_uT=_vector(board.hard_iron_uT), soft_iron=_matrix(board.soft_iron))


def _truth(map_: Map, route: Route, person: Person, place: Placement, seed: int,
           board: Board, motion: Motion, plan: StepPlan, field: SiteField, name: str,
           map_file: str, made_by: str, tilt_rad: FloatArray) -> GroundTruth:
    met = _field_met(motion, field)
    steps = _steps(map_, plan, motion, met)
    return GroundTruth(
        name=name, recording="", recording_format="", made_by=made_by, seed=seed,
        route=route.name, route_length_m=round(route.length_m, 3),
        walked_distance_m=round(float(sum(s.length_m for s in steps)), 3),
        duration_s=round(float(motion.t[-1]), 3), person=person,
        device=_device(place, board, tilt_rad),
        site=Site(map=map_.name, map_file=map_file, north_deg=map_.north_deg,
                  declination_deg=map_.declination_deg,
                  earth_field_uT=_vector(field.earth)),
        start=Start(x=round(float(motion.walker_xy[0, 0]), 3),
                    y=round(float(motion.walker_xy[0, 1]), 3),
                    heading_deg=round(math.degrees(float(motion.heading[0])) % 360.0, 3),
                    t=round(float(plan.t[0]), 3)),
        disturbed_rule={"deflection_deg": DISTURBED_DEFLECTION_DEG,
                        "magnitude_deviation_uT": DISTURBED_MAGNITUDE_UT},
        steps=tuple(steps), track=_track(motion, met))


def _steps(map_: Map, plan: StepPlan, motion: Motion, met: _Field) -> list[TruthStep]:
    """Each true step: times, length, where it ended, and the worst field it met."""
    grid, anomaly, magnitude, deflection = met
    steps = []
    ends_xy = resample_onto(plan.t, motion.t, motion.walker_xy)
    ends_heading = np.degrees(np.interp(plan.t, motion.t, motion.heading)) % 360.0
    for k in range(plan.count):
        inside = (grid >= plan.t[k]) & (grid <= plan.t[k + 1])
        worst_m = float(magnitude[inside].max(initial=0.0))
        worst_d = float(np.abs(deflection[inside]).max(initial=0.0))
        disturbed = worst_d >= DISTURBED_DEFLECTION_DEG or worst_m >= DISTURBED_MAGNITUDE_UT
        x, y = float(ends_xy[k + 1, 0]), float(ends_xy[k + 1, 1])
        steps.append(TruthStep(
            index=k, t_start=round(float(plan.t[k]), 3), t_end=round(float(plan.t[k + 1]), 3),
            length_m=round(float(plan.lengths[k]), 4), x=round(x, 3), y=round(y, 3),
            heading_deg=round(float(ends_heading[k + 1]), 2),
            foot="left" if plan.left[k] else "right",
            anomaly_uT=round(float(anomaly[inside].max(initial=0.0)), 2),
            magnitude_deviation_uT=round(worst_m, 2), deflection_deg=round(worst_d, 2),
            disturbed=disturbed, zone=_nearest_zone(map_, x, y) if disturbed else None))
    return steps


def _nearest_zone(map_: Map, x: float, y: float) -> str | None:
    """The zone containing (x, y), else the one whose centre or vertices are nearest."""
    best, best_d = None, math.inf
    for zone in map_.disturbance_zones:
        if zone_contains(zone, x, y):
            return zone.id
        points = [zone.center] if zone.shape == "circle" else list(zone.points)
        d = min(math.dist(p, (x, y)) for p in points)
        if d < best_d:
            best, best_d = zone.id, d
    return best


def _r(values: FloatArray, digits: int) -> tuple[float, ...]:
    return tuple(round(float(v), digits) for v in values)


def _vector(v: FloatArray) -> tuple[float, float, float]:
    return (round(float(v[0]), 4), round(float(v[1]), 4), round(float(v[2]), 4))


def _matrix(m: FloatArray) -> tuple[tuple[float, float, float], tuple[float, float, float],
                                    tuple[float, float, float]]:
    return (_vector(m[0]), _vector(m[1]), _vector(m[2]))

