"""Replays over a real uvicorn server and a real WebSocket client, checked against analysis."""

from __future__ import annotations

import asyncio
import json
import socket
import time
from pathlib import Path
from typing import Any

import httpx
import pytest
from websockets.asyncio.client import connect
from ws_helpers import receive, until

from pdr.formats import write_pdr_csv
from pdr.synthetic import walk

Message = dict[str, Any]
STEP_FIELDS = ("index", "t", "t_start", "x", "y", "length_m", "heading_deg", "compass_deg",
               "gyro_deg", "a_max", "a_min", "closed_by", "disturbance_level", "disturbed",
               "rate_flag", "kalman_gain", "m2_uT", "rate_difference_dps")


async def upload(server: Any, auth: dict[str, str], path: Path) -> str:
    async with httpx.AsyncClient(base_url=server.http, timeout=30) as http:
        with path.open("rb") as handle:
            answer = await http.post("/api/recordings", headers=auth,
                                     files={"file": (path.name, handle, "text/csv")})
    assert answer.status_code == 201, answer.text
    rec_id: str = answer.json()["id"]
    return rec_id


async def analysis(server: Any, rec_id: str, body: Message | None = None) -> Message:
    async with httpx.AsyncClient(base_url=server.http, timeout=30) as http:
        answer = await http.post(f"/api/recordings/{rec_id}/analysis", json=body or {})
    assert answer.status_code == 200, answer.text
    result: Message = answer.json()
    return result




def ended(message: Message) -> bool:
    return message["type"] == "status" and message["state"] == "ended"


class Track:
    """The client's view: steps per run, as the protocol says to keep them."""

    def __init__(self) -> None:
        self.runs: dict[int, list[Message]] = {}

    def apply(self, message: Message) -> None:
        if message["type"] == "run" or message["type"] == "rewind":
            self.runs[message["run"]] = []
        elif message["type"] == "step":
            self.runs.setdefault(message["run"], []).append(message)


def assert_same_steps(replayed: list[Message], analysed: list[Message]) -> None:
    assert len(replayed) == len(analysed)
    for got, want in zip(replayed, analysed, strict=True):
        for name in STEP_FIELDS:
            if isinstance(want[name], float):
                assert got[name] == pytest.approx(want[name], abs=1e-9), name
            else:
                assert got[name] == want[name], name


def run(coroutine: Any) -> Any:
    return asyncio.run(coroutine)


# --- the replay protocol ------------------------------------------------------------------


def test_replay_at_50x_with_seek_and_speed_change_matches_analysis(
        live_server: Any, auth: dict[str, str], demo_path: Path) -> None:
    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        expected = (await analysis(live_server, rec_id))["steps"]
        async with connect(f"{live_server.ws}/ws/replay/{rec_id}?speed=50") as ws:
            session = await receive(ws)
            assert session["type"] == "session" and session["version"] == 1
            assert session["recording"]["samples"] == 4500
            assert (await receive(ws))["type"] == "run"
            assert (await receive(ws))["state"] == "paused"
            seen: list[Message] = []
            await ws.send(json.dumps({"type": "play"}))
            await until(ws, lambda m: m["type"] == "step" and m["t"] > 30.0, seen)
            await ws.send(json.dumps({"type": "seek", "t": 20.0}))
            await ws.send(json.dumps({"type": "speed", "value": 200}))
            await until(ws, ended, seen)
        track = Track()
        for message in seen:
            track.apply(message)
        assert_same_steps(track.runs[1], expected)
        rewind = next(m for m in seen if m["type"] == "rewind")
        assert rewind["t"] == 20.0
        after = seen[seen.index(rewind):]
        catch_up = [m for m in after if m["type"] == "step" and m["catch_up"]]
        assert catch_up and all(m["t"] <= 20.0 for m in catch_up)
        speeds = [m["speed"] for m in after if m["type"] == "status"]
        assert speeds[-1] == 200.0 and 50.0 in [m["speed"] for m in seen
                                                if m["type"] == "status"]
        headings = [t for m in after if m["type"] == "heading" for t in m["t"]]
        assert headings == sorted(headings) and headings[-1] > 89.0

    run(scenario())


def test_a_seek_back_to_the_start_is_confirmed_at_once(
        live_server: Any, auth: dict[str, str], demo_path: Path) -> None:
    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        async with connect(f"{live_server.ws}/ws/replay/{rec_id}?speed=5&autoplay=true") as ws:
            session = await receive(ws)
            t0 = session["recording"]["t0"]
            await until(ws, lambda m: m["type"] == "step" and m["t"] > t0 + 5.0)
            await ws.send(json.dumps({"type": "seek", "t": t0}))
            seen: list[Message] = []
            await until(ws, lambda m: m["type"] == "rewind", seen)
            # the status after the rewind says where the replay now is: the start, not one
            # status interval later (at 5×, 1.4 s of recording)
            status = await until(ws, lambda m: m["type"] == "status")
            assert status["state"] == "playing" and status["t"] == pytest.approx(t0, abs=1e-9)

    run(scenario())


def test_controls_sent_at_once_on_connecting_apply_after_the_session(
        live_server: Any, auth: dict[str, str], demo_path: Path) -> None:
    """A seek sent before the session came found no clock yet and was lost; and a control's
    status came before the session."""
    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        async with connect(f"{live_server.ws}/ws/replay/{rec_id}") as ws:
            await ws.send(json.dumps({"type": "speed", "value": 2}))
            await ws.send(json.dumps({"type": "seek", "t": 60.0}))
            seen: list[Message] = []
            status = await until(ws, lambda m: m["type"] == "status" and m["t"] >= 59.9, seen,
                                 timeout=5.0)
            assert seen[0]["type"] == "session" and seen[1]["type"] == "run"
            assert (status["state"], status["speed"]) == ("paused", 2.0)

    run(scenario())


def test_new_settings_start_a_new_run_and_keep_the_old_one(
        live_server: Any, auth: dict[str, str], demo_path: Path) -> None:
    changes = {"step_length": {"k": 0.5}, "steps": {"min_amplitude": 1.2}}

    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        first = (await analysis(live_server, rec_id))["steps"]
        second = (await analysis(live_server, rec_id, {"settings": changes}))["steps"]
        seen: list[Message] = []
        async with connect(f"{live_server.ws}/ws/replay/{rec_id}?speed=0&autoplay=true") as ws:
            await until(ws, ended, seen)
            await ws.send(json.dumps({"type": "settings", "settings": changes}))
            new_run = await until(ws, lambda m: m["type"] == "run", seen)
            assert (new_run["run"], new_run["previous"]) == (2, 1)
            assert new_run["settings"]["step_length"]["k"] == 0.5
            await until(ws, ended, seen)
        track = Track()
        for message in seen:
            track.apply(message)
        assert_same_steps(track.runs[1], first)
        assert_same_steps(track.runs[2], second)

    run(scenario())


def test_pause_holds_and_play_resumes(live_server: Any, auth: dict[str, str],
                                      demo_path: Path) -> None:
    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        async with connect(f"{live_server.ws}/ws/replay/{rec_id}?speed=20&autoplay=true") as ws:
            await until(ws, lambda m: m["type"] == "step")
            await ws.send(json.dumps({"type": "pause"}))
            paused = await until(ws, lambda m: m["type"] == "status" and m["state"] == "paused")
            quiet: list[Message] = []
            with pytest.raises(TimeoutError):
                await until(ws, lambda m: False, quiet, timeout=0.3)
            assert not [m for m in quiet if m["type"] == "step" and m["t"] > paused["t"] + 0.2]
            await ws.send(json.dumps({"type": "play"}))
            step = await until(ws, lambda m: m["type"] == "step")
            assert step["t"] > paused["t"]

    run(scenario())


def test_bad_messages_get_problems_and_the_session_goes_on(
        live_server: Any, auth: dict[str, str], demo_path: Path) -> None:
    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        async with connect(f"{live_server.ws}/ws/replay/{rec_id}") as ws:
            problems = []
            for text in ("not json", json.dumps({"type": "jump"}),
                         json.dumps({"type": "speed", "value": 0.01}),
                         json.dumps({"type": "seek", "t": "soon"}),
                         json.dumps({"type": "settings",
                                     "settings": {"steps": {"min_interval_s": 9}}})):
                await ws.send(text)
                problems.append(await until(ws, lambda m: m["type"] == "problem"))
            assert all(p["kind"] == "bad_message" for p in problems)
            assert "0.1 to 1000" in problems[2]["message"]
            assert problems[3]["field"] == "seek.t"
            assert problems[4]["field"] == "settings.steps.min_interval_s"
            assert "≤ 2.0" in problems[4]["message"]
            await ws.send(json.dumps({"type": "speed", "value": 0}))
            await ws.send(json.dumps({"type": "play"}))
            await until(ws, ended)

    run(scenario())


def test_a_bad_speed_while_playing_is_refused_in_the_protocols_terms(
        live_server: Any, auth: dict[str, str], demo_path: Path) -> None:
    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        async with connect(f"{live_server.ws}/ws/replay/{rec_id}?speed=1") as ws:
            await ws.send(json.dumps({"type": "play"}))
            await until(ws, lambda m: m["type"] == "status" and m["state"] == "playing")
            await ws.send(json.dumps({"type": "speed", "value": 2000}))
            problem = await until(ws, lambda m: m["type"] == "problem")
            assert problem["kind"] == "bad_message"
            # a client sends 0 for "as fast as possible"; JSON has no inf
            assert "0 (as fast as possible) or 0.1 to 1000" in problem["message"]
            assert "inf" not in problem["message"]
            await ws.send(json.dumps({"type": "speed", "value": 0}))
            await until(ws, ended)

    run(scenario())


def test_a_missing_recording_is_refused(live_server: Any) -> None:
    async def scenario() -> None:
        async with connect(f"{live_server.ws}/ws/replay/0123456789abcdef") as ws:
            problem = await receive(ws)
            assert problem["kind"] == "not_found"
            await ws.wait_closed()
            assert ws.close_code == 4404

    run(scenario())


def test_a_bad_query_is_told_as_a_problem(live_server: Any, auth: dict[str, str],
                                         demo_path: Path) -> None:
    async def scenario() -> None:
        rec_id = await upload(live_server, auth, demo_path)
        for query, field in (("speed=nan", "speed"), ("speed=inf", "speed"),
                             ("speed=abc", "speed"), ("speed=0.05", "speed"),
                             ("autoplay=maybe", "autoplay"), ("truth=2", "truth")):
            async with connect(f"{live_server.ws}/ws/replay/{rec_id}?{query}") as ws:
                problem = await receive(ws)
                assert (problem["kind"], problem["field"]) == ("invalid", field), query
                await ws.wait_closed()
                assert ws.close_code == 4422, query

    run(scenario())


# --- speed and slow clients ---------------------------------------------------------------


@pytest.fixture
def hour_server(tmp_path: Path, configure: Any, live_server_for: Any) -> Any:
    """A server holding one hour at 50 Hz, 9 axes (a bundled 34 MB pdr-csv)."""
    folder = tmp_path / "hour"
    folder.mkdir()
    write_pdr_csv(walk(duration_s=3600.0, rate_hz=50.0, turn_rate_dps=2.0, noise=0.2,
                       seed=3).recording, folder / "hour.csv")
    return live_server_for(configure(bundled_recordings=folder))


def test_an_hour_as_fast_as_possible_streams_at_500x(hour_server: Any) -> None:
    async def scenario() -> float:
        async with httpx.AsyncClient(base_url=hour_server.http) as http:
            rec_id = (await http.get("/api/recordings")).json()[0]["id"]
        seen: list[Message] = []
        async with connect(f"{hour_server.ws}/ws/replay/{rec_id}?speed=0") as ws:
            await until(ws, lambda m: m["type"] == "status")
            started = time.perf_counter()
            await ws.send(json.dumps({"type": "play"}))
            await until(ws, ended, seen, timeout=60)
            elapsed = time.perf_counter() - started
        steps = [m for m in seen if m["type"] == "step"]
        assert len(steps) > 6000 and steps[-1]["t"] > 3590.0
        return 3600.0 / elapsed

    factor = run(scenario())
    print(f"one hour replayed as fast as possible at {factor:.0f}x real time")
    assert factor >= 500


def test_a_flooding_client_is_cut_off_and_the_others_go_on(live_server: Any) -> None:
    # every message costs its parsing and a bad one a reply that may not be dropped: a
    # client sending hundreds of thousands held the event loop (health: 3-7 s) until its
    # queue overflowed
    from websockets.exceptions import ConnectionClosed

    async def scenario() -> None:
        async with connect(f"{live_server.ws}/ws/live") as other, \
                connect(f"{live_server.ws}/ws/live") as flooder:
            await receive(other)

            async def flood() -> None:
                for _ in range(20_000):
                    await flooder.send("not json")
                async for _ in flooder:
                    pass

            with pytest.raises(ConnectionClosed):
                await asyncio.wait_for(flood(), 20.0)
            # 4429, unless the flooder's own writes kept it from finishing the close
            # handshake in the grace the server gives (then the reset: 1006)
            assert flooder.close_code in (4429, 1006)
            async with httpx.AsyncClient(base_url=live_server.http, timeout=5) as http:
                health = (await http.get("/api/health")).json()
            assert health["disconnected"]["flooding"] == 1
            await other.ping()  # the other viewer is still served

    run(scenario())


def stalled_client(port: int, path: str) -> socket.socket:
    """A WebSocket client that completes the handshake and then never reads."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect(("127.0.0.1", port))
    sock.sendall((f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                  "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                  "Sec-WebSocket-Version: 13\r\n\r\n").encode())
    assert b"101" in sock.recv(1024)
    return sock


def test_a_stalled_client_is_cut_off_without_slowing_others(configure: Any,
                                                           live_server_for: Any) -> None:
    from pdr.server.hub import Envelope
    from pdr.server.live import TOPIC

    live_server = live_server_for(configure(stall_timeout_s=1.0))
    hub = live_server.app.state.services.hub
    payload = "x" * 4000

    async def scenario() -> None:
        stalled = stalled_client(live_server.port, "/ws/live")
        async with connect(f"{live_server.ws}/ws/live") as ws:
            assert (await receive(ws))["type"] == "snapshot"
            lags = []
            for i in range(40):  # 2 s of traffic: 50 messages of 4 kB every 50 ms
                sent = time.perf_counter()
                hub.publish_threadsafe(TOPIC, [Envelope(json.dumps(
                    {"type": "test", "i": i, "j": j, "pad": payload})) for j in range(50)])
                while True:
                    message = await receive(ws, 2.0)
                    if message.get("i") == i and message.get("j") == 49:
                        break
                lags.append(time.perf_counter() - sent)
                await asyncio.sleep(0.05)
            assert max(lags) < 0.5, lags
        async with httpx.AsyncClient(base_url=live_server.http) as http:
            deadline = time.monotonic() + 8.0  # the socket buffers take megabytes first
            while True:
                health = (await http.get("/api/health")).json()
                if health["disconnected"]["stalled"] or time.monotonic() > deadline:
                    break
                await asyncio.sleep(0.1)
        assert health["disconnected"]["stalled"] == 1
        assert health["live_clients"] == 0
        stalled.settimeout(5.0)
        with pytest.raises(ConnectionResetError):  # aborted, not waiting for a close frame
            while stalled.recv(1 << 16):
                pass
        stalled.close()

    run(scenario())


def test_pages_from_other_origins_cannot_open_streams(live_server: Any) -> None:
    async def scenario() -> None:
        async with connect(f"{live_server.ws}/ws/live", origin="http://evil.example") as ws:
            assert (await receive(ws))["kind"] == "forbidden"
            await ws.wait_closed()
            assert ws.close_code == 4403
        own = f"http://127.0.0.1:{live_server.port}"
        async with connect(f"{live_server.ws}/ws/live", origin=own) as ws:
            assert (await receive(ws))["type"] == "snapshot"

    run(scenario())
