"""The map canvas: wheel, drag and pinch move the view; the backing store follows the
devicePixelRatio (crisp at any DPR)."""

from __future__ import annotations

import json
import re
from typing import Any

from e2e_support import Server, open_dashboard
from playwright.sync_api import expect


def view_of(canvas: Any) -> dict[str, Any]:
    return dict(json.loads(canvas.get_attribute("data-view")))


def test_wheel_drag_and_pinch_move_the_map(page: Any, server: Server, shot: Any,
                                           page_errors: list[str]) -> None:
    open_dashboard(page, server)
    region = page.get_by_role("region", name="Replay and analysis")
    expect(region.get_by_label("Steps", exact=True)).not_to_have_text("")
    canvas = page.get_by_role("img", name="Track map")
    box = canvas.bounding_box()
    assert box is not None
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    start = view_of(canvas)
    page.mouse.move(cx, cy)
    page.mouse.wheel(0, -400)
    page.wait_for_timeout(200)
    zoomed = view_of(canvas)
    assert zoomed["ppm"] > start["ppm"] * 1.5, (start, zoomed)
    page.mouse.down()
    page.mouse.move(cx + 120, cy + 60, steps=6)
    page.mouse.up()
    page.wait_for_timeout(200)
    dragged = view_of(canvas)
    # dragging right and down moves the centre left and up, by the drag in metres
    assert abs((zoomed["cx"] - dragged["cx"]) * dragged["ppm"] - 120) < 2
    assert abs((dragged["cy"] - zoomed["cy"]) * dragged["ppm"] - 60) < 2
    # a two-finger pinch spreading from 60 px to 180 px zooms in 3×
    cdp = page.context.new_cdp_session(page)

    def touch(kind: str, spread: float) -> None:
        points = [{"x": cx - spread / 2, "y": cy, "id": 1},
                  {"x": cx + spread / 2, "y": cy, "id": 2}]
        cdp.send("Input.dispatchTouchEvent", {"type": kind,
                                              "touchPoints": [] if kind == "touchEnd" else points})

    touch("touchStart", 60)
    for spread in (90, 120, 150, 180):
        touch("touchMove", spread)
    touch("touchEnd", 180)
    page.wait_for_timeout(200)
    pinched = view_of(canvas)
    assert abs(pinched["ppm"] / dragged["ppm"] - 3) < 0.2, (dragged, pinched)
    # keyboard: the fit key brings the whole track back
    canvas.focus()
    page.keyboard.press("0")
    page.wait_for_timeout(200)
    assert abs(view_of(canvas)["ppm"] - start["ppm"]) < 1e-6
    shot("moved")
    assert page_errors == []


def test_the_canvas_is_drawn_at_the_device_pixel_ratio(browser: Any, server: Server) -> None:
    context = browser.new_context(viewport={"width": 1200, "height": 900}, device_scale_factor=2)
    page = context.new_page()
    try:
        open_dashboard(page, server)
        region = page.get_by_role("region", name="Replay and analysis")
        expect(region.get_by_label("Steps", exact=True)).not_to_have_text("")
        canvas = page.get_by_role("img", name="Track map")
        size = canvas.evaluate("(c) => [c.width, c.height, c.clientWidth, c.clientHeight]")
        assert size[0] == 2 * size[2] and size[1] == 2 * size[3], size
        assert view_of(canvas)["dpr"] == 2
    finally:
        context.close()


def test_every_view_fits_a_narrow_window(page: Any, server: Server, shot: Any,
                                         page_errors: list[str]) -> None:
    page.set_viewport_size({"width": 500, "height": 900})
    open_dashboard(page, server)
    for view in ("replay", "tuning", "monitor", "maps", "calibration"):
        page.goto(f"{server.url}/#/{view}")
        page.wait_for_timeout(800)
        width = page.evaluate("() => [document.documentElement.scrollWidth, innerWidth]")
        assert width[0] <= width[1], f"#/{view} is {width[0]} px wide in a {width[1]} px window"
        shot(f"narrow-{view}")
    assert page_errors == []


def test_the_fitted_track_leaves_room_for_the_names_beside_it(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    campus = next(m for m in server.api("GET", "/api/maps") if m["name"] == "ascom-campus")
    checkpoints = server.api("GET", f"/api/maps/{campus['id']}")["map"]["checkpoints"]
    in_b = [c for c in checkpoints if c["name"].startswith("B-")]
    open_dashboard(page, server)  # on exp1-building-b.txt, a walk around building B
    region = page.get_by_role("region", name="Replay and analysis")
    for width in (1400, 800):
        page.set_viewport_size({"width": width, "height": 900})
        expect(region.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^\d+$"))
        page.wait_for_timeout(300)
        view = view_of(page.get_by_role("img", name="Track map"))
        for c in in_b:
            x = view["width"] / 2 + (c["x"] - view["cx"]) * view["ppm"]
            y = view["height"] / 2 - (c["y"] - view["cy"]) * view["ppm"]
            room = min(x, view["width"] - x, y, view["height"] - y)
            assert room >= 40, f"{c['name']} is {room:.0f} px from the edge at {width} px: {view}"
        shot(f"fitted-{width}")
    assert page_errors == []
