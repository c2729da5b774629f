"""The magnetic field of a site: the Earth's field plus the local fields of steel.

Steel is magnetised by the Earth's field (induced, along it) and carries remanent
magnetisation of its own (any direction). Each source is modelled as point dipoles, whose
field ``B = (3 (m·r̂) r̂ − m) / r³`` (with μ0/4π folded into ``m``, in µT·m³) changes
both the magnitude and the direction of the total field, so both of the thesis's
detectors (the m2 magnitude and the angular rate) have something to find:

- a **circle** zone is a steel column at its centre: six dipoles from 0.25 m to 2.75 m
  above the floor, magnetised along the Earth's field plus a remanent part, scaled so the
  anomaly averaged around the zone's edge at ``REFERENCE_HEIGHT_M`` is ``strength_uT``;
- a **polygon** zone is steel spread under an area (reinforced floor, cabinets, lift
  machinery): dipoles on a 1.2 m grid at floor level with mostly remanent moments, scaled
  so the RMS anomaly inside at the reference height is ``strength_uT``;
- the **background** is the rest of the building's steel, far below the floor: dipoles on
  a 3 m grid 2.5 m below the floor, RMS ``BACKGROUND_UT`` over the map, so even the
  disturbance-free areas are not perfectly uniform, as no real floor is.

The sources are drawn from a seed of the map's name, not of the walk: every walk on a
site meets the same field. The Earth's field points to magnetic north, which is
``north_deg + declination_deg`` clockwise from the map's +y, dipping by the inclination.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..maps import CircleZone, Map, point_in_polygon
from ..samples import FloatArray

#: Height above the floor at which zone strengths are defined (m): about waist height.
REFERENCE_HEIGHT_M = 1.0
#: RMS anomaly of the building's background steel (µT).
BACKGROUND_UT = 1.0
#: Background source spacing and depth below the floor (m).
BACKGROUND_SPACING_M, BACKGROUND_DEPTH_M = 3.0, 2.5
#: Polygon-zone source spacing (m).
AREA_SPACING_M = 1.2
#: Heights of the dipoles that make up a column (m).
COLUMN_HEIGHTS_M = (0.25, 0.75, 1.25, 1.75, 2.25, 2.75)
#: Closest distance at which a point source is evaluated (m): sources have a size.
MIN_DISTANCE_M = 0.25
#: Sources farther than this (m) add under 0.01 µT, a tenth of the iNEMO's step: left out.
REACH_M = 20.0
#: When no Earth field is declared: Göteborg in 2011 (WMM-2010), the thesis's site.
DEFAULT_INTENSITY_UT, DEFAULT_INCLINATION_DEG = 50.8, 72.0


@dataclass(frozen=True)
class Dipoles:
    """Point dipoles: positions (M, 3) in metres and moments (M, 3) in µT·m³."""

    positions: FloatArray
    moments: FloatArray

    def field(self, points: FloatArray, chunk: int = 2048) -> FloatArray:
        """Their summed field (µT) at (N, 3) points (sources beyond ``REACH_M`` left out)."""
        out = np.zeros((len(points), 3))
        if len(self.positions) == 0 or len(points) == 0:
            return out
        low, high = points.min(axis=0) - REACH_M, points.max(axis=0) + REACH_M
        near = np.all((self.positions >= low) & (self.positions <= high), axis=1)
        positions, moments = self.positions[near], self.moments[near]
        for start in range(0, len(points), chunk):
            r = points[start:start + chunk, None, :] - positions[None, :, :]
            dist = np.maximum(np.sqrt(np.einsum("nmk,nmk->nm", r, r)), MIN_DISTANCE_M)
            unit = r / dist[..., None]
            m_dot = np.einsum("nmk,mk->nm", unit, moments)
            b = (3.0 * m_dot[..., None] * unit - moments[None, :, :]) / dist[..., None] ** 3
            out[start:start + chunk] = b.sum(axis=1)
        return out

    def scaled(self, factor: float) -> Dipoles:
        return Dipoles(self.positions, self.moments * factor)


def earth_vector(intensity_uT: float, inclination_deg: float, declination_deg: float,
                 north_deg: float) -> FloatArray:
    """The Earth's field in the map frame (µT): horizontal towards magnetic north, dipping."""
    azimuth = math.radians(north_deg + declination_deg)
    dip = math.radians(inclination_deg)
    horizontal = intensity_uT * math.cos(dip)
    return np.array([horizontal * math.sin(azimuth), horizontal * math.cos(azimuth),
                     -intensity_uT * math.sin(dip)])


def _unit_rows(rng: np.random.Generator, n: int) -> FloatArray:
    v = rng.standard_normal((n, 3))
    unit: FloatArray = v / np.linalg.norm(v, axis=1, keepdims=True)
    return unit


def _column(zone: CircleZone, earth: FloatArray, rng: np.random.Generator) -> Dipoles:
    """Dipoles of a steel column, scaled to the zone's strength at its edge."""
    n = len(COLUMN_HEIGHTS_M)
    positions = np.array([[zone.center[0], zone.center[1], h] for h in COLUMN_HEIGHTS_M])
    induced = np.tile(earth / np.linalg.norm(earth), (n, 1))
    moments = induced + 0.7 * _unit_rows(rng, n)
    unit = Dipoles(positions, moments)
    angles = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
    ring = np.column_stack((zone.center[0] + zone.radius_m * np.cos(angles),
                            zone.center[1] + zone.radius_m * np.sin(angles),
                            np.full(len(angles), REFERENCE_HEIGHT_M)))
    mean = float(np.linalg.norm(unit.field(ring), axis=1).mean())
    return unit.scaled(zone.strength_uT / mean)


def _grid(points: list[tuple[float, float]], spacing: float) -> FloatArray:
    """Grid points (spacing ``spacing``) inside the polygon (at least its centroid)."""
    xs, ys = zip(*points, strict=True)
    gx = np.arange(min(xs) + spacing / 2, max(xs), spacing)
    gy = np.arange(min(ys) + spacing / 2, max(ys), spacing)
    inside = [(x, y) for x in gx for y in gy if point_in_polygon(points, x, y)]
    if not inside:
        inside = [(float(np.mean(xs)), float(np.mean(ys)))]
    return np.array(inside)


def _spread(xy: FloatArray, height: float, earth: FloatArray, induced: float,
            rms_uT: float, rng: np.random.Generator) -> Dipoles:
    """Dipoles at ``xy`` and ``height`` with random moments, scaled to an RMS at 1 m height."""
    positions = np.column_stack((xy, np.full(len(xy), height)))
    moments = induced * earth / np.linalg.norm(earth) + _unit_rows(rng, len(xy))
    unit = Dipoles(positions, moments)
    probe = np.column_stack((xy, np.full(len(xy), REFERENCE_HEIGHT_M)))
    rms = float(np.sqrt(np.mean(np.sum(unit.field(probe) ** 2, axis=1))))
    return unit.scaled(rms_uT / rms)


def _join(parts: list[Dipoles]) -> Dipoles:
    if not parts:
        return Dipoles(np.zeros((0, 3)), np.zeros((0, 3)))
    return Dipoles(np.vstack([p.positions for p in parts]), np.vstack([p.moments for p in parts]))


@dataclass(frozen=True)
class SiteField:
    """The field of a site: Earth's plus its steel's, in the map frame (µT)."""

    earth: FloatArray
    zones: Dipoles
    background: Dipoles

    def anomaly(self, points: FloatArray) -> FloatArray:
        """The steel's field at (N, 3) points (height above the floor in z)."""
        return self.zones.field(points) + self.background.field(points)

    def total(self, points: FloatArray) -> FloatArray:
        """Earth's field plus the anomaly."""
        return self.earth + self.anomaly(points)


@lru_cache(maxsize=8)
def site_field(map_: Map) -> SiteField:
    """The field of ``map_``'s site (fixed by the map's name; see the module docstring)."""
    field = map_.earth_field
    intensity = field.intensity_uT if field else DEFAULT_INTENSITY_UT
    inclination = field.inclination_deg if field else DEFAULT_INCLINATION_DEG
    earth = earth_vector(intensity, inclination, map_.declination_deg, map_.north_deg)
    rng = np.random.default_rng(zlib.crc32(f"site-field:{map_.name}".encode()))
    parts = []
    for zone in map_.disturbance_zones:
        if isinstance(zone, CircleZone):
            parts.append(_column(zone, earth, rng))
        else:
            xy = _grid(list(zone.points), AREA_SPACING_M)
            parts.append(_spread(xy, 0.0, earth, 0.5, zone.strength_uT, rng))
    (x0, y0), (x1, y1) = map_.extent_m
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    background = _spread(_grid(corners, BACKGROUND_SPACING_M), -BACKGROUND_DEPTH_M, earth,
                         0.3, BACKGROUND_UT, rng)
    return SiteField(earth=earth, zones=_join(parts), background=background)


def deflection_deg(total: FloatArray, earth: FloatArray) -> FloatArray:
    """Signed angle (deg) from the Earth's horizontal field to the total's, per row.

    Positive when the total field's horizontal part is turned clockwise seen from above,
    which makes a compass read a heading that much too small.
    """
    h = total[:, :2]
    cross = earth[0] * h[:, 1] - earth[1] * h[:, 0]
    dot = earth[0] * h[:, 0] + earth[1] * h[:, 1]
    result: FloatArray = -np.degrees(np.arctan2(cross, dot))
    return result
