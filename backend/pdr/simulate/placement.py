"""Where the device is worn and how it sits: the placements of the thesis's figure 4.2.

Frames. The simulator's body frames are right-handed forward-left-up (FLU); the
pipeline's body frame is forward-right-up (:mod:`pdr.pipeline.mounting`), so the
pipeline's mounting matrix is ``diag(1, −1, 1) · M`` for a device-to-FLU rotation ``M``.
Devices are right-handed, as the iNEMO's sensors are.

- ``waist``: the iNEMO board flat on the belt at the left hip, x forward, y left, z up:
  the pipeline's ``inemo-waist`` mounting. It moves with the pelvis.
- ``front-pocket``: the board in its phone chassis upright in the centre of the left
  front trouser pocket, x up, y right, z forward (its face away from the thigh): the
  pipeline's ``mobgap-lowerback`` matrix (x up, y right, z forward). It moves with the
  left thigh, 17 cm below the hip joint and 8 cm in front of it.
- ``side-pocket``: on the left side of the left pocket, x up, y forward, z left (face
  outwards): no named mounting has this matrix; the ground truth gives it as a
  ``matrix``. 15 cm below the hip joint, 9 cm to the side.

Each walk draws a static tilt of the device in its place (how it was clipped on or slid
into the pocket) and a slow wobble while walking (a pocket lets the phone shift).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

from ..pipeline.mounting import MOUNTINGS
from ..samples import FloatArray
from .noise import smooth_process

#: FLU to the pipeline's forward-right-up body frame.
FLU_TO_FRU = np.diag([1.0, -1.0, 1.0])
#: Mounting names tried first when a placement's matrix is looked up (clearer names).
PREFERRED_NAMES = ("inemo-waist", "pocket-front", "front-pocket", "pocket-side",
                   "side-pocket")
#: Correlation time of the wobble (s).
WOBBLE_TAU_S = 4.0


@dataclass(frozen=True)
class Placement:
    """How and where the device is worn."""

    name: str
    description: str
    segment: Literal["pelvis", "thigh"]
    device_to_segment: tuple[tuple[float, ...], ...]  # columns: device axes in segment FLU
    lever_m: tuple[float, float, float]  # from pelvis centre / left hip joint, segment FLU
    tilt_sd_deg: float  # static orientation error in its place, per walk
    wobble_sd_deg: float  # slow shifting while walking
    shock_own: float  # share of the shock of the heel strike of the leg it is on
    shock_other: float  # share of the other leg's

    @property
    def matrix(self) -> FloatArray:
        """Device-to-segment rotation ``M`` (``v_segment = M v_device``)."""
        return np.array(self.device_to_segment, dtype=float)

    @property
    def pipeline_matrix(self) -> FloatArray:
        """The pipeline's mounting matrix (rows: body forward, right, up in device axes)."""
        result: FloatArray = FLU_TO_FRU @ self.matrix
        return result

    @property
    def mounting_name(self) -> str | None:
        """The pipeline's name for this mounting, or None when it has no name."""
        return mounting_name(self.pipeline_matrix)


def mounting_name(matrix: FloatArray) -> str | None:
    """A named pipeline mounting with exactly this matrix (clearer names first)."""
    names = [n for n in PREFERRED_NAMES if n in MOUNTINGS]
    names += [n for n in MOUNTINGS if n not in names and n not in ("unknown", "flu")]
    names += ["flu"]
    for name in names:
        if np.allclose(np.array(MOUNTINGS[name], dtype=float), matrix):
            return name
    return None


PLACEMENTS: dict[str, Placement] = {
    "waist": Placement(
        name="waist", description="iNEMO board flat on the belt at the left hip",
        segment="pelvis", device_to_segment=((1, 0, 0), (0, 1, 0), (0, 0, 1)),
        lever_m=(0.05, 0.16, 0.05), tilt_sd_deg=3.0, wobble_sd_deg=0.5,
        shock_own=1.0, shock_other=1.0),
    "front-pocket": Placement(
        name="front-pocket", description="upright in the centre of the left front pocket",
        segment="thigh", device_to_segment=((0, 0, 1), (0, -1, 0), (1, 0, 0)),
        lever_m=(0.08, 0.0, -0.17), tilt_sd_deg=7.0, wobble_sd_deg=1.5,
        shock_own=2.5, shock_other=0.6),
    "side-pocket": Placement(
        name="side-pocket", description="upright on the left side of the left pocket",
        segment="thigh", device_to_segment=((0, 1, 0), (0, 0, 1), (1, 0, 0)),
        lever_m=(0.0, 0.09, -0.15), tilt_sd_deg=7.0, wobble_sd_deg=1.5,
        shock_own=2.5, shock_other=0.6),
}


def device_rotation(placement: Placement, n: int, rate_hz: float,
                    rng: np.random.Generator) -> tuple[Rotation, FloatArray]:
    """Device-to-segment rotation at each of ``n`` samples (static tilt, wobble, mounting),
    and the static tilt drawn (rotation vector, rad)."""
    tilt = rng.standard_normal(3) * math.radians(placement.tilt_sd_deg)
    wobble = np.column_stack([smooth_process(rng, n, WOBBLE_TAU_S * rate_hz,
                                         math.radians(placement.wobble_sd_deg))
                              for _ in range(3)])
    offsets = Rotation.from_rotvec(tilt + wobble)
    return offsets * Rotation.from_matrix(placement.matrix), tilt
