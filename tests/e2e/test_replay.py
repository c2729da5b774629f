"""Opening the dashboard, uploading a recording, and replaying it: real server, real page."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from e2e_support import Server, canvas_stats, open_dashboard, pdr_analyze
from playwright.sync_api import expect
from walks import turning_walk

ROOT = Path(__file__).resolve().parents[2]


def replay_view(page: Any) -> Any:
    return page.get_by_role("region", name="Replay and analysis")


def replay_time(page: Any) -> float:
    return float(replay_view(page).get_attribute("data-t") or "nan")


def replay_sockets(page: Any) -> list[Any]:
    """The page's replay sockets, passed on to the server and kept hold of (newest last),
    so a test can close them or speak as the server."""
    sockets: list[Any] = []

    def through(ws: Any) -> None:
        ws.connect_to_server()
        sockets.append(ws)

    page.route_web_socket(re.compile(r".*/ws/replay/.*"), through)
    return sockets


def wait_until_played_past(page: Any, t: float) -> None:
    page.wait_for_function("(t) => Number(document.querySelector("
                           "'[aria-label=\"Replay and analysis\"]').dataset.t) > t", arg=t)


def wait_for_time_near(page: Any, t: float, within: float) -> None:
    """Until the replay's time is within ``within`` s of ``t`` (a seek a key asked for may
    not have begun when the view still says it is not seeking)."""
    page.wait_for_function("([t, within]) => Math.abs(Number(document.querySelector("
                           "'[aria-label=\"Replay and analysis\"]').dataset.t) - t) < within",
                           arg=[t, within], timeout=15_000)


def test_the_dashboard_lists_the_demo_map_and_recordings(page: Any, server: Server, shot: Any,
                                                         page_errors: list[str]) -> None:
    open_dashboard(page, server)
    expect(page.get_by_role("navigation", name="Views")).to_be_visible()
    view = replay_view(page)
    recordings = view.get_by_role("list", name="Recordings")
    for name in (r"^demo-synthetic-walk\.csv", r"^exp1-building-b\.txt"):
        expect(recordings.get_by_role("button", name=re.compile(name))).to_be_visible()
    bundled_maps = [m["title"] or m["name"] for m in server.api("GET", "/api/maps")]
    assert bundled_maps, "the server has no bundled map"
    options = view.get_by_label("Map", exact=True).locator("option").all_inner_texts()
    for title in bundled_maps:
        assert any(title in o for o in options), (title, options)
    expect(view.get_by_label("Steps", exact=True)).not_to_have_text("")
    shot("listed")
    assert page_errors == []


def test_replay_opens_on_a_demo_walk_with_its_walkers_profile(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    """The first demo walk, analysed with the profile named after its walker and placement
    (what the README's table does on the command line); another choice is taken."""
    walk = ROOT / "recordings" / "exp1-building-b.txt"
    profile = ROOT / "recordings" / "profiles" / "man-waist.json"
    expected = pdr_analyze(walk, "--settings", str(profile))["truth"]["table_4_2"]
    open_dashboard(page, server)
    view = replay_view(page)
    picked = view.get_by_role("button", name=re.compile(r"^exp1-building-b\.txt"))
    expect(picked).to_have_attribute("aria-pressed", "true")
    settings = view.get_by_label("Settings", exact=True)
    expect(settings.locator("option:checked")).to_have_text("man-waist")
    row = view.get_by_role("table", name="Table 4.2").get_by_role(
        "row", name=re.compile("^Distance error"))
    expect(row).to_contain_text(f"{100 * expected['distance_error_rate']:.1f}")
    shot("walker-profile")
    settings.select_option(label="(default preset)")
    default = pdr_analyze(walk)["truth"]["table_4_2"]
    expect(row).to_contain_text(f"{100 * default['distance_error_rate']:.1f}")
    assert page_errors == []


def test_an_uploaded_recording_is_drawn_with_the_step_count_of_pdr_analyze(
        page: Any, server: Server, shot: Any, tmp_path: Path, page_errors: list[str]) -> None:
    walk = turning_walk(tmp_path / "e2e-turning-walk.csv")
    expected = pdr_analyze(walk)["summary"]["steps"]
    open_dashboard(page, server)
    view = replay_view(page)
    view.get_by_label("Map", exact=True).select_option("")  # no floor plan: only the track is blue
    expect(view.get_by_label("Steps", exact=True)).not_to_have_text("")
    view.get_by_label("Recording file", exact=True).set_input_files(str(walk))
    expect(view.get_by_text("Uploaded e2e-turning-walk.csv.")).to_be_visible()
    picked = view.get_by_role("button", name=re.compile(r"^e2e-turning-walk\.csv"))
    expect(picked).to_have_attribute("aria-pressed", "true")
    expect(view.get_by_label("Steps", exact=True)).to_have_text(str(expected))
    # it declares ground truth: the Table 4.2 row is shown
    table = view.get_by_role("table", name="Table 4.2")
    expect(table).to_contain_text("Waypoints")
    expect(table.get_by_role("row", name=re.compile("^Waypoints"))).to_contain_text("8")
    page.wait_for_timeout(300)
    drawn = canvas_stats(page, "Track map")
    assert drawn["blue"] > 500, drawn  # the (faint) track is on the canvas
    shot("uploaded")
    # played at full speed, the whole track is drawn in full colour
    view.get_by_label("Speed", exact=True).select_option(label="as fast as possible")
    view.get_by_role("button", name="Play").click()
    expect(view).to_have_attribute("data-state", "ended", timeout=15_000)
    page.wait_for_timeout(300)
    played = canvas_stats(page, "Track map")
    assert played["blue"] > drawn["blue"], (drawn, played)
    shot("played")
    # exports: the track as GeoJSON and CSV, the view as PNG
    with page.expect_download() as geojson:
        view.get_by_role("button", name="Export GeoJSON").click()
    collection = json.loads(Path(geojson.value.path()).read_text())
    assert len(collection["features"]) == expected + 1  # the line and one point per step
    line = collection["features"][0]["geometry"]["coordinates"]
    assert len(line) == expected + 1  # from the start
    with page.expect_download() as csv:
        view.get_by_role("button", name="Export CSV").click()
    rows = Path(csv.value.path()).read_text().strip().splitlines()
    assert len(rows) == expected + 2  # the header, the start and one row per step
    assert rows[1].split(",")[3:5] == [str(v) for v in line[0]]
    with page.expect_download() as png:
        view.get_by_role("button", name="Export PNG").click()
    image = Path(png.value.path()).read_bytes()
    assert image[:8] == b"\x89PNG\r\n\x1a\n"
    # the map and the three plots, with a title, captions and legends around them
    height = int.from_bytes(image[20:24], "big")
    drawn = page.evaluate("""() => [document.querySelector('canvas[aria-label="Track map"]'),
        ...document.querySelectorAll('[aria-label="Replay and analysis"] figure canvas')]
        .filter(Boolean).reduce((sum, c) => sum + c.height, 0)""")
    assert height >= drawn + 34 + 7 * 22, (height, drawn)
    assert page_errors == []


def test_play_pause_seek_and_speed_move_the_cursor_and_the_plots(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    open_dashboard(page, server)
    view = replay_view(page)
    view.get_by_role("button", name=re.compile(r"^demo-synthetic-walk\.csv")).click()
    expect(view.get_by_label("Replay source", exact=True)).to_have_text(re.compile("replayed"))
    slider = view.get_by_label("Time", exact=True)
    expect(slider).to_be_enabled()
    speed = view.get_by_label("Speed", exact=True)
    speed.select_option("10")
    before = canvas_stats(page, "Track map")
    view.get_by_role("button", name="Play").click()
    expect(view.get_by_role("button", name="Pause")).to_be_visible()
    page.wait_for_timeout(1500)
    t_playing = replay_time(page)
    assert t_playing > 5.0, t_playing  # 1.5 s at 10×
    for name in ("Vertical acceleration plot", "Headings plot", "Disturbance plot"):
        cursor = float(page.get_by_role("figure", name=name).get_attribute("data-cursor") or "nan")
        assert abs(cursor - replay_time(page)) < 3.0, (name, cursor)
    assert canvas_stats(page, "Track map")["sum"] != before["sum"]  # the track grew
    shot("playing")
    view.get_by_role("button", name="Pause").click()
    expect(view.get_by_role("button", name="Play")).to_be_visible()
    expect(view).to_have_attribute("data-state", "paused")
    paused = replay_time(page)
    page.wait_for_timeout(700)
    assert abs(replay_time(page) - paused) < 0.3
    # seek by dragging the timeline to about 3/4
    box = slider.bounding_box()
    assert box is not None
    y = box["y"] + box["height"] / 2
    page.mouse.move(box["x"] + 8, y)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.5, y, steps=5)
    page.mouse.move(box["x"] + box["width"] * 0.75, y, steps=5)
    page.mouse.up()
    expect(view).to_have_attribute("data-seeking", "false", timeout=15000)  # confirmed
    t_seek = replay_time(page)
    assert 55 < t_seek < 80, t_seek  # the demo walk is 90 s
    headings = page.get_by_role("figure", name="Headings plot")
    assert abs(float(headings.get_attribute("data-cursor") or "nan") - t_seek) < 1.0
    shot("seeked")
    # keyboard: + and − step the speed, space plays and pauses, arrows seek
    page.locator("body").click(position={"x": 5, "y": 5})
    page.keyboard.press("+")
    expect(speed).to_have_value("20")
    page.keyboard.press("-")
    page.keyboard.press("-")
    expect(speed).to_have_value("5")
    page.keyboard.press("ArrowLeft")
    wait_for_time_near(page, t_seek - 1, 0.6)
    expect(view).to_have_attribute("data-seeking", "false", timeout=15000)
    # on the focused timeline too, a second (its own step, 0.01 s, moved nothing visible)
    slider.focus()
    before = replay_time(page)
    page.keyboard.press("ArrowRight")
    wait_for_time_near(page, before + 1, 0.6)
    expect(view).to_have_attribute("data-seeking", "false", timeout=15000)
    assert "of" in (slider.get_attribute("aria-valuetext") or "")
    page.locator("body").click(position={"x": 5, "y": 5})
    page.keyboard.press(" ")
    expect(view.get_by_role("button", name="Pause")).to_be_visible()
    page.keyboard.press(" ")
    expect(view.get_by_role("button", name="Play")).to_be_visible()
    # the speed the server reports is the one chosen
    expect(speed).to_have_value("5")
    shot("keys")
    assert page_errors == []


def test_the_plots_show_round_heading_ticks_and_the_disturbance_thresholds(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    open_dashboard(page, server)
    view = replay_view(page)
    view.get_by_role("button", name=re.compile(r"^demo-synthetic-walk\.csv")).click()
    expect(view.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^\d+$"))
    # the semicircle turns through some 180°: ticks at multiples of 45°, three or more
    headings = page.get_by_role("figure", name="Headings plot")
    expect(headings).to_have_attribute("data-ticks-deg", re.compile(r"\d \S+ \S"))
    ticks = [float(v) for v in (headings.get_attribute("data-ticks-deg") or "").split()]
    assert len(ticks) >= 3 and all(v % 45 == 0 for v in ticks), ticks
    # a walk whose |m| deviation stays under 1.5 µT: its axis still reaches the high
    # threshold (10 µT), as the plot's title promises
    view.get_by_role("button", name=re.compile(r"^k-woman-waist\.txt")).click()
    expect(view.get_by_label("Steps", exact=True)).to_have_text("59")
    disturbance = page.get_by_role("figure", name="Disturbance plot")
    expect(disturbance).to_have_attribute("data-range-ut", re.compile(r"\S+ \S+"))
    low, high = (float(v) for v in (disturbance.get_attribute("data-range-ut") or "").split())
    assert low <= 5 and high > 10, (low, high)
    shot("plots")
    assert page_errors == []


def test_a_walk_on_a_map_with_walls_shows_its_hindsight_track(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    open_dashboard(page, server)
    view = replay_view(page)
    campus = next(m for m in server.api("GET", "/api/maps") if m["name"] == "ascom-campus")
    view.get_by_label("Map", exact=True).select_option(campus["id"])
    view.get_by_role("button", name=re.compile(r"^exp1-building-b\.txt")).click()
    legend = view.get_by_label("Smoothed track legend", exact=True)
    expect(legend).to_be_visible(timeout=15_000)
    page.wait_for_timeout(300)
    purple = page.get_by_role("img", name="Track map").evaluate("""(c) => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) {
            const r = d[i], g = d[i + 1], b = d[i + 2];
            if (b > 180 && r > 80 && r < 170 && g < 110) n++;
        }
        return n;
    }""")
    shot("hindsight")
    assert purple > 200, purple  # the dashed hindsight track is drawn
    # without a floor plan there are no walls, so no hindsight track
    view.get_by_label("Map", exact=True).select_option("")
    expect(legend).to_be_hidden(timeout=15_000)
    assert page_errors == []


def test_a_replay_goes_on_in_the_browser_when_the_server_closes_its_socket(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    sockets = replay_sockets(page)
    open_dashboard(page, server)
    view = replay_view(page)
    view.get_by_role("button", name=re.compile(r"^exp1-building-b\.txt")).click()
    source = view.get_by_label("Replay source", exact=True)
    expect(source).to_have_text("replayed by the server")
    view.get_by_label("Speed", exact=True).select_option("5")
    view.get_by_role("button", name="Play").click()
    wait_until_played_past(page, 10.0)
    # Home while playing: back to the start at once, confirmed (not after a 10 s wait)
    page.locator("body").click(position={"x": 2, "y": 2})
    page.keyboard.press("Home")
    expect(view).to_have_attribute("data-seeking", "false", timeout=3000)
    assert replay_time(page) < 5.0
    wait_until_played_past(page, 8.0)
    before = replay_time(page)
    sockets[-1].close(code=1001, reason="server went away")
    expect(source).to_contain_text("replayed in the browser")
    expect(page.get_by_role("alert").filter(has_text="goes on in the browser")).to_be_visible()
    # it goes on from where it was, still playing, and the controls work
    expect(view.get_by_role("button", name="Pause")).to_be_visible()
    page.wait_for_timeout(600)
    after = replay_time(page)
    assert before - 0.5 < after and after > before, (before, after)
    view.get_by_role("button", name="Pause").click()
    expect(view).to_have_attribute("data-state", "paused")
    expect(view.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^\d+$"))
    shot("browser-after-drop")
    assert page_errors == []


def test_the_speed_chosen_stays_when_another_recording_is_picked(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server)
    view = replay_view(page)
    view.get_by_role("button", name=re.compile(r"^exp1-building-b\.txt")).click()
    speed = view.get_by_label("Speed", exact=True)
    expect(view.get_by_label("Replay source", exact=True)).to_have_text("replayed by the server")
    speed.select_option("10")
    page.wait_for_timeout(2500)  # long after the choice: statuses of the old stream came
    view.get_by_role("button", name=re.compile(r"^exp2-building-a\.txt")).click()
    expect(view.get_by_role("heading", name=re.compile("exp2-building-a.txt"))).to_be_visible()
    expect(view.get_by_label("Replay source", exact=True)).to_have_text("replayed by the server")
    page.wait_for_timeout(2500)
    expect(speed).to_have_value("10")
    view.get_by_role("button", name="Play").click()
    expect(view).to_have_attribute("data-state", "playing")
    first = replay_time(page)
    page.wait_for_timeout(1000)
    assert replay_time(page) - first > 5.0  # 10 s of recording a second, not 1
    assert page_errors == []


def test_a_reload_opens_the_same_recording_on_the_same_map(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server)
    view = replay_view(page)
    view.get_by_role("button", name=re.compile(r"^exp2-building-a\.txt")).click()
    view.get_by_label("Map", exact=True).select_option("")  # no floor plan
    heading = view.get_by_role("heading", name=re.compile("exp2-building-a.txt"))
    expect(heading).to_be_visible()
    rec_id = server.recording_id("exp2-building-a.txt")
    expect(page).to_have_url(re.compile(rf"#/replay\?recording={rec_id}&map=$"))
    page.reload()
    view = replay_view(page)
    expect(view.get_by_role("heading", name=re.compile("exp2-building-a.txt"))).to_be_visible()
    expect(view.get_by_label("Map", exact=True)).to_have_value("")
    # the address survives going to another view and back
    page.get_by_role("link", name="Tuning").click()
    expect(page).to_have_url(re.compile(rf"#/tuning\?recording={rec_id}&map=$"))
    page.get_by_role("link", name="Replay").click()
    expect(view.get_by_role("heading", name=re.compile("exp2-building-a.txt"))).to_be_visible()
    assert page_errors == []


def test_what_the_server_reports_on_the_replay_is_shown(
        page: Any, server: Server, page_errors: list[str]) -> None:
    sockets = replay_sockets(page)
    open_dashboard(page, server)
    view = replay_view(page)
    view.get_by_role("button", name=re.compile(r"^exp3-building-c\.txt")).click()
    expect(view.get_by_label("Replay source", exact=True)).to_have_text("replayed by the server")
    page.wait_for_timeout(1000)  # the statuses that answer the opening controls are in
    # as the server says them to a client that reads too slowly, or after a bad control
    sockets[-1].send(json.dumps({"type": "stream", "version": 1, "dropped": 7, "coalesced": 0,
                                 "queued": 0}))
    sockets[-1].send(json.dumps({"type": "problem", "version": 1, "kind": "bad_message",
                                 "message": "speed must be 0 or 0.1 to 1000", "t": None,
                                 "handset": None, "field": "speed"}))
    expect(view.get_by_label("Dropped updates", exact=True)).to_contain_text("7 plot updates")
    expect(page.get_by_role("alert").filter(
        has_text="The replay says: speed must be 0 or 0.1 to 1000")).to_be_visible()
    assert page_errors == []


def test_the_map_follows_the_recording_until_the_operator_chooses_one(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server)
    view = replay_view(page)
    picker = view.get_by_label("Map", exact=True)
    campus = next(m["id"] for m in server.api("GET", "/api/maps") if m["name"] == "ascom-campus")
    # a walk made on the campus is analysed on it; one made elsewhere on no plan at all
    view.get_by_role("button", name=re.compile(r"^exp1-building-b\.txt")).click()
    expect(picker).to_have_value(campus)
    view.get_by_role("button", name=re.compile(r"^demo-synthetic-walk\.csv")).click()
    expect(view.get_by_role("heading", name=re.compile("demo-synthetic-walk.csv"))).to_be_visible()
    expect(picker).to_have_value("")
    rec_id = server.recording_id("demo-synthetic-walk.csv")
    expect(page).to_have_url(re.compile(rf"#/replay\?recording={rec_id}$"))
    # chosen, the map stays for every recording, and the address keeps the choice
    picker.select_option(campus)
    view.get_by_role("button", name=re.compile(r"^exp2-building-a\.txt")).click()
    view.get_by_role("button", name=re.compile(r"^demo-synthetic-walk\.csv")).click()
    expect(picker).to_have_value(campus)
    expect(page).to_have_url(re.compile(rf"#/replay\?recording={rec_id}&map={campus}$"))
    assert page_errors == []


def test_a_keyboard_skips_past_the_recordings_to_the_timeline(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server)
    view = replay_view(page)
    expect(view.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^\d+$"))
    skip = view.get_by_role("link", name="Skip to the timeline")
    page.get_by_role("navigation", name="Views").get_by_role("link").last.focus()
    for _ in range(6):  # the token field, its button, then the view's first stop
        page.keyboard.press("Tab")
        if skip.evaluate("(e) => e === document.activeElement"):
            break
    expect(skip).to_be_focused()
    page.keyboard.press("Enter")
    expect(view.get_by_role("button", name="Play")).to_be_focused()
    page.keyboard.press("Enter")
    expect(view.get_by_role("button", name="Pause")).to_be_visible()
    assert page_errors == []
