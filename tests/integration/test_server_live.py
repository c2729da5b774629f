"""Live handsets over real pseudo-terminals: an emulated iNEMO board, the server, a viewer."""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from websockets.asyncio.client import connect
from ws_helpers import receive, until

from pdr.formats import read_recording
from pdr.inemo.emulator import Emulator
from pdr.samples import Recording
from pdr.synthetic import walk

Message = dict[str, Any]


@pytest.fixture
def walking(demo_path: Any) -> Iterator[Emulator]:
    """An emulated board playing the demo walk in a loop, on a pty."""
    with Emulator(read_recording(demo_path), loop=True) as emulator:
        yield emulator


def standing() -> Recording:
    """Ten seconds of a device lying still (no steps)."""
    return walk(duration_s=10.0, amplitude=0.0).recording




def steps_of(seen: list[Message], run: int) -> list[Message]:
    return [m for m in seen if m["type"] == "step" and m["run"] == run]


def test_an_emulated_handset_streams_live_steps(live_server: Any, auth: dict[str, str],
                                                walking: Emulator) -> None:
    async def scenario() -> None:
        async with httpx.AsyncClient(base_url=live_server.http, timeout=10) as http, \
                connect(f"{live_server.ws}/ws/live") as ws:
            assert await receive(ws) == {"version": 1, "type": "snapshot", "handsets": []}
            made = await http.post("/api/devices", headers=auth, json={
                "name": "walker", "port": walking.path, "mounting": "flu"})
            assert made.status_code == 201, made.text
            assert made.json()["status"] == "connecting"
            seen: list[Message] = []
            await until(ws, lambda m: len(steps_of(seen, 1)) >= 3, seen)
            online = [m for m in seen if m["type"] == "handset"]
            assert online[-1]["state"]["status"] == "online"
            first = steps_of(seen, 1)
            assert all(s["handset"] == "walker" for s in first)
            assert [s["index"] for s in first] == list(range(len(first)))
            assert all(time.time() - s["received_at"] < 5.0 for s in first)
            assert any(m["type"] == "position" for m in seen)

            # new settings apply from now on, as run 2, from where the walker is
            changed = await http.put("/api/devices/walker/settings", headers=auth,
                                     json={"settings": {"step_length": {"k": 0.55}}})
            assert changed.status_code == 200
            second = await until(ws, lambda m: m["type"] == "step" and m["run"] == 2, seen)
            assert second["index"] == 0
            before = steps_of(seen, 1)

            # settings no stage can use are refused, and the handset goes on with run 2
            for refused in ({"compass": {"hard_iron_uT": [1e9, 0, 0]}},
                            {"mounting": {"preset": "matrix",
                                          "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 0]]}},
                            {"mounting": {"preset": "sideways"}}):
                answer = await http.put("/api/devices/walker/settings", headers=auth,
                                        json={"settings": refused})
                assert answer.status_code == 422, (refused, answer.text)
            later = await until(ws, lambda m: m["type"] == "step" and m["run"] == 2
                                and m["index"] > second["index"] + 1, seen)
            assert later["handset"] == "walker"

            # the history, re-run from the recording with the first settings
            rerun = await http.post("/api/devices/walker/rerun", json={"settings": {}})
            assert rerun.status_code == 200
            again = rerun.json()["steps"]
            for live, batch in zip(before, again, strict=False):
                for name in ("t", "x", "y", "length_m", "heading_deg"):
                    assert live[name] == pytest.approx(batch[name], abs=1e-6), name
            assert len(again) >= len(before) - 1
            late = await http.post("/api/devices/walker/rerun",
                                   json={"fixes": [[1e6, 1.0, 2.0]]})
            assert late.status_code == 422 and late.json()["field"] == "fixes"

            # a new viewer gets the handset in its snapshot
            async with connect(f"{live_server.ws}/ws/live") as late:
                snapshot = await receive(late)
                assert [h["name"] for h in snapshot["handsets"]] == ["walker"]

            # two operators disconnect it at once: one gets the recording, the other a 404
            answers = await asyncio.gather(*(http.delete("/api/devices/walker", headers=auth)
                                             for _ in range(2)))
            gone, late_delete = sorted(answers, key=lambda a: a.status_code)
            assert (gone.status_code, late_delete.status_code) == (200, 404), \
                [a.text for a in answers]
            stored = gone.json()["recording"]
            assert stored["origin"] == "live" and stored["format"] == "inemo-log"
            await until(ws, lambda m: m["type"] == "handset"
                        and m["state"]["status"] == "closed")
            listed = (await http.get("/api/recordings")).json()
            assert stored["id"] in [r["id"] for r in listed]
            assert (await http.get("/api/devices")).json() == []

    asyncio.run(scenario())


def test_alarms_for_a_still_and_then_silent_handset(configure: Any, auth: dict[str, str],
                                                    live_server_for: Any,
                                                    tmp_path: Path) -> None:
    server = live_server_for(configure(no_movement_s=0.5, stale_after_s=0.4,
                                       offline_after_s=1.0))

    async def scenario(emulator: Emulator) -> None:
        async with httpx.AsyncClient(base_url=server.http, timeout=10) as http, \
                connect(f"{server.ws}/ws/live") as ws:
            await receive(ws)
            made = await http.post("/api/devices", headers=auth, json={
                "name": "still", "port": emulator.path})
            assert made.status_code == 201, made.text
            moved = await until(ws, lambda m: m["type"] == "alarm")
            assert (moved["kind"], moved["active"]) == ("no_movement", True)
            assert not moved["acknowledged"]
            # acknowledged by one operator: every viewer is told, and a new one sees it
            path = "/api/devices/still/alarms/no_movement/acknowledge"
            assert (await http.post(path)).status_code == 401
            seen = await http.post(path, headers=auth)
            assert seen.status_code == 200 and seen.json()["acknowledged"] == ["no_movement"]
            told = await until(ws, lambda m: m["type"] == "alarm")
            assert (told["kind"], told["active"], told["acknowledged"]) == \
                ("no_movement", True, True)
            async with connect(f"{server.ws}/ws/live") as late:
                snapshot = await receive(late)
                assert snapshot["handsets"][0]["acknowledged"] == ["no_movement"]
            not_raised = await http.post("/api/devices/still/alarms/silent/acknowledge",
                                         headers=auth)
            assert not_raised.status_code == 409
            unknown = await http.post("/api/devices/nobody/alarms/silent/acknowledge",
                                      headers=auth)
            assert unknown.status_code == 404
            emulator.unplug()
            silent = await until(ws, lambda m: m["type"] == "alarm" and m["kind"] == "silent")
            assert silent["active"]
            state = (await http.get("/api/devices/still")).json()
            assert state["status"] == "offline" and "silent" in state["alarms"]
            assert "the port vanished" in state["problem"] and not state["given_up"]
            emulator.plug()
            back = await until(ws, lambda m: m["type"] == "alarm" and m["kind"] == "silent")
            assert not back["active"]
            again = await until(ws, lambda m: m["type"] == "handset"
                                and m["state"]["status"] == "online")
            assert again["state"]["problem"] is None and not again["state"]["given_up"]
            gone = (await http.delete("/api/devices/still", headers=auth)).json()
            assert gone["handset"]["status"] == "closed" and not gone["handset"]["given_up"]

    # behind a link, as udev's /dev/serial/by-id: unplugged and back, the path stays
    with Emulator(standing(), loop=True, link=tmp_path / "inemo-still") as emulator:
        asyncio.run(scenario(emulator))


def test_device_requests_are_validated(live_server: Any, auth: dict[str, str],
                                       walking: Emulator, demo_id_live: str) -> None:
    async def scenario() -> None:
        async with httpx.AsyncClient(base_url=live_server.http, timeout=10) as http:
            async def connect_with(**body: Any) -> httpx.Response:
                return await http.post("/api/devices", headers=auth, json=body)

            refused = await connect_with(name="x", port="/etc/passwd")
            assert refused.status_code == 422 and "PDR_DEVICE_PORTS" in refused.json()["detail"]
            url = await connect_with(name="x", port="socket://example.com:80")
            assert url.status_code == 422
            missing = await connect_with(name="x", port="/dev/ttyUSB97")
            assert missing.status_code == 422 and "no such port" in missing.json()["detail"]
            both = await connect_with(name="x", port=walking.path, emulate=demo_id_live)
            assert both.status_code == 422
            bad_name = await connect_with(name="../x", port=walking.path)
            assert bad_name.status_code == 422
            emulated = await connect_with(name="demo", emulate=demo_id_live, mounting="flu")
            assert emulated.status_code == 201, emulated.text
            twice = await connect_with(name="demo", port=walking.path)
            assert twice.status_code == 409
            assert (await http.get("/api/devices/nobody")).status_code == 404
            assert (await http.delete("/api/devices/nobody", headers=auth)).status_code == 404
            assert (await http.delete("/api/devices/demo", headers=auth)).status_code == 200
            ports = await http.get("/api/devices/ports")
            assert ports.status_code == 200 and isinstance(ports.json(), list)

    asyncio.run(scenario())


def test_a_server_restart_keeps_the_live_sessions(configure: Any, auth: dict[str, str],
                                                  walking: Emulator) -> None:
    from fastapi.testclient import TestClient

    from pdr.server.app import create_app

    config = configure()
    with TestClient(create_app(config), base_url="http://127.0.0.1") as first:
        made = first.post("/api/devices", headers=auth, json={
            "name": "walker", "port": walking.path, "mounting": "flu"})
        assert made.status_code == 201, made.text
        deadline = time.monotonic() + 10
        while first.get("/api/devices").json()[0]["samples"] < 100:
            assert time.monotonic() < deadline, "no samples from the emulated board"
            time.sleep(0.1)
    # the server stopped with the handset connected; a log a crashed server left behind
    leftover = config.data_dir / "live" / "lost" / "iNemo_crashed.txt"
    leftover.parent.mkdir(parents=True)
    leftover.write_bytes((Path(__file__).parents[2] / "recordings" / "exp1-building-b.txt")
                         .read_bytes())
    with TestClient(create_app(config), base_url="http://127.0.0.1") as second:
        live = sorted(r["name"] for r in second.get("/api/recordings").json()
                      if r["origin"] == "live")
    assert len(live) == 2 and live[0] == "lost-iNemo_crashed.txt", live
    assert live[1].startswith("walker-"), live
    assert not leftover.exists()


def test_a_position_fix_moves_the_handset_and_the_steps_after_it(
        configure: Any, live_server_for: Any, auth: dict[str, str], walking: Emulator) -> None:
    maps = Path(__file__).resolve().parents[2] / "maps"
    server = live_server_for(configure(bundled_maps=maps))

    async def scenario() -> None:
        async with httpx.AsyncClient(base_url=server.http, timeout=10) as http, \
                connect(f"{server.ws}/ws/live") as ws:
            await receive(ws)
            campus = (await http.get("/api/maps")).json()[0]["id"]
            made = await http.post("/api/devices", headers=auth, json={
                "name": "guard", "port": walking.path, "mounting": "flu", "map": campus,
                "start": [10.0, 8.0], "heading_deg": 90.0})
            assert made.status_code == 201, made.text
            seen: list[Message] = []
            await until(ws, lambda m: len(steps_of(seen, 1)) >= 4, seen)

            fixed = await http.post("/api/devices/guard/fix", headers=auth,
                                    json={"checkpoint": "A-lobby"})
            assert fixed.status_code == 200, fixed.text
            assert (fixed.json()["x"], fixed.json()["y"]) == (32.0, 8.0)
            fix = await until(ws, lambda m: m["type"] == "fix", seen)
            assert (fix["handset"], fix["checkpoint"], fix["x"], fix["y"]) == \
                ("guard", "A-lobby", 32.0, 8.0)
            assert fix["moved_m"] > 1.0
            await until(ws, lambda m: m["type"] == "position" and m["x"] == 32.0, seen)
            after = await until(ws, lambda m: m["type"] == "step" and m["t"] > fix["t"], seen)
            assert math.hypot(after["x"] - 32.0, after["y"] - 8.0) < 2.0
            await until(ws, lambda m: m["type"] == "step" and m["index"] > after["index"] + 2,
                        seen)

            # refused: no such checkpoint, half a point, both, no token, no such handset
            for body, status in (({"checkpoint": "nowhere"}, 422), ({"x": 1.0}, 422),
                                 ({"x": 1.0, "y": 2.0, "checkpoint": "A-lobby"}, 422),
                                 ({"x": math.nan, "y": 0.0}, 422)):
                answer = await http.post("/api/devices/guard/fix", headers=auth,
                                         content=json.dumps(body))
                assert answer.status_code == status, (body, answer.text)
            assert (await http.post("/api/devices/guard/fix", json={"x": 1, "y": 1})
                    ).status_code == 401
            assert (await http.post("/api/devices/nobody/fix", headers=auth,
                                    json={"x": 1, "y": 1})).status_code == 404

            # the re-run of the recording takes the fix: the same track as live
            rerun = (await http.post("/api/devices/guard/rerun", json={})).json()
            assert [f["index"] for f in rerun["fixes"]] == [after["index"]]
            batch = {s["index"]: s for s in rerun["steps"]}
            for live in steps_of(seen, 1)[:-1]:
                assert (live["x"], live["y"]) == pytest.approx(
                    (batch[live["index"]]["x"], batch[live["index"]]["y"]), abs=1e-6)
            # the map the handset was connected with cannot go while it is connected
            refused = await http.delete(f"/api/maps/{campus}", headers=auth)
            assert refused.status_code == 409, refused.text
            assert "in use by the connected handset 'guard'" in refused.json()["detail"]
            assert (await http.get(f"/api/maps/{campus}")).status_code == 200
            gone = (await http.delete("/api/devices/guard", headers=auth)).json()
            assert gone["fixes"] == [[fix["t"], 32.0, 8.0]]
            # the kept recording carries the fix: its analysis is the live track again
            stored = gone["recording"]
            assert stored["fixes"] == 1
            kept = (await http.post(f"/api/recordings/{stored['id']}/analysis", json={
                "map": campus, "start": [10.0, 8.0], "heading_deg": 90.0})).json()
            assert [f["index"] for f in kept["fixes"]] == [after["index"]]
            assert (kept["steps"][after["index"]]["x"], kept["steps"][after["index"]]["y"]) \
                == pytest.approx((after["x"], after["y"]), abs=1e-6)
            without = (await http.post(f"/api/recordings/{stored['id']}/analysis", json={
                "map": campus, "start": [10.0, 8.0], "heading_deg": 90.0,
                "fixes": []})).json()
            assert without["fixes"] == []
            # ... and it knows where the track began and on which map: told nothing, its
            # analysis (the Replay's) is the live track, not one from the origin
            assert stored["start"] == [10.0, 8.0] and stored["site_map"] == "ascom-campus"
            assert stored["profile"] is None  # connected without one
            own = (await http.post(f"/api/recordings/{stored['id']}/analysis",
                                   json={"map": campus})).json()
            assert own["start"] == [10.0, 8.0]
            assert [s["x"] for s in own["steps"]] == pytest.approx(
                [s["x"] for s in kept["steps"]], abs=1e-9)
            assert [s["y"] for s in own["steps"]] == pytest.approx(
                [s["y"] for s in kept["steps"]], abs=1e-9)
            # disconnected, the handset no longer holds its map
            assert (await http.delete(f"/api/maps/{campus}", headers=auth)).status_code == 204

    asyncio.run(scenario())


def test_an_emulated_simulated_walk_starts_where_the_walk_started(
        configure: Any, auth: dict[str, str]) -> None:
    """As its analysis does, from the ground truth's start and heading, unless told."""
    from fastapi.testclient import TestClient

    from pdr.server.app import create_app
    from pdr.simulate.truth import load_truth

    walk = Path(__file__).parents[2] / "recordings" / "exp1-building-b.txt"
    truth = walk.with_name("exp1-building-b.truth.json")
    start = load_truth(truth).start
    with TestClient(create_app(configure()), base_url="http://127.0.0.1") as client:
        uploaded = client.post("/api/recordings", headers=auth, files={
            "file": (walk.name, walk.read_bytes(), "text/plain"),
            "truth": (truth.name, truth.read_bytes(), "application/json")})
        assert uploaded.status_code == 201, uploaded.text
        rec_id = uploaded.json()["id"]
        own = client.post("/api/devices", headers=auth, json={
            "name": "own", "emulate": rec_id, "record": False})
        assert own.status_code == 201, own.text
        assert (own.json()["x"], own.json()["y"]) == (start.x, start.y)
        told = client.post("/api/devices", headers=auth, json={
            "name": "told", "emulate": rec_id, "record": False, "start": [1.0, 2.0]})
        assert told.status_code == 201, told.text
        assert (told.json()["x"], told.json()["y"]) == (1.0, 2.0)
        for name in ("own", "told"):
            assert client.delete(f"/api/devices/{name}", headers=auth).status_code == 200


def test_new_settings_for_a_handset_on_a_map_keep_the_maps_north(
        configure: Any, auth: dict[str, str]) -> None:
    """A preset in new settings replaced the whole tree, the map's north and declination
    with it; they hold, as at connect."""
    from fastapi.testclient import TestClient

    from pdr.server.app import create_app

    root = Path(__file__).parents[2]
    walk = root / "recordings" / "exp1-building-b.txt"
    config = configure(bundled_maps=root / "maps")
    with TestClient(create_app(config), base_url="http://127.0.0.1") as client:
        campus = next(m for m in client.get("/api/maps").json() if m["name"] == "ascom-campus")
        uploaded = client.post("/api/recordings", headers=auth, files={
            "file": (walk.name, walk.read_bytes(), "text/plain")})
        made = client.post("/api/devices", headers=auth, json={
            "name": "guard", "emulate": uploaded.json()["id"], "record": False,
            "map": campus["id"]})
        assert made.status_code == 201, made.text
        live = client.app.state.services.live  # type: ignore[attr-defined]
        assert live.facts("guard").settings["tracking"]["north_deg"] == 20.0
        changes = {"preset": "default", "smoothing": {"window_s": 0.3}}
        changed = client.put("/api/devices/guard/settings", headers=auth,
                             json={"settings": changes})
        assert changed.status_code == 200, changed.text
        deadline = time.monotonic() + 10
        while live.facts("guard").run < 2:
            assert time.monotonic() < deadline, "the new settings were not applied"
            time.sleep(0.05)
        settings = live.facts("guard").settings
        assert settings["tracking"]["north_deg"] == 20.0
        assert settings["smoothing"]["window_s"] == 0.3
        for _ in range(3):  # the periodic facts after the change (which leave them out)
            facts = live.facts("guard")
            while live.facts("guard") is facts:
                assert time.monotonic() < deadline + 10, "no facts from the worker"
                time.sleep(0.05)
            assert live.facts("guard").settings == settings
        # a change builds on the settings the server knows the handset has
        changed = client.put("/api/devices/guard/settings", headers=auth,
                             json={"settings": {"step_length": {"k": 0.6}}})
        assert changed.status_code == 200, changed.text
        while live.facts("guard").run < 3:
            assert time.monotonic() < deadline + 20, "the second settings were not applied"
            time.sleep(0.05)
        facts = live.facts("guard")
        while live.facts("guard") is facts:
            time.sleep(0.05)
        settings = live.facts("guard").settings
        assert settings["step_length"]["k"] == 0.6
        assert settings["smoothing"]["window_s"] == 0.3
        assert settings["tracking"]["north_deg"] == 20.0
        assert client.delete("/api/devices/guard", headers=auth).status_code == 200


def test_live_messages_go_out_by_the_frame_writer(live_server: Any,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """On uvicorn the live stream writes waiting messages together (:mod:`pdr.server.frames`),
    each still a frame of its own, in order."""
    from pdr.server import frames
    from pdr.server.hub import Envelope
    from pdr.server.live import TOPIC

    batches: list[int] = []
    made = frames.frame_writer

    class Counting(frames.FrameWriter):
        def write(self, texts: list[str]) -> None:
            batches.append(len(texts))
            super().write(texts)

    def counting(send: Any) -> Any:
        write = made(send)
        assert write is not None, "uvicorn's WebSocket protocol was not found"
        return Counting(write._protocol)

    monkeypatch.setattr(frames, "frame_writer", counting)
    hub = live_server.app.state.services.hub

    async def scenario() -> None:
        async with connect(f"{live_server.ws}/ws/live") as ws:
            assert (await receive(ws))["type"] == "snapshot"
            texts = [json.dumps({"type": "probe", "n": i}) for i in range(200)]
            hub._loop.call_soon_threadsafe(
                hub.publish_many, TOPIC, [Envelope(text) for text in texts])
            got = [await asyncio.wait_for(ws.recv(), 10.0) for _ in texts]
            assert got == texts

    asyncio.run(scenario())
    assert sum(batches) >= 201 and max(batches) > 1


def emulated(client: Any, auth: dict[str, str], rec_id: str, **extra: Any) -> Any:
    """The answer to connecting handset ``guard``: an emulated board playing ``rec_id``,
    not recorded."""
    made = client.post("/api/devices", headers=auth, json={
        "name": "guard", "emulate": rec_id, "record": False, **extra})
    assert made.status_code == 201, made.text
    return made


def test_a_handsets_state_names_the_profile_it_runs_with(
        client: Any, demo_id: str, auth: dict[str, str]) -> None:
    """Connected with a profile, or given one later, the state names it; settings given
    otherwise clear it; a change naming nothing, or no such profile, is refused."""
    man, woman = (client.post("/api/profiles", headers=auth, json={
        "name": name, "settings": {"step_length": {"k": k}}}).json()
        for name, k in (("man", 0.45), ("woman", 0.4)))
    made = emulated(client, auth, demo_id, profile=man["id"])
    assert made.json()["profile"] == man["id"]
    live = client.app.state.services.live  # type: ignore[attr-defined]

    def put(body: dict[str, Any]) -> Any:
        return client.put("/api/devices/guard/settings", headers=auth, json=body)

    changed = put({"profile": woman["id"]})
    assert changed.status_code == 200, changed.text
    assert changed.json()["profile"] == woman["id"]
    assert client.get("/api/devices/guard").json()["profile"] == woman["id"]
    assert live.facts("guard").settings["step_length"]["k"] == \
        woman["settings"]["step_length"]["k"]
    # a tree over the profile: the profile's values, the tree's change
    over = put({"profile": man["id"], "settings": {"steps": {"min_amplitude": 1.5}}})
    assert over.json()["profile"] == man["id"]
    settings = live.facts("guard").settings
    assert settings["step_length"]["k"] == man["settings"]["step_length"]["k"]
    assert settings["steps"]["min_amplitude"] == 1.5
    # settings given by hand: no profile named any more
    by_hand = put({"settings": {"preset": "default"}})
    assert by_hand.status_code == 200 and by_hand.json()["profile"] is None
    for body, field in (({}, None), ({"profile": "0" * 16}, "profile")):
        refused = put(body)
        assert refused.status_code == 422, (body, refused.text)
        if field:
            assert refused.json()["field"] == field
    assert client.get("/api/devices/guard").json()["profile"] is None
    assert client.delete("/api/devices/guard", headers=auth).status_code == 200


def test_the_profile_a_handset_runs_with_is_noted_beside_its_log(
        client: Any, demo_id: str, auth: dict[str, str]) -> None:
    """So that a log kept at the next start, after the server died, knows it too."""
    from pdr.server import fix_log

    man, woman = (client.post("/api/profiles", headers=auth, json={
        "name": name, "settings": {}}).json() for name in ("man", "woman"))
    made = client.post("/api/devices", headers=auth, json={
        "name": "guard", "emulate": demo_id, "profile": man["id"]})
    assert made.status_code == 201, made.text
    log = client.app.state.services.live.facts("guard").log_path  # type: ignore[attr-defined]
    assert log is not None and fix_log.read_session(log)["profile"] == man["id"]
    assert client.put("/api/devices/guard/settings", headers=auth,
                      json={"profile": woman["id"]}).status_code == 200
    session = fix_log.read_session(log)
    assert session["profile"] == woman["id"] and "start" in session  # the rest stays
    deadline = time.monotonic() + 10.0
    while client.get("/api/devices/guard").json()["samples"] < 20:  # a log worth keeping
        assert time.monotonic() < deadline, "the emulated board sent no samples"
        time.sleep(0.05)
    gone = client.delete("/api/devices/guard", headers=auth).json()
    assert gone["recording"]["profile"] == woman["id"], gone


def test_a_fix_sent_again_under_its_id_is_taken_once(
        client: Any, demo_id: str, auth: dict[str, str]) -> None:
    emulated(client, auth, demo_id)
    live = client.app.state.services.live  # type: ignore[attr-defined]
    for body in ({"x": 3.0, "y": 4.0, "id": "page-fix-1"},
                 {"x": 3.0, "y": 4.0, "id": "page-fix-1"},
                 {"x": 5.0, "y": 4.0, "id": "page-fix-2"}):
        answer = client.post("/api/devices/guard/fix", headers=auth, json=body)
        assert answer.status_code == 200, answer.text
    assert [f[1:] for f in live.fixes("guard")] == [(3.0, 4.0), (5.0, 4.0)]
    # the first answer lost (the 504 the page retries after): the retry keeps the fix
    taken = client.post("/api/devices/guard/fix", headers=auth,
                        json={"x": 7.0, "y": 4.0, "id": "page-fix-3"})
    assert taken.status_code == 200
    live._watched["guard"].fixes.pop()  # as if its answer had come too late
    again = client.post("/api/devices/guard/fix", headers=auth,
                        json={"x": 7.0, "y": 4.0, "id": "page-fix-3"})
    assert again.status_code == 200
    assert [f[1:] for f in live.fixes("guard")] == [(3.0, 4.0), (5.0, 4.0), (7.0, 4.0)]
    refused = client.post("/api/devices/guard/fix", headers=auth,
                          json={"x": 1.0, "y": 1.0, "id": "not an id!"})
    assert refused.status_code == 422
    assert client.delete("/api/devices/guard", headers=auth).status_code == 200
