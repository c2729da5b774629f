"""One live handset: a board's device session through a tracker, into messages.

:meth:`Handset.pump` reads what the port has buffered (the session records it to a GUI log
as it arrives), feeds it to the handset's tracker and returns the messages for the hub. It
never waits: the live worker (:mod:`.live_worker`) pumps every handset once per
``feed_interval_s``, so the interval trades latency (up to one interval) against pipeline
runs (each costs about the same whatever the number of samples in it).

New settings apply from the moment they are set: the next batch goes to a new tracker
(a new *run*) that starts where the handset is, with its current heading. A position fix
holds from the last sample received: the handset is there at once, and the tracker's
first step ending after that sample starts there (:meth:`Tracker.fix`); the server keeps
the fixes, so that a re-run of the recording takes them too.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import PdrError
from ..inemo.errors import DeviceError
from ..pipeline.mounting import mounting_matrix
from ..pipeline.tracker import Event, HeadingSeries, StepEvent, Tracker
from ..settings import Settings
from ..sources.base import Problem, SampleBatch, concat_batches
from ..sources.live import LiveSource
from . import fix_log
from .events import track_messages
from .hub import Envelope
from .messages import FixMessage, PositionMessage, ProblemMessage

#: The fix ids a handset remembers, to take a fix sent again once.
KEPT_FIX_IDS = 256

log = logging.getLogger("pdr.server.live")


@dataclass(frozen=True)
class HandsetSetup:
    """How a handset's pipeline starts; ``walls`` are map segments ``[x0, y0, x1, y1]``."""

    name: str
    settings: Settings
    mounting: str = "inemo-waist"
    start: tuple[float, float] = (0.0, 0.0)
    heading_deg: float | None = None
    walls: list[list[float]] | None = None
    position_interval_s: float = 1.0
    map_id: str | None = None


@dataclass
class HandsetFacts:
    """What the server knows of a handset at one moment (sent from the worker)."""

    name: str
    port: str
    connected_at: float
    run: int = 1
    x: float = 0.0
    y: float = 0.0
    heading_deg: float | None = None
    steps: int = 0
    distance_m: float = 0.0
    t: float | None = None
    last_sample_at: float | None = None
    last_step_at: float | None = None
    samples: int = 0
    lost_frames: int = 0
    port_lost: bool = False
    closed: bool = False
    #: The board is given up on (its port did not come back, a device error, a fault): not
    #: an operator's disconnect, which only closes it.
    gave_up: bool = False
    error: str | None = None
    log_path: str | None = None
    settings: dict[str, Any] = field(default_factory=dict)
    mounting: str = "inemo-waist"
    start: tuple[float, float] = (0.0, 0.0)
    heading0_deg: float | None = None
    map_id: str | None = None


class Handset:
    """A connected board and its pipeline (no thread of its own: see :meth:`pump`)."""

    def __init__(self, source: LiveSource, setup: HandsetSetup) -> None:
        self.source = source
        self.session = source.session
        self.setup = setup
        self.name = setup.name
        self._tracker = self._new_tracker(setup.settings, setup.start, setup.heading_deg)
        self._pending: Settings | None = None
        self._pending_fixes: list[tuple[float, float, float]] = []
        self._fix_ids: dict[str, tuple[float, float, float]] = {}  # by id, oldest first
        self._lock = threading.Lock()
        self._last_position = -math.inf
        self._closed = False  # facts.closed also says the port gave up, or the worker did
        log = source.log_path
        self.facts = HandsetFacts(
            name=setup.name, port=self.session.path, connected_at=time.time(),
            x=setup.start[0], y=setup.start[1], heading_deg=setup.heading_deg,
            log_path=None if log is None else str(log),
            settings=setup.settings.model_dump(mode="json"), mounting=setup.mounting,
            start=setup.start, heading0_deg=setup.heading_deg, map_id=setup.map_id)
        if log is not None:
            fix_log.write_session(log, setup.mounting, start=setup.start,
                                  heading_deg=setup.heading_deg, map_id=setup.map_id)

    def apply_settings(self, settings: Settings) -> None:
        """Use ``settings`` from the next batch on."""
        with self._lock:
            self._pending = settings
            self.facts.settings = settings.model_dump(mode="json")

    def fix(self, x: float, y: float, checkpoint: str | None = None,
            fix_id: str | None = None) -> tuple[tuple[float, float, float], list[Envelope]]:
        """The handset is at ``(x, y)`` now (as of its last sample): the fix ``(t, x, y)``
        and the messages saying so. A ``fix_id`` taken already (the request sent again)
        gives that fix back, with no messages, and is not taken again."""
        if fix_id is not None and fix_id in self._fix_ids:
            return self._fix_ids[fix_id], []
        facts = self.facts
        with self._lock:
            t = facts.t if facts.t is not None else 0.0  # before any sample: the first step
            moved = math.hypot(facts.x - x, facts.y - y)
            self._pending_fixes.append((t, x, y))
            facts.x, facts.y = x, y
        if facts.log_path is not None:
            fix_log.append(facts.log_path, (t, x, y))
        if fix_id is not None:
            self._fix_ids[fix_id] = (t, x, y)
            while len(self._fix_ids) > KEPT_FIX_IDS:  # the oldest go first
                del self._fix_ids[next(iter(self._fix_ids))]
        fixed = FixMessage(handset=self.name, run=facts.run, t=t, x=x, y=y, moved_m=moved,
                           checkpoint=checkpoint)
        position = PositionMessage(handset=self.name, run=facts.run, t=t, x=x, y=y,
                                   heading_deg=facts.heading_deg)
        return (t, x, y), [Envelope.of(fixed, droppable=False),
                           Envelope.of(position, key=f"position:{self.name}")]

    @property
    def reconnecting(self) -> bool:
        return self.session.state == "reconnecting"

    def close(self) -> None:
        """Stop the board, close the port and the recording (idempotent)."""
        if self._closed:
            return
        self._closed = self.facts.closed = True
        try:
            self.session.close()
        except (PdrError, OSError) as exc:
            self.facts.error = str(exc)

    # --- reading ----------------------------------------------------------------------------

    def pump(self) -> list[Envelope]:
        """Read what has arrived (without waiting), run the pipeline, return the messages."""
        try:
            events = self.session.poll(0.0)
        except DeviceError as exc:
            self.facts.error = str(exc)
            self.facts.closed = self.facts.gave_up = True
            return [self._problem("device_error", str(exc))]
        out = [self._on_problem(e) for e in events if isinstance(e, Problem)]
        batches = [e for e in events if isinstance(e, SampleBatch)]
        if batches:
            out += self._feed(batches[0] if len(batches) == 1 else concat_batches(batches))
        return out

    def _feed(self, batch: SampleBatch) -> list[Envelope]:
        received_at = time.time()
        facts = self.facts
        facts.last_sample_at = received_at
        facts.samples += len(batch)
        facts.t = batch.t_end
        facts.port_lost = False
        with self._lock:
            settings, self._pending = self._pending, None
            fixes, self._pending_fixes = self._pending_fixes, []
        refused = self._apply(settings, batch.t_end) if settings is not None else []
        try:
            for t, x, y in fixes:
                self._tracker.fix(t, x, y)
            events = self._tracker.feed(batch.t, batch.acc, batch.gyro, batch.mag)
        except PdrError as exc:
            return [*refused, self._problem("pipeline_error", str(exc), t=batch.t_end)]
        except Exception as exc:  # a fault of the pipeline must not end the acquisition
            log.exception("handset %s: the pipeline failed on a batch", self.name)
            return [*refused, self._problem("pipeline_error", f"the pipeline failed "
                                            f"({type(exc).__name__}: {exc})", t=batch.t_end)]
        self._account(events, received_at)
        # the heading goes out in the position messages, not as heading messages
        out = [*refused, *(Envelope.of(m) for m in track_messages(
            [e for e in events if not isinstance(e, HeadingSeries)], run=facts.run,
            handset=self.name, received_at=received_at))]
        position = self._position(received_at)
        if position is not None:
            out.append(position)
        return out

    def _apply(self, settings: Settings, t: float) -> list[Envelope]:
        """A new run with ``settings``; settings it cannot use leave the current run going,
        with a problem saying why."""
        facts = self.facts
        refused: list[Envelope] = []
        try:
            self._tracker = self._new_tracker(settings, (facts.x, facts.y), facts.heading_deg)
            facts.run += 1
        except Exception as exc:  # a refused run must not end the handset
            refused.append(self._problem("settings_refused", f"the new settings were not "
                                         f"applied: {exc}", t=t))
        with self._lock:
            if self._pending is None:  # nothing newer asked for: say what is in use
                facts.settings = self._tracker.settings.model_dump(mode="json")
        return refused

    def _account(self, events: list[Event], received_at: float) -> None:
        facts = self.facts
        for event in events:
            if isinstance(event, StepEvent):
                facts.x, facts.y = event.x, event.y
                facts.heading_deg = event.heading_deg
                facts.steps += 1
                facts.distance_m += event.length_m
                facts.last_step_at = received_at
            elif isinstance(event, HeadingSeries) and event.heading_deg:
                facts.heading_deg = event.heading_deg[-1]

    def _position(self, now: float) -> Envelope | None:
        interval = self.setup.position_interval_s
        facts = self.facts
        if interval <= 0 or now - self._last_position < interval or facts.t is None:
            return None
        self._last_position = now
        message = PositionMessage(handset=self.name, run=facts.run, t=facts.t, x=facts.x,
                                  y=facts.y, heading_deg=facts.heading_deg)
        return Envelope.of(message, key=f"position:{self.name}")

    def _on_problem(self, problem: Problem) -> Envelope:
        if problem.kind == "lost_frames":
            self.facts.lost_frames += problem.count
        elif problem.kind == "disconnected":
            self.facts.port_lost = True
            self.facts.error = problem.message
        elif problem.kind == "device_error":
            self.facts.error = problem.message
        elif problem.kind == "reconnected":
            self.facts.port_lost = False
            self.facts.error = None
        return self._problem(problem.kind, problem.message, t=problem.t)

    def _problem(self, kind: str, message: str, *, t: float | None = None) -> Envelope:
        return Envelope.of(ProblemMessage(kind=kind, message=message, t=t, handset=self.name),
                           key=f"problem:{self.name}:{kind}")

    def _new_tracker(self, settings: Settings, start: tuple[float, float],
                     heading_deg: float | None) -> Tracker:
        import numpy as np

        info = self.source.info
        walls = None if self.setup.walls is None else np.asarray(self.setup.walls, dtype=float)
        matrix = mounting_matrix(settings.mounting, self.setup.mounting)
        # live: the latest heading is enough (for positions), and no signal series
        return Tracker(settings, float(self.session.mode.effective_rate_hz), matrix,
                       has_gyro=info.has_gyro, has_mag=info.has_mag, start=start,
                       heading_deg=heading_deg, walls=walls, heading_interval_s=0.5,
                       signal_interval_s=0.0)


def log_name(facts: HandsetFacts) -> str | None:
    """The name of the log a handset is recorded to (not its path on the server)."""
    return None if facts.log_path is None else Path(facts.log_path).name
