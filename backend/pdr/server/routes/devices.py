"""Devices: serial ports, and iNEMO boards connected as named live handsets.

``POST /api/devices`` opens a board on a serial port (``port``), or starts an emulated board
on a pseudo-terminal that plays a stored recording in a loop (``emulate``), and runs it as
a live handset; its samples are recorded to a GUI log. ``DELETE`` disconnects it and keeps
the log as a stored recording. ``PUT .../settings`` applies new settings from that moment;
``POST .../fix`` says where the handset is now (a point, or a checkpoint of its map, like a
beacon of an existing positioning system): its track goes on from there. ``POST .../rerun``
runs the pipeline over what the handset recorded so far, with those fixes.

A port must resolve to a path matching ``PDR_DEVICE_PORTS`` (serial devices and
pseudo-terminals by default); URLs (``socket://``, ``rfc2217://``) are refused.
"""

from __future__ import annotations

import asyncio
import dataclasses
import os
import re
from pathlib import Path
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body, status
from fastapi.responses import Response
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, StrictBool, model_validator

from ... import maps
from ...analysis_inputs import Inputs, analysis_json
from ...inemo.emulator import Emulator
from ...maps import MapError
from ...pipeline.mounting import MOUNTINGS, mounting_matrix
from ...settings import validate_tree, with_changes
from .. import live_logs
from ..analysis import (
    AnalysisBody,
    Finite,
    StoreId,
    analysis_slot,
    checked_fixes,
    live_inputs,
    map_of,
    resolve,
    truth_of,
)
from ..auth import Operator
from ..catalog import check_readable, dumps
from ..handset import HandsetFacts, HandsetSetup
from ..messages import AlarmKind, HandsetState
from ..problems import ApiError, responses
from ..services import AppServices, Services
from ..settings_input import parse_settings
from .recordings import RecordingOut

router = APIRouter(prefix="/devices", tags=["devices"])

HandsetName = Annotated[str, Field(min_length=1, max_length=40,
                                   pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")]


class SerialPortOut(BaseModel):
    device: str
    description: str
    hwid: str


def _json_integer(value: object) -> object:
    """``value`` if it is a JSON integer (lax validation took ``true`` for 1)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError("must be a whole JSON number, one of 1, 10, 25, 30, 50, 100, 400")
    return value


class ConnectBody(AnalysisBody):
    """A board to connect: on ``port``, or an emulator playing the recording ``emulate``."""

    model_config = ConfigDict(extra="forbid")

    name: HandsetName
    port: str | None = Field(default=None, min_length=1, max_length=300,
                             description="Serial port path, e.g. /dev/ttyACM0.")
    emulate: StoreId | None = Field(default=None, description="Recording to play on an "
                                    "emulated board instead of a port; a simulated walk "
                                    "starts where it started unless ``start`` says.")
    rate_hz: Annotated[Literal[1, 10, 25, 30, 50, 100, 400],
                       BeforeValidator(_json_integer)] = Field(default=50)
    mounting: str = Field(default="inemo-waist", max_length=40,
                          description=f"One of {', '.join(sorted(MOUNTINGS))}.")
    record: StrictBool = Field(default=True, description="Record to a GUI log.")

    @model_validator(mode="after")
    def _one_source(self) -> ConnectBody:
        if (self.port is None) == (self.emulate is None):
            raise ValueError("give exactly one of 'port' and 'emulate'")
        if self.fixes is not None:
            raise ValueError("a handset's position is fixed with POST /api/devices/{name}/fix")
        if self.mounting not in MOUNTINGS:
            raise ValueError(f"mounting must be one of {', '.join(sorted(MOUNTINGS))}")
        return self


class SettingsBody(BaseModel):
    """New settings for a handset: a saved profile's, a partial tree, or a tree over a
    profile."""

    model_config = ConfigDict(extra="forbid")

    settings: dict[str, Any] | None = Field(
        default=None, description="Partial tree over the handset's settings (over "
        "``profile``'s, when one is given).")
    profile: StoreId | None = Field(
        default=None, description="Run with this saved profile's settings, as saved now; "
        "the handset's state names it from then on.")

    @model_validator(mode="after")
    def _something(self) -> SettingsBody:
        if self.settings is None and self.profile is None:
            raise ValueError("give 'settings', 'profile' or both")
        return self


class DisconnectOut(BaseModel):
    handset: HandsetState
    recording: RecordingOut | None = Field(description="The stored recording of the session.")
    fixes: list[tuple[float, float, float]] = Field(
        default_factory=list, description="The session's position fixes [t, x, y], to "
        "analyse the recording with (its clock).")
    note: str | None = Field(default=None, description="Why there is no recording, when "
                             "there was a log.")


class FixBody(BaseModel):
    """Where a handset is now: a point of the map, or one of its checkpoints."""

    model_config = ConfigDict(extra="forbid")

    x: Finite | None = None
    y: Finite | None = None
    checkpoint: str | None = Field(default=None, min_length=1, max_length=80,
                                   description="A checkpoint of the handset's map (or of "
                                   "``map``), like a beacon of an existing system.")
    map: StoreId | None = Field(default=None, description="The map of the checkpoint "
                                "(default: the one the handset was connected with).")
    id: str | None = Field(default=None, min_length=1, max_length=64,
                           pattern=r"^[A-Za-z0-9_-]+$",
                           description="The client's name for this fix: the same fix sent "
                           "again with it (after a 504, or an answer lost) is taken once.")

    @model_validator(mode="after")
    def _one_place(self) -> FixBody:
        point = self.x is not None, self.y is not None
        if point[0] != point[1]:
            raise ValueError("give both 'x' and 'y'")
        if point[0] == (self.checkpoint is not None):
            raise ValueError("give either 'x' and 'y', or 'checkpoint'")
        return self


def _checked_port(pattern: str, port: str) -> str:
    """The port if it exists and its resolved path matches ``pattern`` (422 otherwise)."""
    if "://" in port or not port.startswith("/"):
        raise ApiError(422, "the port must be an absolute device path", field="port")
    resolved = os.path.realpath(port)
    if not _may_open(pattern, resolved):
        raise ApiError(422, f"{port!r} is not a serial port this server may open "
                       "(PDR_DEVICE_PORTS)", field="port")
    if not Path(resolved).exists():
        raise ApiError(422, f"no such port: {port!r}", field="port")
    return port


@router.get("/ports", summary="Serial ports on this machine")
def list_ports(services: Services) -> list[SerialPortOut]:
    """The serial ports this server may open (``PDR_DEVICE_PORTS``), the stable names udev
    gives a board (``/dev/serial/by-id/…``, which a replugged board keeps) first."""
    from serial.tools import list_ports as lp

    found = []
    for p in lp.comports(include_links=True):
        target = os.path.realpath(p.device)
        if _may_open(services.config.device_ports, target):
            found.append(SerialPortOut(device=p.device, hwid=p.hwid or "",
                                       description=_described(p.device, target, p.description)))
    return sorted(found, key=lambda p: not p.device.startswith("/dev/serial/by-id/"))


def _may_open(pattern: str, resolved: str) -> bool:
    """Whether ``PDR_DEVICE_PORTS`` (``pattern``, anchored or not) takes a resolved path."""
    return re.fullmatch(pattern.removeprefix("^").removesuffix("$"), resolved) is not None


def _described(device: str, target: str, description: str | None) -> str:
    """A port's description; a link's names the device it points to (``target``)."""
    text = description if description and description != "n/a" else ""
    if target != device:
        text = f"{text} (link to {target})" if text else f"link to {target}"
    return text


@router.get("", summary="Connected handsets")
def list_handsets(services: Services) -> list[HandsetState]:
    live = services.live
    return [live.state(name) for name in live.names]


@router.get("/{name}", summary="One handset's status", responses=responses(404))
def get_handset(services: Services, name: str) -> HandsetState:
    return services.live.state(name)


@router.post("", status_code=status.HTTP_201_CREATED, summary="Connect a handset",
             responses=responses(401, 409, 422))
async def connect(services: Services, _: Operator, body: ConnectBody) -> HandsetState:
    """Open the board, start acquisition and the handset's pipeline."""
    inputs = await asyncio.to_thread(live_inputs, services.store, body)
    emulator = None
    if body.emulate is not None:
        inputs = await asyncio.to_thread(_walk_start, services, body, inputs)
        emulator = await asyncio.to_thread(_start_emulator, services, body.emulate)
        port = emulator.path
    else:
        assert body.port is not None
        port = _checked_port(services.config.device_ports, body.port)
    return await services.live.connect(port, body.rate_hz, _setup(body, inputs),
                                       record=body.record, emulator=emulator,
                                       profile=body.profile)


def _setup(body: ConnectBody, inputs: Inputs) -> HandsetSetup:
    return HandsetSetup(name=body.name, settings=inputs.settings, mounting=body.mounting,
                        start=inputs.start, heading_deg=inputs.heading_deg,
                        walls=None if inputs.walls is None else inputs.walls.tolist(),
                        map_id=body.map)


def _walk_start(services: Services, body: ConnectBody, inputs: Inputs) -> Inputs:
    """An emulated board playing a simulated walk starts where the walk started, as its
    analysis does (its ground truth's start and heading), unless the request says where."""
    assert body.emulate is not None
    truth = truth_of(services.store.recording_path(services.catalog.row(body.emulate)))
    if truth is None:
        return inputs
    start = inputs.start if body.start is not None else (truth.start.x, truth.start.y)
    heading = body.heading_deg if body.heading_deg is not None or body.start is not None \
        else truth.start.heading_deg
    return dataclasses.replace(inputs, start=start, heading_deg=heading)


def _start_emulator(services: Services, rec_id: str) -> Emulator:
    _, recording = services.catalog.load(rec_id)
    emulator = Emulator(recording, loop=True)
    emulator.start()
    return emulator


@router.delete("/{name}", summary="Disconnect a handset; its recording is kept",
               responses=responses(401, 404, 504))
async def disconnect(services: Services, _: Operator, name: str) -> DisconnectOut:
    fixes = services.live.fixes(name)
    state, facts = await services.live.disconnect(name)
    row, note = await asyncio.to_thread(live_logs.keep, services.catalog, facts, fixes,
                                        profile=state.profile)
    return DisconnectOut(handset=state, recording=None if row is None else RecordingOut.of(row),
                         fixes=fixes, note=note)


@router.put("/{name}/settings", summary="New settings for a handset, from now on",
            responses=responses(401, 404, 422, 504))
async def change_settings(services: Services, _: Operator, name: str,
                          body: SettingsBody) -> HandsetState:
    facts = services.live.facts(name)
    base = validate_tree(facts.settings)
    if body.profile is not None:
        row = await asyncio.to_thread(services.store.profile, body.profile)
        if row is None:
            raise ApiError(422, f"no profile with id {body.profile!r}", field="profile")
        base = parse_settings(row.settings, base)
    settings = parse_settings(body.settings, base)
    site = await asyncio.to_thread(_site_of, services, facts)
    if site:  # the map's north and declination hold, as at connect (a preset dropped them)
        settings = with_changes(settings, site)
    mounting_matrix(settings.mounting, facts.mounting)  # refused here (422), not at a step
    await services.live.apply_settings(name, settings.model_dump(mode="json"), body.profile)
    return services.live.state(name)


@router.post("/{name}/fix", summary="The handset is here now: its track goes on from there",
             responses=responses(401, 404, 422, 504))
async def fix(services: Services, _: Operator, name: str, body: FixBody) -> HandsetState:
    """A position fix (a beacon crossed, an operator's word) holds from the handset's last
    sample: the handset is there at once, and its next step starts there. Re-runs of its
    recording take the fixes too."""
    facts = services.live.facts(name)
    x, y = (body.x, body.y) if body.checkpoint is None else \
        _checkpoint(services, facts, body.checkpoint, body.map)
    assert x is not None and y is not None
    return await services.live.fix(name, x, y, body.checkpoint, body.id)


@router.post("/{name}/alarms/{kind}/acknowledge", summary="An operator has seen an alarm",
             responses=responses(401, 404, 409))
async def acknowledge(services: Services, _: Operator, name: str,
                      kind: AlarmKind) -> HandsetState:
    """The handset's raised alarm ``kind`` is acknowledged for every viewer (an ``alarm``
    message with ``acknowledged`` goes out); 409 when it is not raised. Raised again after
    it cleared, it needs a new acknowledgement. On the event loop (async), as the monitor
    and the hub's queues are."""
    return services.live.acknowledge(name, kind)


def _site_of(services: AppServices, facts: HandsetFacts) -> dict[str, object]:
    """What the handset's map sets for the pipeline (its north, the site's declination);
    nothing when it has no map, or its map is gone or unreadable."""
    row = services.store.map(facts.map_id) if facts.map_id is not None else None
    if row is None:
        return {}
    try:
        return maps.site_settings(map_of(row))
    except ApiError:
        return {}


def _checkpoint(services: AppServices, facts: HandsetFacts, name: str,
                map_id: str | None) -> tuple[float, float]:
    """Where checkpoint ``name`` of ``map_id`` (default: the handset's map) is; 422 when
    there is no such map or checkpoint."""
    chosen = map_id or facts.map_id
    if chosen is None:
        raise ApiError(422, f"the handset {facts.name!r} has no map; name one with 'map'",
                       field="map")
    row = services.store.map(chosen)
    if row is None:
        detail = f"no map with id {chosen!r}" if map_id else \
            f"the map {chosen!r} the handset was connected with has been deleted; name " \
            "another with 'map'"
        raise ApiError(422, detail, field="map")
    try:
        point = map_of(row).checkpoint(name)
    except MapError as error:
        raise ApiError(422, str(error), field="checkpoint") from None
    return point.x, point.y


@router.post("/{name}/rerun", summary="Re-run a handset's history from its recording",
             response_model=dict[str, Any], responses=responses(404, 409, 422))
async def rerun(services: Services, name: str,
                body: Annotated[AnalysisBody | None, Body()] = None) -> Response:
    """The analysis (as ``POST /api/recordings/{id}/analysis``) of what the handset has
    recorded so far (up to half a second behind), with the given settings (default: the
    handset's current ones), its map and its position fixes. It waits for a slot as
    analyses do."""
    facts = services.live.facts(name)
    fixes = services.live.fixes(name)
    if facts.log_path is None:
        raise ApiError(409, f"the handset {name!r} is not being recorded")
    async with analysis_slot():
        text = await asyncio.to_thread(_rerun, services, body or AnalysisBody(), facts, fixes)
    return Response(text, media_type="application/json")


def _rerun(services: AppServices, body: AnalysisBody, facts: HandsetFacts,
           fixes: list[tuple[float, float, float]]) -> str:
    assert facts.log_path is not None
    path = Path(facts.log_path)
    recording = check_readable(path, "auto", path.name)
    notes = []
    if body.map is None and facts.map_id is not None and \
            services.store.map(facts.map_id) is None:
        notes.append(f"The map {facts.map_id!r} the handset was connected with has been "
                     "deleted: re-run without it (no map matching), so the track may differ "
                     "from the live one.")
        facts = dataclasses.replace(facts, map_id=None)
    if body.fixes is not None:
        checked_fixes(recording, body.fixes)
    inputs = resolve(services.store, _as_handset(body, facts, fixes), recording)
    if inputs.settings.mounting.preset == "auto":  # a GUI log declares no mounting
        inputs = dataclasses.replace(inputs, settings=with_changes(
            inputs.settings, {"mounting": {"preset": facts.mounting}}))
    data = analysis_json(recording, inputs)
    data["summary"]["notes"].extend(notes)
    return dumps(data)


def _as_handset(request: AnalysisBody, facts: HandsetFacts,
                fixes: list[tuple[float, float, float]]) -> AnalysisBody:
    """A re-run's request: what it leaves open is as the handset has it."""
    changes: dict[str, Any] = {}
    if request.settings is None and request.profile is None:
        changes["settings"] = facts.settings
    if request.start is None:
        changes["start"] = tuple(facts.start)
    if request.heading_deg is None:
        changes["heading_deg"] = facts.heading0_deg
    if request.map is None:  # its walls matched the live track
        changes["map"] = facts.map_id
    if request.fixes is None:
        changes["fixes"] = fixes
    return request.model_copy(update=changes)
