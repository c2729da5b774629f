"""Fan-out of messages to WebSocket clients, with a bounded queue per client.

The hub is the one place that knows about many publishers and many viewers, and the seam
where an external message broker would sit: publishers hand :class:`Envelope` objects to a
:class:`Broker` under a topic; the hub subscribes to the broker once per topic and copies
each envelope into the :class:`ClientQueue` of every local client of that topic. With
:class:`LocalBroker` that is all in one process; a broker client (Redis, NATS, MQTT) that
implements the same two methods lets several server processes share live streams, each
fanning out to its own clients.

Slow clients never slow anyone else: :meth:`ClientQueue.put` never waits. A message with a
``key`` replaces a message with the same key still waiting (superseded state: a handset's
status, a replay's position), counted as *coalesced*; when the queue is full the oldest
*droppable* message is dropped and counted; a client that takes nothing for
``stall_timeout_s`` while messages wait is *stalled* and its endpoint disconnects it.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import Protocol

from pydantic import BaseModel


@dataclass(frozen=True, slots=True)
class Envelope:
    """One serialised message and how a full queue may treat it."""

    text: str
    key: str | None = None  # a waiting message with the same key is replaced
    droppable: bool = True  # may be dropped when the queue is full

    @classmethod
    def of(cls, message: BaseModel, *, key: str | None = None,
           droppable: bool = True) -> Envelope:
        return cls(message.model_dump_json(), key, droppable)


Deliver = Callable[[Envelope], None]


class Broker(Protocol):
    """Moves envelopes from publishers to subscribers by topic (in order, per topic)."""

    def publish(self, topic: str, envelope: Envelope) -> None: ...

    def subscribe(self, topic: str, deliver: Deliver) -> Callable[[], None]:
        """Call ``deliver`` for every envelope published on ``topic``; returns an
        unsubscribe function."""
        ...


class LocalBroker:
    """The in-process broker: delivers synchronously, in the publisher's thread (the event
    loop's: publishers in other threads go through :meth:`Hub.publish_threadsafe`)."""

    def __init__(self) -> None:
        self._subscribers: dict[str, list[Deliver]] = {}

    def publish(self, topic: str, envelope: Envelope) -> None:
        for deliver in self._subscribers.get(topic, ()):
            deliver(envelope)

    def subscribe(self, topic: str, deliver: Deliver) -> Callable[[], None]:
        self._subscribers.setdefault(topic, []).append(deliver)

        def unsubscribe() -> None:
            listeners = self._subscribers.get(topic, [])
            if deliver in listeners:
                listeners.remove(deliver)

        return unsubscribe


@dataclass(slots=True)
class _Slot:
    text: str
    key: str | None
    droppable: bool
    dead: bool = False


@dataclass
class QueueStats:
    delivered: int = 0
    dropped: int = 0
    coalesced: int = 0


class ClientQueue:
    """What waits for one client: bounded, coalescing, never blocking the producer."""

    def __init__(self, maxsize: int, stall_timeout_s: float, *,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.maxsize = maxsize
        self.stall_timeout_s = stall_timeout_s
        self.stats = QueueStats()
        self._clock = clock
        self._items: deque[_Slot] = deque()
        self._droppable: deque[_Slot] = deque()  # the waiting droppable ones, oldest first
        self._dropped = 0  # dropped slots still in _items (take() skips them)
        self._keyed: dict[str, _Slot] = {}
        self._live = 0
        self._ready = asyncio.Event()
        self._room = asyncio.Event()
        self._room.set()
        self._progress = clock()
        self.closed = False

    def __len__(self) -> int:
        return self._live

    def put(self, envelope: Envelope) -> None:
        """Queue ``envelope`` (replacing a waiting one with its key); never waits."""
        if self.closed:
            return
        if envelope.key is not None:
            waiting = self._keyed.get(envelope.key)
            if waiting is not None:
                waiting.text = envelope.text
                self.stats.coalesced += 1
                return
        if self._live >= self.maxsize:
            self._drop_oldest()
        if self._live == 0:
            self._progress = self._clock()  # the stall clock starts when something waits
        slot = _Slot(envelope.text, envelope.key, envelope.droppable)
        self._items.append(slot)
        if slot.droppable:
            self._droppable.append(slot)
        if slot.key is not None:
            self._keyed[slot.key] = slot
        self._live += 1
        self._ready.set()
        if self._live > self.maxsize // 2:
            self._room.clear()

    def _drop_oldest(self) -> None:
        """Drop the oldest droppable message, in constant time however long the queue (a
        slow client's, a flooding one's): its slot leaves the line at the next take, or
        when the dropped ones outnumber the queue's size."""
        if not self._droppable:
            return
        self._kill(self._droppable.popleft())
        self.stats.dropped += 1
        self._dropped += 1
        if self._dropped > self.maxsize:
            self._items = deque(slot for slot in self._items if not slot.dead)
            self._dropped = 0

    def _kill(self, slot: _Slot) -> None:
        slot.dead = True
        self._live -= 1
        if slot.key is not None and self._keyed.get(slot.key) is slot:
            del self._keyed[slot.key]

    def take(self) -> str | None:
        """The next waiting message, or None."""
        while self._items:
            slot = self._items.popleft()
            if slot.dead:
                self._dropped -= 1
                continue
            if slot.droppable:
                self._droppable.popleft()  # the oldest waiting: older ones were dropped
            self._kill(slot)
            if self._live <= self.maxsize // 2:
                self._room.set()
            return slot.text
        self._ready.clear()
        return None

    def take_many(self, limit: int) -> list[str]:
        """Up to ``limit`` waiting messages (fewer when fewer wait)."""
        out: list[str] = []
        while len(out) < limit:
            text = self.take()
            if text is None:
                break
            out.append(text)
        return out

    async def get(self) -> str:
        """Wait for the next message."""
        while True:
            text = self.take()
            if text is not None:
                return text
            if self.closed:
                raise asyncio.CancelledError("the queue is closed")
            await self._ready.wait()

    def sent(self, count: int = 1) -> None:
        """The client took ``count`` messages: progress for the stall check."""
        self.stats.delivered += count
        self._progress = self._clock()

    def stalled(self) -> bool:
        """Messages wait and the client has taken none for ``stall_timeout_s``."""
        return self._live > 0 and self._clock() - self._progress > self.stall_timeout_s

    async def wait_for_room(self) -> None:
        """Wait until the queue is at most half full (for producers that may wait: a
        replay as fast as possible is paced by its one client)."""
        await self._room.wait()

    def close(self) -> None:
        self.closed = True
        self._ready.set()
        self._room.set()


@dataclass
class _Topic:
    clients: set[ClientQueue] = field(default_factory=set)
    unsubscribe: Callable[[], None] | None = None


class Hub:
    """Local clients per topic, fed from the broker."""

    def __init__(self, broker: Broker | None = None, *, queue_size: int = 1024,
                 stall_timeout_s: float = 5.0) -> None:
        self.broker: Broker = broker or LocalBroker()
        self.queue_size = queue_size
        self.stall_timeout_s = stall_timeout_s
        self._topics: dict[str, _Topic] = {}
        self._loop: asyncio.AbstractEventLoop | None = None
        #: Clients disconnected because they stalled, overflowed or flooded, by reason.
        self.disconnected: dict[str, int] = {"stalled": 0, "overflow": 0, "flooding": 0}

    def bind(self, loop: asyncio.AbstractEventLoop) -> None:
        """The event loop that owns the queues (for :meth:`publish_threadsafe`)."""
        self._loop = loop

    def new_queue(self) -> ClientQueue:
        return ClientQueue(self.queue_size, self.stall_timeout_s)

    def attach(self, topic: str, queue: ClientQueue | None = None) -> ClientQueue:
        """A queue receiving every envelope published on ``topic`` from now on."""
        queue = queue or self.new_queue()
        entry = self._topics.setdefault(topic, _Topic())
        if entry.unsubscribe is None:
            entry.unsubscribe = self.broker.subscribe(topic, partial(self._fan, topic))
        entry.clients.add(queue)
        return queue

    def detach(self, topic: str, queue: ClientQueue) -> None:
        queue.close()
        entry = self._topics.get(topic)
        if entry is None:
            return
        entry.clients.discard(queue)
        if not entry.clients and entry.unsubscribe is not None:
            entry.unsubscribe()
            del self._topics[topic]

    def clients(self, topic: str) -> int:
        entry = self._topics.get(topic)
        return len(entry.clients) if entry else 0

    def publish(self, topic: str, envelope: Envelope) -> None:
        """Publish from the event loop's thread."""
        self.broker.publish(topic, envelope)

    def publish_many(self, topic: str, envelopes: list[Envelope]) -> None:
        for envelope in envelopes:
            self.broker.publish(topic, envelope)

    def publish_threadsafe(self, topic: str, envelopes: list[Envelope]) -> None:
        """Publish from any thread (a device reader): handed to the event loop."""
        loop = self._loop
        if loop is None or loop.is_closed():
            return
        with contextlib.suppress(RuntimeError):  # the loop closed meanwhile
            loop.call_soon_threadsafe(self.publish_many, topic, envelopes)

    def _fan(self, topic: str, envelope: Envelope) -> None:
        entry = self._topics.get(topic)
        if entry is None:
            return
        for queue in entry.clients:
            queue.put(envelope)
