"""A live handset's pipeline over the in-memory line of test_inemo_session: settings it
cannot use, and a fault of the pipeline, leave the acquisition and the recording going."""

from __future__ import annotations

import json
import multiprocessing
import time
from typing import Any

import pytest
from test_inemo_session import Line, acquiring

from pdr import settings as settings_mod
from pdr.server.handset import Handset, HandsetSetup
from pdr.server.live_worker import Worker, WorkerOptions
from pdr.sources.live import LiveSource


def live_handset(line: Line) -> Handset:
    session = acquiring(line)
    return Handset(LiveSource(session, name="h1"),
                   HandsetSetup(name="h1", settings=settings_mod.preset("default")))


def pump_for(handset: Handset, line: Line, seconds: float) -> list[dict[str, Any]]:
    messages: list[dict[str, Any]] = []
    end = line.now + seconds
    while line.now < end:
        line.now += 0.05
        messages += [json.loads(e.text) for e in handset.pump()]
    return messages


def problems(messages: list[dict[str, Any]], kind: str) -> list[dict[str, Any]]:
    return [m for m in messages if m["type"] == "problem" and m["kind"] == kind]


def test_the_facts_say_why_the_board_is_silent_until_it_is_back() -> None:
    line = Line()
    handset = Handset(LiveSource(acquiring(line, reconnect_interval_s=0.2,
                                           reconnect_timeout_s=3.0), name="h1"),
                      HandsetSetup(name="h1", settings=settings_mod.preset("default")))
    pump_for(handset, line, 0.5)
    assert handset.facts.error is None
    line.plugged = False
    pump_for(handset, line, 0.5)
    assert "the port vanished" in (handset.facts.error or "") and not handset.facts.closed
    line.plugged = True
    pump_for(handset, line, 1.0)
    assert handset.facts.error is None and not handset.facts.port_lost
    line.plugged = False
    pump_for(handset, line, 4.0)
    assert handset.facts.closed and "did not come back within 3 s" in str(handset.facts.error)
    assert handset.facts.gave_up
    # an operator's disconnect closes a handset; it is not given up on
    other = live_handset(Line())
    other.close()
    assert other.facts.closed and not other.facts.gave_up


def test_settings_the_tracker_refuses_keep_the_current_run() -> None:
    line = Line()
    handset = live_handset(line)
    pump_for(handset, line, 0.5)
    before = handset.facts.samples
    # settings that this handset cannot use (a mounting name nobody knows; the settings
    # refuse it now, so it is put in without their checks)
    unusable = settings_mod.from_dict({}).model_copy(update={
        "mounting": settings_mod.Mounting.model_construct(preset="sideways", matrix=None)})
    handset.apply_settings(unusable)
    messages = pump_for(handset, line, 0.5)
    refused = problems(messages, "settings_refused")
    assert len(refused) == 1 and "unknown mounting 'sideways'" in refused[0]["message"]
    assert handset.facts.run == 1 and handset.facts.samples > before
    assert handset.facts.settings["mounting"]["preset"] == "auto"  # what is in use
    assert not handset.facts.closed
    # usable settings after that: applied, and the facts say so
    handset.apply_settings(settings_mod.from_dict({"step_length": {"k": 0.5}}))
    pump_for(handset, line, 0.3)
    assert handset.facts.run == 2 and handset.facts.settings["step_length"]["k"] == 0.5


def test_a_fault_of_the_pipeline_is_a_problem_not_the_end(monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    line = Line()
    handset = live_handset(line)

    def broken(*_: Any) -> list[Any]:
        raise ValueError("cannot convert float NaN to integer")

    monkeypatch.setattr(handset._tracker, "feed", broken)
    messages = pump_for(handset, line, 0.5)
    failed = problems(messages, "pipeline_error")
    assert failed and "ValueError: cannot convert float NaN to integer" in failed[0]["message"]
    assert handset.facts.samples > 0 and not handset.facts.closed
    assert handset.session.state == "acquiring"


def worker_with_handset(line: Line, tmp_path: Any | None = None
                        ) -> tuple[Worker, Handset, Any, Any]:
    """A worker running one handset ``h1`` on ``line`` (logged to ``tmp_path`` if given):
    the worker, the handset, its recorder (or None) and the server's end of the pipe."""
    from pdr.inemo.recorder import InemoLogWriter

    recorder = None if tmp_path is None else InemoLogWriter.create(
        tmp_path, ("acc", "gyro", "mag", "pressure", "temperature"))
    handset = Handset(LiveSource(acquiring(line, recorder=recorder), name="h1"),
                      HandsetSetup(name="h1", settings=settings_mod.preset("default")))
    mine, theirs = multiprocessing.Pipe()
    worker = Worker(theirs, WorkerOptions())
    worker.handsets["h1"] = handset
    return worker, handset, recorder, mine


def received(conn: Any) -> list[tuple[Any, ...]]:
    """The worker's messages that have arrived on the server's end of the pipe."""
    told = []
    while conn.poll(0.2):
        told.append(conn.recv())
    return told


def test_a_handset_that_fails_in_the_worker_is_closed(monkeypatch: pytest.MonkeyPatch,
                                                      tmp_path: Any) -> None:
    # the worker marked it closed, and Handset.close() then took it for closed already:
    # the port (and its exclusive lock) stayed open, the board acquiring, the log unflushed
    line = Line()
    worker, handset, recorder, mine = worker_with_handset(line, tmp_path)

    def broken() -> list[Any]:
        raise RuntimeError("a bug")

    monkeypatch.setattr(handset, "pump", broken)
    worker._cycle()
    worker._pool.shutdown(wait=True)
    assert "h1" not in worker.handsets and handset.facts.error
    assert "gone" in [m[0] for m in received(mine)]
    assert handset.session.state == "closed" and not line.board.state.acquiring
    assert recorder.closed


def replies(conn: Any) -> list[tuple[Any, ...]]:
    """The worker's ``reply`` messages that have arrived on the server's end of the pipe."""
    return [m for m in received(conn) if m[0] == "reply"]


def test_a_disconnect_after_a_failed_reconnect_attempt_closes_and_answers(
        tmp_path: Any) -> None:
    # a background reconnect attempt of the handset had failed: its exception skipped the
    # close and the reply, and the server waited 30 s for an answer that never came
    from concurrent.futures import Future

    worker, handset, recorder, mine = worker_with_handset(Line(), tmp_path)
    failed: Future[None] = Future()
    failed.set_exception(RuntimeError("a bug in the attempt"))
    worker._busy["h1"] = failed
    worker._disconnect(7, "h1")
    worker._pool.shutdown(wait=True)
    told = replies(mine)
    assert [m[1] for m in told] == [7] and told[0][2] is None
    assert handset.session.state == "closed" and recorder.closed


def test_a_connect_whose_handset_cannot_be_built_closes_the_board(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # the source was open (its port locked, the board acquiring) when building the handset
    # raised: nothing closed it, and an unexpected error left the request unanswered
    import pdr.server.live_worker as live_worker

    line = Line()
    opened: list[LiveSource] = []

    def open_source(*args: Any, **kwargs: Any) -> LiveSource:
        opened.append(LiveSource(acquiring(line), name="h1"))
        return opened[-1]

    def broken(*args: Any, **kwargs: Any) -> Handset:
        raise RuntimeError("a bug")

    monkeypatch.setattr(live_worker.LiveSource, "open", open_source)
    monkeypatch.setattr(live_worker, "Handset", broken)
    mine, theirs = multiprocessing.Pipe()
    worker = Worker(theirs, WorkerOptions())
    worker._connect(3, "h1", "/dev/null", 50,
                    {"settings": settings_mod.preset("default").model_dump(mode="json")}, None)
    told = replies(mine)
    assert [m[1] for m in told] == [3] and "a bug" in told[0][2]
    assert "h1" not in worker.handsets
    assert opened[0].session.state == "closed" and not line.board.state.acquiring


def test_a_handset_whose_close_fails_is_still_reported_gone(monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    # the worker closed a failed handset on its pool without guarding the close, as the
    # disconnect does: an unexpected error there vanished into the pool's future, and the
    # server was never told the handset was gone
    worker, handset, _, mine = worker_with_handset(Line())

    def broken() -> None:
        raise RuntimeError("a bug in closing")

    monkeypatch.setattr(handset.session, "close", broken)
    worker._gone("h1", handset)
    worker._pool.shutdown(wait=True)
    told = received(mine)
    assert [m[:2] for m in told] == [("gone", "h1")] and told[0][2]["closed"]
    assert "h1" not in worker.handsets


@pytest.mark.parametrize("when", ["while connecting", "after connecting"])
def test_a_connect_the_server_gave_up_on_leaves_no_handset(monkeypatch: pytest.MonkeyPatch,
                                                           when: str) -> None:
    # the server forgot a handset whose connect it stopped waiting for (30 s): the worker
    # finished it anyway, and pumped a handset nobody could disconnect, holding its port
    import threading

    import pdr.server.live_worker as live_worker

    line, opened, release = Line(), [], threading.Event()

    def open_source(*args: Any, **kwargs: Any) -> LiveSource:
        release.wait(5.0)
        opened.append(LiveSource(acquiring(line), name="h1"))
        return opened[-1]

    monkeypatch.setattr(live_worker.LiveSource, "open", open_source)
    _mine, theirs = multiprocessing.Pipe()  # kept open: the worker writes to it
    worker = Worker(theirs, WorkerOptions())
    setup = {"settings": settings_mod.preset("default").model_dump(mode="json")}
    worker._command(("connect", 5, "h1", "/dev/x", 50, setup, None))
    if when == "after connecting":
        release.set()
        deadline = time.monotonic() + 5.0
        while "h1" not in worker.handsets and time.monotonic() < deadline:
            time.sleep(0.01)
        assert "h1" in worker.handsets
    worker._command(("abandon", 5, "h1"))
    release.set()
    worker._pool.shutdown(wait=True)
    assert "h1" not in worker.handsets
    assert opened[0].session.state == "closed" and not line.board.state.acquiring


def test_the_server_knows_the_settings_though_the_facts_carry_them_only_when_changed() -> None:
    import warnings

    from pdr.server.handset import HandsetFacts

    with warnings.catch_warnings():  # FastAPI imports opentelemetry._logs (deprecated)
        warnings.simplefilter("ignore", DeprecationWarning)
        from pdr.server.live import _Watch

    line = Line()
    worker, handset, _, mine = worker_with_handset(line)
    connected = handset.facts.settings
    watch = _Watch(HandsetFacts(**vars(handset.facts)), reported_settings=connected)

    def cycle() -> list[dict[str, Any]]:
        """One cycle that reports the facts; the server takes them. The facts sent."""
        line.now += 0.05
        worker._last_facts = -1e9
        worker._cycle()
        sent = [m[1][0] for m in received(mine) if m[0] == "facts"]
        for wire in sent:
            watch.take(wire)
        assert watch.facts.settings == handset.facts.settings
        return sent

    assert "settings" in cycle()[0]  # the first facts carry them
    for _ in range(3):
        assert "settings" not in cycle()[0]  # unchanged: left out, still known
    assert watch.facts.settings == connected and watch.facts.samples == handset.facts.samples

    changed = settings_mod.from_dict({"step_length": {"k": 0.5}}).model_dump(mode="json")
    worker._command(("settings", 1, "h1", changed))
    assert "settings" in cycle()[0]  # asked for, then in use from the next batch
    while handset.facts.run < 2:
        cycle()
    assert "settings" not in cycle()[0]
    assert watch.facts.settings["step_length"]["k"] == 0.5

    unusable = settings_mod.from_dict({}).model_copy(update={
        "mounting": settings_mod.Mounting.model_construct(preset="sideways", matrix=None)})
    handset.apply_settings(unusable)  # refused by the tracker: the ones in use stay
    sent = cycle()[0]
    assert "settings" in sent and watch.facts.settings["step_length"]["k"] == 0.5
    assert watch.facts.settings["mounting"]["preset"] == "auto"
    assert "settings" not in cycle()[0]


def test_a_fix_sent_again_with_its_id_is_taken_once() -> None:
    """After a 504 the page sends the same fix with the same id: the worker, which may have
    taken it meanwhile, gives it back without moving the track again."""
    line = Line()
    worker, handset, _, mine = worker_with_handset(line)
    pump_for(handset, line, 1.0)
    worker._command(("fix", 1, "h1", 5.0, 2.0, None, "fix-a"))
    worker._command(("fix", 2, "h1", 5.0, 2.0, None, "fix-a"))
    # another id, or none, is another fix
    worker._command(("fix", 3, "h1", 6.0, 2.0, None, "fix-b"))
    worker._command(("fix", 4, "h1", 6.0, 2.0, None, None))
    answers = {r[1]: r[3] for r in replies(mine)}
    first = answers[1]["fix"]
    assert first == (handset.facts.t, 5.0, 2.0)
    assert [answers[i]["repeated"] for i in (1, 2, 3, 4)] == [False, True, False, False]
    assert answers[2]["fix"] == first
    assert handset._pending_fixes == [first, answers[3]["fix"], answers[4]["fix"]]
