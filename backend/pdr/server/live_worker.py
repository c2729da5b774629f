"""The live worker: every handset's session and pipeline in one loop, away from the web server.

Parsing serial frames and running the pipeline cost far more CPU than serving WebSockets
(about 5 ms per handset-second at 50 Hz in batches of 0.1 s), and Python threads share one
interpreter lock: two hundred handset threads in the web server's process starve its event
loop, so its clients time out. The worker therefore runs in a process of its own by
default (``PDR_LIVE_WORKER=process``; ``thread`` keeps it in the server's process, for
tests and small setups), and talks to the server over one pipe:

* server to worker: ``("connect", req, name, port, rate_hz, setup, record_dir)``,
  ``("abandon", req, name)`` (the server stopped waiting for that connect),
  ``("disconnect", req, name)``, ``("settings", req, name, settings)``,
  ``("fix", req, name, x, y, checkpoint, fix_id)``, ``("stop",)``;
* worker to server: ``("publish", [(text, key, droppable), ...])`` every :data:`FLUSH_S`,
  ``("facts", [facts, ...])`` every :data:`FACTS_S`, ``("reply", req, error, payload)``,
  ``("gone", name, facts)`` when a handset's port is lost for good. The periodic facts
  leave out a handset's ``settings`` when they are the ones its last periodic facts
  carried (a whole settings tree, pickled and rebuilt for 200 handsets five times a
  second); every other message carries them.

One cycle every ``feed_interval_s`` pumps every handset (:meth:`~.handset.Handset.pump`
never waits). Connecting (the handshake waits for the board's answers), closing and the
polls of a reconnecting session run on a small thread pool, so a slow board never holds
up the others. A cycle that takes longer than the interval is followed at once by the
next: under overload the batches grow and the latency with them, but nothing is lost
while the ports' buffers last.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from ..errors import PdrError
from ..inemo.output_mode import OutputMode
from ..pipeline.compiled import warm_up
from ..settings import validate_tree
from ..sources.live import LiveSource
from .handset import Handset, HandsetFacts, HandsetSetup
from .hub import Envelope

#: How often the worker reports every handset's facts (s).
FACTS_S = 0.2
#: Longest a message waits in a cycle before it is sent to the server (s).
FLUSH_S = 0.005

log = logging.getLogger("pdr.server.live")


@dataclasses.dataclass(frozen=True)
class WorkerOptions:
    feed_interval_s: float = 0.02
    reconnect_timeout_s: float | None = 60.0
    position_interval_s: float = 1.0


def worker_main(conn: Connection, options: WorkerOptions) -> None:
    """Entry point of the worker (process or thread): serve until ``("stop",)``."""
    warm_up()
    Worker(conn, options).run()


class Worker:
    """The handsets and the loop that pumps them."""

    def __init__(self, conn: Connection, options: WorkerOptions) -> None:
        self.conn = conn
        self.options = options
        self.handsets: dict[str, Handset] = {}
        self._lock = threading.Lock()  # the pool adds handsets while the loop pumps
        self._busy: dict[str, Future[Any]] = {}  # reconnecting polls on the pool
        self._connecting: dict[int, str] = {}  # connect requests in progress, by req
        self._abandoned: set[int] = set()  # of those, the ones the server gave up on
        self._send_lock = threading.Lock()
        self._pool = ThreadPoolExecutor(max_workers=8, thread_name_prefix="live-worker")
        self._running = True
        self._last_facts = 0.0
        self._settings_sent: dict[str, dict[str, Any]] = {}  # in the last facts, by handset

    def run(self) -> None:
        try:
            while self._running:
                began = time.monotonic()
                self._commands()
                self._cycle()
                rest = self.options.feed_interval_s - (time.monotonic() - began)
                if rest > 0 and self.conn.poll(rest):
                    continue  # a command came: take it at once
        finally:
            for handset in list(self.handsets.values()):
                handset.close()
            self._pool.shutdown(wait=False, cancel_futures=True)

    # --- talking to the server --------------------------------------------------------------

    def send(self, message: tuple[Any, ...]) -> None:
        with self._send_lock:
            try:
                self.conn.send(message)
            except (OSError, EOFError):
                self._running = False  # the server is gone

    def _commands(self) -> None:
        try:
            while self._running and self.conn.poll(0):
                self._command(self.conn.recv())
        except (OSError, EOFError):
            self._running = False

    def _command(self, message: tuple[Any, ...]) -> None:
        kind = message[0]
        if kind == "stop":
            self._running = False
        elif kind == "connect":
            with self._lock:
                self._connecting[message[1]] = message[2]
            self._pool.submit(self._connect, *message[1:])
        elif kind == "abandon":
            self._abandon(*message[1:])
        elif kind == "disconnect":
            self._disconnect(*message[1:])
        elif kind == "settings":
            self._settings(*message[1:])
        elif kind == "fix":
            self._fix(*message[1:])

    def _reply(self, req: int, error: str | None, payload: Any = None) -> None:
        self.send(("reply", req, error, payload))

    # --- commands ---------------------------------------------------------------------------

    def _connect(self, req: int, name: str, port: str, rate_hz: int, setup: dict[str, Any],
                 record_dir: str | None) -> None:
        """On the pool: open the board (the handshake waits for answers), then pump it.
        Every request is answered; a board opened for a handset that could not be made is
        closed again (its port and the board's acquisition are not left behind)."""
        source: LiveSource | None = None
        try:
            source = LiveSource.open(port, OutputMode(rate_hz=rate_hz),
                                     record_to=None if record_dir is None else Path(record_dir),
                                     reconnect_timeout_s=self.options.reconnect_timeout_s)
            handset = Handset(source, _setup(name, setup, self.options))
        except Exception as exc:  # the server waits for this answer, whatever went wrong
            if not isinstance(exc, (PdrError, OSError, ValueError)):
                log.exception("connecting %s failed", name)
            if source is not None:
                _close_quietly(source.session.close, name)
            self._settle(req)
            self._reply(req, str(exc) or repr(exc))
            return
        if self._settle(req, name, handset):
            self._reply(req, None, _wire(handset.facts))
        else:  # the server stopped waiting: nobody could disconnect it
            _close_abandoned(handset, name)

    def _settle(self, req: int, name: str = "", handset: Handset | None = None) -> bool:
        """Connect ``req`` is over: its ``handset`` (if made) is added, unless the server
        gave up on it (then False)."""
        with self._lock:
            self._connecting.pop(req, None)
            if req in self._abandoned:
                self._abandoned.discard(req)
                return False
            if handset is not None:
                self.handsets[name] = handset
            return True

    def _abandon(self, req: int, name: str) -> None:
        """The server stopped waiting for connect ``req`` of handset ``name`` (it did not
        answer in time) and forgot the handset: finishing it would leave a handset nobody
        can disconnect, holding its port. One still connecting is closed when it is made;
        one made meanwhile is closed now."""
        with self._lock:
            if req in self._connecting:
                self._abandoned.add(req)
                return
            handset = self.handsets.pop(name, None)
        if handset is not None:
            self._pool.submit(_close_abandoned, handset, name)

    def _disconnect(self, req: int, name: str) -> None:
        with self._lock:
            handset = self.handsets.pop(name, None)
        if handset is None:
            self._reply(req, f"no handset named {name!r}")
            return

        def close() -> None:
            pending = self._busy.pop(name, None)
            if pending is not None:  # a reconnect attempt running: let it end first
                _close_quietly(pending.result, name)
            _close_quietly(handset.close, name)
            self._reply(req, None, _wire(handset.facts))

        self._pool.submit(close)

    def _settings(self, req: int, name: str, settings: dict[str, Any]) -> None:
        handset = self.handsets.get(name)
        if handset is None:
            self._reply(req, f"no handset named {name!r}")
            return
        handset.apply_settings(validate_tree(settings))
        self._reply(req, None, handset.facts.run + 1)

    def _fix(self, req: int, name: str, x: float, y: float, checkpoint: str | None,
             fix_id: str | None) -> None:
        handset = self.handsets.get(name)
        if handset is None:
            self._reply(req, f"no handset named {name!r}")
            return
        fixed, envelopes = handset.fix(x, y, checkpoint, fix_id)
        self._publish(envelopes)
        self._reply(req, None, {"facts": _wire(handset.facts), "fix": fixed,
                                "repeated": not envelopes})

    # --- the cycle --------------------------------------------------------------------------

    def _cycle(self) -> None:
        """Pump every handset; messages leave every :data:`FLUSH_S` of the cycle (not at
        its end, which would delay the first handset's by the time the others take)."""
        with self._lock:
            handsets = list(self.handsets.items())
        out: list[Envelope] = []
        flushed = time.monotonic()
        for name, handset in handsets:
            try:
                out += self._pump(name, handset)
            except Exception as exc:  # a bug must not stop the other handsets
                log.exception("handset %s failed", name)
                handset.facts.error = f"internal error: {exc!r}"
                handset.facts.closed = handset.facts.gave_up = True
            if handset.facts.closed:
                self._gone(name, handset)
            if out and time.monotonic() - flushed >= FLUSH_S:
                self._publish(out)
                out, flushed = [], time.monotonic()
        if out:
            self._publish(out)
        now = time.monotonic()
        if now - self._last_facts >= FACTS_S:
            self._last_facts = now
            self.send(("facts", self._facts(handsets)))

    def _facts(self, handsets: list[tuple[str, Handset]]) -> list[dict[str, Any]]:
        """Every handset's facts, without the settings the last facts carried (the server
        keeps those). A handset's settings change by a new tree (never in place), so the
        same object is the same settings."""
        sent: dict[str, dict[str, Any]] = {}
        out = []
        for name, handset in handsets:
            wire = _wire(handset.facts)
            settings = wire["settings"]
            if self._settings_sent.get(name) is settings:
                del wire["settings"]
            sent[name] = settings
            out.append(wire)
        self._settings_sent = sent
        return out

    def _publish(self, envelopes: list[Envelope]) -> None:
        self.send(("publish", [(e.text, e.key, e.droppable) for e in envelopes]))

    def _pump(self, name: str, handset: Handset) -> list[Envelope]:
        """The handset's messages; a reconnecting one is polled on the pool (it may wait)."""
        out: list[Envelope] = []
        busy = self._busy.get(name)
        if busy is not None:
            if not busy.done():
                return out
            out += self._busy.pop(name).result()
        if handset.reconnecting:
            self._busy[name] = self._pool.submit(handset.pump)
            return out
        return out + handset.pump()

    def _gone(self, name: str, handset: Handset) -> None:
        """The port did not come back: close the handset and tell the server."""
        with self._lock:
            if self.handsets.get(name) is not handset:
                return
            del self.handsets[name]

        def close() -> None:
            _close_quietly(handset.close, name)  # the server is told whatever happens
            self.send(("gone", name, _wire(handset.facts)))

        self._pool.submit(close)


def _wire(facts: HandsetFacts) -> dict[str, Any]:
    """The facts as the pipe carries them: a shallow copy, which ``send`` pickles at once
    (``dataclasses.asdict`` deep-copies the settings tree: 0.2 ms a handset, five times a
    second)."""
    return dict(vars(facts))


def _setup(name: str, data: dict[str, Any], options: WorkerOptions) -> HandsetSetup:
    start = data.get("start") or (0.0, 0.0)
    return HandsetSetup(name=name, settings=validate_tree(data["settings"]),
                        mounting=data.get("mounting", "inemo-waist"),
                        start=(float(start[0]), float(start[1])),
                        heading_deg=data.get("heading_deg"), walls=data.get("walls"),
                        position_interval_s=options.position_interval_s,
                        map_id=data.get("map_id"))


def _close_abandoned(handset: Handset, name: str) -> None:
    """Close a handset the server gave up connecting (and so forgot)."""
    log.warning("%s connected after the server gave up on it: closed", name)
    _close_quietly(handset.close, name)


def _close_quietly(close: Callable[[], object], name: str) -> None:
    """Run one step of closing handset ``name``; a failure is logged, not raised, so the
    rest of the closing (and the answer the server waits for) still happens."""
    try:
        close()
    except Exception:  # a bug here must not leave the request unanswered
        log.exception("closing %s failed", name)
