"""Every message that crosses a WebSocket: one typed model per ``type``, with a version.

Server to client (:data:`ServerMessage`): ``session``, ``run``, ``rewind``, ``step``,
``heading``, ``signal``, ``disturbance``, ``status`` and ``problem`` on a replay; ``snapshot``,
``handset``, ``step``, ``position``, ``alarm`` and ``problem`` on the live stream; ``stream``
(what the server dropped for this client) on both. Client to server
(:data:`ClientMessage`): ``play``, ``pause``, ``seek``, ``speed``, ``settings``.

Every message carries ``version`` (:data:`VERSION`); a change that breaks a client bumps
it. Units are the pipeline's: seconds of the recording's (or the live session's) clock,
metres in the map frame, degrees clockwise from the map's +y axis.

``python -m pdr.server.messages [PATH]`` writes the JSON Schema of both unions to PATH
(default ``frontend/src/api/messages.schema.json``), for the front end's types.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any, Final, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter

#: The version of the message schema.
VERSION: Final = 1

Finite = Annotated[float, Field(allow_inf_nan=False)]


class _Message(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    version: Literal[1] = Field(default=VERSION, description="Schema version.")


class _Tracked(_Message):
    """Fields shared by the pipeline's events."""

    run: int = Field(description="Which run of the pipeline (a new one per settings change).")
    handset: str | None = Field(default=None, description="The live handset; None on a replay.")
    catch_up: bool = Field(default=False, description="Re-sent history after a rewind or a "
                           "new run, not paced by the clock.")


# --- the pipeline's events ------------------------------------------------------------------


class StepMessage(_Tracked):
    """A detected step, its position, and the pipeline's reasoning about it."""

    type: Literal["step"] = "step"
    index: int
    t: float = Field(description="End of the step (s).")
    t_start: float
    x: float = Field(description="Position after the step (m).")
    y: float
    dr_x: float | None = Field(default=None, description="Dead-reckoned position before map "
                               "matching (m); equal to x, y without a map.")
    dr_y: float | None = None
    length_m: float
    heading_deg: float = Field(description="The Kalman filter's heading.")
    compass_deg: float | None = None
    gyro_deg: float | None = None
    a_max: float
    a_min: float
    closed_by: str
    rate_difference_dps: float | None = None
    m2_uT: float | None = None
    m2_deviation_uT: float | None = None
    disturbance_level: Literal["low", "medium", "high"]
    rate_flag: bool
    disturbed: bool
    kalman_gain: float
    received_at: float | None = Field(default=None, description="Live only: wall clock (Unix "
                                      "s) when the server read the frames that completed it.")


class HeadingMessage(_Tracked):
    """Headings at a decimated rate (10 Hz), columnar, for plotting."""

    type: Literal["heading"] = "heading"
    t: list[float]
    heading_deg: list[float] = Field(description="Filtered heading.")
    compass_deg: list[float] | None = None
    gyro_deg: list[float] | None = None


class SignalMessage(_Tracked):
    """The smoothed, offset-free vertical acceleration the step detector saw (m/s², 50 Hz),
    columnar, for plotting against the thresholds (replays only)."""

    type: Literal["signal"] = "signal"
    t: list[float]
    vertical_acc: list[float]


class DisturbanceMessage(_Tracked):
    """The compass gate opened or closed at a step."""

    type: Literal["disturbance"] = "disturbance"
    t: float
    index: int
    disturbed: bool
    level: Literal["low", "medium", "high"]


class ProblemMessage(_Message):
    """Something the client should know: a bad message, lost frames, a device error."""

    type: Literal["problem"] = "problem"
    kind: str = Field(description="'bad_message', 'not_found', 'lost_frames', "
                      "'disconnected', 'reconnected', 'device_error', 'pipeline_error', ...")
    message: str
    t: float | None = None
    handset: str | None = None
    field: str | None = None


class StreamMessage(_Message):
    """This client's stream health: what was dropped or merged because it read too slowly."""

    type: Literal["stream"] = "stream"
    dropped: int = Field(description="Messages dropped since connecting.")
    coalesced: int = Field(description="Superseded state messages merged away.")
    queued: int = Field(description="Messages waiting now.")


# --- replay ---------------------------------------------------------------------------------


class RecordingSummary(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    id: str
    name: str
    format: str
    t0: float
    duration_s: float
    sample_rate_hz: float
    sensors: list[str]
    samples: int


class SessionMessage(_Message):
    """First message of a replay: what is replayed and how."""

    type: Literal["session"] = "session"
    recording: RecordingSummary
    run: int
    settings: dict[str, Any]
    start: tuple[float, float]
    heading_deg: float | None


class RunMessage(_Message):
    """A new run of the pipeline (new settings); the previous run's track stays valid for
    comparison; catch-up events of the new run up to ``t`` follow."""

    type: Literal["run"] = "run"
    run: int
    previous: int | None
    settings: dict[str, Any]
    t: float


class RewindMessage(_Message):
    """The current run restarts (a seek): drop its track; catch-up events up to ``t`` follow."""

    type: Literal["rewind"] = "rewind"
    run: int
    t: float


class StatusMessage(_Message):
    """Where a replay is: state, position in time and speed."""

    type: Literal["status"] = "status"
    state: Literal["playing", "paused", "ended"]
    t: float = Field(description="Position (s, the recording's clock).")
    t0: float
    t_end: float
    speed: float = Field(description="Factor of real time; 0: as fast as possible.")
    run: int
    dropped: int = 0


# --- live -----------------------------------------------------------------------------------

HandsetStatus = Literal["connecting", "online", "stale", "offline", "closed"]
AlarmKind = Literal["no_movement", "silent"]


class HandsetState(BaseModel):
    """What is known about one live handset now."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    port: str
    status: HandsetStatus
    run: int
    x: float
    y: float
    heading_deg: float | None
    steps: int
    distance_m: float
    t: float | None = Field(description="Session time of the last sample (s).")
    last_sample_at: float | None = Field(description="Wall clock of the last sample (Unix s).")
    last_step_at: float | None
    connected_at: float
    samples: int
    lost_frames: int
    alarms: list[AlarmKind]
    acknowledged: list[AlarmKind] = Field(
        default_factory=list, description="Its raised alarms an operator has acknowledged "
        "(for every viewer; a cleared alarm raised again is not).")
    recording: str | None = Field(default=None, description="Name of the log being recorded.")
    problem: str | None = Field(
        default=None, description="Why the board is not sending, when the server knows: "
        "the port vanished, another board answered there, it did not come back. Cleared "
        "when the board is back.")
    given_up: bool = Field(
        default=False, description="The server has stopped trying to reach the board (its "
        "port did not come back in time, or its live worker stopped): disconnect the "
        "handset and connect it again.")
    profile: str | None = Field(
        default=None, description="Id of the saved profile the handset runs with: the one "
        "it was connected with, or last given (PUT /api/devices/{name}/settings with "
        "'profile'); null for a preset or settings given otherwise.")


class HandsetMessage(_Message):
    """A handset's state changed (superseded by the next one for the same handset)."""

    type: Literal["handset"] = "handset"
    state: HandsetState


class PositionMessage(_Message):
    """A handset's latest position and heading (superseded by the next one)."""

    type: Literal["position"] = "position"
    handset: str
    run: int
    t: float
    x: float
    y: float
    heading_deg: float | None


class FixMessage(_Message):
    """A handset's position was fixed (a beacon crossed, an operator's word): its track goes
    on from ``x, y``."""

    type: Literal["fix"] = "fix"
    handset: str
    run: int
    t: float = Field(description="Session time the fix holds from (s): the last sample's.")
    x: float
    y: float
    moved_m: float = Field(description="How far the handset's position was from the fix.")
    checkpoint: str | None = Field(default=None, description="The map checkpoint, if named.")


class AlarmMessage(_Message):
    """An alarm was raised (``active``), acknowledged (``acknowledged``) or cleared."""

    type: Literal["alarm"] = "alarm"
    handset: str
    kind: AlarmKind
    active: bool
    since: float = Field(description="Wall clock (Unix s) when the condition began.")
    acknowledged: bool = Field(default=False, description="An operator acknowledged it: "
                               "sent again, still active, with this set.")
    message: str


class SnapshotMessage(_Message):
    """First message of the live stream: every handset's current state."""

    type: Literal["snapshot"] = "snapshot"
    handsets: list[HandsetState]


ServerMessage = Annotated[
    SessionMessage | RunMessage | RewindMessage | StepMessage | HeadingMessage
    | SignalMessage | DisturbanceMessage | StatusMessage | ProblemMessage | StreamMessage
    | SnapshotMessage | HandsetMessage | PositionMessage | FixMessage | AlarmMessage,
    Field(discriminator="type")]


# --- client to server -----------------------------------------------------------------------


class _Control(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    version: Literal[1] = VERSION


class PlayControl(_Control):
    type: Literal["play"]


class PauseControl(_Control):
    type: Literal["pause"]


class SeekControl(_Control):
    type: Literal["seek"]
    t: Finite = Field(description="Target (s, the recording's clock; clipped to its span).")


class SpeedControl(_Control):
    type: Literal["speed"]
    value: float = Field(ge=0.0, le=10000.0, description="Factor of real time; 0: as fast "
                         "as possible.")


class SettingsControl(_Control):
    type: Literal["settings"]
    settings: dict[str, Any] = Field(description="A partial settings tree over the run's.")


ClientMessage = Annotated[PlayControl | PauseControl | SeekControl | SpeedControl
                          | SettingsControl, Field(discriminator="type")]

SERVER_ADAPTER: TypeAdapter[ServerMessage] = TypeAdapter(ServerMessage)
CLIENT_ADAPTER: TypeAdapter[ClientMessage] = TypeAdapter(ClientMessage)


def json_schema() -> dict[str, Any]:
    """One JSON Schema document holding both unions (``$defs`` shared)."""
    server = SERVER_ADAPTER.json_schema(ref_template="#/$defs/{model}")
    client = CLIENT_ADAPTER.json_schema(ref_template="#/$defs/{model}")
    all_defs = {**server.pop("$defs", {}), **client.pop("$defs", {})}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "PDR console WebSocket messages",
        "description": (__doc__ or "").split("\n\n")[0],
        "version": VERSION,
        "$defs": {**all_defs, "ServerMessage": server, "ClientMessage": client},
    }


DEFAULT_SCHEMA_PATH = Path("frontend/src/api/messages.schema.json")


def write_schema(path: Path = DEFAULT_SCHEMA_PATH) -> Path:
    """Write :func:`json_schema` to ``path`` (folders created); returns the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(json_schema(), indent=2, sort_keys=True) + "\n",
                    encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    target = write_schema(Path(args[0]) if args else DEFAULT_SCHEMA_PATH)
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
