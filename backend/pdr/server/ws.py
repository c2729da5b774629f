"""The WebSocket endpoints: ``/ws/replay/{recording_id}`` and ``/ws/live``.

Each connection runs four tasks: the *sender* takes messages from the client's
:class:`~.hub.ClientQueue` and writes them; the *receiver* reads the client's control
messages; the *producer* (a replay session; none for the live stream, which the hub feeds)
fills the queue; the *watchdog* tells the client what was dropped (``stream`` messages) and
ends the connection of a stalled client (close code 4408) or of one whose queue overflows
with messages that may not be dropped (4409); the receiver ends that of a client that
sends more than :data:`MESSAGES_PER_S` messages a second (4429): a close frame, then, half
a second later, the TCP connection is aborted. When one task ends, the others are cancelled.

A replay of a recording that does not exist, or with inputs that are not valid, is
answered with a ``problem`` message and close code 4404 or 4422. A browser page from an
origin that is neither the server's nor one of ``PDR_CORS_ORIGINS`` gets 4403.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Awaitable, Callable
from typing import Annotated
from urllib.parse import urlsplit

from fastapi import APIRouter, Query, WebSocket, WebSocketDisconnect
from pydantic import BaseModel, ConfigDict, ValidationError

from .abort import SCOPE_KEY
from .analysis import AnalysisBody, load_inputs
from .frames import SCOPE_KEY as FRAMES_KEY
from .hub import ClientQueue, Envelope
from .live import TOPIC
from .messages import (
    CLIENT_ADAPTER,
    ProblemMessage,
    RecordingSummary,
    SnapshotMessage,
    StreamMessage,
)
from .problems import ApiError
from .replay import ReplaySession
from .services import AppServices, get_services

log = logging.getLogger("pdr.server")
router = APIRouter()

#: How often the watchdog looks at a client (s).
WATCH_S = 0.5
CLOSE_STALLED, CLOSE_OVERFLOW, CLOSE_NOT_FOUND, CLOSE_INVALID = 4408, 4409, 4404, 4422
CLOSE_FLOODING = 4429
#: Why a client is cut off (the health count's key), the close code and its text.
Verdict = tuple[str, int, str]
#: What a client may send: a burst of this many messages, then this many a second (a
#: dashboard sends a few a second; dragging a slider, a few dozen).
MESSAGE_BURST, MESSAGES_PER_S = 500, 200.0
CLOSE_FORBIDDEN = 4403
ORIGIN_REFUSED = "this page's origin may not open the stream (PDR_CORS_ORIGINS)"
#: Time a cut-off client has to take the close frame before its connection is aborted (s).
CUT_OFF_GRACE_S = 0.5
#: Most messages one write to a client carries.
SEND_BATCH = 64


@router.websocket("/ws/replay/{rec_id}")
async def replay_endpoint(
        websocket: WebSocket, rec_id: str,
        profile: Annotated[str | None, Query(max_length=40)] = None,
        map: Annotated[str | None, Query(max_length=40)] = None,
        speed: Annotated[str | None, Query(max_length=40)] = None,
        autoplay: Annotated[str | None, Query(max_length=10)] = None,
        truth: Annotated[str | None, Query(max_length=10)] = None) -> None:
    """A replay of one recording (see :mod:`.replay` for the protocol). The query is
    checked after the handshake, so a bad value is told as a ``problem`` (close 4422)."""
    services = get_services(websocket)
    if not await _accept(websocket, services):
        return
    try:
        query = _replay_query({"speed": speed, "autoplay": autoplay, "truth": truth})
        session = await _replay_session(services, rec_id, profile, map, query)
    except ApiError as error:
        code = CLOSE_NOT_FOUND if error.status == 404 else CLOSE_INVALID
        await _refuse(websocket, ProblemMessage(kind="not_found" if code == CLOSE_NOT_FOUND
                                                else "invalid", message=error.problem.detail,
                                                field=error.problem.field), code)
        return
    session.open()  # before the client's controls are read
    try:
        await _serve(websocket, session.queue, session.serve(), _replay_controls(session),
                     services.hub.disconnected)
    finally:
        session.close()  # also when serve() was cancelled before it began


class ReplayQuery(BaseModel):
    """The replay socket's query values."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    speed: float = 1.0
    autoplay: bool = False
    truth: bool = True


def _replay_query(raw: dict[str, str | None]) -> ReplayQuery:
    try:
        return ReplayQuery.model_validate({k: v for k, v in raw.items() if v is not None})
    except ValidationError as error:
        raise _invalid_query(error) from None


def _invalid_query(error: ValidationError) -> ApiError:
    problem = error.errors()[0]
    where = ".".join(str(p) for p in problem["loc"])
    return ApiError(422, f"invalid query: {where}: {problem['msg']}", field=where)


async def _replay_session(services: AppServices, rec_id: str, profile: str | None,
                          map_id: str | None, query: ReplayQuery) -> ReplaySession:
    try:
        body = AnalysisBody(profile=profile, map=map_id, truth=query.truth)
    except ValidationError as error:
        raise _invalid_query(error) from None
    row, recording, inputs = await asyncio.to_thread(load_inputs, services.catalog, rec_id,
                                                     body)
    info = row.info
    summary = RecordingSummary(id=row.id, name=row.name, format=row.format, t0=info["t0"],
                               duration_s=info["duration_s"],
                               sample_rate_hz=info["sample_rate_hz"], sensors=info["sensors"],
                               samples=info["samples"])
    speed = query.speed
    if speed != 0 and not 0.1 <= speed <= 1000:
        raise ApiError(422, "speed must be 0 (as fast as possible) or 0.1 to 1000",
                       field="speed")
    return ReplaySession(recording, summary, inputs, services.hub.new_queue(),
                         speed=float("inf") if speed == 0 else speed, autoplay=query.autoplay)


def _replay_controls(session: ReplaySession) -> Callable[[str], None]:
    def on_text(text: str) -> None:
        try:
            message = CLIENT_ADAPTER.validate_json(text)
        except ValidationError as error:
            first = error.errors()[0]
            where = ".".join(str(p) for p in first["loc"])
            session.queue.put(Envelope.of(ProblemMessage(
                kind="bad_message", message=f"{where}: {first['msg']}" if where else
                first["msg"], field=where or None), droppable=False))
            return
        session.control(message)

    return on_text


@router.websocket("/ws/live")
async def live_endpoint(websocket: WebSocket) -> None:
    """Every live handset: a snapshot first, then steps, positions, states and alarms."""
    services = get_services(websocket)
    if not await _accept(websocket, services):
        return
    hub = services.hub
    queue = hub.new_queue()
    queue.put(Envelope.of(SnapshotMessage(handsets=services.live.view.snapshot()),
                          droppable=False))
    hub.attach(TOPIC, queue)

    def on_text(_: str) -> None:
        queue.put(Envelope.of(ProblemMessage(kind="bad_message", message="the live stream "
                                             "takes no messages"), droppable=False))

    await _serve(websocket, queue, None, on_text, hub.disconnected,
                 on_end=lambda: hub.detach(TOPIC, queue))


async def _accept(websocket: WebSocket, services: AppServices) -> bool:
    """Accept the connection; a page from an origin not allowed is told why and closed."""
    await websocket.accept()
    if origin_allowed(websocket, services.config.cors_origins):
        return True
    await _refuse(websocket, ProblemMessage(kind="forbidden", message=ORIGIN_REFUSED),
                  CLOSE_FORBIDDEN)
    return False


def origin_allowed(websocket: WebSocket, allowed: tuple[str, ...]) -> bool:
    """Browsers send ``Origin``; a page may open a stream from the server's own origin or
    from one of the configured CORS origins (programs send no ``Origin``: allowed)."""
    origin = websocket.headers.get("origin")
    if origin is None or origin in allowed:
        return True
    host = websocket.headers.get("host", "")
    return urlsplit(origin).netloc == host


# --- one connection -------------------------------------------------------------------------


async def _serve(websocket: WebSocket, queue: ClientQueue, producer: Awaitable[None] | None,
                 on_text: Callable[[str], None], disconnected: dict[str, int],
                 on_end: Callable[[], None] | None = None) -> None:
    watchdog = asyncio.ensure_future(_watch(queue))
    receiver = asyncio.ensure_future(_receive(websocket, queue, on_text))
    tasks = [asyncio.ensure_future(_send(websocket, queue)), receiver, watchdog]
    if producer is not None:
        tasks.append(asyncio.ensure_future(producer))
    try:
        done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        for task in done:
            if task is not watchdog and not task.cancelled() and task.exception() is not None:
                error = task.exception()
                if not isinstance(error, WebSocketDisconnect | OSError):
                    log.error("WebSocket task failed", exc_info=error)
    finally:
        queue.close()
        if on_end is not None:
            on_end()
        for task in tasks:
            task.cancel()
        for task in tasks:
            with contextlib.suppress(BaseException):
                await task
    verdict = _verdict(watchdog) or _verdict(receiver)
    if verdict is not None:
        disconnected[verdict[0]] += 1
        await _cut_off(websocket, *verdict[1:])
    else:
        with contextlib.suppress(Exception):
            await asyncio.wait_for(websocket.close(), 1.0)


def _verdict(task: asyncio.Future[Verdict] | asyncio.Future[Verdict | None]) -> Verdict | None:
    """Why the watchdog or the receiver ended the connection (reason, close code, text);
    None when it was cancelled, failed, or saw the client go."""
    if not task.done() or task.cancelled() or task.exception() is not None:
        return None
    return task.result()


async def _send(websocket: WebSocket, queue: ClientQueue) -> None:
    """Send what waits, as it comes: where the connection has a frame writer
    (:mod:`.frames`) and the transport takes data, every message waiting (up to
    :data:`SEND_BATCH`) in one write; else one message through ASGI, which waits while the
    transport is full."""
    writer = websocket.scope.get(FRAMES_KEY)
    while True:
        text = await queue.get()
        if writer is not None and writer.ready():
            texts = [text, *queue.take_many(SEND_BATCH - 1)]
            writer.write(texts)
            queue.sent(len(texts))
        else:
            await websocket.send_text(text)
            queue.sent()


class MessageBudget:
    """A token bucket of the messages a client may send: ``burst`` at once, refilled at
    ``per_s`` a second. Each message (valid or not) costs the server its parsing, and a bad
    one a reply; a client that sends faster than this is flooding."""

    def __init__(self, burst: int, per_s: float,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._burst, self._per_s, self._clock = float(burst), per_s, clock
        self._tokens, self._at = float(burst), clock()

    def take(self) -> bool:
        """Spend one message; False when none is left."""
        now = self._clock()
        self._tokens = min(self._burst, self._tokens + (now - self._at) * self._per_s)
        self._at = now
        if self._tokens < 1.0:
            return False
        self._tokens -= 1.0
        return True


async def _receive(websocket: WebSocket, queue: ClientQueue,
                   on_text: Callable[[str], None]) -> Verdict | None:
    """Hand the client's messages to ``on_text`` until it goes (None) or floods (the verdict
    to cut it off with)."""
    budget = MessageBudget(MESSAGE_BURST, MESSAGES_PER_S)
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return None
        if not budget.take():
            return ("flooding", CLOSE_FLOODING,
                    f"flooding: more than a burst of {MESSAGE_BURST}, then "
                    f"{MESSAGES_PER_S:g} messages a second")
        text = message.get("text")
        if text is None:
            queue.put(Envelope.of(ProblemMessage(kind="bad_message", message="send JSON text "
                                                 "messages, not binary ones"), droppable=False))
            continue
        on_text(text)


async def _watch(queue: ClientQueue) -> Verdict:
    """Return (why, close code, reason) once the client must go; report drops meanwhile."""
    reported = 0
    while True:
        await asyncio.sleep(WATCH_S)
        if queue.stalled():
            return ("stalled", CLOSE_STALLED,
                    f"stalled: took no message for {queue.stall_timeout_s:g} s")
        if len(queue) > 2 * queue.maxsize:
            return ("overflow", CLOSE_OVERFLOW,
                    "too slow: messages that cannot be dropped overflow the queue")
        stats = queue.stats
        if stats.dropped != reported:
            reported = stats.dropped
            queue.put(Envelope.of(StreamMessage(dropped=stats.dropped,
                                                coalesced=stats.coalesced,
                                                queued=len(queue)), key="stream"))


async def _cut_off(websocket: WebSocket, code: int, reason: str) -> None:
    """Send a close frame (it waits behind what the client has not read), then abort the
    TCP connection after a short grace: a stalled client would hold it open for ever."""
    log.info("cutting off a WebSocket client (%d): %s", code, reason)
    with contextlib.suppress(Exception):
        await asyncio.wait_for(websocket.close(code=code, reason=reason), CUT_OFF_GRACE_S)
    await asyncio.sleep(CUT_OFF_GRACE_S)
    abort = websocket.scope.get(SCOPE_KEY)
    if abort is not None:
        abort()


async def _refuse(websocket: WebSocket, problem: ProblemMessage, code: int) -> None:
    with contextlib.suppress(Exception):
        await websocket.send_text(problem.model_dump_json())
        await websocket.close(code=code, reason=problem.message[:120])
