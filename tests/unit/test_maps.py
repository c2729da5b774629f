"""The map format: validation with clear errors, frames, geometry, and the bundled campus."""

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from pdr.maps import (
    Map,
    MapError,
    load_map,
    parse_map,
    point_in_polygon,
    polyline_length,
    to_json,
    wall_crossings,
    zone_contains,
)
from pdr.simulate.campus import EXPERIMENT_DISTANCES_M, campus_map

ROOT = Path(__file__).resolve().parents[2]
BUNDLED = ROOT / "maps" / "ascom-campus.json"


def minimal(**changes):
    data = {"format": "pdr-map", "name": "tiny", "image": "tiny.svg",
            "image_size_px": [100, 50], "metres_per_pixel": 0.1, "origin_px": [10, 40],
            "north_deg": 0.0, "declination_deg": 0.0,
            "routes": [{"name": "r", "waypoints": [[0, 0], [3, 4]]}]}
    data.update(changes)
    return data


def test_a_minimal_map_parses_with_defaults():
    map_ = parse_map(minimal())
    assert map_.version == 1 and map_.walls == () and map_.route("r").length_m == 5.0


def test_unknown_key_is_an_error_naming_it():
    with pytest.raises(MapError, match=r"metres_per_pixle"):
        parse_map(minimal(metres_per_pixle=0.1))


def test_not_a_map():
    with pytest.raises(MapError, match="not a pdr map"):
        parse_map({"name": "x"})
    with pytest.raises(MapError, match="JSON object"):
        parse_map([1, 2])


def test_bad_zone_names_the_field_and_bound():
    zone = {"shape": "circle", "id": "z", "center": [1, 1], "radius_m": -1, "strength_uT": 5}
    with pytest.raises(MapError, match=r"disturbance_zones\.0\.circle\.radius_m.*greater than 0"):
        parse_map(minimal(disturbance_zones=[zone]))


def test_unknown_zone_shape():
    with pytest.raises(MapError, match="disturbance_zones"):
        parse_map(minimal(disturbance_zones=[{"shape": "ellipse", "id": "z"}]))


def test_repeated_names_are_errors():
    routes = [{"name": "r", "waypoints": [[0, 0], [1, 0]]}] * 2
    with pytest.raises(MapError, match="repeated route names: r"):
        parse_map(minimal(routes=routes))


def test_degenerate_geometry_is_rejected():
    with pytest.raises(MapError, match="at least 2 points"):
        parse_map(minimal(walls=[{"points": [[0, 0]]}]))
    with pytest.raises(MapError, match="repeats the waypoint"):
        parse_map(minimal(routes=[{"name": "r", "waypoints": [[0, 0], [0, 0], [1, 1]]}]))
    with pytest.raises(MapError, match="non-finite"):
        parse_map(minimal(walls=[{"points": [[0, 0], [float("nan"), 1]]}]))


def test_unknown_route_lists_the_known_ones():
    with pytest.raises(MapError, match="no route 'x'; its routes: r"):
        parse_map(minimal()).route("x")


def test_pixels_and_metres():
    map_ = parse_map(minimal())
    assert map_.to_pixel(0.0, 0.0) == (10.0, 40.0)
    assert map_.to_pixel(1.0, 2.0) == pytest.approx((20.0, 20.0))
    assert map_.from_pixel(*map_.to_pixel(3.3, -1.2)) == pytest.approx((3.3, -1.2))
    assert map_.extent_m == (pytest.approx((-1.0, -1.0)), pytest.approx((9.0, 4.0)))


def test_zones_and_polygons():
    square = ((0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0))
    assert point_in_polygon(square, 1.0, 1.0) and not point_in_polygon(square, 3.0, 1.0)
    map_ = parse_map(minimal(disturbance_zones=[
        {"shape": "circle", "id": "c", "center": [0, 0], "radius_m": 1, "strength_uT": 5},
        {"shape": "polygon", "id": "p", "points": square, "strength_uT": 5}]))
    circle, polygon = map_.disturbance_zones
    assert zone_contains(circle, 0.6, 0.6) and not zone_contains(circle, 0.8, 0.8)
    assert zone_contains(polygon, 1.5, 0.5) and not zone_contains(polygon, -0.1, 0.5)


def test_wall_crossings():
    map_ = parse_map(minimal(walls=[{"points": [[1, -1], [1, 1]]}]))
    assert wall_crossings(map_, [(0.0, 0.0), (2.0, 0.0)]) == [(0, 0)]
    assert wall_crossings(map_, [(0.0, 0.0), (0.5, 3.0)]) == []
    assert polyline_length([(0.0, 0.0), (3.0, 4.0), (3.0, 5.0)]) == 6.0


def test_load_map_errors_say_where(tmp_path):
    path = tmp_path / "m.json"
    path.write_text("{\n  oops", encoding="utf-8")
    with pytest.raises(MapError, match=r"not JSON: .* line 2"):
        load_map(path)
    path.write_text(json.dumps(minimal()), encoding="utf-8")
    with pytest.raises(MapError, match=r"image 'tiny\.svg' is not beside it"):
        load_map(path)
    assert load_map(path, check_image=False).name == "tiny"
    with pytest.raises(MapError, match=r"missing.json: no such file \(of the map\)"):
        load_map(tmp_path / "missing.json")


def test_the_campus_routes_have_table_4_2s_distances_and_cross_no_wall():
    map_ = campus_map()
    lengths = [r.length_m for r in map_.routes if r.name.startswith("exp")]
    assert lengths == pytest.approx(list(EXPERIMENT_DISTANCES_M), abs=1e-6)
    for route in map_.routes:
        assert wall_crossings(map_, route.waypoints) == [], route.name
    assert {b.name for b in map_.buildings} == {"A", "B", "C"}
    assert map_.checkpoint("calibration-spot").x == 25.0


def test_the_bundled_map_is_the_campus_and_its_image_matches():
    map_ = load_map(BUNDLED)
    assert BUNDLED.read_text(encoding="utf-8") == to_json(campus_map()), \
        "maps/ is stale: run python -m pdr.simulate.demo"
    svg = ET.parse(BUNDLED.parent / map_.image).getroot()
    assert (int(svg.get("width")), int(svg.get("height"))) == map_.image_size_px
    assert isinstance(map_, Map) and math.isclose(map_.north_deg, 20.0)


def test_many_checkpoints_are_checked_for_repeated_names_at_once():
    """Repeated names were found with ``names.count`` for every name (quadratic): a map of
    50 000 checkpoints took minutes to load."""
    import time

    checkpoints = [{"name": f"c{i}", "x": 0.0, "y": 0.0} for i in range(50_000)]
    checkpoints.append({"name": "c7", "x": 1.0, "y": 1.0})
    started = time.perf_counter()
    with pytest.raises(MapError, match="repeated checkpoint names: c7"):
        parse_map(minimal(checkpoints=checkpoints))
    assert time.perf_counter() - started < 5.0


def test_a_number_written_as_a_string_is_refused() -> None:
    doc = json.loads(BUNDLED.read_text(encoding="utf-8"))
    doc["metres_per_pixel"] = "0.1"
    with pytest.raises(MapError, match="metres_per_pixel: Input should be a valid number"):
        parse_map(doc)
    doc["metres_per_pixel"] = 1  # an integer is a number
    assert parse_map(doc).metres_per_pixel == 1.0
