"""REST API through FastAPI's TestClient: recordings, analysis, profiles, auth, limits."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from pdr.cli import main as pdr_main


def upload(client: TestClient, auth: dict[str, str], name: str, content: bytes,
           **data: str) -> Any:
    return client.post("/api/recordings", headers=auth, data=data,
                       files={"file": (name, io.BytesIO(content), "text/plain")})


# --- reading needs nothing, changing needs the token ---------------------------------------


def test_health_and_reading_need_no_token(client: TestClient) -> None:
    assert client.get("/api/health").json()["status"] == "ok"
    assert client.get("/api/recordings").json() == []
    assert client.get("/api/maps").status_code == 200
    assert client.get("/api/profiles").status_code == 200


@pytest.mark.parametrize(("method", "path"), [
    ("post", "/api/recordings"), ("delete", "/api/recordings/0123456789abcdef"),
    ("post", "/api/profiles"), ("put", "/api/profiles/0123456789abcdef"),
    ("delete", "/api/profiles/0123456789abcdef"), ("post", "/api/maps"),
    ("patch", "/api/maps/0123456789abcdef"), ("post", "/api/devices"),
    ("delete", "/api/devices/h1"), ("put", "/api/devices/h1/settings")])
def test_changes_need_the_operator_token(client: TestClient, method: str, path: str) -> None:
    answer = client.request(method, path)
    assert answer.status_code == 401
    assert answer.headers["www-authenticate"] == "Bearer"
    assert "operator token (missing)" in answer.json()["detail"]
    wrong = client.request(method, path, headers={"Authorization": "Bearer nope"})
    assert wrong.status_code == 401
    assert "(wrong)" in wrong.json()["detail"]


def test_a_client_checks_its_operator_token_without_changing_anything(
        client: TestClient, auth: dict[str, str]) -> None:
    assert client.get("/api/operator", headers=auth).status_code == 204
    assert client.get("/api/operator").status_code == 401
    assert client.get("/api/operator", headers={"Authorization": "Bearer nope"}).status_code \
        == 401


# --- recordings ---------------------------------------------------------------------------


def test_upload_list_get_download_delete(client: TestClient, auth: dict[str, str],
                                         demo_path: Path) -> None:
    answer = upload(client, auth, demo_path.name, demo_path.read_bytes())
    assert answer.status_code == 201
    made = answer.json()
    assert made["format"] == "pdr-csv" and made["samples"] == 4500
    assert made["sensors"] == ["accelerometer", "gyroscope", "magnetometer"]
    assert made["declared"]["mounting"] == "flu"
    rec_id = made["id"]
    assert [r["id"] for r in client.get("/api/recordings").json()] == [rec_id]
    assert client.get(f"/api/recordings/{rec_id}").json() == made
    download = client.get(f"/api/recordings/{rec_id}/file")
    assert download.content == demo_path.read_bytes()
    assert demo_path.name in download.headers["content-disposition"]
    assert client.delete(f"/api/recordings/{rec_id}", headers=auth).status_code == 204
    assert client.get(f"/api/recordings/{rec_id}").status_code == 404
    assert client.delete(f"/api/recordings/{rec_id}", headers=auth).status_code == 404


def test_a_file_missing_from_the_data_folder_is_a_clear_404(
        client: TestClient, config: Any, auth: dict[str, str], demo_path: Path) -> None:
    rec_id = upload(client, auth, demo_path.name, demo_path.read_bytes()).json()["id"]
    for stored in (config.data_dir / "recordings" / rec_id).iterdir():
        stored.unlink()  # damaged by hand, or a disk that lost it
    answer = client.get(f"/api/recordings/{rec_id}/file")
    assert answer.status_code == 404 and "missing from the data folder" in answer.json()["detail"]


def test_a_bad_file_says_what_and_where(client: TestClient, auth: dict[str, str]) -> None:
    content = b"t_s,acc_x,acc_y,acc_z\n0.00,0.1,0.2,9.8\n0.02,0.1,oops,9.8\n0.04,0.1,0.2,9.8\n"
    answer = upload(client, auth, "walk.csv", content)
    assert answer.status_code == 422
    problem = answer.json()
    assert problem["line"] == 3
    assert problem["detail"].startswith("walk.csv, line 3")
    assert client.get("/api/recordings").json() == []  # not kept


def test_an_unknown_format_and_an_empty_file(client: TestClient, auth: dict[str, str]) -> None:
    answer = upload(client, auth, "notes.txt", b"hello\nworld\n")
    assert answer.status_code == 422
    assert "cannot tell the format" in answer.json()["detail"]
    empty = upload(client, auth, "empty.csv", b"")
    assert empty.status_code == 422 and empty.json()["field"] == "file"
    with_truth = client.post("/api/recordings", headers=auth, files={
        "file": ("walk.csv", b"t_s,acc_x,acc_y,acc_z\n0,0,0,9.8\n0.02,0,0,9.8\n", "text/csv"),
        "truth": ("walk.truth.json", b"", "application/json")})
    assert with_truth.status_code == 422 and with_truth.json()["field"] == "truth"
    assert with_truth.json()["detail"] == "the uploaded truth is empty"
    forced = upload(client, auth, "x.csv", b"a,b\n", format="no-such-format")
    assert forced.status_code == 422 and "unknown format" in forced.json()["detail"]


def test_names_cannot_reach_outside_the_data_folder(client: TestClient, auth: dict[str, str],
                                                    demo_path: Path, config: Any) -> None:
    answer = upload(client, auth, "../../../etc/evil.csv", demo_path.read_bytes())
    assert answer.status_code == 201
    assert answer.json()["name"] == "evil.csv"
    stored = list((config.data_dir / "recordings").rglob("*.csv"))
    assert [p.name for p in stored] == ["evil.csv"]
    assert client.get("/api/recordings/..%2F..%2Fpdr.sqlite3/file").status_code == 404
    assert client.get("/api/maps/../../pdr.sqlite3").status_code == 404


def test_uploads_are_size_limited(configure: Any, open_client: Any,
                                  auth: dict[str, str]) -> None:
    small = open_client(configure(max_upload_bytes=2048, max_body_bytes=1024))
    answer = upload(small, auth, "big.csv", b"t_s,acc_x,acc_y,acc_z\n" + b"0,0,0,9.8\n" * 9000)
    assert answer.status_code == 413
    body = small.post("/api/profiles", headers=auth, json={"name": "x" * 10,
                                                            "settings": {"a": "b" * 5000}})
    assert body.status_code == 413


# --- analysis -----------------------------------------------------------------------------


def cli_json(path: Path, capsys: pytest.CaptureFixture[str], *args: str) -> Any:
    assert pdr_main(["analyze", str(path), "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_analysis_is_what_pdr_analyze_prints(client: TestClient, demo_id: str, demo_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    answer = client.post(f"/api/recordings/{demo_id}/analysis")
    assert answer.status_code == 200
    assert answer.headers["x-pdr-cache"] == "miss"
    served = answer.json()
    expected = cli_json(demo_path, capsys)
    assert served["recording"].pop("source") == demo_path.name
    expected["recording"].pop("source")
    assert served == expected
    again = client.post(f"/api/recordings/{demo_id}/analysis", json={})
    assert again.headers["x-pdr-cache"] == "hit"
    assert again.json()["steps"] == served["steps"]


def test_analysis_with_settings_start_and_heading(client: TestClient, demo_id: str,
                                                  demo_path: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    body = {"settings": {"preset": "thesis", "steps": {"min_amplitude": 1.5}},
            "start": [3.0, -2.0], "heading_deg": 90.0}
    served = client.post(f"/api/recordings/{demo_id}/analysis", json=body).json()
    settings_file = tmp_path / "s.json"
    settings_file.write_text(json.dumps(body["settings"]))
    expected = cli_json(demo_path, capsys, "--settings", str(settings_file), "--start",
                        "3,-2", "--heading", "90")
    assert served["steps"] == expected["steps"]
    assert served["settings"] == expected["settings"]
    assert served["settings"]["preset"] == "thesis"


def test_invalid_settings_name_the_field_and_range(client: TestClient, demo_id: str) -> None:
    answer = client.post(f"/api/recordings/{demo_id}/analysis",
                         json={"settings": {"steps": {"min_interval_s": 7}}})
    assert answer.status_code == 422
    problem = answer.json()
    assert problem["field"] == "settings.steps.min_interval_s"
    assert problem["range"] == "≥ 0.05 and ≤ 2.0"
    assert "allowed: ≥ 0.05 and ≤ 2.0" in problem["detail"]
    unknown = client.post(f"/api/recordings/{demo_id}/analysis",
                          json={"settings": {"steps": {"min_intervall_s": 0.3}}}).json()
    assert unknown["field"] == "settings.steps.min_intervall_s"
    assert "unknown setting" in unknown["detail"]
    preset = client.post(f"/api/recordings/{demo_id}/analysis",
                         json={"settings": {"preset": "fast"}}).json()
    assert preset["field"] == "settings.preset"
    extra = client.post(f"/api/recordings/{demo_id}/analysis", json={"setings": {}})
    assert extra.status_code == 422 and extra.json()["field"] == "body.setings"


def test_a_fix_outside_the_recording_is_refused_not_dropped_or_moved_to_the_start(
        client: TestClient, demo_id: str) -> None:
    url = f"/api/recordings/{demo_id}/analysis"
    for t in (1e9, -5.0):
        answer = client.post(url, json={"fixes": [[10.0, 1.0, 1.0], [t, 2.0, 3.0]]})
        assert answer.status_code == 422, answer.text
        assert answer.json()["detail"].startswith(f"fix 2 is at t = {t:g} s, outside the "
                                                  "recording, which runs from ")
        assert answer.json()["field"] == "fixes"
    inside = client.post(url, json={"fixes": [[10.0, 1.0, 1.0]]})
    assert inside.status_code == 200 and len(inside.json()["fixes"]) == 1


def test_flags_of_a_request_are_booleans_not_words_or_numbers(client: TestClient,
                                                              demo_id: str) -> None:
    for value in ("yes", 0, 1):
        answer = client.post(f"/api/recordings/{demo_id}/analysis", json={"truth": value})
        assert answer.status_code == 422 and answer.json()["field"] == "body.truth", value


def test_settings_nested_too_deeply_are_a_422(client: TestClient, demo_id: str) -> None:
    nested: dict[str, Any] = {"min_interval_s": 0.3}
    for _ in range(300):
        nested = {"steps": nested}
    answer = client.post(f"/api/recordings/{demo_id}/analysis", json={"settings": nested})
    assert answer.status_code == 422, answer.text
    assert answer.json()["detail"] == "settings: nested too deeply to be a settings tree"


def test_analysis_of_a_missing_recording(client: TestClient) -> None:
    assert client.post("/api/recordings/0123456789abcdef/analysis").status_code == 404
    assert client.post("/api/recordings/not-an-id/analysis").status_code == 404


# --- profiles -----------------------------------------------------------------------------


def test_profiles_crud(client: TestClient, auth: dict[str, str], demo_id: str) -> None:
    made = client.post("/api/profiles", headers=auth, json={
        "name": "Anna", "settings": {"step_length": {"k": 0.5}}})
    assert made.status_code == 201
    profile = made.json()
    assert profile["settings"]["step_length"]["k"] == 0.5
    assert profile["settings"]["smoothing"]["window_s"] == 0.25  # the full tree
    pid = profile["id"]
    assert client.get(f"/api/profiles/{pid}").json() == profile
    twice = client.post("/api/profiles", headers=auth, json={"name": "Anna"})
    assert twice.status_code == 409
    for alike in ("Anna ", "Anna\t", "Anna B "):  # would read as another profile's name
        spaced = client.post("/api/profiles", headers=auth, json={"name": alike})
        assert spaced.status_code == 422 and spaced.json()["field"] == "body.name", alike
    assert client.post("/api/profiles", headers=auth, json={"name": "A"}).status_code == 201
    # names differing only in case read as one in every list: refused, naming the other
    for alike in ("anna", "ANNA"):
        cased = client.post("/api/profiles", headers=auth, json={"name": alike})
        assert cased.status_code == 409 and cased.json()["field"] == "name", cased.text
        assert "'Anna' exists already, which differs from" in cased.json()["detail"]
    other = client.post("/api/profiles", headers=auth, json={"name": "Bob"}).json()["id"]
    assert client.put(f"/api/profiles/{other}", headers=auth,
                      json={"name": "anna"}).status_code == 409
    # a profile may change the case of its own name
    assert client.put(f"/api/profiles/{other}", headers=auth,
                      json={"name": "BOB"}).status_code == 200
    changed = client.put(f"/api/profiles/{pid}", headers=auth, json={
        "name": "Anna B", "settings": {"preset": "thesis"}}).json()
    assert changed["name"] == "Anna B" and changed["settings"]["preset"] == "thesis"
    bad = client.put(f"/api/profiles/{pid}", headers=auth, json={
        "name": "Anna B", "settings": {"kalman": {"r_deg2": -1}}})
    assert bad.status_code == 422 and bad.json()["range"] == "> 0.0 and ≤ 100000.0"
    crossed = client.put(f"/api/profiles/{pid}", headers=auth, json={
        "name": "Anna B", "settings": {"disturbance": {"m2_medium_uT": 20.0}}})
    assert crossed.status_code == 422 and crossed.json()["field"] == "settings.disturbance"
    assert crossed.json()["detail"] == ("settings.disturbance: m2_medium_uT (20) must not "
                                        "exceed m2_high_uT (10)")
    by_profile = client.post(f"/api/recordings/{demo_id}/analysis", json={"profile": pid})
    assert by_profile.json()["settings"]["preset"] == "thesis"
    assert client.delete(f"/api/profiles/{pid}", headers=auth).status_code == 204
    assert client.get(f"/api/profiles/{pid}").status_code == 404
    assert client.post(f"/api/recordings/{demo_id}/analysis",
                       json={"profile": pid}).status_code == 422


def test_presets_and_schemas(client: TestClient) -> None:
    presets = client.get("/api/settings/presets").json()
    assert set(presets) == {"default", "thesis"}
    assert "properties" in client.get("/api/settings/schema").json()
    schema = client.get("/api/messages/schema").json()
    assert schema["version"] == 1
    assert "StepMessage" in schema["$defs"] and "SeekControl" in schema["$defs"]


# --- the rest of the surface --------------------------------------------------------------


def test_dashboard_not_built_page(client: TestClient) -> None:
    page = client.get("/")
    assert page.status_code == 200 and "not built" in page.text


def test_dashboard_served_when_built(tmp_path: Path, configure: Any, open_client: Any) -> None:
    dist = tmp_path / "dist"
    dist.mkdir()
    (dist / "index.html").write_text("<p>dashboard</p>")
    built = open_client(configure(frontend_dist=dist))
    assert built.get("/").text == "<p>dashboard</p>"
    assert built.get("/replay/abc").text == "<p>dashboard</p>"  # client-side route
    assert built.get("/api/health").status_code == 200


def test_cors_is_limited_to_the_configured_origins(configure: Any, open_client: Any) -> None:
    cors = open_client(configure(cors_origins="http://dash.example"))
    ok = cors.get("/api/health", headers={"Origin": "http://dash.example"})
    assert ok.headers["access-control-allow-origin"] == "http://dash.example"
    other = cors.get("/api/health", headers={"Origin": "http://evil.example"})
    assert "access-control-allow-origin" not in other.headers


def test_a_loopback_server_answers_only_to_loopback_names(client: Any) -> None:
    """A page on evil.example that renames itself to 127.0.0.1 (DNS rebinding) still sends
    Host: evil.example, and gets nothing."""
    assert client.get("/api/health", headers={"Host": "localhost:8000"}).status_code == 200
    assert client.get("/api/health", headers={"Host": "[::1]:8000"}).status_code == 200
    refused = client.get("/api/recordings", headers={"Host": "evil.example:8000"})
    assert refused.status_code == 400 and refused.text == "Invalid host header"


def test_allowed_hosts_open_the_server_to_the_names_set(configure: Any,
                                                         open_client: Any) -> None:
    proxied = open_client(configure(allowed_hosts="pdr.example.org,*.site.example"))
    assert proxied.get("/api/health", headers={"Host": "pdr.example.org"}).status_code == 200
    assert proxied.get("/api/health", headers={"Host": "a.site.example"}).status_code == 200
    assert proxied.get("/api/health", headers={"Host": "localhost"}).status_code == 400
    anywhere = open_client(configure(host="0.0.0.0"))
    assert anywhere.get("/api/health", headers={"Host": "10.1.2.3:8000"}).status_code == 200


def test_the_compose_server_published_on_loopback_answers_only_to_loopback_names(
        configure: Any) -> None:
    """docker-compose listens on 0.0.0.0 in the container (so any name was answered) but
    publishes the port on the host's 127.0.0.1 only: a page renaming itself to 127.0.0.1
    reached it as it would a loopback server."""
    import re

    text = (Path(__file__).resolve().parents[2] / "docker-compose.yml").read_text()
    assert re.search(r'^\s*- "127\.0\.0\.1:8000:8000"', text, re.M), "published elsewhere"
    env = dict(re.findall(r"^\s+(PDR_[A-Z_]+): *(.*)$", text, re.M))
    default = re.sub(r"\$\{\w+:-([^}]*)\}", r"\1", env.get("PDR_ALLOWED_HOSTS", "")).strip('"')
    config = configure(host=env["PDR_HOST"], allowed_hosts=default)
    assert "*" not in config.trusted_hosts()
    assert {"localhost", "127.0.0.1"} <= set(config.trusted_hosts())  # the healthcheck's


@pytest.mark.parametrize(("raw", "hosts"), [
    ("[::1],pdr.example.org", ("[::1]", "pdr.example.org")),
    ("[::1]", ("[::1]",)),
    ('["[::1]", "a.example"]', ("[::1]", "a.example")),
])
def test_allowed_hosts_may_begin_with_an_ipv6_literal(configure: Any, raw: str,
                                                      hosts: tuple[str, ...]) -> None:
    # a list starting with '[' was read as JSON: '[::1],pdr.example.org' stopped the server
    assert configure(allowed_hosts=raw).allowed_hosts == hosts


@pytest.mark.parametrize("pattern", ["a*.example", "*example", "*.", ""])
def test_an_allowed_host_pattern_that_cannot_match_is_refused(configure: Any,
                                                              pattern: str) -> None:
    with pytest.raises(ValueError, match="not a host name"):
        configure(allowed_hosts=(pattern,))


def test_bundled_data_is_loaded_once(configure: Any, open_client: Any, demo_path: Path,
                                     auth: dict[str, str], tmp_path: Path) -> None:
    bundled = tmp_path / "bundled"
    (bundled / "profiles").mkdir(parents=True)
    (bundled / "README.md").write_text("# not a recording\n")
    shutil.copy(demo_path, bundled / "walk.csv")
    (bundled / "calibration").mkdir()
    shutil.copy(demo_path, bundled / "calibration" / "a-straight-walk.csv")
    (bundled / "profiles" / "anna.json").write_text('{"step_length": {"k": 0.5}}')
    maps = demo_path.parents[1] / "maps"
    config = configure(bundled_recordings=bundled, bundled_maps=maps)
    first = open_client(config)
    listed = first.get("/api/recordings").json()
    # the folder's own files first, then its subfolders'
    assert [(r["name"], r["origin"]) for r in listed] == [("walk.csv", "bundled"),
                                                          ("a-straight-walk.csv", "bundled")]
    profiles = first.get("/api/profiles").json()
    assert [(p["name"], p["settings"]["step_length"]["k"]) for p in profiles] == [("anna", 0.5)]
    assert len(first.get("/api/maps").json()) == len(list(maps.glob("*.json")))
    for row in listed:
        assert first.delete(f"/api/recordings/{row['id']}", headers=auth).status_code == 204
    second = open_client(config)
    assert second.get("/api/recordings").json() == []  # deleted stays deleted


def test_a_bundled_recording_with_another_kind_of_truth_is_loaded_without_it(
        configure: Any, open_client: Any, demo_path: Path, tmp_path: Path) -> None:
    """The compass-calibration turn's truth is not a walk's: the turn is still bundled."""
    turn = demo_path.parent / "compass-calibration.txt"
    if not turn.is_file():
        pytest.skip("the compass-calibration recording is not bundled")
    bundled = tmp_path / "bundled"
    bundled.mkdir()
    shutil.copy(turn, bundled / turn.name)
    shutil.copy(turn.with_name("compass-calibration.truth.json"), bundled)
    served = open_client(configure(bundled_recordings=bundled))
    assert [r["name"] for r in served.get("/api/recordings").json()] == [turn.name]


def test_a_simulated_walk_with_its_truth_and_a_map(client: TestClient, auth: dict[str, str],
                                                   demo_path: Path, configure: Any,
                                                   open_client: Any,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """A bundled demo walk: its ground truth and the campus map apply as with the CLI."""
    walk_path = demo_path.parent / "exp1-building-b.txt"
    campus = demo_path.parents[1] / "maps" / "ascom-campus.json"
    if not walk_path.is_file() or not campus.is_file():
        pytest.skip("the simulated demo walks or the campus map are not bundled")
    served = open_client(configure(bundled_maps=campus.parent))
    truth = walk_path.with_name("exp1-building-b.truth.json")
    answer = served.post("/api/recordings", headers=auth, files={
        "file": (walk_path.name, walk_path.read_bytes(), "text/plain"),
        "truth": (truth.name, truth.read_bytes(), "application/json")})
    assert answer.status_code == 201, answer.text
    assert answer.json()["truth"] is True
    assert answer.json()["walker"] == "man-waist"  # the bundled profile that fits it
    rec_id = answer.json()["id"]
    map_id = served.get("/api/maps").json()[0]["id"]
    for body, args in (({}, ()), ({"map": map_id}, ("--map", str(campus)))):
        result = served.post(f"/api/recordings/{rec_id}/analysis", json=body).json()
        expected = cli_json(walk_path, capsys, *args)
        result["recording"].pop("source")
        expected["recording"].pop("source")
        assert result == expected
        assert "truth" in result
    plain = served.post(f"/api/recordings/{rec_id}/analysis", json={"truth": False}).json()
    assert "truth" not in plain and plain["start"] == [0.0, 0.0]
    bad = served.post("/api/recordings", headers=auth, files={
        "file": (walk_path.name, walk_path.read_bytes(), "text/plain"),
        "truth": ("t.json", b'{"format": "nope"}', "application/json")})
    assert bad.status_code == 422 and bad.json()["field"] == "truth"
    # a recording named like a ground truth keeps its own content beside its truth
    for name in ("walk.truth.json", "upload.truth.json", "truth"):
        odd = served.post("/api/recordings", headers=auth, files={
            "file": (name, walk_path.read_bytes(), "text/plain"),
            "truth": (truth.name, truth.read_bytes(), "application/json")})
        assert odd.status_code == 201 and odd.json()["truth"] is True, odd.text
        kept = served.get(f"/api/recordings/{odd.json()['id']}/file")
        assert kept.content == walk_path.read_bytes(), name


def test_a_profile_changed_while_its_analysis_waits_does_not_poison_the_cache(
        client: TestClient, auth: dict[str, str], demo_id: str,
        monkeypatch: pytest.MonkeyPatch) -> None:
    import pdr.server.analysis as analysis

    def put_k(k: float) -> None:
        client.put(f"/api/profiles/{profile}", headers=auth,
                   json={"name": "p", "settings": {"step_length": {"k": k}}})

    profile = client.post("/api/profiles", headers=auth, json={
        "name": "p", "settings": {"step_length": {"k": 0.42}}}).json()["id"]
    real = analysis.load_inputs

    def edited_meanwhile(*args: Any) -> Any:
        put_k(0.8)  # an operator saves the profile while the request waits for a slot
        return real(*args)

    monkeypatch.setattr(analysis, "load_inputs", edited_meanwhile)
    first = client.post(f"/api/recordings/{demo_id}/analysis", json={"profile": profile})
    assert first.json()["settings"]["step_length"]["k"] == 0.8
    monkeypatch.setattr(analysis, "load_inputs", real)
    put_k(0.42)  # and sets it back: the k = 0.8 result is not its answer
    second = client.post(f"/api/recordings/{demo_id}/analysis", json={"profile": profile})
    assert second.json()["settings"]["step_length"]["k"] == 0.42
    assert second.headers["X-PDR-Cache"] == "miss"
    again = client.post(f"/api/recordings/{demo_id}/analysis", json={"profile": profile})
    assert again.headers["X-PDR-Cache"] == "hit"


def test_a_cache_that_cannot_be_written_still_answers(
        client: TestClient, demo_id: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import sqlite3

    from pdr.server.store import Store

    def disk_full(*_: Any) -> None:
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(Store, "cache_analysis", disk_full)
    answer = client.post(f"/api/recordings/{demo_id}/analysis", json={})
    assert answer.status_code == 200 and answer.json()["summary"]["steps"] > 50


def test_the_cache_keeps_to_its_size_and_gives_the_space_back(tmp_path: Path,
                                                              demo_path: Path) -> None:
    from pdr.server.catalog import Catalog
    from pdr.server.store import Store

    store = Store(tmp_path / "data", cache_bytes=3000)
    row = Catalog(store).import_file(demo_path, name="walk.csv", move=False)
    for i in range(5):
        store.cache_analysis(row.id, f"k{i}", "x" * 1000)
    kept = [k for k in (f"k{i}" for i in range(5)) if store.cached_analysis(row.id, k)]
    assert kept == ["k2", "k3", "k4"]  # the newest that fit in 3000 bytes
    store.cache_analysis(row.id, "huge", "x" * 5000)  # larger than the budget: not kept
    assert store.cached_analysis(row.id, "huge") is None and store.cached_analysis(row.id, "k4")
    store.cache_bytes = 2_000_000  # room for all: the delete below frees them at once
    for i in range(100):
        store.cache_analysis(row.id, f"big{i}", "y" * 15_000)

    def pages(kind: str) -> int:
        return int(store._db.execute(f"PRAGMA {kind}").fetchone()[0])

    assert pages("page_count") > 300  # 1.5 MB in 4 kB pages (in the write-ahead log)
    store.delete_recording(row.id)
    assert pages("freelist_count") == 0, "the deleted rows' pages went back to the disk"
    assert pages("page_count") < 20


def test_analyses_waiting_for_a_slot_do_not_hold_up_the_other_routes(
        live_server: Any, demo_id_live: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import asyncio
    import time

    import httpx

    import pdr.server.analysis as analysis

    real = analysis.analysis_json

    def slow(recording: Any, inputs: Any) -> Any:
        time.sleep(1.0)
        return real(recording, inputs)

    monkeypatch.setattr(analysis, "analysis_json", slow)

    async def scenario() -> None:
        async with httpx.AsyncClient(base_url=live_server.http, timeout=60) as http:
            burst = [asyncio.create_task(http.post(
                f"/api/recordings/{demo_id_live}/analysis",
                json={"settings": {"step_length": {"k": 0.40 + i / 1000}}}))
                for i in range(48)]  # more than the server's thread pool (40)
            await asyncio.sleep(0.5)
            started = time.monotonic()
            health = await http.get("/api/health")
            waited = time.monotonic() - started
            assert health.status_code == 200 and waited < 0.5, waited
            for task in burst:
                task.cancel()
            await asyncio.gather(*burst, return_exceptions=True)

    asyncio.run(scenario())


def test_recordings_stored_by_an_older_version_get_their_site_map_and_walker(
        tmp_path: Path) -> None:
    from pdr.server.catalog import Catalog
    from pdr.server.store import Store

    root = Path(__file__).resolve().parents[2] / "recordings"
    catalog = Catalog(Store(tmp_path / "data"))
    row = catalog.import_file(root / "exp1-building-b.txt", name="exp1.txt", move=False,
                              truth=root / "exp1-building-b.truth.json")
    assert row.info["site_map"] == "ascom-campus" and row.info["walker"] == "man-waist"
    plain = catalog.import_file(root / "demo-synthetic-walk.csv", name="plain.csv", move=False)
    assert plain.info["site_map"] is None and plain.info["walker"] is None
    for older in (("site_map", "walker"), ("walker",)):  # as older versions kept it
        old = {k: v for k, v in row.info.items() if k not in older}
        with catalog.store._tx() as db:
            db.execute("UPDATE recordings SET info = ? WHERE id = ?", (json.dumps(old), row.id))
        assert catalog.backfill_truth_facts() == 1
        info = catalog.store.recording(row.id).info  # type: ignore[union-attr]
        assert info["site_map"] == "ascom-campus" and info["walker"] == "man-waist"
        assert catalog.backfill_truth_facts() == 0


def test_an_upload_names_the_folder_it_came_from_for_the_placement(
        client: TestClient, auth: dict[str, str]) -> None:
    walk = Path(__file__).resolve().parents[2].parent / "shared" / "datasets" / \
        "oxford-step-counter" / "data" / "Pixel_Jamie_Hard_FrontPocket_1" / "accelerometer.csv"
    if not walk.is_file():
        pytest.skip("the shared data sets are not beside the repository")
    content = walk.read_bytes()
    named = client.post("/api/recordings", headers=auth, data={"folder": walk.parent.name},
                        files={"file": ("accelerometer.csv", content, "text/csv")})
    assert named.status_code == 201, named.text
    assert any("Placement 'front-pocket' from the folder name 'Pixel_Jamie_Hard_FrontPocket_1'"
               in note for note in named.json()["notes"]), named.json()["notes"]
    # read again (as after a restart), it is still the walk it was uploaded as
    stored = named.json()["id"]
    client.app.state.services.catalog._loaded.clear()  # type: ignore[attr-defined]
    again = client.post(f"/api/recordings/{stored}/analysis", json={}).json()
    assert any("'front-pocket'" in note for note in again["summary"]["notes"])
    unnamed = client.post("/api/recordings", headers=auth,
                          files={"file": ("accelerometer.csv", content, "text/csv")})
    assert any("Placement unknown: the folder name 'upload' names none" in note
               for note in unnamed.json()["notes"]), unnamed.json()["notes"]


def test_a_recording_that_cannot_be_stored_is_left_where_it_was(
        tmp_path: Path, demo_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import sqlite3

    from pdr.server import live_logs
    from pdr.server.catalog import Catalog
    from pdr.server.handset import HandsetFacts
    from pdr.server.store import Store

    store = Store(tmp_path / "data")
    log = tmp_path / "data" / "live" / "h3" / "iNemo_01012026_000000.tsv"
    log.parent.mkdir(parents=True)
    shutil.copyfile(Path(__file__).resolve().parents[2] / "recordings" / "exp1-building-b.txt",
                    log)

    def disk_full(*_: Any) -> Any:
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(Store, "_tx", disk_full)
    facts = HandsetFacts(name="h3", port="/dev/pts/9", connected_at=0.0, log_path=str(log))
    row, why = live_logs.keep(Catalog(store), facts, [(12.0, 30.0, 8.0)])
    assert row is None and "stored at the next start" in (why or "")  # not stored now ...
    assert log.is_file() and not any((tmp_path / "data" / "recordings").iterdir())
    monkeypatch.undo()
    assert live_logs.recover(Catalog(store), tmp_path / "data" / "live") == \
        ["h3-iNemo_01012026_000000.tsv"]  # ... but at the next start, with the fixes
    assert store.recordings()[0].info["fixes"] == [[12.0, 30.0, 8.0]]


def test_a_log_recovered_after_a_crash_keeps_its_mounting_and_fixes(tmp_path: Path) -> None:
    from pdr.server import fix_log, live_logs
    from pdr.server.catalog import Catalog
    from pdr.server.store import Store

    log = tmp_path / "data" / "live" / "h2" / "iNemo_01012026_000000.tsv"
    log.parent.mkdir(parents=True)
    shutil.copyfile(Path(__file__).resolve().parents[2] / "recordings" / "exp1-building-b.txt",
                    log)
    # as the handset wrote them before the server died
    fix_log.write_session(log, "flu", start=(30.0, 8.0), heading_deg=90.0, map_id="gone")
    fix_log.note_profile(log, "0123456789abcdef")
    fix_log.append(log, (12.0, 30.0, 8.0))
    catalog = Catalog(Store(tmp_path / "data"))
    assert live_logs.recover(catalog, tmp_path / "data" / "live") == [
        "h2-iNemo_01012026_000000.tsv"]
    (row,) = catalog.store.recordings()
    assert row.info["mounting"] == "flu" and row.info["fixes"] == [[12.0, 30.0, 8.0]]
    assert row.info["session"] == {"start": [30.0, 8.0], "heading_deg": 90.0,
                                   "map_id": "gone", "profile": "0123456789abcdef"}
    assert row.info.get("site_map") is None  # no map of that id any more
    assert catalog.load(row.id)[1].meta["mounting"] == "flu"
    assert list(log.parent.iterdir()) == []  # nothing is left beside the log


def test_a_kept_live_log_names_the_profile_it_ran_with(tmp_path: Path) -> None:
    from pdr.server import live_logs
    from pdr.server.catalog import Catalog
    from pdr.server.handset import HandsetFacts
    from pdr.server.routes.recordings import RecordingOut
    from pdr.server.store import Store

    log = tmp_path / "data" / "live" / "h4" / "iNemo_01012026_000000.tsv"
    log.parent.mkdir(parents=True)
    shutil.copyfile(Path(__file__).resolve().parents[2] / "recordings" / "exp1-building-b.txt",
                    log)
    facts = HandsetFacts(name="h4", port="/dev/pts/9", connected_at=0.0, log_path=str(log),
                         start=(45.5, 34.0), heading0_deg=None)
    row, why = live_logs.keep(Catalog(Store(tmp_path / "data")), facts, [],
                              profile="0123456789abcdef")
    assert row is not None, why
    out = RecordingOut.of(row)
    assert out.profile == "0123456789abcdef" and out.start == [45.5, 34.0]
    assert out.site_map is None and out.fixes == 0


def test_a_fix_line_a_full_disk_cut_short_costs_only_itself(tmp_path: Path) -> None:
    from pdr.server import fix_log

    log = tmp_path / "iNemo_01012026_000000.tsv"
    fix_log.path_for(log).write_text("[12.5, 3")  # the disk filled up in the middle
    fix_log.append(log, (20.0, 40.0, 9.0))
    assert fix_log.read(log) == [(20.0, 40.0, 9.0)]


def zipped_phone_folder(archive: Path) -> Path:
    """A zip at ``archive`` of the Android sensor folder fixture, as a folder."""
    import zipfile

    folder = Path(__file__).resolve().parents[1] / "data" / "formats" / "tyrex" / \
        "Test_Nexus5_Dist_BackPocket"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as out:
        for file in folder.iterdir():
            out.write(file, f"{folder.name}/{file.name}")
    return archive


def test_a_zipped_recording_folder_can_be_uploaded(client: TestClient, auth: dict[str, str],
                                                   tmp_path: Path) -> None:
    # a phone logger's folder (here Android sensor text files) cannot be uploaded as a
    # folder from a browser: zipped, it is one file
    archive = zipped_phone_folder(tmp_path / "walk.zip")
    made = client.post("/api/recordings", headers=auth,
                       files={"file": ("walk.zip", archive.read_bytes(), "application/zip")})
    assert made.status_code == 201, made.text
    row = made.json()
    assert row["format"] == "tyrex-dir" and row["name"] == "walk.zip"
    assert "Unpacked from the zip archive walk.zip." in row["notes"]
    download = client.get(f"/api/recordings/{row['id']}/file")
    assert download.content == archive.read_bytes()
    client.app.state.services.catalog._loaded.clear()  # type: ignore[attr-defined]
    analysed = client.post(f"/api/recordings/{row['id']}/analysis", json={})
    assert analysed.status_code == 200, analysed.text
    assert analysed.json()["recording"]["format"] == "tyrex-dir"


@pytest.mark.parametrize(("fixture", "fmt"), [
    ("phyphox/Walk_FrontPocket_2024-05-01", "phyphox"),
    ("sensorlogger/Corridor_BackPocket-2024-05-01_10-00-00", "sensor-logger")])
def test_a_phone_app_export_can_be_uploaded(client: TestClient, auth: dict[str, str],
                                            tmp_path: Path, fixture: str, fmt: str) -> None:
    """phyphox and Sensor Logger share their exports as zips of the sensor files at the
    archive's root (phyphox's device facts in meta/)."""
    import zipfile

    folder = Path(__file__).resolve().parents[1] / "data" / "formats" / fixture
    archive = tmp_path / "export.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as out:
        for file in sorted(folder.rglob("*")):
            if file.is_file():
                out.write(file, file.relative_to(folder).as_posix())
    made = client.post("/api/recordings", headers=auth,
                       files={"file": ("export.zip", archive.read_bytes(), "application/zip")})
    assert made.status_code == 201, made.text
    assert made.json()["format"] == fmt
    analysed = client.post(f"/api/recordings/{made.json()['id']}/analysis", json={})
    assert analysed.status_code == 200, analysed.text
    assert analysed.json()["recording"]["samples"] == 6


def test_an_uploaded_archive_is_unpacked_once(client: TestClient, auth: dict[str, str],
                                              tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    # unpacking is the costly part of reading an archive: reading it detects its format
    from contextlib import contextmanager

    from pdr.formats import archive as archives

    unpacks: list[Path] = []
    unpacked = archives.unpacked

    @contextmanager
    def counted(path: Path) -> Any:
        unpacks.append(path)
        with unpacked(path) as inside:
            yield inside

    monkeypatch.setattr(archives, "unpacked", counted)
    archive = zipped_phone_folder(tmp_path / "walk.zip")
    made = client.post("/api/recordings", headers=auth,
                       files={"file": ("walk.zip", archive.read_bytes(), "application/zip")})
    assert made.status_code == 201, made.text
    assert made.json()["format"] == "tyrex-dir" and len(unpacks) == 1


def test_the_ports_offered_are_those_the_server_may_open_stable_names_first(
        client: TestClient, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import os
    from types import SimpleNamespace

    from serial.tools import list_ports

    controller, device = os.openpty()
    link = tmp_path / "inemo"
    target = os.ttyname(device)
    link.symlink_to(target)
    seen = [SimpleNamespace(device=str(link), description=None, hwid=""),
            SimpleNamespace(device="/dev/ttyS0", description="n/a", hwid="n/a"),
            SimpleNamespace(device="/dev/ttyXYZ9", description="a modem", hwid="PNP"),
            SimpleNamespace(device="/dev/serial/by-id/usb-STMicro_iNEMO-if00",
                            description="iNEMO", hwid="USB VID:PID=0483:5740")]
    asked: list[bool] = []

    def comports(include_links: bool = False) -> list[SimpleNamespace]:
        asked.append(include_links)
        return seen

    monkeypatch.setattr(list_ports, "comports", comports)
    try:
        ports = client.get("/api/devices/ports").json()
    finally:
        os.close(controller)
        os.close(device)
    assert asked == [True]
    assert [p["device"] for p in ports] == ["/dev/serial/by-id/usb-STMicro_iNEMO-if00",
                                             str(link), "/dev/ttyS0"]
    assert [p["description"] for p in ports] == ["iNEMO", f"link to {target}", ""]


def test_the_formats_an_upload_may_name_are_listed_with_what_they_expect(
        client: TestClient) -> None:
    from pdr.formats import FORMAT_NAMES

    listed = client.get("/api/recordings/formats").json()
    assert [f["name"] for f in listed] == list(FORMAT_NAMES)
    assert all(f["summary"] for f in listed)
    assert client.get("/api/recordings/0123456789abcdef").status_code == 404  # ids still


def test_weinbergs_k_is_fitted_on_a_stored_walk_as_pdr_calibrate_fits_it(
        client: TestClient, demo_id: str, demo_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    from pdr.cli import main

    url = f"/api/recordings/{demo_id}/step-length-fit"
    answer = client.post(url, json={"distance_m": 120.0, "settings": {"preset": "thesis"}})
    assert answer.status_code == 200, answer.text
    fitted = answer.json()
    assert main(["calibrate", str(demo_path), "--distance", "120", "--preset", "thesis"]) == 0
    assert fitted["report"] == capsys.readouterr().out.strip()
    assert fitted["k"] == pytest.approx(fitted["previous_k"] * 120.0 / fitted["estimated_m"])
    from pdr.settings import preset

    assert fitted["previous_k"] == preset("thesis").step_length.k and fitted["steps"] > 0
    for bad in (0.0, -5.0, "far"):
        refused = client.post(url, json={"distance_m": bad})
        assert refused.status_code == 422 and refused.json()["field"] == "body.distance_m"
    impossible = client.post(url, json={"distance_m": 90000.0})
    assert impossible.status_code == 422 and "cannot have walked" in impossible.json()["detail"]
    assert client.post("/api/recordings/0123456789abcdef/step-length-fit",
                       json={"distance_m": 40.0}).status_code == 404



def uploaded(client: TestClient, auth: dict[str, str], name: str, content: bytes) -> str:
    answer = upload(client, auth, name, content)
    assert answer.status_code == 201, answer.text
    rec_id: str = answer.json()["id"]
    return rec_id


def test_the_compass_is_fitted_on_a_stored_turn_as_pdr_calibrate_fits_it(
        client: TestClient, auth: dict[str, str], demo_path: Path) -> None:
    from pdr.calibration import fit_compass
    from pdr.errors import PipelineError
    from pdr.formats import read_recording
    from pdr.pipeline import compass

    turn_path = Path(__file__).parents[2] / "recordings" / "compass-calibration.txt"
    turn = uploaded(client, auth, turn_path.name, turn_path.read_bytes())
    recording = read_recording(turn_path)
    assert recording.mag is not None
    for method in ("ellipsoid", "ellipse", "caruso"):
        answer = client.post(f"/api/recordings/{turn}/compass-fit", json={"method": method})
        assert answer.status_code == 200, answer.text
        fit = answer.json()
        expected = fit_compass(recording, method)
        assert fit["method"] == method and fit["refused"] is None and fit["warnings"] == []
        assert fit["hard_iron_uT"] == pytest.approx(expected.hard_iron_uT)
        assert np.array(fit["soft_iron"]) == pytest.approx(np.array(expected.soft_iron))
        assert fit["field_uT"] == pytest.approx(expected.field_uT)
        # the samples for the plot: evenly spaced, at most PLOT_SAMPLES, calibrated by the fit
        assert fit["samples"] == len(recording.mag)
        shown = np.array(fit["raw_uT"])
        assert 0 < len(shown) <= 4000 and shown[0] == pytest.approx(recording.mag[0], abs=1e-3)
        assert np.array(fit["calibrated_uT"]) == pytest.approx(expected.apply(shown), abs=2e-3)
    # ellipsoid by default; the route offers the fits there are
    assert client.post(f"/api/recordings/{turn}/compass-fit").json()["method"] == "ellipsoid"
    from typing import get_args

    from pdr.server.routes.analysis import CompassFitBody

    assert set(get_args(CompassFitBody.model_fields["method"].annotation)) == set(compass.FITS)
    # a walk is no calibration: the fit is refused with the reason, the samples still shown
    walk_id = uploaded(client, auth, demo_path.name, demo_path.read_bytes())
    walk = client.post(f"/api/recordings/{walk_id}/compass-fit",
                       json={"method": "ellipsoid"}).json()
    with pytest.raises(PipelineError) as raised:
        compass.fit_ellipsoid(read_recording(demo_path).mag)  # type: ignore[arg-type]
    assert walk["refused"] == str(raised.value) and walk["raw_uT"]
    assert walk["calibrated_uT"] is None and walk["hard_iron_uT"] is None
    # no magnetometer, a method that is none, a recording that is not there
    text = demo_path.read_text(encoding="utf-8").splitlines()
    header = next(line for line in text if not line.startswith("#")).split(",")
    keep = [i for i, name in enumerate(header) if not name.startswith("mag")]
    rows = [",".join(line.split(",")[i] for i in keep) if not line.startswith("#") else line
            for line in text]
    acc_only = uploaded(client, auth, "no-field.csv", ("\n".join(rows) + "\n").encode())
    refused = client.post(f"/api/recordings/{acc_only}/compass-fit")
    assert refused.status_code == 422 and "has no magnetometer" in refused.json()["detail"]
    wrong = client.post(f"/api/recordings/{turn}/compass-fit", json={"method": "sphere"})
    assert wrong.status_code == 422 and wrong.json()["field"] == "body.method"
    assert client.post("/api/recordings/0123456789abcdef/compass-fit").status_code == 404


@pytest.mark.parametrize(("body", "field"), [
    ({"heading_deg": "90"}, "body.heading_deg"), ({"heading_deg": True}, "body.heading_deg"),
    ({"start": ["1", 2]}, "body.start.0"), ({"fixes": [[1.0, 2.0, "3"]]}, "body.fixes.0.2"),
])
def test_analysis_numbers_written_as_strings_or_booleans_are_refused(
        client: TestClient, demo_id: str, body: dict[str, Any], field: str) -> None:
    answer = client.post(f"/api/recordings/{demo_id}/analysis", json=body)
    assert answer.status_code == 422 and answer.json()["field"] == field, answer.text
    # the same as numbers is fine (JSON arrays for the pairs and triples)
    fine = {k: [[1.0, 2.0, 3.0]] if k == "fixes" else [1, 2] if k == "start" else 90
            for k in body}
    assert client.post(f"/api/recordings/{demo_id}/analysis", json=fine).status_code == 200


def test_profiles_an_older_server_let_differ_in_case_can_still_be_saved(tmp_path: Path) -> None:
    from pdr.server.store import Store, StoreConflict

    store = Store(tmp_path / "data")
    anna = store.add_profile("Anna", {})
    with store._tx() as db:  # as an older server, which checked exact names only, let it
        db.execute("INSERT INTO profiles VALUES ('0123456789abcdef', 'anna', '{}', 0, 0)")
    assert store.update_profile(anna.id, "Anna", {"step_length": {"k": 0.5}}) is not None
    assert store.update_profile("0123456789abcdef", "anna", {}) is not None
    with pytest.raises(StoreConflict, match="differs from 'ANNA' only in case"):
        store.update_profile(anna.id, "ANNA", {})  # a new name must be free of both
