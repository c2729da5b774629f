"""The map format (``pdr-map``): a floor plan image plus a JSON description in metres.

One JSON file describes one floor of a site; the image it names (SVG preferred) lies beside
it. The simulator, the server and the dashboard read the same file through :func:`load_map`.

Frames. The map frame is the pipeline's: x to the right, y up, metres, headings clockwise
from +y. The image's pixel frame has x to the right and y *down*; pixel
``origin_px`` is the map's (0, 0) and one pixel is ``metres_per_pixel`` metres, so
``px = origin_x + x / mpp`` and ``py = origin_y − y / mpp`` (:meth:`Map.to_pixel`).
``north_deg`` is the direction of true north clockwise from the map's +y axis, and
``declination_deg`` the site's magnetic declination (east positive): the pipeline's
``tracking.north_deg`` and ``compass.declination_deg``.

Contents: ``walls`` (polylines in metres, for drawing, checking routes and later map
matching), ``disturbance_zones`` (circles or polygons around steel structures, each with a
``strength_uT``), ``checkpoints`` (named points, like the short-range beacons of the
existing positioning system), ``routes`` (named polylines of waypoints, which the
simulator walks) and ``buildings`` (named outlines, for labels). Every model is frozen and
rejects unknown keys, so a misspelt key is an error, not a silent default.
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from collections.abc import Sequence
from itertools import pairwise
from pathlib import Path
from typing import Annotated, Any, Final, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
)

from . import repository
from .errors import PdrError
from .jsonfile import JsonFileError, read_json
from .pipeline.map_matching import crosses
from .samples import FloatArray

#: The value of the ``format`` key of every map file.
FORMAT: Final = "pdr-map"
#: The version of the format this module reads and writes.
VERSION: Final = 1
#: The coarsest scale of a map (m per px).
MAX_METRES_PER_PIXEL: Final = 100.0

Point = tuple[float, float]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Name = Annotated[str, Field(min_length=1, max_length=80, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")]


class MapError(PdrError):
    """A map file that cannot be read or does not follow the format; says where."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


def _points(points: Sequence[Point], least: int, what: str) -> tuple[Point, ...]:
    """Check a list of finite (x, y) points has at least ``least`` entries."""
    if len(points) < least:
        raise ValueError(f"{what} needs at least {least} points, got {len(points)}")
    for x, y in points:
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"{what} has a non-finite coordinate ({x}, {y})")
    return tuple((float(x), float(y)) for x, y in points)


class Wall(_Frozen):
    """A wall as a polyline (metres); ``kind`` says how to draw it."""

    points: tuple[Point, ...] = Field(description="Polyline vertices (m).")
    kind: Literal["outer", "inner", "glass"] = Field(default="inner")

    @field_validator("points")
    @classmethod
    def _two_points(cls, value: tuple[Point, ...]) -> tuple[Point, ...]:
        return _points(value, 2, "a wall")


class Building(_Frozen):
    """A named building outline (polygon, metres)."""

    name: Name
    outline: tuple[Point, ...]

    @field_validator("outline")
    @classmethod
    def _polygon(cls, value: tuple[Point, ...]) -> tuple[Point, ...]:
        return _points(value, 3, "a building outline")


class CircleZone(_Frozen):
    """A disturbance around a compact steel structure (a column, a cabinet)."""

    shape: Literal["circle"]
    id: Name
    source: str = Field(default="", max_length=200, description="What is there, in words.")
    center: Point = Field(description="Centre (m).")
    radius_m: float = Field(gt=0.0, le=100.0, description="Radius (m).")
    strength_uT: float = Field(gt=0.0, le=500.0, description="Field anomaly at the edge (µT).")

    @field_validator("center")
    @classmethod
    def _finite(cls, value: Point) -> Point:
        return _points([value], 1, "a zone centre")[0]


class PolygonZone(_Frozen):
    """A disturbance over an area (steel-reinforced floor, a server room, a lift shaft)."""

    shape: Literal["polygon"]
    id: Name
    source: str = Field(default="", max_length=200, description="What is there, in words.")
    points: tuple[Point, ...] = Field(description="Polygon vertices (m).")
    strength_uT: float = Field(gt=0.0, le=500.0, description="RMS field anomaly inside (µT).")

    @field_validator("points")
    @classmethod
    def _polygon(cls, value: tuple[Point, ...]) -> tuple[Point, ...]:
        return _points(value, 3, "a polygon zone")


Zone = Annotated[CircleZone | PolygonZone, Field(discriminator="shape")]


class Checkpoint(_Frozen):
    """A named point of the map, like a short-range beacon of the existing system."""

    name: Name
    x: Finite
    y: Finite


class Route(_Frozen):
    """A named walk: waypoints (m) joined by straight lines."""

    name: Name
    description: str = Field(default="", max_length=500)
    waypoints: tuple[Point, ...]

    @field_validator("waypoints")
    @classmethod
    def _two_points(cls, value: tuple[Point, ...]) -> tuple[Point, ...]:
        points = _points(value, 2, "a route")
        for a, b in pairwise(points):
            if math.dist(a, b) < 1e-6:
                raise ValueError(f"a route repeats the waypoint {a}")
        return points

    @property
    def length_m(self) -> float:
        """Length of the polyline (m)."""
        return polyline_length(self.waypoints)


class EarthField(_Frozen):
    """The undisturbed geomagnetic field at the site."""

    intensity_uT: float = Field(gt=10.0, le=80.0, description="Total intensity (µT).")
    inclination_deg: float = Field(ge=-90.0, le=90.0, description="Dip below horizontal (deg).")


class Map(_Frozen):
    """One floor of a site (see the module docstring for frames and units)."""

    format: Literal["pdr-map"] = FORMAT
    version: Literal[1] = VERSION
    name: Name
    title: str = Field(default="", max_length=200)
    floor: str = Field(default="", max_length=40)
    image: str = Field(min_length=1, description="Image file name, relative to the JSON file.")
    image_size_px: tuple[int, int] = Field(description="Image width and height (px).")
    metres_per_pixel: float = Field(gt=0.0, le=MAX_METRES_PER_PIXEL)
    origin_px: tuple[Finite, Finite] = Field(description="Pixel of the map's (0, 0).")
    north_deg: float = Field(ge=-360.0, le=360.0, description="True north, clockwise from +y.")
    declination_deg: float = Field(ge=-180.0, le=180.0, description="East positive (deg).")
    earth_field: EarthField | None = None
    buildings: tuple[Building, ...] = ()
    walls: tuple[Wall, ...] = ()
    disturbance_zones: tuple[Zone, ...] = ()
    checkpoints: tuple[Checkpoint, ...] = ()
    routes: tuple[Route, ...] = ()

    @field_validator("image_size_px")
    @classmethod
    def _positive_size(cls, value: tuple[int, int]) -> tuple[int, int]:
        if value[0] <= 0 or value[1] <= 0:
            raise ValueError(f"the image size must be positive, got {value}")
        return value

    @field_validator("routes", "checkpoints", "disturbance_zones", "buildings")
    @classmethod
    def _unique_names(cls, value: tuple[Any, ...], info: ValidationInfo) -> tuple[Any, ...]:
        what = {"routes": "route", "checkpoints": "checkpoint", "buildings": "building",
                "disturbance_zones": "disturbance zone"}[str(info.field_name)]
        names = [item.id if isinstance(item, CircleZone | PolygonZone) else item.name
                 for item in value]
        repeated = sorted(n for n, count in Counter(names).items() if count > 1)
        if repeated:
            raise ValueError(f"repeated {what} names: {', '.join(repeated)}")
        return value

    def route(self, name: str) -> Route:
        """The route called ``name`` (MapError listing the known routes otherwise)."""
        for route in self.routes:
            if route.name == name:
                return route
        known = ", ".join(r.name for r in self.routes) or "none"
        raise MapError(f"map {self.name!r} has no route {name!r}; its routes: {known}")

    def checkpoint(self, name: str) -> Checkpoint:
        """The checkpoint called ``name``."""
        for checkpoint in self.checkpoints:
            if checkpoint.name == name:
                return checkpoint
        raise MapError(f"map {self.name!r} has no checkpoint {name!r}")

    def to_pixel(self, x: float, y: float) -> Point:
        """Image pixel of map point (x, y) in metres."""
        return (self.origin_px[0] + x / self.metres_per_pixel,
                self.origin_px[1] - y / self.metres_per_pixel)

    def from_pixel(self, px: float, py: float) -> Point:
        """Map point (m) of image pixel (px, py)."""
        return ((px - self.origin_px[0]) * self.metres_per_pixel,
                (self.origin_px[1] - py) * self.metres_per_pixel)

    @property
    def extent_m(self) -> tuple[Point, Point]:
        """Lower-left and upper-right corners of the image in map metres."""
        width, height = self.image_size_px
        (x0, y1), (x1, y0) = self.from_pixel(0, 0), self.from_pixel(width, height)
        return (x0, y0), (x1, y1)


def polyline_length(points: Sequence[Point]) -> float:
    """Length of a polyline (m)."""
    return float(sum(math.dist(a, b) for a, b in pairwise(points)))


def zone_contains(zone: CircleZone | PolygonZone, x: float, y: float) -> bool:
    """Whether map point (x, y) lies inside the zone."""
    if isinstance(zone, CircleZone):
        return math.dist(zone.center, (x, y)) <= zone.radius_m
    return point_in_polygon(zone.points, x, y)


def point_in_polygon(polygon: Sequence[Point], x: float, y: float) -> bool:
    """Even-odd rule: whether (x, y) is inside the polygon."""
    inside = False
    for (x1, y1), (x2, y2) in zip(polygon, [*polygon[1:], polygon[0]], strict=True):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def wall_crossings(map_: Map, points: Sequence[Point]) -> list[tuple[int, int]]:
    """(segment index, wall index) of every place the polyline properly crosses a wall."""
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    moves = (xy[:-1, 0], xy[:-1, 1], xy[1:, 0], xy[1:, 1])
    found = [(int(i), j) for j, wall in enumerate(map_.walls)
             for i in np.flatnonzero(crosses(*moves, _segments((wall,))))]
    return sorted(found)


def describe(error: ValidationError) -> str:
    """A map's validation errors in one line, each after the field it is about."""
    parts = []
    for item in error.errors():
        where = ".".join(str(p) for p in item["loc"]) or "(top level)"
        parts.append(f"{where}: {str(item['msg']).removeprefix('Value error, ')}")
    return "; ".join(parts[:5]) + (f" (and {len(parts) - 5} more)" if len(parts) > 5 else "")


def parse_map(data: object, *, source: str = "map") -> Map:
    """A Map from decoded JSON, validated (MapError naming each bad field)."""
    if not isinstance(data, dict):
        raise MapError(f"{source}: a map must be a JSON object")
    if data.get("format") != FORMAT:
        raise MapError(f"{source}: not a pdr map (expected \"format\": \"{FORMAT}\")")
    try:
        # as the JSON it came as, strictly: a string is no number ("metres_per_pixel":
        # "0.1"), an array is a tuple, an integer a float
        return Map.model_validate_json(json.dumps(data), strict=True)
    except ValidationError as error:
        raise MapError(f"{source}: invalid map: {describe(error)}") from None


#: The repository's bundled maps (``maps/`` at the top of the repository).
BUNDLED_MAPS = repository.ROOT / "maps"


def find_map(spec: str) -> Path:
    """A map JSON path, or the name of a bundled map (``ascom-campus``); MapError naming
    the bundled ones when it is neither."""
    path = Path(spec)
    if path.is_file():
        return path
    bundled = BUNDLED_MAPS / f"{spec}.json"
    if bundled.is_file():
        return bundled
    names = sorted(p.stem for p in BUNDLED_MAPS.glob("*.json")) if BUNDLED_MAPS.is_dir() else []
    raise MapError(f"{spec}: no such map file, nor a bundled map (bundled: "
                   f"{', '.join(names) or 'none'})")


def load_map(path: str | Path, *, check_image: bool = True) -> Map:
    """Read and validate the map JSON at ``path``; with ``check_image`` its image must exist."""
    source = str(path)
    try:
        data = read_json(path, "the map")
    except JsonFileError as error:
        raise MapError(f"{source}: {error}") from None
    map_ = parse_map(data, source=source)
    if check_image and not image_path(path, map_).is_file():
        raise MapError(f"{source}: its image {map_.image!r} is not beside it")
    return map_


def image_path(json_path: str | Path, map_: Map) -> Path:
    """Where the map's image lies (relative to its JSON file)."""
    return Path(json_path).parent / map_.image


_NUMBERS = re.compile(r"\[\s*(-?[0-9.eE+-]+(?:,\s*-?[0-9.eE+-]+)*)\s*\]")
_ROWS = re.compile(r"\[\s*((?:\[[^\[\]]*\],\s*)*\[[^\[\]]*\])\s*\]")


def redrawn(doc: dict[str, Any], metres_per_pixel: float,
            origin_px: Sequence[float]) -> dict[str, Any]:
    """A map document (JSON) on a new scale and origin, with everything drawn on it (walls,
    buildings, zones, checkpoints, routes: metres) moved so it stays on the same pixels."""
    old_mpp, (old_x, old_y) = float(doc["metres_per_pixel"]), doc["origin_px"]
    new_x, new_y = float(origin_px[0]), float(origin_px[1])

    def move(p: Sequence[float]) -> list[float]:  # metres -> pixel (y down) -> new metres
        px, py = old_x + p[0] / old_mpp, old_y - p[1] / old_mpp
        return [(px - new_x) * metres_per_pixel, (new_y - py) * metres_per_pixel]

    def zone(z: dict[str, Any]) -> dict[str, Any]:
        if z.get("shape") == "circle":
            return {**z, "center": move(z["center"]),
                    "radius_m": z["radius_m"] * metres_per_pixel / old_mpp}
        return {**z, "points": [move(p) for p in z["points"]]}

    def checkpoint(c: dict[str, Any]) -> dict[str, Any]:
        x, y = move((c["x"], c["y"]))
        return {**c, "x": x, "y": y}

    out = dict(doc, metres_per_pixel=metres_per_pixel, origin_px=[new_x, new_y])
    out["walls"] = [{**w, "points": [move(p) for p in w["points"]]} for w in doc.get("walls", [])]
    out["buildings"] = [{**b, "outline": [move(p) for p in b["outline"]]}
                        for b in doc.get("buildings", [])]
    out["disturbance_zones"] = [zone(z) for z in doc.get("disturbance_zones", [])]
    out["checkpoints"] = [checkpoint(c) for c in doc.get("checkpoints", [])]
    out["routes"] = [{**r, "waypoints": [move(p) for p in r["waypoints"]]}
                     for r in doc.get("routes", [])]
    return out


def compact_json(data: Any) -> str:
    """Indented JSON with every vector and matrix on one line."""
    text = json.dumps(data, indent=1, ensure_ascii=False)
    text = _NUMBERS.sub(lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text)
    return _ROWS.sub(lambda m: "[" + re.sub(r"\],\s+", "], ", m.group(1)) + "]", text)


def to_json(map_: Map) -> str:
    """The map as indented JSON text (what :func:`load_map` reads), a polyline per line."""
    return compact_json(map_.model_dump(mode="json")) + "\n"


def wall_segments(map_: Map) -> FloatArray:
    """Every wall as straight segments, rows ``x0, y0, x1, y1`` in metres (for map matching)."""
    return _segments(map_.walls)


def _segments(walls: Sequence[Wall]) -> FloatArray:
    rows = [(a[0], a[1], b[0], b[1]) for wall in walls for a, b in pairwise(wall.points)]
    segments: FloatArray = np.array(rows, dtype=float).reshape(-1, 4)
    return segments


def site_settings(map_: Map) -> dict[str, object]:
    """What the map declares for the pipeline: its north and the site's declination."""
    return {"tracking": {"north_deg": map_.north_deg},
            "compass": {"declination_deg": map_.declination_deg}}
