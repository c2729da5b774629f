"""Maps: upload a floor plan, georeference it by two clicked points and their distance,
set the origin and north, and draw a checkpoint."""

from __future__ import annotations

import json
import re
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from e2e_support import Server, answer_next_dialog, canvas_stats, open_dashboard, requests_sent
from playwright.sync_api import expect

PLAN = """<svg xmlns="http://www.w3.org/2000/svg" width="800" height="400" viewBox="0 0 800 400">
<rect x="0" y="0" width="800" height="400" fill="#ffffff"/>
<rect x="100" y="100" width="400" height="200" fill="none" stroke="#333" stroke-width="4"/>
<circle cx="100" cy="100" r="6" fill="#d00"/><circle cx="500" cy="100" r="6" fill="#d00"/>
</svg>"""


def click_image_pixel(page: Any, px: float, py: float) -> None:
    """Click the plan editor at image pixel (px, py) (its frame: x right, y = −row)."""
    canvas = page.get_by_role("img", name="Floor plan editor")
    view = json.loads(canvas.get_attribute("data-view"))
    x = view["width"] / 2 + (px - view["cx"]) * view["ppm"]
    y = view["height"] / 2 - (-py - view["cy"]) * view["ppm"]
    canvas.click(position={"x": x, "y": y})


def upload_plan(page: Any, server: Server, tmp_path: Path, name: str) -> Any:
    """Open Maps and upload ``PLAN`` as ``name``; returns the Maps view."""
    image = tmp_path / "plan.svg"
    image.write_text(PLAN)
    open_dashboard(page, server, "maps")
    view = page.get_by_role("region", name="Maps")
    view.get_by_label("Floor plan image", exact=True).set_input_files(str(image))
    view.get_by_label("Map name", exact=True).fill(name)
    view.get_by_role("button", name="Upload map").click()
    expect(view.get_by_label("Map scale", exact=True)).to_contain_text("800×400 px")
    page.wait_for_timeout(300)  # the plan drawn, before a test clicks on it
    return view


@contextmanager
def own_plan(page: Any, server: Server, tmp_path: Path, prefix: str) -> Iterator[tuple[Any, str]]:
    """Upload ``PLAN`` under a name of its own (the server is shared); the Maps view and the
    map's id. The map is deleted afterwards."""
    name = f"{prefix}-{uuid.uuid4().hex[:8]}"
    view = upload_plan(page, server, tmp_path, name)
    map_id = next(m["id"] for m in server.api("GET", "/api/maps") if m["name"] == name)
    try:
        yield view, map_id
    finally:
        if any(m["id"] == map_id for m in server.api("GET", "/api/maps")):  # a test may delete it
            server.api("DELETE", f"/api/maps/{map_id}")


def georeference(page: Any, view: Any, distance_m: str) -> None:
    """Scale the plan by its two red dots (400 px apart), ``distance_m`` apart."""
    view.get_by_role("radio", name="Scale: two points").check()
    click_image_pixel(page, 100, 100)
    click_image_pixel(page, 500, 100)
    view.get_by_label("Distance between the points (m)", exact=True).fill(distance_m)
    view.get_by_role("button", name="Save georeference").click()
    expect(page.get_by_role("status").filter(has_text="Georeferenced")).to_be_visible()


def test_a_bad_zone_strength_or_radius_is_refused_not_replaced(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    with own_plan(page, server, tmp_path, "e2e-zone-limits") as (view, map_id):
        georeference(page, view, "400")  # 1 m per pixel
        scale = view.get_by_label("Map scale", exact=True)
        strength = view.get_by_label("Zone strength (µT)", exact=True)
        view.get_by_role("radio", name="Circle zone").check()
        for text, why in [("-5", "must be greater than 0 µT"), ("abc", "enter a number"),
                          ("1000", "must be at most 500 µT")]:
            strength.fill(text)
            expect(strength).to_have_attribute("aria-invalid", "true")
            expect(view.get_by_text(why)).to_be_visible()
            click_image_pixel(page, 300, 200)
            # this refusal's own alert (each names its reason), not the one before it
            expect(page.get_by_role("alert").filter(
                has_text=f"Not drawn: the zone strength is not valid ({why}")).to_be_visible()
            expect(scale).to_contain_text("0 zones")
        strength.fill("30")
        expect(strength).not_to_have_attribute("aria-invalid", "true")
        # 150 m is more than a zone's radius can be: refused, the centre kept for another edge
        click_image_pixel(page, 300, 200)
        click_image_pixel(page, 450, 200)
        expect(page.get_by_role("alert").filter(has_text="radius is at most 100 m")).to_be_visible()
        expect(scale).to_contain_text("0 zones")
        click_image_pixel(page, 340, 200)
        expect(scale).to_contain_text("1 zone ")
        view.get_by_role("button", name="Save drawing").click()
        expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
        (zone,) = server.api("GET", f"/api/maps/{map_id}")["map"]["disturbance_zones"]
        assert zone["strength_uT"] == 30 and abs(zone["radius_m"] - 40) < 1.5, zone
    assert page_errors == []


def test_georeference_numbers_are_checked_on_their_fields(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    with own_plan(page, server, tmp_path, "e2e-georef-fields") as (view, map_id):
        click_image_pixel(page, 100, 100)  # the scale tool is chosen after an upload
        click_image_pixel(page, 500, 100)
        distance = view.get_by_label("Distance between the points (m)", exact=True)
        north = view.get_by_label("North (deg, clockwise from image up)", exact=True)
        save = view.get_by_role("button", name="Save georeference")
        # Number() would take these: hexadecimal, an exponent
        for text in ["0x10", "1e3", "-20"]:
            distance.fill(text)
            save.click()
            expect(distance).to_have_attribute("aria-invalid", "true")
            expect(distance).to_be_focused()
        distance.fill("20")
        expect(distance).not_to_have_attribute("aria-invalid", "true")
        north.fill("400")
        save.click()
        expect(north).to_have_attribute("aria-invalid", "true")
        expect(view.get_by_text("must be at most 360 deg")).to_be_visible()
        # a distance the server refuses (250 m per pixel) is marked on its field too
        north.fill("10")
        distance.fill("100000")
        save.click()
        expect(page.get_by_role("alert").filter(has_text="The georeference was refused")) \
            .to_be_visible()
        expect(distance).to_have_attribute("aria-invalid", "true")
        expect(view.get_by_text("m per pixel; a map has at most 100")).to_be_visible()
        assert server.api("GET", f"/api/maps/{map_id}")["georeferenced"] is False
        distance.fill("20")
        save.click()
        expect(page.get_by_role("status").filter(has_text="Georeferenced")).to_be_visible()
        assert server.api("GET", f"/api/maps/{map_id}")["map"]["north_deg"] == 10
    assert page_errors == []


def open_map(page: Any, server: Server, map_id: str) -> Any:
    """Open Maps in ``page`` on the map ``map_id``; the Maps view."""
    open_dashboard(page, server, "maps")
    view = page.get_by_role("region", name="Maps")
    view.get_by_label("Map to edit", exact=True).select_option(map_id)
    expect(view.get_by_label("Map scale", exact=True)).to_contain_text("800×400 px")
    page.wait_for_timeout(300)
    return view


def add_checkpoint(page: Any, view: Any, name: str, px: float, py: float) -> None:
    view.get_by_role("radio", name="Checkpoint").check()
    view.get_by_label("Checkpoint name", exact=True).fill(name)
    click_image_pixel(page, px, py)


def pixel_of(doc: dict[str, Any], checkpoint: dict[str, Any]) -> tuple[float, float]:
    return (doc["origin_px"][0] + checkpoint["x"] / doc["metres_per_pixel"],
            doc["origin_px"][1] - checkpoint["y"] / doc["metres_per_pixel"])


def two_tabs(context: Any) -> tuple[Any, Any, list[str]]:
    """Two pages of one browser, as two tabs, and their uncaught errors."""
    tabs = context.new_page(), context.new_page()
    errors: list[str] = []
    for tab in tabs:
        tab.on("pageerror", lambda error: errors.append(str(error)))
    return *tabs, errors


def test_a_drawing_saved_after_someone_else_is_reapplied_on_their_version(
        context: Any, server: Server, tmp_path: Path) -> None:
    tab_a, tab_b, errors = two_tabs(context)
    with own_plan(tab_a, server, tmp_path, "e2e-two-tabs") as (view_a, map_id):
        server.api("PATCH", f"/api/maps/{map_id}", json={"checkpoints": [
            {"name": "old", "x": 5, "y": 5}]})
        view_a = open_map(tab_a, server, map_id)
        view_b = open_map(tab_b, server, map_id)
        # tab A erases old, draws door, saves, then georeferences (another scale and origin)
        view_a.get_by_role("radio", name="Erase").check()
        click_image_pixel(tab_a, 100, 300)  # old: 5 m right of and above (0, 400) at 0.05 m/px
        add_checkpoint(tab_a, view_a, "door", 200, 200)
        view_a.get_by_role("button", name="Save drawing").click()
        expect(tab_a.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
        georeference(tab_a, view_a, "40")  # 0.1 m per pixel, the origin at (100, 100)
        # tab B, on the map as it was: erases old too, draws door and from-b, saves
        view_b.get_by_role("radio", name="Erase").check()
        click_image_pixel(tab_b, 100, 300)
        add_checkpoint(tab_b, view_b, "door", 300, 200)
        add_checkpoint(tab_b, view_b, "from-b", 400, 200)
        scale_b = view_b.get_by_label("Map scale", exact=True)
        expect(scale_b).to_contain_text("2 checkpoints")
        view_b.get_by_role("button", name="Save drawing").click()
        alert = tab_b.get_by_role("alert")
        expect(alert).to_contain_text("Someone else saved this map meanwhile: your 2 unsaved "
                                      "changes are re-applied on their version; check and "
                                      "save again.")
        expect(alert).to_contain_text("Erasing checkpoint old is skipped")
        expect(alert).to_contain_text("Your checkpoint door is now door-2")
        expect(scale_b).to_contain_text("0.1000 m/px")
        expect(scale_b).to_contain_text("3 checkpoints")
        expect(view_b.get_by_role("button", name="Save drawing")).to_be_enabled()
        assert server.api("GET", f"/api/maps/{map_id}")["map"]["checkpoints"][0]["name"] == "door"
        view_b.get_by_role("button", name="Save drawing").click()
        expect(tab_b.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
        doc = server.api("GET", f"/api/maps/{map_id}")["map"]
        where = {c["name"]: pixel_of(doc, c) for c in doc["checkpoints"]}
        assert sorted(where) == ["door", "door-2", "from-b"], where
        # each where it was clicked on the plan, whatever scale the map had then
        for name, (px, py) in [("door", (200, 200)), ("door-2", (300, 200)),
                               ("from-b", (400, 200))]:
            assert abs(where[name][0] - px) < 1.5 and abs(where[name][1] - py) < 1.5, where
    assert errors == []


def test_a_georeference_saved_after_someone_else_keeps_the_drawing_and_the_picks(
        context: Any, server: Server, tmp_path: Path) -> None:
    tab_a, tab_b, errors = two_tabs(context)
    with own_plan(tab_a, server, tmp_path, "e2e-two-tabs-georef") as (view_a, map_id):
        view_b = open_map(tab_b, server, map_id)
        add_checkpoint(tab_b, view_b, "pending", 300, 200)
        add_checkpoint(tab_a, view_a, "theirs", 200, 200)
        view_a.get_by_role("button", name="Save drawing").click()
        expect(tab_a.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
        view_b.get_by_role("radio", name="Scale: two points").check()
        click_image_pixel(tab_b, 100, 100)
        click_image_pixel(tab_b, 500, 100)
        view_b.get_by_label("Distance between the points (m)", exact=True).fill("20")
        save = view_b.get_by_role("button", name="Save georeference")
        save.click()
        expect(tab_b.get_by_role("alert")).to_contain_text(
            "your 1 unsaved change is re-applied on their version")
        expect(tab_b.get_by_role("alert")).to_contain_text("Save georeference again")
        expect(view_b.get_by_label("Map scale", exact=True)).to_contain_text("2 checkpoints")
        save.click()
        expect(tab_b.get_by_role("status").filter(has_text="with the drawing")).to_be_visible()
        entry = server.api("GET", f"/api/maps/{map_id}")
        assert entry["georeferenced"] is True
        names = sorted(c["name"] for c in entry["map"]["checkpoints"])
        assert names == ["pending", "theirs"], names
    assert errors == []


def test_a_floor_plan_is_georeferenced_by_two_points(page: Any, server: Server, shot: Any,
                                                     tmp_path: Path,
                                                     page_errors: list[str]) -> None:
    view = upload_plan(page, server, tmp_path, "e2e-plan")
    expect(view.get_by_label("Map scale", exact=True)).to_contain_text("not georeferenced")
    # the scale tool is chosen after an upload: click A and B, 400 px apart, 20 m apart
    expect(view.get_by_role("radio", name="Scale: two points")).to_be_checked()
    click_image_pixel(page, 100, 100)
    click_image_pixel(page, 500, 100)
    expect(view.get_by_label("Picked points", exact=True)).to_contain_text("px apart")
    view.get_by_label("Distance between the points (m)", exact=True).fill("20")
    view.get_by_role("radio", name="Origin").check()
    click_image_pixel(page, 100, 300)
    view.get_by_label("North (deg, clockwise from image up)", exact=True).fill("15")
    shot("picked")
    view.get_by_role("button", name="Save georeference").click()
    expect(page.get_by_role("status").filter(has_text="Georeferenced e2e-plan")).to_be_visible()
    entry = next(m for m in server.api("GET", "/api/maps") if m["name"] == "e2e-plan")
    doc = server.api("GET", f"/api/maps/{entry['id']}")
    assert doc["georeferenced"] is True
    mpp = doc["map"]["metres_per_pixel"]
    assert abs(mpp - 0.05) < 0.05 * 0.01, mpp  # within 1 %
    ox, oy = doc["map"]["origin_px"]
    assert abs(ox - 100) < 1.5 and abs(oy - 300) < 1.5, (ox, oy)
    assert doc["map"]["north_deg"] == 15
    # draw a checkpoint at the plan's top-right corner: 20 m right of and 10 m above the origin
    view.get_by_role("radio", name="Checkpoint").check()
    view.get_by_label("Checkpoint name", exact=True).fill("corner")
    click_image_pixel(page, 500, 100)
    view.get_by_role("button", name="Save drawing").click()
    expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
    doc = server.api("GET", f"/api/maps/{entry['id']}")
    (corner,) = doc["map"]["checkpoints"]
    assert corner["name"] == "corner"
    assert abs(corner["x"] - 20) < 0.2 and abs(corner["y"] - 10) < 0.2, corner
    expect(view.get_by_label("Map scale", exact=True)).to_contain_text("1 checkpoint")
    shot("georeferenced")
    # draw a circle zone and a second checkpoint, then undo with another tool chosen:
    # the last two drawn go, in reverse order, and nothing saved before them
    scale = view.get_by_label("Map scale", exact=True)
    view.get_by_role("radio", name="Circle zone").check()
    click_image_pixel(page, 300, 200)
    click_image_pixel(page, 340, 200)
    expect(scale).to_contain_text("1 zone ")
    view.get_by_role("radio", name="Checkpoint").check()
    view.get_by_label("Checkpoint name", exact=True).fill("middle")
    click_image_pixel(page, 300, 300)
    expect(scale).to_contain_text("2 checkpoints · 1 zone")
    view.get_by_role("radio", name="Pan and zoom").check()
    undo = view.get_by_role("button", name="Undo last")
    undo.click()
    expect(scale).to_contain_text("1 checkpoint · 1 zone")
    undo.click()
    expect(scale).to_contain_text("1 checkpoint · 0 zones")
    expect(view.get_by_role("button", name="Save drawing")).to_be_disabled()
    undo.click()  # nothing more drawn: the saved checkpoint stays
    expect(scale).to_contain_text("1 checkpoint · 0 zones")
    # a drawing not saved is not lost to another choice of map without asking
    view.get_by_role("radio", name="Checkpoint").check()
    view.get_by_label("Checkpoint name", exact=True).fill("pending")
    click_image_pixel(page, 200, 200)
    expect(scale).to_contain_text("2 checkpoints")
    asked: list[str] = []
    answer_next_dialog(page, asked, accept=False)
    picker = view.get_by_label("Map to edit", exact=True)
    picker.select_option("")
    expect(scale).to_contain_text("2 checkpoints")
    assert asked and "unsaved" in asked[0], asked
    assert picker.input_value() == entry["id"]
    page.once("dialog", lambda d: d.accept())
    picker.select_option("")
    expect(view.get_by_role("button", name="Save drawing")).to_be_disabled()
    picker.select_option(entry["id"])
    expect(scale).to_contain_text("1 checkpoint · 0 zones")
    # the replay shows the plan; a zone drawn and saved in Maps shows there without a reload
    page.goto(f"{server.url}/#/replay")
    replay = page.get_by_role("region", name="Replay and analysis")
    replay.get_by_label("Map", exact=True).select_option(entry["id"])
    # a walk from the origin, where the zone is drawn
    replay.get_by_role("button", name=re.compile(r"^demo-synthetic-walk\.csv")).click()
    expect(replay.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^\d+$"))
    page.wait_for_timeout(1000)
    before = canvas_stats(page, "Track map")["sum"]
    page.goto(f"{server.url}/#/maps")
    view.get_by_role("radio", name="Circle zone").check()
    click_image_pixel(page, 100, 300)
    click_image_pixel(page, 200, 300)
    view.get_by_role("button", name="Save drawing").click()
    expect(scale).to_contain_text("1 checkpoint · 1 zone")
    page.goto(f"{server.url}/#/replay")
    page.wait_for_timeout(1500)
    after = canvas_stats(page, "Track map")
    assert after["sum"] != before, "the replay still shows the old plan"
    assert page_errors == []


def test_without_a_pointer_enter_clicks_at_the_centre_of_the_plan(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server, "maps")
    view = page.get_by_role("region", name="Maps")
    campus = next(m for m in server.api("GET", "/api/maps") if m["name"] == "ascom-campus")
    view.get_by_label("Map to edit", exact=True).select_option(campus["id"])
    scale = view.get_by_label("Map scale", exact=True)
    expect(scale).to_contain_text("17 checkpoints")
    view.get_by_role("radio", name="Checkpoint").check()
    view.get_by_label("Checkpoint name", exact=True).fill("by-keyboard")
    canvas = page.get_by_role("img", name="Floor plan editor")
    canvas.focus()
    for _ in range(3):
        page.keyboard.press("ArrowLeft")  # the plan moves right: the centre moves left
    page.wait_for_timeout(200)
    centre = json.loads(canvas.get_attribute("data-view"))
    page.keyboard.press("Enter")
    expect(scale).to_contain_text("18 checkpoints")
    view.get_by_role("button", name="Save drawing").click()
    expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
    doc = server.api("GET", f"/api/maps/{campus['id']}")["map"]
    (placed,) = [c for c in doc["checkpoints"] if c["name"] == "by-keyboard"]
    # the editor's frame is image pixels (x right, y = −row): the centre's pixel, in metres
    px, row = centre["cx"], -centre["cy"]
    expected = ((px - doc["origin_px"][0]) * doc["metres_per_pixel"],
                (doc["origin_px"][1] - row) * doc["metres_per_pixel"])
    assert abs(placed["x"] - expected[0]) < 0.2 and abs(placed["y"] - expected[1]) < 0.2, \
        (placed, expected)
    server.api("PATCH", f"/api/maps/{campus['id']}", json={  # the bundled map as it was
        "checkpoints": [c for c in doc["checkpoints"] if c["name"] != "by-keyboard"]})
    assert page_errors == []


def test_a_new_georeference_keeps_a_drawing_not_yet_saved(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    view = upload_plan(page, server, tmp_path, "e2e-plan-drawn")
    scale = view.get_by_label("Map scale", exact=True)
    view.get_by_role("radio", name="Checkpoint").check()
    view.get_by_label("Checkpoint name", exact=True).fill("door")
    click_image_pixel(page, 300, 200)
    expect(scale).to_contain_text("1 checkpoint")
    view.get_by_role("radio", name="Scale: two points").check()
    click_image_pixel(page, 100, 100)
    click_image_pixel(page, 500, 100)
    view.get_by_label("Distance between the points (m)", exact=True).fill("20")
    view.get_by_role("button", name="Save georeference").click()
    expect(page.get_by_role("status").filter(has_text="with the drawing")).to_be_visible()
    entry = next(m for m in server.api("GET", "/api/maps") if m["name"] == "e2e-plan-drawn")
    doc = server.api("GET", f"/api/maps/{entry['id']}")["map"]
    (door,) = doc["checkpoints"]
    # it stays on its pixel (300, 200) of the plan, now 0.05 m/px from the origin at (100, 100)
    px = doc["origin_px"][0] + door["x"] / doc["metres_per_pixel"]
    row = doc["origin_px"][1] - door["y"] / doc["metres_per_pixel"]
    assert abs(px - 300) < 1.5 and abs(row - 200) < 1.5, (px, row)
    expect(scale).to_contain_text("1 checkpoint")
    assert page_errors == []


def test_walls_are_drawn_and_what_is_drawn_can_be_erased(
        page: Any, server: Server, shot: Any, tmp_path: Path, page_errors: list[str]) -> None:
    view = upload_plan(page, server, tmp_path, "e2e-plan-walls")
    scale = view.get_by_label("Map scale", exact=True)
    click_image_pixel(page, 100, 100)  # the scale tool is chosen after an upload
    click_image_pixel(page, 500, 100)
    view.get_by_label("Distance between the points (m)", exact=True).fill("20")
    view.get_by_role("button", name="Save georeference").click()
    expect(page.get_by_role("status").filter(has_text="Georeferenced e2e-plan-walls")) \
        .to_be_visible()
    # a wall along the plan's bottom edge, and a checkpoint
    view.get_by_role("radio", name="Wall").check()
    view.get_by_label("Wall kind", exact=True).select_option("outer")
    click_image_pixel(page, 100, 300)
    click_image_pixel(page, 500, 300)
    view.get_by_role("button", name="Finish shape").click()
    expect(scale).to_contain_text("1 wall")
    view.get_by_role("radio", name="Checkpoint").check()
    view.get_by_label("Checkpoint name", exact=True).fill("door")
    click_image_pixel(page, 300, 200)
    view.get_by_role("button", name="Save drawing").click()
    expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
    entry = next(m for m in server.api("GET", "/api/maps") if m["name"] == "e2e-plan-walls")
    doc = server.api("GET", f"/api/maps/{entry['id']}")["map"]
    (wall,) = doc["walls"]
    assert wall["kind"] == "outer" and len(wall["points"]) == 2, wall
    (x0, y0), (x1, y1) = wall["points"]
    assert abs(abs(x1 - x0) - 20) < 0.2 and abs(y1 - y0) < 0.2, wall  # 400 px at 0.05 m/px
    shot("wall")
    # erased: a click on the wall's middle, then on the checkpoint (nothing there: a notice)
    view.get_by_role("radio", name="Erase").check()
    click_image_pixel(page, 300, 302)
    expect(scale).to_contain_text("0 walls")
    click_image_pixel(page, 450, 150)
    expect(page.get_by_role("status").filter(has_text="Nothing drawn there")).to_be_visible()
    click_image_pixel(page, 301, 200)
    expect(scale).to_contain_text("0 checkpoints")
    view.get_by_role("button", name="Undo last").click()  # the checkpoint comes back
    expect(scale).to_contain_text("1 checkpoint · 0 zones · 0 walls")
    view.get_by_role("button", name="Save drawing").click()
    expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
    doc = server.api("GET", f"/api/maps/{entry['id']}")["map"]
    assert doc["walls"] == [] and [c["name"] for c in doc["checkpoints"]] == ["door"]
    assert page_errors == []


def test_a_wall_in_progress_stays_a_wall_whatever_tool_finishes_it(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    view = upload_plan(page, server, tmp_path, "e2e-plan-finish")
    scale = view.get_by_label("Map scale", exact=True)
    view.get_by_role("radio", name="Wall").check()
    click_image_pixel(page, 100, 300)
    click_image_pixel(page, 300, 300)
    click_image_pixel(page, 500, 300)
    view.get_by_role("radio", name="Erase").check()  # then another tool, then Finish
    view.get_by_role("button", name="Finish shape").click()
    expect(scale).to_contain_text("0 zones · 1 wall")
    assert page_errors == []


def map_options(page: Any, map_id: str) -> Any:
    """The options naming map ``map_id`` in every map select of the app (each view's)."""
    return page.locator(f'select option[value="{map_id}"]')


def test_a_map_is_deleted_after_the_operator_confirms(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    with own_plan(page, server, tmp_path, "e2e-delete") as (view, map_id):
        name = server.api("GET", f"/api/maps/{map_id}")["name"]
        expect(map_options(page, map_id)).to_have_count(4)  # Monitor, Replay, Tuning, Maps
        asked: list[str] = []
        deletes = requests_sent(page, {"DELETE"})  # every DELETE the page sends, in order
        delete = view.get_by_role("button", name="Delete map")
        answer_next_dialog(page, asked, accept=False)
        delete.click()  # returns once the dialog was answered
        assert len(asked) == 1 and name in asked[0], asked
        # declined: the map stays on the server and in the lists, and no deletion is said
        assert any(m["id"] == map_id for m in server.api("GET", "/api/maps"))
        expect(map_options(page, map_id)).to_have_count(4)
        expect(page.get_by_role("status").filter(has_text="Deleted the map")).to_have_count(0)
        answer_next_dialog(page, asked, accept=True)
        delete.click()
        expect(page.get_by_role("status").filter(has_text=f"Deleted the map {name}")) \
            .to_be_visible()
        # one DELETE, the confirmed one's: the declined click sent none, even late
        assert [url.rsplit("/", 1)[-1] for _, url in deletes] == [map_id], deletes
        assert len(asked) == 2 and name in asked[1], asked
        assert "Recordings are not affected" in asked[1], asked
        assert "new data folder" in asked[1], asked
        assert all(m["id"] != map_id for m in server.api("GET", "/api/maps"))
        expect(map_options(page, map_id)).to_have_count(0)
        # the editor shows another map
        picked = view.get_by_label("Map to edit", exact=True)
        expect(picked).not_to_have_value(map_id)
        expect(picked).not_to_have_value("")
        expect(view.get_by_label("Map scale", exact=True)).not_to_contain_text("800×400 px")
    assert page_errors == []


def test_a_map_is_renamed_in_every_map_list_and_a_conflict_is_said(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    with own_plan(page, server, tmp_path, "e2e-rename") as (view, map_id):
        title = view.get_by_label("Title", exact=True)
        save = view.get_by_role("button", name="Save title")
        add_checkpoint(page, view, "pending", 300, 200)  # a drawing not yet saved
        title.fill("Building A, floor 2")
        save.click()
        expect(page.get_by_role("status").filter(has_text="Saved the title")).to_be_visible()
        assert server.api("GET", f"/api/maps/{map_id}")["title"] == "Building A, floor 2"
        options = map_options(page, map_id)
        expect(options).to_have_count(4)
        for i in range(4):
            expect(options.nth(i)).to_contain_text("Building A, floor 2")
        # the drawing is still there to save, on the title's revision
        view.get_by_role("button", name="Save drawing").click()
        expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
        # someone else saves the map meanwhile: the title typed stays for Save title again
        server.api("PATCH", f"/api/maps/{map_id}", json={"floor": "2"})
        title.fill("Building A, level 2")
        save.click()
        expect(page.get_by_role("alert")).to_contain_text("Someone else saved this map meanwhile")
        expect(page.get_by_role("alert")).to_contain_text("Save title again")
        expect(title).to_have_value("Building A, level 2")
        assert server.api("GET", f"/api/maps/{map_id}")["title"] == "Building A, floor 2"
        save.click()
        expect(page.get_by_role("status").filter(has_text="Saved the title")).to_be_visible()
        entry = server.api("GET", f"/api/maps/{map_id}")
        assert entry["title"] == "Building A, level 2" and entry["floor"] == "2", entry
        assert [c["name"] for c in entry["map"]["checkpoints"]] == ["pending"]
        expect(options.first).to_contain_text("Building A, level 2")
        # a title typed, then the drawing saved: the map opens again with the title kept
        title.fill("typed, not saved")
        add_checkpoint(page, view, "later", 320, 220)
        view.get_by_role("button", name="Save drawing").click()
        expect(view.get_by_role("button", name="Save drawing")).to_be_disabled()
        expect(title).to_have_value("typed, not saved")
    assert page_errors == []


def test_a_checkpoint_is_moved_and_renamed_as_part_of_the_drawing(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    with own_plan(page, server, tmp_path, "e2e-move") as (view, map_id):
        scale = view.get_by_label("Map scale", exact=True)
        add_checkpoint(page, view, "door", 200, 200)
        add_checkpoint(page, view, "lift", 400, 200)
        view.get_by_role("button", name="Save drawing").click()
        expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
        chosen = view.get_by_label("Chosen checkpoint", exact=True)
        view.get_by_role("radio", name="Move / rename").check()
        click_image_pixel(page, 300, 300)  # nothing there
        expect(page.get_by_role("status").filter(has_text="No checkpoint there")).to_be_visible()
        click_image_pixel(page, 201, 200)
        expect(chosen).to_have_value("door")
        click_image_pixel(page, 300, 250)
        expect(page.get_by_role("status").filter(has_text="Moved checkpoint door")).to_be_visible()
        click_image_pixel(page, 400, 200)
        expect(chosen).to_have_value("lift")
        chosen.fill("door")  # taken: given a name of its own
        view.get_by_role("button", name="Rename checkpoint").click()
        expect(chosen).to_have_value("door-2")
        view.get_by_role("button", name="Undo last").click()  # the name comes back
        expect(chosen).to_have_value("")
        click_image_pixel(page, 400, 200)
        expect(chosen).to_have_value("lift")
        save = view.get_by_role("button", name="Save drawing")
        view.get_by_role("button", name="Rename checkpoint").click()  # its own name: no change
        expect(page.get_by_role("status").filter(has_text="already named lift")).to_be_visible()
        chosen.fill("stairs")
        view.get_by_role("button", name="Rename checkpoint").click()
        expect(chosen).to_have_value("stairs")
        expect(scale).to_contain_text("2 checkpoints")
        save.click()
        expect(page.get_by_role("status").filter(has_text="Saved the drawing")).to_be_visible()
        expect(save).to_be_disabled()
        doc = server.api("GET", f"/api/maps/{map_id}")["map"]
        where = {c["name"]: pixel_of(doc, c) for c in doc["checkpoints"]}
        assert sorted(where) == ["door", "stairs"], where
        for name, (px, py) in [("door", (300, 250)), ("stairs", (400, 200))]:
            assert abs(where[name][0] - px) < 1.5 and abs(where[name][1] - py) < 1.5, where
        # renamed to its own name once saved: nothing to save
        click_image_pixel(page, 400, 200)
        expect(chosen).to_have_value("stairs")
        view.get_by_role("button", name="Rename checkpoint").click()
        expect(page.get_by_role("status").filter(has_text="already named stairs")).to_be_visible()
        expect(save).to_be_disabled()
    assert page_errors == []


def test_the_plan_stays_in_view_while_a_tool_below_the_fold_is_chosen(
        page: Any, server: Server, page_errors: list[str]) -> None:
    """The tools that ask for a click on the plan sit low in the side column: choosing one
    scrolled the plan away, and the click landed beside it."""
    page.set_viewport_size({"width": 1400, "height": 900})
    open_dashboard(page, server, "maps")
    view = page.get_by_role("region", name="Maps")
    tool = view.get_by_role("radio", name="Wall")
    tool.scroll_into_view_if_needed()
    tool.check()
    assert page.evaluate("window.scrollY") > 300  # the side column is taller than the window
    canvas = view.locator("canvas").first
    box = canvas.bounding_box()
    assert box is not None and box["y"] >= 0 and box["y"] + box["height"] <= 900, box
    assert page_errors == []
