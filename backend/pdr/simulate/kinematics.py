"""From the walker's path and gait to what an ideal device feels: specific force and rate.

Frames, all right-handed: the navigation frame N (map x right, map y up, z up; metres),
the walking frame W (forward along the heading, left, up), the pelvis P (W turned by the
pelvis's yaw, roll and pitch), the left thigh T (P turned by the hip angles about the hip
joint) and the device D. The device's attitude is ``R_ND = R_NW · R_WP [· R_PT] · R_SD``.

Its position is the walker's path point at hip height plus the lever arm carried by those
rotations; the acceleration is that position's second difference (so turns give their
centripetal acceleration and a swinging thigh its tangential one) plus the gait's pelvis
acceleration and heel-strike shocks. An accelerometer measures the specific force
``f = R_DN (a + g ẑ)``; a gyroscope the body rate ``ω`` with
``R(t + dt) = R(t) exp([ω] dt)``, taken by central differences of the attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..samples import FloatArray
from .gait import Gait
from .placement import Placement

#: Local gravity (m/s²) at Göteborg's latitude, 57.7° N (the thesis's site).
GRAVITY = 9.8166
#: Left hip joint from the pelvis centre (m, pelvis FLU).
HIP_JOINT_M = (0.0, 0.09, 0.0)


@dataclass(frozen=True)
class Motion:
    """An ideal device's motion on a regular time grid."""

    t: FloatArray  # s
    position: FloatArray  # (N, 3) device position, navigation frame (m)
    attitude: Rotation  # device to navigation frame
    specific_force: FloatArray  # (N, 3) device frame (m/s²)
    rate: FloatArray  # (N, 3) device frame (rad/s)
    walker_xy: FloatArray  # (N, 2) the walker's path point (m)
    heading: FloatArray  # (N,) walking heading, rad clockwise from the map's +y


def walking_rotation(heading: FloatArray) -> Rotation:
    """W to N: forward = (sin ψ, cos ψ, 0), i.e. a turn of π/2 − ψ about z."""
    return Rotation.from_euler("z", (math.pi / 2.0 - np.asarray(heading))[:, None])


def second_difference(values: FloatArray, dt: float) -> FloatArray:
    """Second derivative of rows sampled every ``dt`` (ends copied from their neighbours)."""
    out = np.empty_like(values)
    out[1:-1] = (values[2:] - 2.0 * values[1:-1] + values[:-2]) / (dt * dt)
    out[0], out[-1] = out[1], out[-2]
    return out


def body_rates(attitude: Rotation, dt: float) -> FloatArray:
    """Body-frame angular rate of each attitude by central differences (rad/s)."""
    n = len(attitude)
    rates = np.empty((n, 3))
    rates[1:-1] = (attitude[:-2].inv() * attitude[2:]).as_rotvec() / (2.0 * dt)
    rates[0], rates[-1] = rates[1], rates[-2]
    return rates


def device_motion(t: FloatArray, walker_xy: FloatArray, heading: FloatArray, gait: Gait,
                  placement: Placement, device_to_segment: Rotation,
                  hip_height_m: float) -> Motion:
    """The device's motion for a walker at ``walker_xy`` with ``heading`` (rad)."""
    dt = float(t[1] - t[0])
    to_nav = walking_rotation(heading)
    pelvis = Rotation.from_euler("ZXY", gait.pelvis)
    segment = to_nav * pelvis
    lever = np.asarray(placement.lever_m, dtype=float)
    up = np.array([0.0, 0.0, 1.0])
    if placement.segment == "thigh":
        hip = gait.hip
        thigh = Rotation.from_euler("YXZ", np.column_stack((-hip[:, 0], -hip[:, 1],
                                                            hip[:, 2])))
        offset_pelvis = np.asarray(HIP_JOINT_M) + thigh.apply(lever)
        segment = segment * thigh
        # the left heel's shock runs up the thigh, the right one's reaches it via the pelvis
        shocks = (placement.shock_own * gait.shock_left)[:, None] * segment.apply(up) + \
            (placement.shock_other * gait.shock_right)[:, None] * up
    else:
        offset_pelvis = np.tile(lever, (len(t), 1))
        shocks = (placement.shock_own * (gait.shock_left + gait.shock_right))[:, None] * up
    position = np.column_stack((walker_xy, np.full(len(t), hip_height_m)))
    position = position + to_nav.apply(pelvis.apply(offset_pelvis))
    acc = second_difference(position, dt) + to_nav.apply(gait.acc_walk) + shocks
    attitude = segment * device_to_segment
    force = attitude.inv().apply(acc + np.array([0.0, 0.0, GRAVITY]))
    return Motion(t=t, position=position, attitude=attitude, specific_force=force,
                  rate=body_rates(attitude, dt), walker_xy=walker_xy, heading=heading)
