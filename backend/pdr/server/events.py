"""The pipeline's events (:mod:`pdr.pipeline.tracker`) as WebSocket messages.

The step fields are exactly those of ``pdr analyze --json`` (:func:`~pdr.pipeline.analyze.
step_json`), so a client can compare a replayed track with an analysis field by field.
Long heading and signal series (a catch-up over an hour) are split into messages of at
most :data:`HEADING_POINTS` points.
"""

from __future__ import annotations

from collections.abc import Iterator

from ..pipeline.analyze import step_json
from ..pipeline.tracker import DisturbanceEvent, Event, HeadingSeries, SignalSeries, StepEvent
from .messages import DisturbanceMessage, HeadingMessage, SignalMessage, StepMessage

#: Most points in one heading message.
HEADING_POINTS = 2000

TrackMessage = StepMessage | HeadingMessage | SignalMessage | DisturbanceMessage


#: The step fields a message carries (a test checks that they are all of ``step_json``'s; a
#: field the pipeline adds is left out here, not a crash, until the message has it too).
_STEP_FIELDS = frozenset(StepMessage.model_fields)


def step_message(step: StepEvent, *, run: int, handset: str | None = None,
                 catch_up: bool = False, received_at: float | None = None) -> StepMessage:
    fields = {k: v for k, v in step_json(step).items() if k in _STEP_FIELDS}
    return StepMessage(run=run, handset=handset, catch_up=catch_up, received_at=received_at,
                       **fields)


def heading_messages(series: HeadingSeries, *, run: int, handset: str | None = None,
                     catch_up: bool = False) -> Iterator[HeadingMessage]:
    for begin in range(0, len(series.t), HEADING_POINTS):
        end = begin + HEADING_POINTS
        yield HeadingMessage(
            run=run, handset=handset, catch_up=catch_up, t=series.t[begin:end],
            heading_deg=series.heading_deg[begin:end],
            compass_deg=None if series.compass_deg is None else series.compass_deg[begin:end],
            gyro_deg=None if series.gyro_deg is None else series.gyro_deg[begin:end])


def signal_messages(series: SignalSeries, *, run: int, handset: str | None = None,
                    catch_up: bool = False) -> Iterator[SignalMessage]:
    for begin in range(0, len(series.t), HEADING_POINTS):
        end = begin + HEADING_POINTS
        yield SignalMessage(run=run, handset=handset, catch_up=catch_up,
                            t=series.t[begin:end], vertical_acc=series.vertical_acc[begin:end])


def disturbance_message(event: DisturbanceEvent, *, run: int, handset: str | None = None,
                        catch_up: bool = False) -> DisturbanceMessage:
    return DisturbanceMessage(run=run, handset=handset, catch_up=catch_up, t=event.t,
                              index=event.index, disturbed=event.disturbed,
                              level=event.level)


def track_messages(events: list[Event], *, run: int, handset: str | None = None,
                   catch_up: bool = False, received_at: float | None = None
                   ) -> list[TrackMessage]:
    """Messages for ``events``, in order."""
    out: list[TrackMessage] = []
    for event in events:
        if isinstance(event, StepEvent):
            out.append(step_message(event, run=run, handset=handset, catch_up=catch_up,
                                    received_at=received_at))
        elif isinstance(event, DisturbanceEvent):
            out.append(disturbance_message(event, run=run, handset=handset, catch_up=catch_up))
        elif isinstance(event, HeadingSeries) and event.t:
            out.extend(heading_messages(event, run=run, handset=handset, catch_up=catch_up))
        elif isinstance(event, SignalSeries) and event.t:
            out.extend(signal_messages(event, run=run, handset=handset, catch_up=catch_up))
    return out
