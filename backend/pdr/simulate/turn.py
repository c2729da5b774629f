"""A compass-calibration recording: the board held in the hand and turned through 360°.

As the thesis's static calibration needs (section 2.2.4, figure 2.5): the board is held
level and turned slowly through a full turn about the vertical, then, so that a full
ellipsoid fit is possible as well, through a full turn on its side (x up) and on its end
(y up). The hand trembles a little and tilts the board by a few degrees. Between the
phases the board rests, then tips over in two seconds. The spot is a checkpoint of the
map (by default ``calibration-spot``), away from the steel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..maps import Map
from ..samples import FloatArray, Recording
from .kinematics import GRAVITY, Motion, body_rates, second_difference
from .magnetic import site_field
from .noise import smooth_process, stream
from .sensors import Board, make_board, measure
from .simulator import FINE_HZ
from .truth import CalibrationTruth, Device, Site

#: Turn rate (deg/s), rest and tip durations (s), hand tremor (m) and wobble (deg).
TURN_DPS, REST_S, TIP_S, TREMOR_M, WOBBLE_DEG = 30.0, 3.0, 2.0, 0.003, 2.0
#: Height of the hand (m).
HAND_HEIGHT_M = 1.1
#: The three orientations turned about the vertical: which device axis points up.
FACES = (("level (z up)", Rotation.identity()),
         ("on its side (x up)", Rotation.from_euler("y", -90.0, degrees=True)),
         ("on its end (y up)", Rotation.from_euler("x", 90.0, degrees=True)))


@dataclass(frozen=True)
class CalibrationRun:
    recording: Recording
    truth: CalibrationTruth
    motion: Motion


def _attitudes(t: FloatArray) -> tuple[Rotation, list[str]]:
    """Board-to-map attitude at each time: rest, turn, tip, ... (see the module docstring)."""
    turn_s = 360.0 / TURN_DPS
    keys_t, keys_r, phases = [0.0], [FACES[0][1]], []
    clock = 0.0
    for i, (label, face) in enumerate(FACES):
        if i:
            clock += TIP_S
            keys_t.append(clock)
            keys_r.append(face)
            phases.append(f"tipped {label}")
        clock += REST_S
        keys_t.append(clock)
        keys_r.append(face)
        phases.append(f"rest {label}")
        for quarter in range(1, 5):
            keys_t.append(clock + quarter * turn_s / 4)
            keys_r.append(Rotation.from_euler("z", 90.0 * quarter, degrees=True) * face)
        clock += turn_s
        phases.append(f"turned 360° about the vertical, {label}")
    keys_t.append(clock + REST_S)
    keys_r.append(keys_r[-1])
    # interpolate the rotation along the chain of key attitudes (constant rate per leg)
    leg = np.clip(np.searchsorted(keys_t, t, side="right") - 1, 0, len(keys_t) - 2)
    frac = np.clip((t - np.take(keys_t, leg)) / np.diff(keys_t)[leg], 0.0, 1.0)
    deltas = Rotation.concatenate([keys_r[i].inv() * keys_r[i + 1] for i in leg])
    steps = Rotation.from_rotvec(deltas.as_rotvec() * frac[:, None])
    starts = Rotation.concatenate([keys_r[i] for i in leg])
    return starts * steps, phases


def turn_duration_s() -> float:
    return len(FACES) * (REST_S + 360.0 / TURN_DPS) + (len(FACES) - 1) * TIP_S + REST_S


def simulate_turn(map_: Map, seed: int, *, spot: str = "calibration-spot",
                  board: Board | None = None, name: str = "compass-calibration",
                  map_file: str = "", made_by: str = "") -> CalibrationRun:
    """The board turned through 360° at the checkpoint ``spot`` of ``map_``."""
    board_ = board or make_board()
    where = map_.checkpoint(spot)
    t = np.arange(0.0, turn_duration_s(), 1.0 / FINE_HZ)
    rng = stream(seed, "hand")
    tau = 0.5 * FINE_HZ
    tremor = np.column_stack([smooth_process(rng, len(t), tau, TREMOR_M) for _ in range(3)])
    wobble = np.column_stack([smooth_process(rng, len(t), 4 * tau, math.radians(WOBBLE_DEG))
                              for _ in range(3)])
    base, phases = _attitudes(t)
    attitude = Rotation.from_rotvec(wobble) * base
    position = np.array([where.x, where.y, HAND_HEIGHT_M]) + tremor
    dt = 1.0 / FINE_HZ
    force = attitude.inv().apply(second_difference(position, dt) + np.array([0.0, 0.0, GRAVITY]))
    xy = np.tile([where.x, where.y], (len(t), 1))
    motion = Motion(t=t, position=position, attitude=attitude, specific_force=force,
                    rate=body_rates(attitude, dt), walker_xy=xy, heading=np.zeros(len(t)))
    field = site_field(map_)
    samples = measure(motion, field.total, board_, stream(seed, "sensors"))
    recording = Recording(t=samples.t, acc=samples.acc, gyro=samples.gyro, mag=samples.mag,
                          format="simulated", source=name,
                          meta={"name": name, "placement": "hand", "mounting": "flu",
                                "simulated": True, "board": board_.serial, "seed": seed,
                                "map": map_.name, "spot": spot})
    here = field.total(position[:1])[0]
    truth = CalibrationTruth(
        name=name, recording="", recording_format="", made_by=made_by, seed=seed,
        device=Device(board=board_.serial, placement="hand", mounting="flu",
                      mounting_matrix=((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
                      tilt_deg=(0.0, 0.0, 0.0), hard_iron_uT=_vec(board_.hard_iron_uT),
                      soft_iron=(_vec(board_.soft_iron[0]), _vec(board_.soft_iron[1]),
                                 _vec(board_.soft_iron[2]))),
        site=Site(map=map_.name, map_file=map_file, north_deg=map_.north_deg,
                  declination_deg=map_.declination_deg, earth_field_uT=_vec(field.earth)),
        position=_vec(position[0]), field_uT=_vec(here), phases=tuple(phases))
    return CalibrationRun(recording=recording, truth=truth, motion=motion)


def _vec(v: FloatArray) -> tuple[float, float, float]:
    return (round(float(v[0]), 4), round(float(v[1]), 4), round(float(v[2]), 4))
