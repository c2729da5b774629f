"""A bad upload shows a readable error, and the dashboard goes on working."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from e2e_support import Server, answer_next_dialog, open_dashboard, requests_sent
from playwright.sync_api import expect

DEMO_WALK = Path(__file__).resolve().parents[2] / "recordings" / "demo-synthetic-walk.csv"


def _zipped(folder: Path, archive: Path, *, under: str = "") -> Path:
    """``folder``'s files zipped into ``archive``, at its root or under a folder."""
    import zipfile

    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as out:
        for file in sorted(folder.iterdir()):
            out.write(file, f"{under}/{file.name}" if under else file.name)
    return archive


def _upload(view: Any, path: Path, fmt: str | None = None) -> None:
    """Upload ``path`` in the Replay view: it is listed, picked (and read as ``fmt``)."""
    view.get_by_label("Recording file", exact=True).set_input_files(str(path))
    expect(view.get_by_text(f"Uploaded {path.name}.")).to_be_visible()
    if fmt is not None:
        picked = view.get_by_role("button", name=re.compile("^" + re.escape(path.name)))
        expect(picked).to_have_attribute("aria-pressed", "true")
        expect(picked).to_contain_text(fmt)


def test_a_bad_recording_is_refused_readably_and_nothing_breaks(
        page: Any, server: Server, shot: Any, tmp_path: Path, page_errors: list[str]) -> None:
    bad = tmp_path / "not-a-walk.csv"
    bad.write_text("t_s,acc_x,acc_y,acc_z\n0.00,0.1,0.2,9.8\n0.02,oops,0.2,9.8\n" +
                   "".join(f"{0.04 + i / 50:.2f},abc,def,ghi\n" for i in range(20)))
    listed = len(server.api("GET", "/api/recordings"))
    open_dashboard(page, server)
    view = page.get_by_role("region", name="Replay and analysis")
    expect(view.get_by_label("Steps", exact=True)).not_to_have_text("")
    view.get_by_label("Recording file", exact=True).set_input_files(str(bad))
    alert = view.get_by_role("alert").filter(has_text="Upload refused")
    expect(alert).to_be_visible()
    text = alert.inner_text()
    assert "not-a-walk.csv" in text and "Traceback" not in text, text
    assert re.search(r"line \d+", text), text  # says where
    shot("refused")
    # an empty file, and a file that is no text at all
    empty = tmp_path / "empty.csv"
    empty.write_bytes(b"")
    view.get_by_label("Recording file", exact=True).set_input_files(str(empty))
    expect(view.get_by_role("alert").filter(has_text="empty")).to_be_visible()
    binary = tmp_path / "image.csv"
    binary.write_bytes(bytes(range(256)) * 40)
    view.get_by_label("Recording file", exact=True).set_input_files(str(binary))
    expect(view.get_by_role("alert").filter(has_text="image.csv")).to_be_visible()
    # nothing was stored, and the rest of the page still works
    assert len(server.api("GET", "/api/recordings")) == listed
    view.get_by_role("button", name=re.compile(r"^exp1-building-b\.txt")).click()
    expect(view.get_by_role("heading", name=re.compile("exp1-building-b.txt"))).to_be_visible()
    expect(view.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^\d+$"))
    view.get_by_role("button", name="Play").click()
    expect(view.get_by_role("button", name="Pause")).to_be_visible()
    shot("still-working")
    assert page_errors == []


def test_a_file_of_unknown_format_is_read_as_the_format_chosen(
        page: Any, server: Server, shot: Any, tmp_path: Path, page_errors: list[str]) -> None:
    unknown = tmp_path / "unknown.csv"
    unknown.write_text("foo,bar,baz\n1,2,3\n")
    open_dashboard(page, server)
    view = page.get_by_role("region", name="Replay and analysis")
    fmt = view.get_by_label("Format", exact=True)
    expect(fmt).to_have_value("auto")
    expect(fmt.locator("option", has_text="pdr-csv")).to_have_count(1)
    # each format says what its reader expects
    expect(fmt.locator('option[value="pdr-csv"]')).to_have_attribute(
        "title", re.compile("the project's CSV"))
    view.get_by_label("Recording file", exact=True).set_input_files(str(unknown))
    alert = view.get_by_role("alert").filter(has_text="Upload refused")
    # the first line says what to do here, the server's whole list of formats is folded
    expect(alert).to_contain_text("(its first line: 'foo,bar,baz'); choose the format in "
                                  "the Format selector")
    expect(alert.get_by_text("the whole message")).to_be_visible()
    assert "name its format" not in alert.evaluate("(e) => e.firstChild.textContent")
    shot("automatic-refused")
    fmt.select_option("pdr-csv")
    view.get_by_label("Recording file", exact=True).set_input_files(str(unknown))
    expect(alert).to_contain_text("line 1: unknown column names 'foo'")
    expect(alert.get_by_text("the whole message")).to_have_count(0)
    assert page_errors == []


def test_a_refusal_after_an_upload_takes_its_success_down(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("foo,bar,baz\n1,2,3\n")
    good = tmp_path / "uploaded-before-a-refusal.csv"  # a name no other test lists
    good.write_bytes(DEMO_WALK.read_bytes())
    open_dashboard(page, server)
    view = page.get_by_role("region", name="Replay and analysis")
    status = page.locator("#status-region")
    _upload(view, good)
    try:
        expect(status).to_have_class(re.compile(r"\bvisible\b"))
        view.get_by_label("Recording file", exact=True).set_input_files(str(bad))
        expect(view.get_by_role("alert").filter(has_text="Upload refused")).to_be_visible()
        expect(status).not_to_have_class(re.compile(r"\bvisible\b"))
        expect(status).to_have_text("")
    finally:
        for row in server.api("GET", "/api/recordings"):
            if row["name"] == good.name:
                server.api("DELETE", f"/api/recordings/{row['id']}")
    assert page_errors == []


def test_a_zipped_phone_folder_is_uploaded_and_analysed(
        page: Any, server: Server, shot: Any, tmp_path: Path, page_errors: list[str]) -> None:
    # a phone logger writes a folder, which a browser cannot upload: zipped, it is one file
    folder = Path(__file__).resolve().parents[1] / "data" / "formats" / "tyrex" / \
        "Test_Nexus5_Dist_BackPocket"
    archive = _zipped(folder, tmp_path / "phone-walk.zip", under=folder.name)
    open_dashboard(page, server)
    view = page.get_by_role("region", name="Replay and analysis")
    expect(view.get_by_text("a folder: zip it first")).to_be_visible()
    _upload(view, archive, "tyrex-dir")
    expect(view.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^\d+$"))
    shot("zip-uploaded")
    assert page_errors == []


def test_a_phone_apps_export_is_uploaded_as_the_app_shares_it(
        page: Any, server: Server, shot: Any, tmp_path: Path, page_errors: list[str]) -> None:
    # Sensor Logger shares a zip of its CSV files at the archive's root
    from pdr.formats import read_recording
    from pdr.formats.sensor_logger import write_sensor_logger

    folder = tmp_path / "2024-05-01_10-00-00"
    write_sensor_logger(read_recording(DEMO_WALK), folder)
    archive = _zipped(folder, tmp_path / "2024-05-01_10-00-00.zip")
    open_dashboard(page, server)
    view = page.get_by_role("region", name="Replay and analysis")
    _upload(view, archive, "sensor-logger")
    expect(view.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^[1-9]\d+$"))
    expect(view.get_by_label("Levels low/medium/high", exact=True)).to_have_text(
        re.compile(r"^\d+/\d+/\d+$"))
    expect(view.get_by_text(re.compile("seconds_elapsed column of TotalAcceleration.csv"))) \
        .to_be_visible()
    shot("phone-export-uploaded")
    assert page_errors == []


def test_a_walk_without_magnetometer_shows_no_m2_levels(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    # every step of it is "low" for want of a field, which the page must not show as measured
    text = DEMO_WALK.read_text(encoding="utf-8").splitlines()
    header = next(line for line in text if not line.startswith("#"))
    keep = [i for i, name in enumerate(header.split(",")) if name.startswith(("t", "acc"))]
    acc_only = tmp_path / "acc-only.csv"
    acc_only.write_text("\n".join(line if line.startswith("#") else
                                   ",".join(line.split(",")[i] for i in keep)
                                   for line in text) + "\n", encoding="utf-8")
    open_dashboard(page, server)
    view = page.get_by_role("region", name="Replay and analysis")
    _upload(view, acc_only)
    expect(view.get_by_label("Steps", exact=True)).to_have_text(re.compile(r"^[1-9]\d+$"))
    expect(view.get_by_label("Levels low/medium/high", exact=True)).to_have_text(
        "no magnetometer")
    assert page_errors == []


def test_a_wrong_operator_token_is_found_when_it_is_set(
        page: Any, server: Server, page_errors: list[str]) -> None:
    open_dashboard(page, server)  # the right one: "accepted"
    token = page.get_by_label("Operator token", exact=True)
    state = page.get_by_label("Operator token state", exact=True)
    page.reload()  # the token kept for the tab is checked again, not just said "set"
    expect(state).to_have_text("accepted")
    token.fill("not-the-token")
    page.get_by_role("button", name="Save operator token").click()
    expect(state).to_have_text("wrong token")
    expect(page.get_by_role("alert").filter(has_text="refused this operator token")) \
        .to_be_visible()
    # a change then says where the token goes, in the dashboard's words
    view = page.get_by_role("region", name="Replay and analysis")
    view.get_by_label("Recording file", exact=True).set_input_files(str(DEMO_WALK))
    expect(view.get_by_role("alert").filter(has_text="under Operator token")).to_be_visible()
    token.fill("")
    page.get_by_role("button", name="Save operator token").click()
    expect(state).to_have_text("not set")
    assert page_errors == []


def test_the_same_file_twice_is_said_and_a_recording_can_be_deleted(
        page: Any, server: Server, tmp_path: Path, page_errors: list[str]) -> None:
    content = b"# note: e2e twice\n" + DEMO_WALK.read_bytes()  # not the bundled file's
    first = tmp_path / "e2e-twice.csv"
    first.write_bytes(content)
    open_dashboard(page, server)
    view = page.get_by_role("region", name="Replay and analysis")
    status = page.locator("#status-region")
    _upload(view, first)
    expect(status).to_have_text("Uploaded e2e-twice.csv")
    again = tmp_path / "e2e-twice-again.csv"
    again.write_bytes(content)
    _upload(view, again)
    expect(status).to_have_text("Uploaded e2e-twice-again.csv: the same file as e2e-twice.csv, "
                                "stored before; both are kept (Delete recording removes the "
                                "one shown).")
    ids = [r["id"] for r in server.api("GET", "/api/recordings")
           if r["name"] in ("e2e-twice.csv", "e2e-twice-again.csv")]
    assert len(ids) == 2
    # the one shown (the last upload) is deleted after the operator confirms
    recordings = view.get_by_role("list", name="Recordings")
    deletes = requests_sent(page, {"DELETE"})
    asked: list[str] = []
    answer_next_dialog(page, asked, accept=False)
    view.get_by_role("button", name="Delete the recording shown").click()
    assert len(asked) == 1 and "e2e-twice-again.csv" in asked[0], asked
    answer_next_dialog(page, asked, accept=True)
    view.get_by_role("button", name="Delete the recording shown").click()
    expect(status).to_have_text("Deleted the recording e2e-twice-again.csv")
    expect(recordings.get_by_role("button", name=re.compile(r"^e2e-twice-again\.csv"))
           ).to_have_count(0)
    names = [r["name"] for r in server.api("GET", "/api/recordings")]
    assert "e2e-twice-again.csv" not in names and "e2e-twice.csv" in names
    assert len(deletes) == 1, deletes  # the declined one sent none
    server.api("DELETE", f"/api/recordings/{server.recording_id('e2e-twice.csv')}")
    assert page_errors == []
