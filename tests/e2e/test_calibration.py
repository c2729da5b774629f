"""The compass calibration: fit the bundled 360° turn, look at each plane, keep the fit."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest
from e2e_support import (
    ROOT,
    Server,
    answer_next_dialog,
    canvas_stats,
    open_dashboard,
    requests_sent,
)
from playwright.sync_api import expect

from pdr.formats import read_recording
from pdr.pipeline import compass

PLOT = "Magnetometer samples: raw ellipse and calibrated circle"
TURN = ROOT / "recordings" / "compass-calibration.txt"


def visible_bounds(view: dict[str, Any]) -> tuple[float, float, float, float]:
    """The data rectangle a canvas shows, from its ``data-view`` (CSS pixels per unit)."""
    half_w, half_h = view["width"] / 2 / view["ppm"], view["height"] / 2 / view["ppm"]
    return (view["cx"] - half_w, view["cx"] + half_w, view["cy"] - half_h, view["cy"] + half_h)


def numbers(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", text)]


def test_the_turn_is_fitted_like_the_backend_every_plane_fits_and_the_fit_is_saved(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    field = read_recording(TURN).mag
    assert field is not None
    backend = compass.fit_ellipsoid(field)
    open_dashboard(page, server, "calibration")
    view = page.get_by_role("region", name="Calibration")
    # it opens on the calibration recording, not on the first walk
    picker = view.get_by_label("Calibration recording", exact=True)
    expect(picker).to_have_value(server.recording_id(TURN.name))
    # a straight walk is no calibration, and the view says so
    picker.select_option(server.recording_id("k-man-waist.txt"))
    expect(view.get_by_role("alert").filter(has_text="not the Earth's")).to_be_visible()
    picker.select_option(server.recording_id(TURN.name))
    expect(view.get_by_role("alert")).to_have_count(0)
    view.get_by_label("Method", exact=True).select_option("ellipsoid")
    hard = view.get_by_label("Hard iron", exact=True)
    expect(hard).to_have_text(re.compile(r"^-?\d"))
    assert np.allclose(numbers(hard.inner_text()), backend.hard_iron_uT, atol=0.05), \
        (hard.inner_text(), backend.hard_iron_uT)
    radius = numbers(view.get_by_label("Field radius", exact=True).inner_text())[0]
    assert abs(radius - backend.field_uT) < 0.05 * backend.field_uT
    # the level turn's least-squares ellipse, as `pdr calibrate --method ellipse` fits it
    ellipse = compass.fit_ellipse(field)
    view.get_by_label("Method", exact=True).select_option("ellipse")
    expect(view.get_by_text("; ellipse")).to_be_visible()
    assert np.allclose(numbers(hard.inner_text()), ellipse.hard_iron_uT, atol=0.005)
    view.get_by_label("Method", exact=True).select_option("ellipsoid")
    expect(view.get_by_text("; ellipsoid")).to_be_visible()
    # a walk through the building fits an ellipsoid of a plausible radius: said untrustworthy
    picker.select_option(server.recording_id("exp1-building-b.txt"))
    expect(view.get_by_role("alert").filter(has_text="magnitude varies by 8.")).to_be_visible()
    expect(view.get_by_role("alert").filter(has_text="enough orientations")).to_be_visible()
    picker.select_option(server.recording_id(TURN.name))
    expect(view.get_by_role("alert")).to_have_count(0)
    expect(hard).to_have_text(re.compile(r"^-?\d"))
    shot("fitted")
    for plane, (i, j) in {"xz": (0, 2), "yz": (1, 2), "xy": (0, 1)}.items():
        drawn = canvas_stats(page, PLOT)["view"]["draws"]
        view.get_by_label("Plane shown", exact=True).select_option(plane)
        page.wait_for_function(
            "([label, drawn]) => JSON.parse(document.querySelector("
            "`canvas[aria-label=\"${label}\"]`).dataset.view || '{}').draws > drawn",
            arg=[PLOT, drawn])
        xmin, xmax, ymin, ymax = visible_bounds(canvas_stats(page, PLOT)["view"])
        x, y = field[:, i], field[:, j]
        inside = (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)
        assert inside.all(), f"plane {plane}: {int((~inside).sum())} raw samples off the plot"
        shot(f"plane-{plane}")
    view.get_by_label("Profile name", exact=True).fill("e2e compass")
    view.get_by_role("button", name="Save as profile").click()
    expect(page.get_by_role("status").filter(has_text="e2e compass")).to_be_visible()
    saved = [p for p in server.api("GET", "/api/profiles") if p["name"] == "e2e compass"]
    assert len(saved) == 1
    stored = server.api("GET", f"/api/profiles/{saved[0]['id']}")
    assert np.allclose(stored["settings"]["compass"]["hard_iron_uT"], backend.hard_iron_uT,
                       atol=0.05)
    # saved again under the same name (after a fit by another method): asked first, declined
    # nothing changes; accepted, the profile is updated
    view.get_by_label("Method", exact=True).select_option("caruso")
    expect(view.get_by_text("; caruso")).to_be_visible()  # fitted (none to save before)
    asked: list[str] = []
    saves = requests_sent(page, {"POST", "PUT"}, "/api/profiles")  # every profile write
    answer_next_dialog(page, asked, accept=False)
    view.get_by_role("button", name="Save as profile").click()
    assert len(asked) == 1 and "e2e compass" in asked[0], asked
    answer_next_dialog(page, asked, accept=True)
    view.get_by_role("button", name="Save as profile").click()
    expect(page.get_by_role("status").filter(
        has_text="Updated the compass calibration of profile e2e compass")).to_be_visible()
    # the declined one sent none
    assert len(asked) == 2 and [method for method, _ in saves] == ["PUT"], (asked, saves)
    again = [p for p in server.api("GET", "/api/profiles") if p["name"] == "e2e compass"]
    assert [p["id"] for p in again] == [saved[0]["id"]]
    assert not np.allclose(again[0]["settings"]["compass"]["hard_iron_uT"],
                           stored["settings"]["compass"]["hard_iron_uT"], atol=1e-6)
    assert page_errors == []


def test_k_is_fitted_on_a_walk_of_known_length_and_kept_in_a_profile(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    from pdr.calibration import fit_step_length
    from pdr.settings import preset

    walk = ROOT / "recordings" / "calibration" / "k-man-waist.txt"
    open_dashboard(page, server, "calibration")
    panel = page.get_by_role("region", name="Step length calibration")
    panel.get_by_label("Walk", exact=True).select_option(server.recording_id(walk.name))
    # the walk's walker's profile is what it is analysed with, and where k goes
    expect(panel.get_by_label("Analysed with", exact=True).locator("option:checked")
           ).to_have_text("profile: man-waist")
    expect(panel.get_by_label("Profile to keep k in", exact=True)).to_have_value("man-waist")
    distance = panel.get_by_label("Distance walked (m)", exact=True)
    distance.fill("-40")
    panel.get_by_role("button", name="Fit k").click()
    expect(distance).to_have_attribute("aria-invalid", "true")
    expect(panel).to_contain_text("The distance must be greater than 0 m.")
    distance.fill("40")
    panel.get_by_role("button", name="Fit k").click()
    fitted = panel.get_by_label("Fitted k", exact=True)
    expect(fitted).to_have_text(re.compile(r"^k = 0\.\d{4} from \d+ steps over 40 m"))
    expect(distance).not_to_have_attribute("aria-invalid", "true")
    # the fit is the command line's (the profile's k does not change it: k scales the sum)
    expected = fit_step_length(read_recording(walk), 40.0, preset("default")).k
    assert numbers(fitted.inner_text())[0] == round(expected, 4)
    shot("k-fitted")
    # kept in a new profile (the walker's is left alone here)
    panel.get_by_label("Profile to keep k in", exact=True).fill("e2e k from a walk")
    panel.get_by_role("button", name="Save k to profile").click()
    expect(page.get_by_role("status").filter(has_text="Saved profile e2e k from a walk")
           ).to_be_visible()
    saved = [p for p in server.api("GET", "/api/profiles") if p["name"] == "e2e k from a walk"]
    assert len(saved) == 1
    stored = server.api("GET", f"/api/profiles/{saved[0]['id']}")
    assert stored["settings"]["step_length"]["k"] == pytest.approx(expected, abs=1e-9)
    # ... over the profile the walk was analysed with: its calibration and mounting kept
    walker = next(p for p in server.api("GET", "/api/profiles") if p["name"] == "man-waist")
    for group in ("compass", "mounting"):
        assert stored["settings"][group] == walker["settings"][group], group
    server.api("DELETE", f"/api/profiles/{saved[0]['id']}")
    # another walk: the fit shown was not of it, and there is nothing to save
    panel.get_by_label("Walk", exact=True).select_option(
        server.recording_id("k-woman-waist.txt"))
    expect(fitted).to_have_text("")
    panel.get_by_role("button", name="Save k to profile").click()
    expect(page.get_by_role("alert")).to_have_text("Fit k on a walk first.")
    assert page_errors == []
