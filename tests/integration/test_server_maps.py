"""Maps through the API: upload an image, georeference it, edit its contents, delete it."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

SVG = (b'<?xml version="1.0"?>\n<svg xmlns="http://www.w3.org/2000/svg" width="800" '
       b'height="400"><rect width="800" height="400" fill="#eee"/></svg>\n')


def png(width: int, height: int) -> bytes:
    """A valid (blank, greyscale) PNG of the given size."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(
            ">I", zlib.crc32(kind + data))

    rows = b"".join(b"\x00" + b"\xff" * width for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0,
                                                            0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def upload(client: TestClient, auth: dict[str, str], name: str, content: bytes,
           filename: str = "plan.svg") -> Any:
    return client.post("/api/maps", headers=auth, data={"name": name, "title": "Floor 2"},
                       files={"image": (filename, content, "application/octet-stream")})


def test_upload_georeference_edit_delete(client: TestClient, auth: dict[str, str]) -> None:
    made = upload(client, auth, "lab-2", SVG)
    assert made.status_code == 201, made.text
    floor = made.json()
    assert (floor["georeferenced"], floor["image_size_px"], floor["revision"]) == \
        (False, [800, 400], 1)
    map_id = floor["id"]
    image = client.get(f"/api/maps/{map_id}/image")
    assert image.content == SVG and image.headers["content-type"].startswith("image/svg+xml")
    assert "default-src 'none'" in image.headers["content-security-policy"]

    # two clicked points 200 px apart that are 10 m apart on the ground: 0.05 m/px
    geo = client.post(f"/api/maps/{map_id}/georeference", headers=auth, json={
        "points_px": [[100, 300], [300, 300]], "distance_m": 10.0, "north_deg": 15.0})
    assert geo.status_code == 200, geo.text
    doc = geo.json()["map"]
    assert doc["metres_per_pixel"] == pytest.approx(0.05)
    assert doc["origin_px"] == [100.0, 300.0] and doc["north_deg"] == 15.0
    assert geo.json()["georeferenced"] and geo.json()["revision"] == 2

    edited = client.patch(f"/api/maps/{map_id}", headers=auth, json={
        "revision": 2,
        "walls": [{"points": [[0, 0], [10, 0], [10, 5]], "kind": "outer"}],
        "checkpoints": [{"name": "door", "x": 1.0, "y": 2.0}],
        "disturbance_zones": [{"shape": "circle", "id": "column", "center": [5, 2],
                               "radius_m": 1.0, "strength_uT": 20.0}]})
    assert edited.status_code == 200, edited.text
    assert edited.json()["map"]["checkpoints"] == [{"name": "door", "x": 1.0, "y": 2.0}]
    stale = client.patch(f"/api/maps/{map_id}", headers=auth,
                         json={"revision": 2, "title": "late"})
    assert stale.status_code == 409
    twice = client.patch(f"/api/maps/{map_id}", headers=auth, json={
        "checkpoints": [{"name": "a", "x": 0, "y": 0}, {"name": "a", "x": 1, "y": 1}]})
    assert twice.status_code == 422 and twice.json() == {
        "detail": "checkpoints: repeated checkpoint names: a", "field": "checkpoints"}
    untitled = client.patch(f"/api/maps/{map_id}", headers=auth, json={"title": None})
    assert untitled.status_code == 422 and untitled.json()["field"] == "title"
    short = client.patch(f"/api/maps/{map_id}", headers=auth,
                         json={"walls": [{"points": [[0, 0]]}]})
    assert short.status_code == 422
    assert [m["id"] for m in client.get("/api/maps").json()] == [map_id]
    assert client.delete(f"/api/maps/{map_id}", headers=auth).status_code == 204
    assert client.get(f"/api/maps/{map_id}").status_code == 404


def test_images_are_checked(client: TestClient, auth: dict[str, str]) -> None:
    assert upload(client, auth, "raster", png(64, 32), "plan.png").json()["image_size_px"] \
        == [64, 32]
    assert upload(client, auth, "raster", png(8, 8), "plan.png").status_code == 409
    assert upload(client, auth, "text", b"hello", "plan.svg").status_code == 415
    marked = upload(client, auth, "marked", b"\xef\xbb\xbf" + SVG)  # a UTF-8 byte-order mark
    assert marked.status_code == 201 and marked.json()["image_size_px"] == [800, 400]
    empty = upload(client, auth, "empty", b"")
    assert empty.status_code == 422 and empty.json()["field"] == "image"
    entity = b'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "b">]><svg width="1" height="1"/>'
    assert upload(client, auth, "bomb", entity).status_code == 422
    broken = upload(client, auth, "broken", b"<svg width='10' height='10'><g></svg>")
    assert broken.status_code == 422 and broken.json()["line"] == 1
    assert upload(client, auth, "../evil", SVG).status_code == 422
    huge = "9" * 400
    for attributes in ('viewBox="0 0 nan nan"', 'viewBox="0 0 inf 10"', 'viewBox="0 0 1e400 10"',
                       f'width="{huge}" height="10"'):
        odd = upload(client, auth, "odd", f'<svg xmlns="http://www.w3.org/2000/svg" '
                     f'{attributes}/>'.encode())
        assert odd.status_code == 422 and odd.json()["field"] == "image", (attributes, odd.text)
    same = client.post("/api/maps/0123456789abcdef/georeference", headers=auth, json={
        "points_px": [[1, 1], [1, 1]], "distance_m": 1.0})
    assert same.status_code == 404


def test_an_svg_in_an_encoding_that_cannot_be_read(client: TestClient,
                                                   auth: dict[str, str]) -> None:
    for encoding in ("bogus", "euc-jp", "hex", "idna"):
        svg = f'<?xml version="1.0" encoding="{encoding}"?><svg width="8" height="8"/>'
        answer = upload(client, auth, "encoded", svg.encode())
        assert answer.status_code == 422, (encoding, answer.text)
        assert answer.json()["field"] == "image" and "UTF-8" in answer.json()["detail"]


def test_georeference_needs_two_distinct_points(client: TestClient, auth: dict[str, str]) -> None:
    map_id = upload(client, auth, "lab-3", SVG).json()["id"]
    answer = client.post(f"/api/maps/{map_id}/georeference", headers=auth, json={
        "points_px": [[5, 5], [5.2, 5]], "distance_m": 3.0})
    assert answer.status_code == 422 and answer.json()["field"] == "points_px"


def test_a_georeference_beyond_the_scales_says_which_value(client: TestClient,
                                                          auth: dict[str, str]) -> None:
    map_id = upload(client, auth, "lab-4", SVG).json()["id"]
    far = client.post(f"/api/maps/{map_id}/georeference", headers=auth, json={
        "points_px": [[0, 0], [100, 0]], "distance_m": 50_000.0})
    assert far.status_code == 422 and far.json()["field"] == "distance_m"
    assert far.json()["detail"] == "50000 m over 100.0 px is 500 m per pixel; a map has at " \
        "most 100"
    for text in ("NaN", "Infinity"):
        odd = client.post(f"/api/maps/{map_id}/georeference", headers={
            **auth, "content-type": "application/json"},
            content='{"points_px": [[0, 0], [100, 0]], "distance_m": ' + text + "}")
        assert odd.status_code == 422 and odd.json()["field"] == "body.distance_m"
        assert "finite" in odd.json()["detail"], odd.text


def test_analysis_with_an_uploaded_map(client: TestClient, auth: dict[str, str],
                                       demo_id: str) -> None:
    map_id = upload(client, auth, "site", SVG).json()["id"]
    client.post(f"/api/maps/{map_id}/georeference", headers=auth, json={
        "points_px": [[0, 400], [800, 400]], "distance_m": 40.0, "north_deg": 90.0,
        "declination_deg": 3.0})
    settings = client.post(f"/api/recordings/{demo_id}/analysis",
                           json={"map": map_id}).json()["settings"]
    assert settings["tracking"]["north_deg"] == 90.0
    assert settings["compass"]["declination_deg"] == 3.0
    missing = client.post(f"/api/recordings/{demo_id}/analysis",
                          json={"map": "0123456789abcdef"})
    assert missing.status_code == 422 and missing.json()["field"] == "map"


def test_bundled_map_image(configure: Any, open_client: Any, demo_path: Path) -> None:
    campus = demo_path.parents[1] / "maps"
    if not list(campus.glob("*.json")):
        pytest.skip("no bundled maps")
    served = open_client(configure(bundled_maps=campus))
    floor = served.get("/api/maps").json()[0]
    assert floor["georeferenced"]
    image = served.get(f"/api/maps/{floor['id']}/image")
    assert image.status_code == 200 and image.content.lstrip().startswith(b"<")


def test_a_new_georeference_keeps_everything_drawn_on_its_pixels(client: TestClient,
                                                                auth: dict[str, str]) -> None:
    map_id = upload(client, auth, "lab-3", SVG).json()["id"]
    client.post(f"/api/maps/{map_id}/georeference", headers=auth, json={
        "points_px": [[100, 300], [300, 300]], "distance_m": 10.0})  # 0.05 m/px, origin 100,300
    drawn = client.patch(f"/api/maps/{map_id}", headers=auth, json={
        "walls": [{"points": [[0, 0], [10, 0]]}],
        "buildings": [{"name": "A", "outline": [[0, 0], [10, 0], [10, 5]]}],
        "checkpoints": [{"name": "door", "x": 10.0, "y": 5.0}],
        "disturbance_zones": [{"shape": "circle", "id": "col", "center": [0, 0],
                               "radius_m": 1.0, "strength_uT": 20.0},
                              {"shape": "polygon", "id": "lift", "points": [[0, 0], [1, 0],
                                                                            [1, 1]],
                               "strength_uT": 10.0}],
        "routes": [{"name": "r", "waypoints": [[0, 0], [10, 5]]}]})
    assert drawn.status_code == 200, drawn.text
    # a finer scale (0.025 m/px) and another origin (200, 350)
    again = client.post(f"/api/maps/{map_id}/georeference", headers=auth, json={
        "points_px": [[200, 350], [600, 350]], "distance_m": 10.0})
    assert again.status_code == 200, again.text
    doc = again.json()["map"]

    def pixel(p: list[float]) -> list[float]:
        return [round(doc["origin_px"][0] + p[0] / doc["metres_per_pixel"], 6),
                round(doc["origin_px"][1] - p[1] / doc["metres_per_pixel"], 6)]

    assert [pixel(p) for p in doc["walls"][0]["points"]] == [[100, 300], [300, 300]]
    assert [pixel(p) for p in doc["buildings"][0]["outline"]][2] == [300, 200]
    assert pixel([doc["checkpoints"][0]["x"], doc["checkpoints"][0]["y"]]) == [300, 200]
    circle, polygon = doc["disturbance_zones"]
    assert pixel(circle["center"]) == [100, 300] and circle["radius_m"] == pytest.approx(0.5)
    assert pixel(polygon["points"][2]) == [120, 280]
    assert [pixel(p) for p in doc["routes"][0]["waypoints"]] == [[100, 300], [300, 200]]


@pytest.mark.parametrize(("body", "field"), [
    ({"points_px": [[0, 0], [100, 0]], "distance_m": "50"}, "body.distance_m"),
    ({"points_px": [[0, 0], [100, 0]], "distance_m": True}, "body.distance_m"),
    ({"points_px": [["0", 0], [100, 0]], "distance_m": 50}, "body.points_px.0.0"),
    ({"points_px": [[0, 0], [100, 0]], "distance_m": 50, "north_deg": "90"},
     "body.north_deg"),
    ({"points_px": [[0, 0], [100, 0]], "distance_m": 50, "revision": "1"}, "body.revision"),
])
def test_a_number_written_as_a_string_or_a_boolean_is_refused(
        client: TestClient, auth: dict[str, str], body: dict[str, Any], field: str) -> None:
    """Lax validation read "50" as 50 and true as 1; a client sending either has a bug
    that should be said, as the map files' and settings' strict reading says it."""
    map_id = upload(client, auth, "lab-strict", SVG).json()["id"]
    answer = client.post(f"/api/maps/{map_id}/georeference", headers=auth, json=body)
    assert answer.status_code == 422 and answer.json()["field"] == field, answer.text
