"""Tuning: a step-detection threshold changes the step count and the drawn track; the
settings are saved as a profile and loaded back after a reload."""

from __future__ import annotations

import re
from typing import Any

from e2e_support import Server, canvas_stats, open_dashboard
from playwright.sync_api import expect


def tuning_view(page: Any) -> Any:
    return page.get_by_role("region", name="Tuning")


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
    expect(view.get_by_text("must be at most 50 m/s²")).to_be_visible()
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
