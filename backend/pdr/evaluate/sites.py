"""Maps of the shared data sets' sites, as wall segments for map matching.

The competition floor (``msft-indoor-2020/site1-F1``) comes as GeoJSON shop and floor
outlines in longitude/latitude; its metre frame is the longitude/latitude bounding box of
the file scaled to the map's width and height (``floor_info.json``), x east, y north. Every
ring edge is a wall: the corridors between the shops are where the walkers went.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..samples import FloatArray


def msft_walls(site: Path) -> FloatArray:
    """Wall segments ``(N, 4)`` rows ``x0, y0, x1, y1`` in metres of the floor map."""
    try:
        features = json.loads((site / "geojson_map.json").read_text(encoding="utf-8"))["features"]
        info = json.loads((site / "floor_info.json").read_text(encoding="utf-8"))["map_info"]
        width, height = float(info["width"]), float(info["height"])
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise FormatError(f"{site}: not a competition site folder ({error})") from None
    rings = [np.asarray(ring, dtype=float) for f in features for ring in _rings(f["geometry"])]
    points = np.concatenate(rings)
    low, high = points.min(axis=0), points.max(axis=0)
    scale = np.array([width, height]) / (high - low)
    segments = [np.hstack(((r[:-1] - low) * scale, (r[1:] - low) * scale)) for r in rings]
    walls: FloatArray = np.concatenate(segments)
    return walls


def _rings(geometry: dict[str, Any]) -> list[list[list[float]]]:
    if geometry["type"] == "Polygon":
        return list(geometry["coordinates"])
    if geometry["type"] == "MultiPolygon":
        return [ring for polygon in geometry["coordinates"] for ring in polygon]
    return []
