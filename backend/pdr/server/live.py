"""Live handsets as the web server sees them: connecting, status, alarms, the snapshot.

The handsets themselves live in the live worker (:mod:`.live_worker`, a process of its own
by default); :class:`WorkerLink` carries commands to it and its messages back: the
envelopes it publishes go straight to the hub's :data:`TOPIC`, and its periodic *facts*
(counts, times of the last sample and step) feed the monitor. The monitor, a task on the
event loop, derives each handset's status and raises or clears the alarms:

* ``online`` while samples arrive; ``stale`` after ``stale_after_s`` without one;
  ``offline`` after ``offline_after_s``, or at once when the port vanished, which raises
  the ``silent`` alarm;
* ``no_movement``: online without a step for ``no_movement_s``.

The snapshot a new client gets first is built by :class:`LiveView` from the ``handset`` and
``position`` messages on the topic, not from the handsets, so behind an external broker it
would show the handsets of every server process.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import itertools
import multiprocessing
import threading
import time
from collections.abc import Coroutine
from multiprocessing.connection import Connection
from typing import Any

from ..inemo.emulator import Emulator
from . import fix_log
from .config import ServerConfig
from .handset import HandsetFacts, HandsetSetup, log_name
from .hub import Envelope, Hub
from .live_worker import WorkerOptions, worker_main
from .messages import (
    AlarmKind,
    AlarmMessage,
    HandsetMessage,
    HandsetState,
    HandsetStatus,
    PositionMessage,
)
from .problems import ApiError

TOPIC = "live"
#: How often the monitor looks at the handsets (s).
MONITOR_S = 0.2
#: Least time between two ``handset`` messages that only bring counts up to date (s).
STATE_REFRESH_S = 2.0
#: Longest wait for the worker to answer a command (s).
REPLY_TIMEOUT_S = 30.0


class LiveView:
    """The latest state of every handset, as the ``handset`` and ``position`` messages on
    the topic say."""

    def __init__(self) -> None:
        self.handsets: dict[str, HandsetState] = {}

    def deliver(self, envelope: Envelope) -> None:
        key = envelope.key
        if key is None:
            return
        if key.startswith("handset:"):
            state = HandsetMessage.model_validate_json(envelope.text).state
            if state.status == "closed":
                self.handsets.pop(state.name, None)
            else:
                self.handsets[state.name] = state
        elif key.startswith("position:"):
            position = PositionMessage.model_validate_json(envelope.text)
            known = self.handsets.get(position.handset)
            if known is not None:
                self.handsets[position.handset] = known.model_copy(update={
                    "x": position.x, "y": position.y, "heading_deg": position.heading_deg,
                    "t": position.t})

    def snapshot(self) -> list[HandsetState]:
        return [self.handsets[name] for name in sorted(self.handsets)]


class WorkerError(Exception):
    """The worker refused a command (the message says why)."""


class WorkerLink:
    """The pipe to the live worker, started on first use."""

    def __init__(self, mode: str, options: WorkerOptions, manager: LiveManager) -> None:
        self.mode, self.options, self.manager = mode, options, manager
        self._conn: Connection | None = None
        self._worker: Any = None
        self._reader: threading.Thread | None = None
        self._replies: dict[int, asyncio.Future[Any]] = {}
        self._ids = itertools.count(1)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._send_lock = threading.Lock()

    def _start(self) -> Connection:
        if self._conn is not None:
            return self._conn
        self._loop = asyncio.get_running_loop()
        mine, theirs = multiprocessing.Pipe()
        if self.mode == "process":
            context = multiprocessing.get_context("spawn")
            self._worker = context.Process(target=worker_main, args=(theirs, self.options),
                                           name="pdr-live-worker", daemon=True)
        else:
            self._worker = threading.Thread(target=worker_main, args=(theirs, self.options),
                                            name="pdr-live-worker", daemon=True)
        self._worker.start()
        self._conn = mine
        # the reader keeps its own reference: close() and _lost() clear self._conn under it
        self._reader = threading.Thread(target=self._read, args=(mine,), name="pdr-live-link",
                                        daemon=True)
        self._reader.start()
        return mine

    async def request(self, kind: str, *args: Any) -> Any:
        """Send a command and wait for the worker's reply (WorkerError on refusal)."""
        conn = self._start()
        req = next(self._ids)
        future: asyncio.Future[Any] = asyncio.get_running_loop().create_future()
        self._replies[req] = future
        try:
            with self._send_lock:
                conn.send((kind, req, *args))
        except OSError:
            self._replies.pop(req, None)
            raise WorkerError("the live worker has stopped; try again") from None
        try:
            return await asyncio.wait_for(future, REPLY_TIMEOUT_S)
        except TimeoutError:
            if kind == "connect":  # the caller forgets the handset: so must the worker
                with self._send_lock, contextlib.suppress(OSError):
                    conn.send(("abandon", req, args[0]))
            raise TimeoutError(f"the live worker did not answer {kind!r} within "
                               f"{REPLY_TIMEOUT_S:g} s") from None
        finally:
            self._replies.pop(req, None)

    def close(self) -> None:
        conn, self._conn = self._conn, None
        if conn is None:
            return
        with contextlib.suppress(OSError), self._send_lock:
            conn.send(("stop",))
        self._worker.join(10.0)
        if self.mode == "process" and self._worker.is_alive():
            self._worker.terminate()
        conn.close()

    def _read(self, conn: Connection) -> None:
        """In a thread: every message from the worker, handed to the event loop."""
        assert self._loop is not None
        loop = self._loop
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                with contextlib.suppress(RuntimeError):  # the loop closed
                    loop.call_soon_threadsafe(self._lost)
                return
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(self._dispatch, message)

    def _lost(self) -> None:
        """The worker is gone (it crashed, or was stopped): its handsets with it; the next
        command starts a new one."""
        self._conn = None
        for future in self._replies.values():
            if not future.done():
                future.set_exception(WorkerError("the live worker has stopped; try again"))
        self.manager.worker_lost(self)

    def _dispatch(self, message: tuple[Any, ...]) -> None:
        kind = message[0]
        if kind == "publish":
            self.manager.hub.publish_many(TOPIC, [Envelope(*item) for item in message[1]])
        elif kind == "facts":
            self.manager.update(message[1])
        elif kind == "reply":
            future = self._replies.get(message[1])
            if future is not None and not future.done():
                if message[2] is not None:
                    future.set_exception(WorkerError(message[2]))
                else:
                    future.set_result(message[3])
        elif kind == "gone":
            self.manager.gone(message[2])


@dataclasses.dataclass
class _Watch:
    """The monitor's view of one handset."""

    facts: HandsetFacts
    status: HandsetStatus = "connecting"
    alarms: dict[AlarmKind, float] = dataclasses.field(default_factory=dict)
    # the alarms an operator acknowledged, by when their condition began: one that clears
    # and is raised again for the same condition (a stale moment) stays acknowledged
    acknowledged: dict[AlarmKind, float] = dataclasses.field(default_factory=dict)
    emulator: Emulator | None = None
    fixes: list[tuple[float, float, float]] = dataclasses.field(default_factory=list)
    # the settings the worker last said the handset has: its periodic facts leave them out
    # while they stay the same (``facts.settings`` may meanwhile be those just asked for)
    reported_settings: dict[str, Any] = dataclasses.field(default_factory=dict)
    # the saved profile the handset's settings came from (at connect, or the last change)
    profile: str | None = None

    def take(self, wire: dict[str, Any]) -> None:
        """Facts from the worker; without settings, the handset's are the ones reported."""
        if "settings" in wire:
            self.facts = HandsetFacts(**wire)
            self.reported_settings = self.facts.settings
        else:
            self.facts = HandsetFacts(**wire, settings=self.reported_settings)

    def acknowledges(self, kind: AlarmKind, since: float | None = None) -> bool:
        """Whether the alarm ``kind`` raised since ``since`` (default: the one raised now)
        is acknowledged: one acknowledged for an earlier condition is not."""
        since = self.alarms.get(kind) if since is None else since
        return since is not None and self.acknowledged.get(kind) == since


async def _answered(reply: Coroutine[Any, Any, Any]) -> Any:
    """The worker's reply to a request about a handset; a worker that does not answer in
    time (stuck, or gone in a way the pipe did not tell) is a 504, the handset kept, so
    that the operator can try again."""
    try:
        return await reply
    except TimeoutError as error:
        raise ApiError(504, f"{error}; try again") from None


class LiveManager:
    """The handsets of this server process (run by its live worker)."""

    def __init__(self, hub: Hub, config: ServerConfig) -> None:
        self.hub = hub
        self.config = config
        self.view = LiveView()
        self._unsubscribe = hub.broker.subscribe(TOPIC, self.view.deliver)
        self._watched: dict[str, _Watch] = {}
        self._leaving: set[str] = set()  # being disconnected (a second request finds none)
        self._connecting: set[str] = set()
        self._published: dict[str, tuple[HandsetState, float]] = {}
        self._monitor: asyncio.Task[None] | None = None
        self.recordings_dir = config.data_dir / "live"
        self._options = WorkerOptions(feed_interval_s=config.live_feed_interval_s,
                                      reconnect_timeout_s=config.offline_after_s * 6)
        self._links: list[WorkerLink] = []
        self._link_of: dict[str, WorkerLink] = {}

    def _link_for_new(self) -> WorkerLink:
        """A worker with room for one more handset (a new one when all are full)."""
        load = {id(link): 0 for link in self._links}
        for link in self._link_of.values():
            load[id(link)] += 1
        for link in self._links:
            if load[id(link)] < self.config.handsets_per_worker:
                return link
        link = WorkerLink(self.config.live_worker, self._options, self)
        self._links.append(link)
        return link

    def _link(self, name: str) -> WorkerLink:
        link = self._link_of.get(name)
        if link is None:
            raise ApiError(404, f"no handset named {name!r}")
        return link

    async def start(self) -> None:
        self._monitor = asyncio.get_running_loop().create_task(self._watch())

    async def close(self) -> list[tuple[HandsetFacts, str | None]]:
        """Disconnect every handset and stop the workers; returns the handsets' last facts
        and the saved profile each ran with (their logs are to be kept: :mod:`.live_logs`)."""
        if self._monitor is not None:
            self._monitor.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._monitor
        closed = []
        for name in list(self._watched):
            with contextlib.suppress(ApiError, WorkerError, TimeoutError):
                state, facts = await self.disconnect(name)
                closed.append((facts, state.profile))
        for link in self._links:
            await asyncio.to_thread(link.close)
        self._unsubscribe()
        return closed

    @property
    def names(self) -> list[str]:
        return sorted(self._watched)

    def _watch_of(self, name: str) -> _Watch:
        watch = self._watched.get(name)
        if watch is None:
            raise ApiError(404, f"no handset named {name!r}")
        return watch

    def facts(self, name: str) -> HandsetFacts:
        return self._watch_of(name).facts

    def state(self, name: str) -> HandsetState:
        return _state(self._watch_of(name))

    # --- commands ---------------------------------------------------------------------------

    async def connect(self, port: str, rate_hz: int, setup: HandsetSetup, *,
                      record: bool = True, emulator: Emulator | None = None,
                      profile: str | None = None) -> HandsetState:
        """Have the worker open the board on ``port`` and run it as a handset (with the
        settings of the saved ``profile``, when it is named)."""
        name = setup.name
        if name in self._watched or name in self._connecting:
            if emulator is not None:
                emulator.close()
            raise ApiError(409, f"a handset named {name!r} is connected already")
        self._connecting.add(name)
        folder = str(self.recordings_dir / name) if record else None
        wire = {"settings": setup.settings.model_dump(mode="json"), "mounting": setup.mounting,
                "start": list(setup.start), "heading_deg": setup.heading_deg,
                "walls": setup.walls, "map_id": setup.map_id}
        link = self._link_for_new()
        self._link_of[name] = link
        try:
            facts = await link.request("connect", name, port, rate_hz, wire, folder)
        except (WorkerError, TimeoutError) as error:
            del self._link_of[name]
            if emulator is not None:
                emulator.close()
            raise ApiError(422, f"cannot connect {name!r} on {port}: {error}",
                           field="port") from None
        finally:
            self._connecting.discard(name)
        watch = _Watch(HandsetFacts(**facts), emulator=emulator,
                       reported_settings=facts["settings"], profile=profile)
        self._watched[name] = watch
        self._note_profile(watch)
        self._publish_state(watch, time.time())
        return _state(watch)

    async def disconnect(self, name: str) -> tuple[HandsetState, HandsetFacts]:
        """Stop the handset and close its session; it leaves the live stream. While that
        runs, the handset is already gone for other requests (404)."""
        if name in self._leaving:
            raise ApiError(404, f"no handset named {name!r} (it is being disconnected)")
        watch = self._watch_of(name)
        self._leaving.add(name)
        try:
            with contextlib.suppress(WorkerError):  # gone meanwhile: close what is left
                watch.take(await _answered(self._link(name).request("disconnect", name)))
            self._forget(name)
        finally:
            self._leaving.discard(name)
        return _state(watch), watch.facts

    async def apply_settings(self, name: str, settings: dict[str, Any],
                             profile: str | None = None) -> int:
        """New settings for a handset from now on (those of the saved ``profile``, when it
        is named); returns the new run's number."""
        self.facts(name)
        try:
            run: int = await _answered(self._link(name).request("settings", name, settings))
        except WorkerError as error:
            raise ApiError(404, str(error)) from None
        watch = self._watched.get(name)
        if watch is None:  # disconnected meanwhile
            raise ApiError(404, f"no handset named {name!r}")
        watch.facts.settings = settings
        watch.profile = profile
        self._note_profile(watch)
        self._publish_state(watch, time.time())
        return run

    @staticmethod
    def _note_profile(watch: _Watch) -> None:
        """Beside the handset's log, the profile it runs with (for a log kept at the next
        start, should the server die)."""
        if watch.facts.log_path is not None:
            fix_log.note_profile(watch.facts.log_path, watch.profile)

    async def fix(self, name: str, x: float, y: float, checkpoint: str | None,
                  fix_id: str | None = None) -> HandsetState:
        """The handset is at ``(x, y)`` now; its track goes on from there. A fix whose
        ``fix_id`` the handset has taken already is not taken again."""
        self.facts(name)
        try:
            reply = await _answered(self._link(name).request("fix", name, x, y, checkpoint,
                                                             fix_id))
        except WorkerError as error:
            raise ApiError(404, str(error)) from None
        watch = self._watched.get(name)
        if watch is None:
            raise ApiError(404, f"no handset named {name!r}")
        watch.take(reply["facts"])
        fixed = tuple(reply["fix"])
        # a fix sent again: the first answer may have been lost (a 504), its fix not kept
        if not reply["repeated"] or fixed not in watch.fixes:
            watch.fixes.append(fixed)
        return _state(watch)

    def fixes(self, name: str) -> list[tuple[float, float, float]]:
        """The handset's position fixes so far, ``(t, x, y)`` in order."""
        return list(self._watch_of(name).fixes)

    def _forget(self, name: str) -> None:
        self._link_of.pop(name, None)
        watch = self._watched.pop(name, None)
        if watch is None:
            return
        if watch.emulator is not None:
            watch.emulator.close()
        watch.status = "closed"
        self._publish_state(watch, time.time(), force=True)
        self._published.pop(name, None)

    # --- from the worker --------------------------------------------------------------------

    def update(self, all_facts: list[dict[str, Any]]) -> None:
        """The worker's periodic facts (as the pipe carries them: :meth:`_Watch.take`)."""
        for wire in all_facts:
            watch = self._watched.get(wire["name"])
            if watch is not None:
                watch.take(wire)

    def worker_lost(self, link: WorkerLink) -> None:
        """Every handset of a worker that stopped is closed (the alarms say so)."""
        now = time.time()
        for name, watch in self._watched.items():
            if self._link_of.get(name) is link:
                watch.facts.closed = watch.facts.gave_up = True
                watch.facts.error = "the live worker stopped"
                self.check(watch, now)

    def gone(self, wire: dict[str, Any]) -> None:
        """The worker gave up on a handset (its port did not come back)."""
        watch = self._watched.get(wire["name"])
        if watch is not None:
            watch.take(wire)
            self.check(watch, time.time())

    # --- the monitor ------------------------------------------------------------------------

    async def _watch(self) -> None:
        while True:
            await asyncio.sleep(MONITOR_S)
            now = time.time()
            for watch in list(self._watched.values()):
                self.check(watch, now)

    def check(self, watch: _Watch, now: float) -> None:
        """Update the handset's status and alarms; publish what changed."""
        status = self.status_of(watch.facts, now)
        alarms = self._alarms_of(watch, status, now)
        watch.status = status
        for kind in set(watch.alarms) - set(alarms):
            self._alarm(watch.facts.name, kind, False, watch.alarms[kind])
        for kind in set(alarms) - set(watch.alarms):
            self._alarm(watch.facts.name, kind, True, alarms[kind],
                        acknowledged=watch.acknowledges(kind, alarms[kind]))
        watch.alarms = alarms
        self._publish_state(watch, now)

    def status_of(self, facts: HandsetFacts, now: float) -> HandsetStatus:
        if facts.closed:
            return "offline"
        last = facts.last_sample_at
        if last is None:
            silent_for = now - facts.connected_at
            return "offline" if silent_for > self.config.offline_after_s else "connecting"
        if facts.port_lost or now - last > self.config.offline_after_s:
            return "offline"
        return "stale" if now - last > self.config.stale_after_s else "online"

    def _alarms_of(self, watch: _Watch, status: HandsetStatus, now: float
                   ) -> dict[AlarmKind, float]:
        facts = watch.facts
        alarms: dict[AlarmKind, float] = {}
        if status == "offline":
            alarms["silent"] = watch.alarms.get("silent", facts.last_sample_at or now)
        moved = facts.last_step_at or facts.connected_at
        if status == "online" and now - moved > self.config.no_movement_s:
            alarms["no_movement"] = watch.alarms.get("no_movement", moved)
        return alarms

    def acknowledge(self, name: str, kind: AlarmKind) -> HandsetState:
        """An operator has seen the handset's raised ``kind`` alarm: every viewer is told
        (409 when it is not raised)."""
        watch = self._watch_of(name)
        if kind not in watch.alarms:
            raise ApiError(409, f"the handset {name!r} has no {kind} alarm raised")
        if not watch.acknowledges(kind):
            watch.acknowledged[kind] = watch.alarms[kind]
            self._alarm(name, kind, True, watch.alarms[kind], acknowledged=True)
            self._publish_state(watch, time.time(), force=True)
        return _state(watch)

    def _alarm(self, name: str, kind: AlarmKind, active: bool, since: float, *,
               acknowledged: bool = False) -> None:
        what = {"silent": "sends nothing", "no_movement": "has not moved"}[kind]
        text = f"{name} {what}" if active else f"{name}: {kind} cleared"
        self.hub.publish(TOPIC, Envelope.of(AlarmMessage(
            handset=name, kind=kind, active=active, since=since, acknowledged=acknowledged,
            message=text), droppable=False))

    def _publish_state(self, watch: _Watch, now: float, *, force: bool = False) -> None:
        """A ``handset`` message when the status, alarms or run changed, or when only the
        counts did and the last message is older than :data:`STATE_REFRESH_S`."""
        state = _state(watch)
        previous = self._published.get(state.name)
        if previous is not None and not force:
            last, at = previous
            if state == last or (_same(last, state) and now - at < STATE_REFRESH_S):
                return
        self._published[state.name] = (state, now)
        self.hub.publish(TOPIC, Envelope.of(HandsetMessage(state=state),
                                            key=f"handset:{state.name}", droppable=False))


def _state(watch: _Watch) -> HandsetState:
    f = watch.facts
    return HandsetState(
        name=f.name, port=f.port, status=watch.status, run=f.run, x=f.x, y=f.y,
        heading_deg=f.heading_deg, steps=f.steps, distance_m=f.distance_m, t=f.t,
        last_sample_at=f.last_sample_at, last_step_at=f.last_step_at,
        connected_at=f.connected_at, samples=f.samples, lost_frames=f.lost_frames,
        alarms=sorted(watch.alarms),
        acknowledged=sorted(k for k in watch.alarms if watch.acknowledges(k)),
        recording=log_name(f), problem=f.error, given_up=f.gave_up, profile=watch.profile)


#: The state's fields that change with every sample or step.
_COUNTS = frozenset({"t", "last_sample_at", "samples", "x", "y", "heading_deg", "steps",
                     "distance_m", "last_step_at", "lost_frames"})
#: The others (plain values and lists of them: compared as they are, not dumped, for 200
#: handsets five times a second).
_COMPARED = tuple(name for name in HandsetState.model_fields if name not in _COUNTS)


def _same(a: HandsetState, b: HandsetState) -> bool:
    """Whether two states differ only in what changes with every sample or step."""
    return all(getattr(a, name) == getattr(b, name) for name in _COMPARED)

