"""Tuning: a step-detection threshold changes the step count and the drawn track; the
settings are saved as a profile and loaded back after a reload."""

from __future__ import annotations

import re
from typing import Any

import pytest
from e2e_support import Server, answer_next_dialog, canvas_stats, open_dashboard, requests_sent
from playwright.sync_api import expect


@pytest.fixture(autouse=True)
def _saved_profiles_removed(server: Server) -> Any:
    """The profiles a test saves are deleted after it (the server is shared: a rerun, or a
    later test, would meet them, and the overwrite question)."""
    before = {p["id"] for p in server.api("GET", "/api/profiles")}
    yield
    for p in server.api("GET", "/api/profiles"):
        if p["id"] not in before:
            server.api("DELETE", f"/api/profiles/{p['id']}")


def tuning_view(page: Any) -> Any:
    return page.get_by_role("region", name="Tuning")


def open_tuning(page: Any, server: Server, recording: str, map_label: str | None = None) -> Any:
    """The Tuning view on ``recording`` (and a map, by its label), its baseline analysed."""
    open_dashboard(page, server, "tuning")
    view = tuning_view(page)
    view.get_by_label("Recording", exact=True).select_option(server.recording_id(recording))
    if map_label is not None:
        view.get_by_label("Map", exact=True).select_option(label=map_label)
    expect(run_status(view)).to_have_text("Change a setting to re-run the analysis.",
                                          timeout=15_000)
    return view


def run_status(view: Any) -> Any:
    return view.get_by_role("status", name="Run status")


def setting_row(view: Any, path: str) -> Any:
    return view.get_by_role("row", name=re.compile(rf"^{re.escape(path)}\b"))


def set_setting(view: Any, path: str, value: str) -> Any:
    field = view.get_by_label(path, exact=True)
    field.fill(value)
    field.press("Enter")
    return field


def test_a_threshold_change_reruns_the_analysis_and_saves_as_a_profile(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    demo = server.recording_id("demo-synthetic-walk.csv")
    baseline = server.api("POST", f"/api/recordings/{demo}/analysis", json={})["summary"]["steps"]
    open_dashboard(page, server, "tuning")
    view = tuning_view(page)
    view.get_by_label("Recording", exact=True).select_option(demo)
    deltas = view.get_by_role("table", name="Metric deltas")
    expect(deltas.get_by_label("Tuned steps", exact=True)).to_have_text(str(baseline))
    field = view.get_by_label("steps.min_amplitude", exact=True)
    expect(field).to_have_value("1")
    # every threshold is listed with its unit, default and range
    row = view.get_by_role("row", name=re.compile(r"^steps\.min_amplitude"))
    expect(row).to_contain_text("m/s²")
    expect(row).to_contain_text("0 … 50")
    page.wait_for_timeout(300)
    before = canvas_stats(page, "Tuning map")
    # an out-of-range value is refused with its bound, and nothing re-runs
    field.fill("99")
    field.press("Enter")
    expect(view.get_by_text("must be at most 50 m/s²", exact=True)).to_be_visible()
    # the demo walk's steps swing by about 3.2 m/s²: 3.25 rejects some of them
    field.fill("3.25")
    field.press("Enter")
    tuned = deltas.get_by_label("Tuned steps", exact=True)
    expect(tuned).not_to_have_text(str(baseline), timeout=15_000)
    tuned_steps = int(tuned.inner_text())
    assert 0 < tuned_steps < baseline
    expected = server.api("POST", f"/api/recordings/{demo}/analysis",
                          json={"settings": {"steps": {"min_amplitude": 3.25}}})["summary"]["steps"]
    assert tuned_steps == expected
    page.wait_for_timeout(300)
    after = canvas_stats(page, "Tuning map")
    assert after["sum"] != before["sum"], "the tuned track is not drawn"
    shot("tuned")
    # save as a named profile
    view.get_by_label("Profile name", exact=True).fill("e2e strict steps")
    view.get_by_role("button", name="Save profile").click()
    saved_note = page.get_by_role("status").filter(has_text="Saved profile e2e strict steps")
    expect(saved_note).to_be_visible()
    saved = [p for p in server.api("GET", "/api/profiles") if p["name"] == "e2e strict steps"]
    assert saved and saved[0]["settings"]["steps"]["min_amplitude"] == 3.25
    # reload the page: the profile is listed; loading it brings the threshold back
    page.reload()
    view = tuning_view(page)
    view.get_by_label("Recording", exact=True).select_option(demo)
    view.get_by_label("Start from", exact=True).select_option(label="profile: e2e strict steps")
    expect(view.get_by_label("steps.min_amplitude", exact=True)).to_have_value("3.25")
    deltas = view.get_by_role("table", name="Metric deltas")
    expect(deltas.get_by_label("Tuned steps", exact=True)).to_have_text(str(expected))
    view.get_by_label("Start from", exact=True).select_option(label="preset: default")
    expect(view.get_by_label("steps.min_amplitude", exact=True)).to_have_value("1")
    shot("reloaded")
    assert page_errors == []


def test_integer_settings_refuse_fractions_and_the_servers_refusal_marks_its_rows(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    view = open_tuning(page, server, "demo-synthetic-walk.csv")
    # a fraction or hex in an integer setting is refused here, before any run
    for text in ("300.5", "0x1F4"):
        particles = set_setting(view, "map_matching.particles", text)
        expect(particles).to_have_attribute("aria-invalid", "true")
        expect(setting_row(view, "map_matching.particles")).to_contain_text("enter a whole number")
    # the status says the refused text is not what the map shows
    expect(run_status(view)).to_have_text(
        "Change a setting to re-run the analysis. Not applied: map_matching.particles = 0x1F4 "
        "(enter a whole number); the map and the deltas still show the baseline.")
    set_setting(view, "map_matching.particles", "300")
    expect(particles).not_to_have_attribute("aria-invalid", "true")
    expect(run_status(view)).not_to_contain_text("Not applied")
    # a check only the server makes (across two fields) marks both rows with its message
    set_setting(view, "steps.max_duration_s", "0.25")
    expect(run_status(view)).to_contain_text("Refused:", timeout=15_000)
    for path in ("steps.min_interval_s", "steps.max_duration_s"):
        expect(view.get_by_label(path, exact=True)).to_have_attribute("aria-invalid", "true")
        expect(setting_row(view, path)).to_contain_text("must be shorter than max_duration_s")
    shot("refused")
    set_setting(view, "steps.max_duration_s", "1.5")  # the default, as is 300 particles
    expect(run_status(view)).to_have_text("Back at the baseline.", timeout=15_000)
    expect(view.get_by_label("steps.min_interval_s", exact=True)).not_to_have_attribute(
        "aria-invalid", "true")
    assert page_errors == []


def test_a_profile_is_not_saved_while_a_field_is_invalid(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    view = open_tuning(page, server, "demo-synthetic-walk.csv")
    # a null default reads as what it means: a reference the pipeline finds, or no matrix
    expect(setting_row(view, "disturbance.m2_reference_uT").locator("td.default")
           ).to_have_text("auto")
    expect(setting_row(view, "mounting.matrix").locator("td.default")).to_have_text("none")
    set_setting(view, "steps.min_amplitude", "3.25")
    expect(run_status(view)).to_contain_text("Re-run with", timeout=15_000)
    field = set_setting(view, "steps.min_amplitude", "99")
    expect(run_status(view)).to_have_text(
        "Re-run with steps.min_amplitude = 3.25. Not applied: steps.min_amplitude = 99 (must be "
        "at most 50 m/s²); the map and the deltas still show the last run.")
    view.get_by_label("Profile name", exact=True).fill("e2e refused while invalid")
    view.get_by_role("button", name="Save profile").click()
    expect(page.get_by_role("alert")).to_have_text(
        "Not saved: steps.min_amplitude must be at most 50 m/s². Correct it or reset to the "
        "baseline.")
    expect(field).to_be_focused()
    expect(page.get_by_role("status").filter(has_text="Saved profile")).to_have_count(0)
    names = [p["name"] for p in server.api("GET", "/api/profiles")]
    assert "e2e refused while invalid" not in names
    shot("refused")
    # corrected, it saves
    set_setting(view, "steps.min_amplitude", "3")
    view.get_by_role("button", name="Save profile").click()
    expect(page.get_by_role("status").filter(has_text="Saved profile e2e refused while invalid")
           ).to_be_visible(timeout=15_000)
    assert page_errors == []


def test_edits_follow_to_another_recording_and_map(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    campus, title = next((m["id"], m["title"]) for m in server.api("GET", "/api/maps")
                         if m["name"] == "ascom-campus")
    walk = server.recording_id("exp1-building-b.txt")

    def steps(body: dict[str, Any]) -> int:
        return int(server.api("POST", f"/api/recordings/{walk}/analysis", json=body)
                   ["summary"]["steps"])

    tuned_on_campus = steps({"map": campus, "settings": {"preset": "default",
                                                         "steps": {"min_amplitude": 3.25}}})
    assert tuned_on_campus != steps({"map": campus}), "the edit changes nothing on this walk"
    view = open_tuning(page, server, "demo-synthetic-walk.csv", map_label=title)
    set_setting(view, "steps.min_amplitude", "3.25")
    set_setting(view, "kalman.r_deg2", "150")
    set_setting(view, "kalman.r_deg2", "400")  # back at the default: no edit
    expect(run_status(view)).to_have_text("Re-run with steps.min_amplitude = 3.25.",
                                          timeout=15_000)
    # another recording: the edit is kept, shown as changed, and re-run on the new baseline
    view.get_by_label("Recording", exact=True).select_option(walk)
    deltas = view.get_by_role("table", name="Metric deltas")
    expect(deltas.get_by_label("Tuned steps", exact=True)).to_have_text(str(tuned_on_campus),
                                                                         timeout=15_000)
    expect(run_status(view)).to_have_text("Re-run with steps.min_amplitude = 3.25.")
    expect(view.get_by_label("steps.min_amplitude", exact=True)).to_have_value("3.25")
    expect(setting_row(view, "steps.min_amplitude")).to_have_class(re.compile(r"\bchanged\b"))
    expect(setting_row(view, "kalman.r_deg2")).not_to_have_class(re.compile(r"\bchanged\b"))
    # the simulated walk's score against its truth is among the deltas
    expect(deltas.get_by_role("row", name=re.compile(r"^distance error"))).to_be_visible()
    shot("other-recording")
    # another map (none): still the operator's edit
    view.get_by_label("Map", exact=True).select_option(label="(no floor plan)")
    expect(run_status(view)).to_have_text("Re-run with steps.min_amplitude = 3.25.",
                                          timeout=15_000)
    expect(view.get_by_label("steps.min_amplitude", exact=True)).to_have_value("3.25")
    # reset drops the edits
    view.get_by_role("button", name="Reset to baseline").click()
    expect(view.get_by_label("steps.min_amplitude", exact=True)).to_have_value("1")
    assert page_errors == []


def test_a_saved_profile_holds_the_edits_not_what_the_site_imposed(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    title = next(m["title"] for m in server.api("GET", "/api/maps") if m["name"] == "ascom-campus")
    # a simulated walk on the campus: its truth sets the mounting, the map north and declination
    view = open_tuning(page, server, "exp1-building-b.txt", map_label=title)
    # it starts from the walker's profile, as Replay analyses the walk; here, from the preset
    start_from = view.get_by_label("Start from", exact=True)
    expect(start_from.locator("option:checked")).to_have_text("profile: man-waist")
    start_from.select_option(label="preset: default")
    expect(run_status(view)).to_have_text("Change a setting to re-run the analysis.",
                                          timeout=15_000)
    expect(view.get_by_label("tracking.north_deg", exact=True)).to_have_value("20")
    set_setting(view, "steps.min_amplitude", "1.5")
    expect(run_status(view)).to_contain_text("Re-run with", timeout=15_000)

    def saved(name: str) -> dict[str, Any]:
        view.get_by_label("Profile name", exact=True).fill(name)
        view.get_by_role("button", name="Save profile").click()
        expect(page.get_by_role("status").filter(has_text=f"Saved profile {name}")).to_be_visible(
            timeout=15_000)
        expect(run_status(view)).to_have_text("Change a setting to re-run the analysis.",
                                              timeout=15_000)
        return next(p["settings"] for p in server.api("GET", "/api/profiles")
                    if p["name"] == name)

    default = server.api("GET", "/api/settings/presets")["default"]
    over_preset = saved("e2e over the preset")
    assert over_preset["steps"]["min_amplitude"] == 1.5
    for group in ("tracking", "compass", "mounting"):
        assert over_preset[group] == default[group], group
    # over a profile: that profile's values and the new edit, still nothing of the site's
    set_setting(view, "kalman.r_deg2", "150")
    expect(run_status(view)).to_contain_text("Re-run with", timeout=15_000)
    over_profile = saved("e2e over a profile")
    assert over_profile["steps"]["min_amplitude"] == 1.5
    assert over_profile["kalman"]["r_deg2"] == 150
    for group in ("tracking", "compass", "mounting"):
        assert over_profile[group] == default[group], group
    assert page_errors == []


def test_an_edit_the_site_overrides_is_marked_not_claimed(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    title = next(m["title"] for m in server.api("GET", "/api/maps") if m["name"] == "ascom-campus")
    view = open_tuning(page, server, "demo-synthetic-walk.csv", map_label=title)
    row = setting_row(view, "tracking.north_deg")
    # the map declares north 20°: the row says so before any edit, ...
    expect(row).to_contain_text("set by the map: 20 (an edit here is kept for a profile, not "
                                "used on this recording)")
    expect(setting_row(view, "steps.min_amplitude")).not_to_contain_text("set by")
    # ... an edit of it does nothing, and the view says so
    set_setting(view, "tracking.north_deg", "45")
    expect(run_status(view)).to_have_text(
        "Re-run, but none of the changes took effect. Not used: tracking.north_deg (set by the "
        "map: 20).", timeout=15_000)
    expect(row).to_contain_text("set by the map: 20")
    set_setting(view, "steps.min_amplitude", "3.25")
    expect(run_status(view)).to_have_text(
        "Re-run with steps.min_amplitude = 3.25. Not used: tracking.north_deg (set by the map: "
        "20).", timeout=15_000)
    shot("set-by-map")
    # without a map, on a walk without ground truth, the edit takes effect
    view.get_by_label("Map", exact=True).select_option(label="(no floor plan)")
    expect(run_status(view)).to_have_text(
        "Re-run with tracking.north_deg = 45, steps.min_amplitude = 3.25.", timeout=15_000)
    expect(row).not_to_contain_text("set by")
    # a simulated walk's ground truth declares its site (north 20°, declination 2.6°)
    view.get_by_label("Recording", exact=True).select_option(
        server.recording_id("exp1-building-b.txt"))
    expect(row).to_contain_text("set by the ground truth: 20", timeout=15_000)
    set_setting(view, "compass.declination_deg", "-3")
    expect(setting_row(view, "compass.declination_deg")).to_contain_text(
        "set by the ground truth: 2.6", timeout=15_000)
    expect(run_status(view)).to_contain_text("Not used: tracking.north_deg (set by the ground "
                                             "truth: 20), compass.declination_deg")
    # saved, the profile holds them as typed, and the note says where they apply
    view.get_by_label("Profile name", exact=True).fill("e2e north not used here")
    view.get_by_role("button", name="Save profile").click()
    expect(page.get_by_role("status").filter(has_text="Saved profile e2e north not used here")
           ).to_have_text(
        "Saved profile e2e north not used here. It holds tracking.north_deg = 45 (the ground "
        "truth sets 20 here), compass.declination_deg = -3 (the ground truth sets 2.6 here) as "
        "typed: where no map or ground truth sets them, they apply.", timeout=15_000)
    held = next(p["settings"] for p in server.api("GET", "/api/profiles")
                if p["name"] == "e2e north not used here")
    assert (held["tracking"]["north_deg"], held["compass"]["declination_deg"]) == (45, -3)
    assert page_errors == []


def test_tuning_opened_directly_opens_on_a_walk_not_the_calibration_turn(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server, "tuning")
    expect(tuning_view(page).get_by_label("Recording", exact=True)).to_have_value(
        server.recording_id("exp1-building-b.txt"))
    assert page_errors == []


def test_saving_over_a_profile_asks_first_and_keeps_it_when_declined(
        page: Any, server: Server, page_errors: list[str]) -> None:
    """The name field starts as the walker's profile (man-waist, calibrated): one click on
    Save replaced it without a word, and the bundled calibration was gone for good."""
    before = next(p for p in server.api("GET", "/api/profiles") if p["name"] == "man-waist")
    view = open_tuning(page, server, "exp1-building-b.txt")
    expect(view.get_by_label("Profile name", exact=True)).to_have_value("man-waist")
    set_setting(view, "disturbance.rate_threshold_dps", "5")
    expect(run_status(view)).to_contain_text("Re-run with", timeout=15_000)
    asked: list[str] = []
    answer_next_dialog(page, asked, accept=False)
    view.get_by_role("button", name="Save profile").click()
    expect(page.get_by_role("status").filter(
        has_text="Not saved: the profile man-waist is kept as it was.")).to_be_visible()
    assert asked and asked[0].startswith("Replace the saved profile man-waist")
    after = next(p for p in server.api("GET", "/api/profiles") if p["name"] == "man-waist")
    assert after["settings"] == before["settings"]
    # a new name saves without asking
    view.get_by_label("Profile name", exact=True).fill("e2e man-waist touchy detector")
    view.get_by_role("button", name="Save profile").click()
    expect(page.get_by_role("status").filter(
        has_text="Saved profile e2e man-waist touchy detector")).to_be_visible(timeout=15_000)
    assert len(asked) == 1
    made = [p for p in server.api("GET", "/api/profiles")
            if p["name"] == "e2e man-waist touchy detector"]
    assert len(made) == 1
    # deleting it (the view runs on it now) asks too: declined, it stays
    deletes = requests_sent(page, {"DELETE"})
    answer_next_dialog(page, asked, accept=False)
    view.get_by_role("button", name="Delete profile").click()
    assert len(asked) == 2 and "e2e man-waist touchy detector" in asked[1], asked
    answer_next_dialog(page, asked, accept=True)
    view.get_by_role("button", name="Delete profile").click()
    expect(page.get_by_role("status").filter(
        has_text="Deleted profile e2e man-waist touchy detector")).to_be_visible()
    assert [url.rsplit("/", 1)[-1] for _, url in deletes] == [made[0]["id"]], deletes


def test_at_800_px_the_controls_and_deltas_come_before_the_settings_table(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    page.set_viewport_size({"width": 800, "height": 900})
    view = open_tuning(page, server, "demo-synthetic-walk.csv")
    deltas = view.get_by_role("region", name="Metric deltas")
    save = view.get_by_role("button", name="Save profile")
    table = view.get_by_role("table", name="Settings")
    shot("narrow")
    table_top = table.bounding_box()["y"]
    for control in (view.get_by_label("Start from", exact=True), deltas, save):
        assert control.bounding_box()["y"] < table_top, control
    assert deltas.bounding_box()["y"] < 1800, "the deltas are far down the page"
    # the table fits its box (it wraps or scrolls inside it): the page does not scroll sideways
    form = view.locator(".settings-form")
    box = form.bounding_box()
    assert box["x"] >= 0 and box["x"] + box["width"] <= 800, box
    assert page.evaluate("document.documentElement.scrollWidth") <= 800
    assert table.bounding_box()["width"] <= box["width"] + 0.5, "the table is wider than its box"
    expect(setting_row(view, "steps.min_amplitude")).to_contain_text("0 … 50")  # still a table
    assert page_errors == []


def test_leaving_the_page_with_edits_not_saved_asks_first(
        page: Any, server: Server, page_errors: list[str]) -> None:
    view = open_tuning(page, server, "exp1-building-b.txt")
    asked: list[str] = []
    page.on("dialog", lambda d: (asked.append(d.type), d.accept()))
    set_setting(view, "steps.min_amplitude", "1.5")
    expect(run_status(view)).not_to_have_text("Change a setting to re-run the analysis.")
    page.close(run_before_unload=True)
    page.wait_for_event("close")
    assert asked == ["beforeunload"], asked


def test_leaving_the_page_without_edits_asks_nothing(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_tuning(page, server, "exp1-building-b.txt")
    asked: list[str] = []
    page.on("dialog", lambda d: (asked.append(d.type), d.accept()))
    page.get_by_label("Recording", exact=True).click()  # the page has had a user's gesture
    page.keyboard.press("Escape")
    page.close(run_before_unload=True)
    page.wait_for_event("close")
    assert asked == [], asked
