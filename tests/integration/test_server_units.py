"""The server's parts on their own: the hub's queues, the message schema, the CLI entry."""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import pytest

from pdr.pipeline.analyze import analyze, step_json
from pdr.server import messages
from pdr.server.cli import add_parser
from pdr.server.hub import ClientQueue, Envelope, Hub, LocalBroker
from pdr.server.settings_input import field_range
from pdr.settings import preset
from pdr.synthetic import walk

ROOT = Path(__file__).resolve().parents[2]


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def drain(queue: ClientQueue) -> list[str]:
    out = []
    while (text := queue.take()) is not None:
        out.append(text)
    return out


# --- the client queue ---------------------------------------------------------------------


def test_superseded_state_is_coalesced() -> None:
    queue = ClientQueue(10, 5.0)
    queue.put(Envelope("a", key="status"))
    queue.put(Envelope("step 1"))
    queue.put(Envelope("b", key="status"))
    assert drain(queue) == ["b", "step 1"]  # the newest state, in the first one's place
    assert queue.stats.coalesced == 1
    queue.put(Envelope("c", key="status"))  # none waiting: queued again
    assert drain(queue) == ["c"]


def test_a_full_queue_drops_the_oldest_droppable() -> None:
    queue = ClientQueue(3, 5.0)
    queue.put(Envelope("alarm", droppable=False))
    for i in range(4):
        queue.put(Envelope(f"step {i}"))
    assert drain(queue) == ["alarm", "step 2", "step 3"]
    assert queue.stats.dropped == 2


def test_only_undroppable_messages_overflow_instead_of_vanishing() -> None:
    queue = ClientQueue(2, 5.0)
    for i in range(4):
        queue.put(Envelope(f"alarm {i}", droppable=False))
    assert len(queue) == 4 and queue.stats.dropped == 0  # the endpoint cuts the client off


def test_a_full_queue_costs_the_same_however_long_its_client_lags() -> None:
    # a slow client (a message now and then, so never stalled) behind a busy stream, and a
    # client flooding messages that may not be dropped: every put scanned all that had been
    # dropped (or all that waited), which froze the event loop for seconds
    slow, flooded = ClientQueue(1024, 5.0), ClientQueue(1024, 5.0)
    began = time.perf_counter()
    for i in range(40_000):
        slow.put(Envelope(f"step {i}"))
        if i % 4000 == 0:
            slow.take()
    for i in range(20_000):
        flooded.put(Envelope(f"problem {i}", droppable=False))
    assert time.perf_counter() - began < 1.0
    assert len(slow._items) <= 2 * slow.maxsize  # what was dropped does not pile up
    assert drain(slow) == [f"step {i}" for i in range(40_000 - 1024, 40_000)]
    assert len(flooded) == 20_000 and flooded.stats.dropped == 0


def test_a_client_that_takes_nothing_is_stalled() -> None:
    clock = Clock()
    queue = ClientQueue(10, 2.0, clock=clock)
    clock.now = 100.0
    assert not queue.stalled()  # idle is not stalled
    queue.put(Envelope("x"))
    clock.now = 101.5
    assert not queue.stalled()
    queue.take()
    queue.sent()
    queue.put(Envelope("y"))
    clock.now = 103.0
    assert not queue.stalled()
    clock.now = 103.6
    assert queue.stalled()


def test_a_producer_may_wait_for_room() -> None:
    async def scenario() -> list[str]:
        queue = ClientQueue(4, 5.0)
        for i in range(4):
            queue.put(Envelope(str(i)))
        waiter = asyncio.ensure_future(queue.wait_for_room())
        await asyncio.sleep(0)
        assert not waiter.done()
        got = [await queue.get(), await queue.get()]
        await asyncio.wait_for(waiter, 1.0)
        return got

    assert asyncio.run(scenario()) == ["0", "1"]


def test_the_hub_fans_out_through_the_broker_until_detached() -> None:
    broker = LocalBroker()
    hub = Hub(broker, queue_size=8)
    first, second = hub.attach("live"), hub.attach("live")
    hub.publish("live", Envelope("hello"))
    hub.publish("other", Envelope("not for them"))
    assert drain(first) == ["hello"] and drain(second) == ["hello"]
    hub.detach("live", first)
    hub.publish("live", Envelope("again"))
    assert drain(first) == [] and drain(second) == ["again"]
    hub.detach("live", second)
    assert hub.clients("live") == 0
    assert broker._subscribers["live"] == []  # the hub unsubscribed


# --- messages -----------------------------------------------------------------------------


def test_a_step_message_carries_every_field_of_the_analysis() -> None:
    recording = walk(duration_s=5.0).recording
    step = analyze(recording, preset("default")).steps[0]
    fields = set(messages.StepMessage.model_fields)
    assert set(step_json(step)) <= fields


def test_messages_round_trip_through_the_union() -> None:
    status = messages.StatusMessage(state="playing", t=1.0, t0=0.0, t_end=9.0, speed=2.0,
                                    run=1)
    parsed = messages.SERVER_ADAPTER.validate_json(status.model_dump_json())
    assert parsed == status
    seek = messages.CLIENT_ADAPTER.validate_json('{"type": "seek", "t": 12.5}')
    assert isinstance(seek, messages.SeekControl) and seek.version == messages.VERSION


def test_the_front_end_schema_file_is_up_to_date(tmp_path: Path) -> None:
    written = messages.write_schema(tmp_path / "messages.schema.json")
    fresh = json.loads(written.read_text())
    assert fresh["version"] == messages.VERSION
    assert {"ServerMessage", "ClientMessage", "StepMessage"} <= set(fresh["$defs"])
    shipped = ROOT / messages.DEFAULT_SCHEMA_PATH
    if shipped.is_file():
        assert json.loads(shipped.read_text()) == fresh, \
            "run `python -m pdr.server.messages` (then `npm run types` in frontend/)"


# --- settings ranges and the CLI ----------------------------------------------------------


@pytest.mark.parametrize(("loc", "expected"), [
    (("steps", "min_interval_s"), "≥ 0.05 and ≤ 2.0"),
    (("kalman", "r_deg2"), "> 0.0 and ≤ 100000.0"),
    (("tilt", "mode"), None), (("nope",), None)])
def test_field_ranges(loc: tuple[str, ...], expected: str | None) -> None:
    assert field_range(loc) == expected


def test_serve_registers_with_a_func(monkeypatch: pytest.MonkeyPatch) -> None:
    parser = argparse.ArgumentParser(prog="pdr")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["serve", "--port", "9001", "--data", "/tmp/x"])
    assert (args.port, args.data, args.host) == (9001, Path("/tmp/x"), None)
    assert callable(args.func)
    monkeypatch.setenv("PDR_PORT", "not a port")
    bad = parser.parse_args(["serve"])
    assert bad.func(bad) == 2  # a bad environment is one line and status 2


def test_serve_prints_a_generated_token(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    import uvicorn

    ran: dict[str, Any] = {}
    monkeypatch.delenv("PDR_OPERATOR_TOKEN", raising=False)

    def run(server: Any, sockets: list[Any]) -> None:
        ran.update(app=server.config.app, port=sockets[0].getsockname()[1])
        sockets[0].close()

    monkeypatch.setattr(uvicorn.Server, "run", run)
    parser = argparse.ArgumentParser(prog="pdr")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["serve", "--data", str(tmp_path), "--port", "0"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    token = out.split("operator token (set PDR_OPERATOR_TOKEN to choose one): ")[1].split()[0]
    assert ran["app"].state.operator_token == token and len(token) >= 24
    # port 0: the port said is the one chosen
    assert f"serving on http://127.0.0.1:{ran['port']} " in out and ran["port"] > 0


def test_serve_on_a_port_in_use_is_one_line_and_makes_nothing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import socket

    taken = socket.create_server(("127.0.0.1", 0))
    try:
        port = taken.getsockname()[1]
        parser = argparse.ArgumentParser(prog="pdr")
        add_parser(parser.add_subparsers(dest="command", required=True))
        args = parser.parse_args(["serve", "--data", str(tmp_path / "data"), "--port",
                                  str(port)])
        assert args.func(args) == 2
    finally:
        taken.close()
    captured = capsys.readouterr()
    assert captured.err.startswith(f"pdr: error: cannot listen on 127.0.0.1:{port}: ")
    assert "operator token" not in captured.out and not (tmp_path / "data").exists()


def test_a_data_folder_that_cannot_be_used_is_a_clear_error(tmp_path: Path) -> None:
    from pdr.errors import PdrError
    from pdr.server.store import Store

    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "pdr.sqlite3").write_bytes(b"not a database at all, just some bytes" * 40)
    with pytest.raises(PdrError, match=r"database .*pdr\.sqlite3 cannot be read"):
        Store(junk)
    blocked = tmp_path / "blocked"
    blocked.mkdir()
    (blocked / "recordings").write_text("a file where a folder belongs")
    with pytest.raises(PdrError, match=r"data folder .*blocked cannot be used"):
        Store(blocked)


def test_stored_names_keep_accented_letters_without_their_accents() -> None:
    from pdr.server.store import safe_name

    assert safe_name("Étage 2 — ouest.txt") == "Etage_2_ouest.txt"
    assert safe_name("../../etc/passwd") == "passwd" and safe_name("...") == "file"


def test_a_large_svg_is_checked_without_building_its_tree() -> None:
    """An SVG of 4 MB of elements took 90 MB to read two attributes of its root (a tree of
    every element; seconds on the event loop for one of 16 MB); the parser's buffer is left."""
    import tracemalloc

    from pdr.server.images import inspect_image
    from pdr.server.problems import ApiError

    data = b'<svg xmlns="http://www.w3.org/2000/svg" width="30" height="20">' + \
        b"<g/>" * 1_000_000 + b"</svg>"
    tracemalloc.start()
    try:
        info = inspect_image(data)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert (info.width, info.height) == (30, 20)
    assert peak < 8 * 2**20, f"{peak / 2**20:.0f} MB to read a {len(data) / 2**20:.0f} MB SVG"
    with pytest.raises(ApiError) as cut:  # still checked to its end
        inspect_image(data[:-3])
    assert cut.value.problem.line == 1 and "not well-formed" in cut.value.problem.detail


def test_controls_that_wait_for_the_end_of_a_replay_all_apply_in_order() -> None:
    """Sent while the end is processed (the clock done, the last batches not), a settings
    change and a seek both wait, and apply in the order they came."""
    from pdr.analysis_inputs import Inputs
    from pdr.server.messages import RecordingSummary, SeekControl, SettingsControl
    from pdr.server.replay import ReplaySession
    from pdr.synthetic import walk

    rec = walk(duration_s=10.0).recording
    summary = RecordingSummary(id="0123456789abcdef", name="w.csv", format="pdr-csv",
                               t0=0.0, duration_s=rec.duration_s, sample_rate_hz=50.0,
                               sensors=["acc", "gyro", "mag"], samples=len(rec))
    session = ReplaySession(rec, summary, Inputs(preset("default"), (0.0, 0.0), None),
                            ClientQueue(1000, 60.0))
    done: list[str] = []
    session._restart = lambda offset, settings, ended=False: done.append(  # type: ignore
        f"restart {offset:g} {settings.step_length.k if settings else None}")
    session._exhausted, session._ended = True, False  # the clock ended; the end is not in
    session.control(SettingsControl(type="settings", settings={"step_length": {"k": 0.6}}))
    session.control(SeekControl(type="seek", t=3.0))
    assert done == [] and len(session._deferred) == 2
    session._ended = True  # the end processed: what waited runs
    for action in session._deferred:
        action()
    assert done == ["restart 0 0.6", "restart 3 None"]  # nothing was fed: from the start
    # a play and then a pause, while the end is processed: the pause has the last word
    from pdr.server.messages import PauseControl, PlayControl

    session._deferred, session._ended, session._playing = [], False, False
    session.control(PlayControl(type="play"))
    session.control(PauseControl(type="pause"))
    session._ended = True
    for action in session._deferred:
        action()
    assert session._playing is False


def test_a_settings_change_keeps_the_place_a_seek_asked_for() -> None:
    """A settings change took the last sample fed for where the client was: during a seek's
    catch-up, the replay stopped where the catch-up had got to; before a seek back's Rewind
    came, it went back to where it had been before the seek."""
    from pdr.analysis_inputs import Inputs
    from pdr.server.messages import (
        PauseControl,
        RecordingSummary,
        SeekControl,
        SettingsControl,
    )
    from pdr.server.replay import ReplaySession
    from pdr.synthetic import walk

    rec = walk(duration_s=60.0).recording
    summary = RecordingSummary(id="0123456789abcdef", name="w.csv", format="pdr-csv",
                               t0=0.0, duration_s=rec.duration_s, sample_rate_hz=50.0,
                               sensors=["acc", "gyro", "mag"], samples=len(rec))
    change = SettingsControl(type="settings", settings={"step_length": {"k": 0.6}})

    async def handle(session: ReplaySession, events: int | None = None) -> None:
        """Handle ``events`` of the clock's events one by one (None: until it pauses)."""
        while events is None or events > 0:
            try:
                event = await asyncio.wait_for(session._inbox.get(), 0.5)
            except TimeoutError:
                return
            await session._handle(event)
            events = None if events is None else events - 1

    async def scenario(autoplay: bool) -> ReplaySession:
        session = ReplaySession(rec, summary, Inputs(preset("default"), (0.0, 0.0), None),
                                ClientQueue(100_000, 60.0), speed=float("inf"),
                                autoplay=autoplay)
        session.open()
        if autoplay:  # as fast as possible; the clock runs ahead of what is fed
            await handle(session, 100)
            session.control(PauseControl(type="pause"))
            session.control(SeekControl(type="seek", t=5.0))  # back: a Rewind is to come
            await handle(session, 3)
            assert session.t > 10.0  # samples from before the seek
        else:
            session.control(SeekControl(type="seek", t=50.0))
            await handle(session, 5)
            assert session.t < 1.0  # the catch-up has begun
        session.control(change)
        await handle(session)
        session.close()
        return session

    paused = asyncio.run(scenario(autoplay=False))
    assert paused.run.number == 2 and paused.t == pytest.approx(50.0, abs=0.1)
    back = asyncio.run(scenario(autoplay=True))
    assert back.run.number == 2 and back.t == pytest.approx(5.0, abs=0.1)


def test_a_replays_new_settings_keep_what_the_map_sets_as_an_analysis_does() -> None:
    """A settings change over a replay on a map (or of a simulated walk) took the preset it
    named, or the north it set, without the map's north and declination: a track the
    analysis of the same settings and map does not give."""
    from pdr import maps
    from pdr.analysis_inputs import resolve
    from pdr.server.messages import RecordingSummary, SettingsControl
    from pdr.server.replay import ReplaySession
    from pdr.synthetic import walk

    rec = walk(duration_s=10.0).recording
    floor = maps.parse_map({"format": "pdr-map", "version": 1, "name": "lab", "image": "a.svg",
                            "image_size_px": [100, 100], "metres_per_pixel": 0.1,
                            "origin_px": [0, 100], "north_deg": 30.0, "declination_deg": 3.0})
    summary = RecordingSummary(id="0123456789abcdef", name="w.csv", format="pdr-csv",
                               t0=0.0, duration_s=rec.duration_s, sample_rate_hz=50.0,
                               sensors=["acc", "gyro", "mag"], samples=len(rec))
    inputs = resolve(preset("default"), rec, start=None, heading_deg=None, floor=floor)
    for changes in ({"preset": "thesis"}, {"tracking": {"north_deg": 80.0}}):
        session = ReplaySession(rec, summary, inputs, ClientQueue(1000, 60.0))
        session.control(SettingsControl(type="settings", settings=changes))
        analysed = resolve(preset(str(changes.get("preset", "default"))), rec, start=None,
                           heading_deg=None, floor=floor).settings
        assert session.run.number == 2 and session.run.settings == analysed, changes
        assert (analysed.tracking.north_deg, analysed.compass.declination_deg) == (30.0, 3.0)


def test_a_replay_takes_the_recordings_fixes_as_its_analysis_does() -> None:
    from pdr.analysis_inputs import Inputs
    from pdr.pipeline.analyze import analyze
    from pdr.pipeline.tracker import StepEvent
    from pdr.server.messages import RecordingSummary
    from pdr.server.replay import ReplaySession
    from pdr.synthetic import walk

    rec = walk(duration_s=20.0).recording
    fixes = ((8.0, 40.0, -3.0),)
    summary = RecordingSummary(id="0123456789abcdef", name="w.csv", format="pdr-csv",
                               t0=0.0, duration_s=rec.duration_s, sample_rate_hz=50.0,
                               sensors=["acc", "gyro", "mag"], samples=len(rec))
    inputs = Inputs(preset("default"), (0.0, 0.0), None, fixes=fixes)
    session = ReplaySession(rec, summary, inputs, ClientQueue(1000, 60.0))
    tracker = session._tracker(inputs.settings)
    replayed = [e for e in tracker.feed(rec.t, rec.acc, rec.gyro, rec.mag) + tracker.finish()
                if isinstance(e, StepEvent)]
    batch = analyze(rec, inputs.settings, fixes=fixes)
    assert len(batch.fixes) == 1
    assert [(s.x, s.y) for s in replayed] == [(s.x, s.y) for s in batch.steps]


# --- the live manager ---------------------------------------------------------------------


class SilentLink:
    """A live worker that never answers (stuck, or its reply lost)."""

    async def request(self, kind: str, *args: Any) -> Any:
        raise TimeoutError(f"the live worker did not answer {kind!r} in time")


@pytest.mark.parametrize("call", ["disconnect", "apply_settings", "fix"])
def test_a_live_worker_that_does_not_answer_is_a_504_and_keeps_the_handset(
        config: Any, call: str) -> None:
    # its TimeoutError escaped the routes as a 500 (a disconnect: after 30 s of waiting)
    from pdr.server.handset import HandsetFacts
    from pdr.server.live import LiveManager, _Watch
    from pdr.server.problems import ApiError

    manager = LiveManager(Hub(LocalBroker(), queue_size=8), config)
    manager._watched["h1"] = _Watch(HandsetFacts(name="h1", port="/dev/x", connected_at=0.0))
    manager._link_of["h1"] = SilentLink()  # type: ignore[assignment]
    args = {"disconnect": (), "apply_settings": ({},), "fix": (1.0, 2.0, None)}[call]
    with pytest.raises(ApiError) as raised:
        asyncio.run(getattr(manager, call)("h1", *args))
    assert raised.value.status == 504 and "did not answer" in str(raised.value)
    assert manager.facts("h1").name == "h1"  # still listed: a retry can reach it
    assert "h1" not in manager._leaving


def test_the_504_of_a_silent_worker_is_documented(config: Any) -> None:
    # the routes that can answer it listed only 401, 404 (and 422)
    from pdr.server import create_app

    paths = create_app(config).openapi()["paths"]
    for path, method in (("/api/devices/{name}", "delete"),
                         ("/api/devices/{name}/settings", "put"),
                         ("/api/devices/{name}/fix", "post")):
        assert "504" in paths[path][method]["responses"], (method, path)


def test_the_message_budget_allows_a_burst_then_its_rate() -> None:
    from pdr.server.ws import MessageBudget

    clock = Clock()
    budget = MessageBudget(3, 2.0, clock=clock)
    assert [budget.take() for _ in range(4)] == [True, True, True, False]
    clock.now += 0.5  # one message's worth
    assert [budget.take() for _ in range(2)] == [True, False]
    clock.now += 100.0  # refilled to the burst, not beyond
    assert sum(budget.take() for _ in range(10)) == 3


def test_a_connect_the_server_stops_waiting_for_is_abandoned(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import pdr.server.live as live
    from pdr.server.live_worker import WorkerOptions

    class Pipe:
        def __init__(self) -> None:
            self.sent: list[tuple[Any, ...]] = []

        def send(self, message: tuple[Any, ...]) -> None:
            self.sent.append(message)

    pipe = Pipe()
    link = live.WorkerLink("thread", WorkerOptions(), None)  # type: ignore[arg-type]
    monkeypatch.setattr(link, "_start", lambda: pipe)
    monkeypatch.setattr(live, "REPLY_TIMEOUT_S", 0.05)
    with pytest.raises(TimeoutError, match="did not answer 'connect'"):
        asyncio.run(link.request("connect", "h1", "/dev/x", 50, {}, None))
    (_, req, *_), abandon = pipe.sent
    assert abandon == ("abandon", req, "h1")


def test_an_acknowledged_alarm_stays_so_while_its_condition_lasts(configure: Any) -> None:
    """A stale moment clears the no-movement alarm and raises it again for the same
    standstill: still acknowledged. A new standstill (after a step) is news again."""
    from pdr.server.handset import HandsetFacts
    from pdr.server.live import LiveManager, _Watch

    config = configure(no_movement_s=10.0, stale_after_s=2.0, offline_after_s=60.0)
    manager = LiveManager(Hub(LocalBroker(), queue_size=64), config)
    watch = _Watch(HandsetFacts(name="h1", port="/dev/x", connected_at=0.0, last_step_at=5.0,
                                last_sample_at=20.0))
    manager._watched["h1"] = watch
    manager.check(watch, 20.5)
    assert manager.state("h1").alarms == ["no_movement"]
    assert manager.acknowledge("h1", "no_movement").acknowledged == ["no_movement"]
    manager.check(watch, 23.0)  # stale: the alarm clears
    assert manager.state("h1").alarms == []
    watch.facts = dataclasses.replace(watch.facts, last_sample_at=23.5)
    manager.check(watch, 24.0)  # online again, the same standstill since 5 s
    assert manager.state("h1").acknowledged == ["no_movement"]
    watch.facts = dataclasses.replace(watch.facts, last_step_at=30.0, last_sample_at=41.0)
    manager.check(watch, 30.5)  # it walked: cleared
    manager.check(watch, 41.5)  # and stands again since 30 s: not acknowledged
    state = manager.state("h1")
    assert state.alarms == ["no_movement"] and state.acknowledged == []


def test_an_acknowledgement_is_published_on_the_event_loop(
        client: Any, auth: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> None:
    """The hub's queues belong to the event loop: the route ran in a worker thread (a sync
    route), so the viewers' queues were set from another thread (their senders not woken,
    a set of clients changing under the fan-out) and it raced the monitor."""
    import time

    from pdr.server.handset import HandsetFacts
    from pdr.server.live import _Watch

    services = client.app.state.services
    now = time.time()
    watch = _Watch(HandsetFacts(name="h1", port="/dev/x", connected_at=now - 100.0,
                                last_sample_at=now + 60.0, last_step_at=now - 100.0),
                   status="online", alarms={"no_movement": now - 100.0})
    services.live._watched["h1"] = watch
    on_loop: list[bool] = []
    publish = services.hub.publish

    def watched(topic: str, envelope: Any) -> None:
        try:
            asyncio.get_running_loop()
            on_loop.append(True)
        except RuntimeError:
            on_loop.append(False)
        publish(topic, envelope)

    monkeypatch.setattr(services.hub, "publish", watched)
    answer = client.post("/api/devices/h1/alarms/no_movement/acknowledge", headers=auth)
    assert answer.status_code == 200, answer.text
    assert answer.json()["acknowledged"] == ["no_movement"]
    assert on_loop and all(on_loop), on_loop


def test_take_many_takes_what_waits_in_order() -> None:
    queue = ClientQueue(10, 5.0)
    for i in range(5):
        queue.put(Envelope(f"m{i}"))
    assert queue.take_many(3) == ["m0", "m1", "m2"]
    assert queue.take_many(10) == ["m3", "m4"] and queue.take_many(10) == []
    queue.sent(5)
    assert queue.stats.delivered == 5 and not queue.stalled()


def test_a_server_without_uvicorns_websocket_protocol_has_no_frame_writer() -> None:
    from pdr.server.frames import frame_writer

    async def send(message: Any) -> None:
        pass

    assert frame_writer(send) is None
