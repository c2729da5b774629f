"""The results view: Table 4.2 of every walk with ground truth, as the command line scores
them, with each walk's walker profile or one choice for all, exported as CSV."""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path
from typing import Any

import pytest
from e2e_support import ROOT, Server, open_dashboard
from playwright.sync_api import expect

from pdr.simulate.demo import EXPERIMENTS, score_walk


def open_results(page: Any, server: Server) -> tuple[Any, Any]:
    """The Results view and its state line, once its first table is scored."""
    open_dashboard(page, server, "results")
    view = page.get_by_role("region", name="Results")
    state = view.get_by_label("Results state", exact=True)
    expect(state).to_have_text(re.compile(r"^\d+ of \d+ walks scored\.$"), timeout=60_000)
    return view, state


def row_of(view: Any, server: Server, name: str) -> Any:
    table = view.get_by_role("table", name="Table 4.2 of every walk with ground truth")
    return table.locator(f'tr[data-recording="{server.recording_id(name)}"]')


def cells(row: Any) -> list[str]:
    return [c.strip() for c in row.locator("th, td").all_inner_texts()]


def shown(text: str, value: float, unit: str) -> bool:
    """Whether ``text`` is ``value`` with one decimal and ``unit`` (the page rounds half
    up, Python's format half to even: either way within half the last digit)."""
    match = re.fullmatch(r"(-?\d+\.\d) " + re.escape(unit), text)
    return match is not None and abs(float(match.group(1)) - value) <= 0.05 + 1e-9


def test_every_simulated_walk_has_its_table_4_2_row_as_the_command_line_scores_it(
        page: Any, server: Server, shot: Any, page_errors: list[str]) -> None:
    view, _ = open_results(page, server)
    expect(view.get_by_label("Analyse with", exact=True)).to_have_value("@walker")
    for spec in EXPERIMENTS:
        recording = ROOT / "recordings" / f"{spec.name}.txt"
        score = score_walk(recording, ROOT / "recordings" / "profiles" / f"{spec.profile}.json")
        t = score.table
        row = cells(row_of(view, server, recording.name))
        assert row[0] == recording.name and row[1] == f"profile: {spec.profile}", row
        assert shown(row[2], t["distance_m"], "m"), row
        assert shown(row[3], t["estimated_distance_m"], "m"), row
        assert shown(row[4], 100 * abs(t["distance_error_rate"]), "%"), row
        assert shown(row[5], t["max_position_error_m"], "m"), row
        assert shown(row[6], 100 * t["max_position_error_rate"], "%"), row
        rate = score.rate
        found = f"{100 * rate.detection_rate:.0f} %" if rate.disturbed else "–"
        assert row[8] == f"{found} / {100 * rate.false_alarm_rate:.0f} %", row
    # the calibration turn is no walk: no row
    turn = server.recording_id("compass-calibration.txt")
    assert view.locator(f'tr[data-recording="{turn}"]').count() == 0
    expect(view.get_by_label("Mean distance error", exact=True)).to_have_text(re.compile(r"%$"))
    shot("results")
    # the CSV holds the rows shown
    with page.expect_download() as download:
        view.get_by_role("button", name="Export CSV").click()
    lines = list(csv.DictReader(io.StringIO(Path(download.value.path()).read_text())))
    by_walk = {line["walk"]: line for line in lines}
    first = EXPERIMENTS[0]
    score = score_walk(ROOT / "recordings" / f"{first.name}.txt",
                       ROOT / "recordings" / "profiles" / f"{first.profile}.json")
    exported = by_walk[f"{first.name}.txt"]
    assert exported["settings"] == f"profile: {first.profile}"
    assert float(exported["max_position_error_m"]) == pytest.approx(
        score.table["max_position_error_m"], abs=1e-3)
    assert page_errors == []


def test_one_choice_for_every_walk_re_runs_them_all(
        page: Any, server: Server, page_errors: list[str]) -> None:
    from pdr.simulate.demo import score_walk as scored

    view, state = open_results(page, server)
    first = EXPERIMENTS[0]
    name = f"{first.name}.txt"
    with_walker = cells(row_of(view, server, name))
    view.get_by_label("Analyse with", exact=True).select_option("")  # the default preset
    row = row_of(view, server, name)
    expect(row.locator("td").first).to_have_text("(default preset)")
    expect(state).to_have_text(re.compile(r"walks scored\.$"), timeout=60_000)
    plain = cells(row)
    expected = scored(ROOT / "recordings" / name, None).table  # the default preset
    assert shown(plain[3], expected["estimated_distance_m"], "m"), plain
    assert plain[3] != with_walker[3]  # the walker's k is not the default's
    assert page_errors == []


def test_on_the_walks_own_map_the_rows_are_map_matched(
        page: Any, server: Server, page_errors: list[str]) -> None:
    from pdr.settings import with_changes
    from pdr.simulate.demo import EXPERIMENTS as walks

    view, state = open_results(page, server)
    view.get_by_label(re.compile("^On the walk's own map")).check()
    first = walks[0]
    name = f"{first.name}.txt"
    row = row_of(view, server, name)
    expect(row.locator("td").first).to_have_text(f"profile: {first.profile}, on ascom-campus")
    expect(state).to_have_text(re.compile(r"walks scored\.$"), timeout=120_000)
    # as `pdr analyze --map maps/ascom-campus.json` scores it
    from pdr import maps, settings
    from pdr.formats import read_recording
    from pdr.pipeline.analyze import analyze
    from pdr.simulate.score import score, site_settings, start_of
    from pdr.simulate.truth import load_truth, truth_path

    recording = ROOT / "recordings" / name
    truth = load_truth(truth_path(recording))
    campus = maps.load_map(ROOT / "maps" / "ascom-campus.json")
    used = with_changes(settings.load(ROOT / "recordings" / "profiles" / f"{first.profile}.json"),
                        site_settings(truth))
    used = with_changes(used, maps.site_settings(campus))
    start, heading = start_of(truth)
    result = analyze(read_recording(recording), used, start=start, heading_deg=heading,
                     walls=maps.wall_segments(campus))
    matched = score(result, truth).table
    assert shown(cells(row)[5], matched["max_position_error_m"], "m"), cells(row)
    assert page_errors == []
