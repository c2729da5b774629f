"""Monitor: emulated handsets (iNEMO boards on pseudo-terminals, started by the server)
move on the live map; one that stops walking raises the no-movement alarm, which the
operator acknowledges."""

from __future__ import annotations

import contextlib
import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from e2e_support import Server, canvas_stats, open_dashboard
from playwright.sync_api import expect
from walks import walk_then_stop


@pytest.fixture(autouse=True)
def disconnect_handsets(server: Server) -> Iterator[None]:
    """Every handset a test connected is disconnected after it, passed or failed (the
    server is shared by the browser tests)."""
    before = {d["name"] for d in server.api("GET", "/api/devices")}
    yield
    for device in server.api("GET", "/api/devices"):
        if device["name"] not in before:
            with contextlib.suppress(Exception):  # gone meanwhile
                server.api("DELETE", f"/api/devices/{device['name']}")


@pytest.fixture
def stopping_recording(server: Server, tmp_path: Path) -> str:
    path = walk_then_stop(tmp_path / "e2e-walk-then-stop.csv")
    with path.open("rb") as f:
        row = server.api("POST", "/api/recordings", files={"file": (path.name, f, "text/csv")})
    return str(row["id"])


def connect_form(page: Any, server: Server, name: str) -> tuple[Any, Any]:
    """The Monitor view and its Connect form, filled to emulate the demo walk as ``name``."""
    open_dashboard(page, server, "monitor")
    view = page.get_by_role("region", name="Monitor")
    form = view.get_by_role("region", name="Connect a handset")
    form.get_by_label("Handset name", exact=True).fill(name)
    form.get_by_label("Emulate recording", exact=True).select_option(
        server.recording_id("demo-synthetic-walk.csv"))
    return view, form


def coordinates(item: Any) -> str:
    match = re.search(r"\(([-\d.]+), ([-\d.]+)\) m", item.inner_text())
    assert match, item.inner_text()
    return match.group(0)


def test_emulated_handsets_move_and_a_stopped_one_raises_an_alarm(
        page: Any, server: Server, shot: Any, stopping_recording: str,
        page_errors: list[str]) -> None:
    demo = server.recording_id("demo-synthetic-walk.csv")
    open_dashboard(page, server, "monitor")
    view = page.get_by_role("region", name="Monitor")
    expect(view.get_by_label("Live connection", exact=True)).to_have_text("live")
    # one handset connected from the form, the other through the API
    form = view.get_by_role("region", name="Connect a handset")
    form.get_by_label("Handset name", exact=True).fill("walker")
    form.get_by_label("Emulate recording", exact=True).select_option(demo)
    form.get_by_role("button", name="Connect").click()
    server.api("POST", "/api/devices", json={"name": "stopper", "emulate": stopping_recording,
                                             "start": [5.0, 0.0]})
    handsets = view.get_by_role("list", name="Handsets")
    walker = handsets.locator('[data-handset="walker"]')
    stopper = handsets.locator('[data-handset="stopper"]')
    for item, name in ((walker, "walker"), (stopper, "stopper")):
        status = item.get_by_label(f"{name} status", exact=True)
        expect(status).to_have_text("online", timeout=10_000)
    # the walker moves: its position in the list and the live map change
    expect(walker).to_contain_text(re.compile(r"[1-9]\d* steps"), timeout=10_000)
    first = coordinates(walker)
    map_before = canvas_stats(page, "Live map")
    page.wait_for_timeout(2000)
    assert coordinates(walker) != first
    assert canvas_stats(page, "Live map")["sum"] != map_before["sum"]
    shot("moving")
    # click to follow it
    follow = walker.get_by_role("button", name="Follow walker")
    follow.click()
    expect(follow).to_have_attribute("aria-pressed", "true")
    # the stopper stands still after 4 s: the no-movement alarm (after 3 s here) shows
    alarms = view.get_by_role("list", name="Alarms")
    alarm = alarms.locator('[data-alarm="stopper/no_movement"]')
    expect(alarm).to_be_visible(timeout=20_000)
    expect(alarm).to_contain_text("stopper: no movement")
    expect(page.get_by_role("link", name="Monitor")).to_have_attribute("data-alarms", "1")
    shot("alarm")
    # a page opened after the alarm was raised (a reload, another operator) lists it too
    page.reload()
    view = page.get_by_role("region", name="Monitor")
    alarm = view.get_by_role("list", name="Alarms").locator('[data-alarm="stopper/no_movement"]')
    expect(alarm).to_contain_text("stopper: no movement", timeout=10_000)
    expect(page.get_by_role("link", name="Monitor")).to_have_attribute("data-alarms", "1")
    alarm.get_by_role("button", name="Acknowledge no movement alarm of stopper").click()
    expect(alarm).to_contain_text("acknowledged")
    expect(page.get_by_role("link", name="Monitor")).to_have_attribute("data-alarms", "")
    shot("acknowledged")
    # acknowledged on the server: another operator's page (or this one reloaded) knows it
    stopper_state = server.api("GET", "/api/devices/stopper")
    assert stopper_state["acknowledged"] == ["no_movement"], json.dumps(stopper_state)
    page.reload()
    view = page.get_by_role("region", name="Monitor")
    alarm = view.get_by_role("list", name="Alarms").locator('[data-alarm="stopper/no_movement"]')
    expect(alarm).to_contain_text("acknowledged", timeout=10_000)
    expect(page.get_by_role("link", name="Monitor")).to_have_attribute("data-alarms", "")
    walker = view.get_by_role("list", name="Handsets").locator('[data-handset="walker"]')
    stopper = view.get_by_role("list", name="Handsets").locator('[data-handset="stopper"]')
    # disconnected from the list: it leaves the list, and its session is kept as a recording
    # asked first: cancelled, it stays; confirmed, it goes
    page.once("dialog", lambda d: d.dismiss())
    walker.get_by_role("button", name="Disconnect walker").click()
    expect(walker).to_have_count(1)
    page.once("dialog", lambda d: (d.message.startswith("Disconnect walker?") and d.accept()))
    walker.get_by_role("button", name="Disconnect walker").click()
    expect(walker).to_have_count(0)
    expect(stopper).to_have_count(1)
    assert any(r["origin"] == "live" and r["name"].startswith("walker-")
               for r in server.api("GET", "/api/recordings"))
    assert page_errors == []


def click_map_point(page: Any, name: str, x: float, y: float) -> None:
    """Click the canvas ``name`` at map point (x, y) metres (x right, y up)."""
    canvas = page.get_by_role("img", name=name)
    view = json.loads(canvas.get_attribute("data-view"))
    canvas.click(position={"x": view["width"] / 2 + (x - view["cx"]) * view["ppm"],
                           "y": view["height"] / 2 - (y - view["cy"]) * view["ppm"]})


def test_the_operator_fixes_a_handsets_position_at_a_checkpoint_and_by_a_click(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    demo = server.recording_id("demo-synthetic-walk.csv")
    open_dashboard(page, server, "monitor")
    view = page.get_by_role("region", name="Monitor")
    expect(view.get_by_label("Live connection", exact=True)).to_have_text("live")
    panel = view.get_by_role("region", name="Position fix")
    expect(panel.get_by_label("Handset to fix", exact=True)).to_have_value("")
    expect(panel.get_by_label("Handset to fix", exact=True)).to_contain_text("(no handset)")
    server.api("POST", "/api/devices", json={"name": "guard", "emulate": demo,
                                             "start": [10.0, 8.0]})
    guard = view.get_by_role("list", name="Handsets").locator('[data-handset="guard"]')
    expect(guard).to_contain_text(re.compile(r"[1-9]\d* steps"), timeout=10_000)
    panel.get_by_label("Handset to fix", exact=True).select_option("guard")
    panel.get_by_label("At checkpoint", exact=True).select_option("A-lobby")
    panel.get_by_role("button", name="Fix at checkpoint").click()
    expect(guard.get_by_label("guard last fix", exact=True)).to_contain_text(
        "fixed at A-lobby")
    state = server.api("GET", "/api/devices/guard")
    assert abs(state["x"] - 32.0) < 3.0 and abs(state["y"] - 8.0) < 3.0, state
    shot("fixed at a checkpoint")
    # placed by a click: the next click on the map puts it there (Escape cancels)
    panel.get_by_role("button", name="Place the handset by a click on the map").click()
    expect(panel.get_by_label("Position fix status")).to_contain_text("Click the map")
    page.keyboard.press("Escape")
    expect(panel.get_by_label("Position fix status")).to_have_text("Placing cancelled.")
    panel.get_by_role("button", name="Place the handset by a click on the map").click()
    click_map_point(page, "Live map", 60.0, 8.0)
    expect(panel.get_by_label("Position fix status")).to_contain_text("guard fixed at (")
    placed = server.api("GET", "/api/devices/guard")
    assert abs(placed["x"] - 60.0) < 3.0 and abs(placed["y"] - 8.0) < 3.0, placed
    assert page_errors == []


def test_the_handset_to_fix_stays_the_one_picked_while_another_is_followed(
        page: Any, server: Server, page_errors: list[str]) -> None:
    demo = server.recording_id("demo-synthetic-walk.csv")
    open_dashboard(page, server, "monitor")
    view = page.get_by_role("region", name="Monitor")
    expect(view.get_by_label("Live connection", exact=True)).to_have_text("live")
    for name, start in (("alpha", [10.0, 8.0]), ("beta", [20.0, 8.0])):
        server.api("POST", "/api/devices", json={"name": name, "emulate": demo, "start": start})
    handsets = view.get_by_role("list", name="Handsets")
    for name in ("alpha", "beta"):
        expect(handsets.locator(f'[data-handset="{name}"]')).to_contain_text(
            re.compile(r"[1-9]\d* steps"), timeout=10_000)
    panel = view.get_by_role("region", name="Position fix")
    chosen = panel.get_by_label("Handset to fix", exact=True)
    handsets.get_by_role("button", name="Follow beta").click()
    expect(chosen).to_have_value("beta")  # nothing picked: the followed one is offered
    handsets.get_by_role("button", name="Follow alpha").click()
    expect(chosen).to_have_value("alpha")
    chosen.select_option("beta")  # the operator's pick stays, though alpha is followed
    page.wait_for_timeout(1500)  # positions and steps keep coming meanwhile
    assert chosen.input_value() == "beta"
    panel.get_by_label("At checkpoint", exact=True).select_option("A-lobby")
    panel.get_by_role("button", name="Fix at checkpoint").click()
    expect(handsets.locator('[data-handset="beta"]').get_by_label("beta last fix")
           ).to_contain_text("fixed at A-lobby")
    expect(handsets.locator('[data-handset="alpha"]').get_by_label("alpha last fix")
           ).to_have_count(0)
    # the picker names the map the handsets are shown on
    shown = view.get_by_label("Map", exact=True).input_value()
    assert shown and shown == next(m["id"] for m in server.api("GET", "/api/maps")
                                   if m["name"] == "ascom-campus")
    assert page_errors == []


def test_a_handset_connected_at_a_checkpoint_starts_there(
        page: Any, server: Server, page_errors: list[str]) -> None:
    view, form = connect_form(page, server, "porter")
    # the serial ports the server sees are offered for the port field
    ports = [p["device"] for p in server.api("GET", "/api/devices/ports")]
    offered = form.locator("datalist#serial-ports option")
    expect(offered).to_have_count(len(ports))
    assert offered.evaluate_all("(os) => os.map((o) => o.value)") == ports
    start_at = form.get_by_label("Start at", exact=True)
    expect(start_at.locator("option", has_text="A-lobby")).to_have_count(1)
    start_at.select_option("A-lobby")
    form.get_by_role("button", name="Connect").click()
    porter = view.get_by_role("list", name="Handsets").locator('[data-handset="porter"]')
    expect(porter).to_have_count(1, timeout=10_000)
    state = server.api("GET", "/api/devices/porter")
    # at A-lobby (32, 8) or a step or two from it: not at the map's origin
    assert abs(state["x"] - 32.0) < 4.0 and abs(state["y"] - 8.0) < 4.0, state
    assert page_errors == []


def test_a_handset_runs_with_the_profile_it_is_connected_with_then_with_another(
        page: Any, server: Server, page_errors: list[str]) -> None:
    profile = next(p for p in server.api("GET", "/api/profiles") if p["name"] == "man-waist")
    view, form = connect_form(page, server, "nurse")
    choice = form.get_by_label("Settings profile", exact=True)
    expect(choice.locator("option", has_text=re.compile(r"^man-waist$"))).to_have_count(1)
    choice.select_option(label="man-waist")
    form.get_by_role("button", name="Connect").click()
    nurse = view.get_by_role("list", name="Handsets").locator('[data-handset="nurse"]')
    expect(nurse).to_have_count(1, timeout=10_000)
    # the next handset is another board: the form offers the automatic choice again
    expect(choice).to_have_value("")
    expect(nurse).to_contain_text(re.compile(r"[1-9]\d* steps?"), timeout=10_000)
    # the handset runs with the profile's k and compass calibration, not the defaults
    rerun = server.api("POST", "/api/devices/nurse/rerun", json={})
    assert rerun["settings"]["step_length"]["k"] == profile["settings"]["step_length"]["k"]
    assert rerun["settings"]["compass"]["hard_iron_uT"] == \
        profile["settings"]["compass"]["hard_iron_uT"]
    assert server.api("GET", "/api/devices/nurse")["profile"] == profile["id"]
    expect(nurse.get_by_label("nurse profile", exact=True)).to_have_text("profile man-waist")
    # another profile from now on, chosen in the handset settings panel
    other = next(p for p in server.api("GET", "/api/profiles") if p["name"] == "woman-waist")
    assert other["settings"]["step_length"]["k"] != profile["settings"]["step_length"]["k"]
    panel = view.get_by_role("region", name="Handset settings")
    panel.get_by_label("Handset", exact=True).select_option("nurse")
    chosen = panel.get_by_label("Profile", exact=True)
    expect(chosen).to_have_value(profile["id"])  # what it was connected with
    chosen.select_option(label="woman-waist")
    panel.get_by_role("button", name="Apply profile").click()
    expect(page.get_by_role("status").filter(
        has_text="nurse runs with profile woman-waist from now on")).to_be_visible()
    rerun = server.api("POST", "/api/devices/nurse/rerun", json={})
    assert rerun["settings"]["step_length"]["k"] == other["settings"]["step_length"]["k"]
    assert server.api("GET", "/api/devices/nurse")["profile"] == other["id"]
    # the handset's state names it: a reload (or another operator) offers it too
    page.reload()
    panel = page.get_by_role("region", name="Monitor").get_by_role(
        "region", name="Handset settings")
    panel.get_by_label("Handset", exact=True).select_option("nurse")
    chosen = panel.get_by_label("Profile", exact=True)
    expect(chosen).to_have_value(other["id"], timeout=10_000)
    expect(view.get_by_role("list", name="Handsets").locator('[data-handset="nurse"]')
           .get_by_label("nurse profile", exact=True)).to_have_text("profile woman-waist")
    # and back to the defaults
    chosen.select_option(label="(default preset)")
    panel.get_by_role("button", name="Apply profile").click()
    expect(page.get_by_role("status").filter(
        has_text="nurse runs with the default preset from now on")).to_be_visible()
    rerun = server.api("POST", "/api/devices/nurse/rerun", json={})
    default = server.api("GET", "/api/settings/presets")["default"]
    assert rerun["settings"]["step_length"]["k"] == default["step_length"]["k"]
    assert server.api("GET", "/api/devices/nurse")["profile"] is None
    expect(view.get_by_role("list", name="Handsets").locator('[data-handset="nurse"]')
           .get_by_label("nurse profile", exact=True)).to_have_count(0)
    assert page_errors == []


def test_a_board_whose_port_vanished_says_why_on_its_card_after_a_reload(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    """The reason is the server's (in the handset's state), not only the problem message a
    page saw arrive: a reload, or a second operator, sees it too."""
    from pdr.inemo.emulator import Emulator
    from pdr.synthetic import walk

    standing = walk(duration_s=10.0, amplitude=0.0).recording
    with Emulator(standing, loop=True, link=tmp_path / "inemo-desk") as emulator:
        server.api("POST", "/api/devices", json={"name": "desk", "port": emulator.path})
        try:
            open_dashboard(page, server, "monitor")
            card = page.get_by_role("list", name="Handsets").locator('[data-handset="desk"]')
            expect(card.get_by_label("desk status", exact=True)).to_have_text("online",
                                                                               timeout=10_000)
            expect(card.get_by_label("desk connection", exact=True)).to_have_count(0)
            emulator.unplug()
            note = card.get_by_label("desk connection", exact=True)
            expect(note).to_contain_text("the port vanished", timeout=10_000)
            page.reload()
            expect(note).to_contain_text("waiting for it to come back", timeout=10_000)
            emulator.plug()
            expect(note).to_have_count(0, timeout=15_000)
        finally:
            server.api("DELETE", "/api/devices/desk")
    assert not page_errors


def test_a_handset_on_the_default_preset_shows_it_in_the_handset_settings(
        page: Any, server: Server, page_errors: list[str]) -> None:
    view, form = connect_form(page, server, "porter2")
    form.get_by_role("button", name="Connect").click()
    expect(view.get_by_role("list", name="Handsets").locator('[data-handset="porter2"]')
           ).to_have_count(1, timeout=10_000)
    panel = view.get_by_role("region", name="Handset settings")
    expect(panel.get_by_label("Handset", exact=True)).to_have_value("porter2")
    chosen = panel.get_by_label("Profile", exact=True)
    expect(chosen).to_have_value("")
    expect(chosen.locator("option:checked")).to_have_text("(default preset)")
    # "" is also what the list shows before any handset's state: another handset on a
    # profile shows that, and going back to porter2 shows the default preset again
    profile = next(p for p in server.api("GET", "/api/profiles") if p["name"] == "man-waist")
    server.api("POST", "/api/devices", json={
        "name": "porter3", "emulate": server.recording_id("demo-synthetic-walk.csv"),
        "profile": profile["id"]})
    handset = panel.get_by_label("Handset", exact=True)
    expect(handset.locator('option[value="porter3"]')).to_have_count(1, timeout=10_000)
    handset.select_option("porter3")
    expect(chosen).to_have_value(profile["id"])
    handset.select_option("porter2")
    expect(chosen).to_have_value("")
    expect(chosen.locator("option:checked")).to_have_text("(default preset)")
    assert page_errors == []


def test_connect_without_a_port_or_a_recording_says_what_to_enter(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server, "monitor")
    form = page.get_by_role("region", name="Monitor").get_by_role(
        "region", name="Connect a handset")
    expect(form.get_by_label("Emulate recording", exact=True)).to_have_value("")
    form.get_by_role("button", name="Connect").click()
    alert = page.locator("#alert-region")
    expect(alert).to_have_text("Enter a serial port or choose a recording to emulate.")
    expect(form.get_by_label("Serial port", exact=True)).to_be_focused()
    assert all(d["name"] != "handset-1" for d in server.api("GET", "/api/devices"))
    # the name field's own pattern works (a pattern the browser cannot compile is ignored)
    name = form.get_by_label("Handset name", exact=True)
    name.fill("a b")
    assert name.evaluate("(el) => el.validity.patternMismatch")
    name.fill("guard-2.b_c")
    assert not name.evaluate("(el) => el.validity.patternMismatch")
    assert page_errors == []


def test_a_trail_of_no_minutes_is_marked_and_the_last_valid_one_stays(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server, "monitor")
    view = page.get_by_role("region", name="Monitor")
    trail = view.get_by_label("Trail (minutes)", exact=True)
    trail.fill("2")
    trail.press("Tab")
    for typed in ("-5", "0"):
        trail.fill(typed)
        trail.press("Tab")
        expect(trail).to_have_attribute("aria-invalid", "true")
        expect(view.locator("#trail-error")).to_have_text(
            "A trail is 0.5 to 240 minutes. The map keeps showing the last 2.")
    trail.fill("10")
    trail.press("Tab")
    expect(trail).not_to_have_attribute("aria-invalid", "true")
    expect(view.locator("#trail-error")).to_have_text("")
    assert page_errors == []


def test_the_live_map_stays_in_view_while_the_side_column_scrolls(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    page.set_viewport_size({"width": 1400, "height": 900})
    open_dashboard(page, server, "monitor")
    view = page.get_by_role("region", name="Monitor")
    view.get_by_role("region", name="Connect a handset").get_by_role(
        "button", name="Connect").scroll_into_view_if_needed()
    assert page.evaluate("window.scrollY") > 300  # the side column is taller than the window
    box = page.get_by_role("img", name="Live map").bounding_box()
    assert box is not None and box["y"] >= 0 and box["y"] + box["height"] <= 900, box
    shot("scrolled")
    assert page_errors == []
