"""Analysis requests: which settings, start and heading, the result, and its cache.

A request names settings (a partial tree), a stored profile to lay them over, a start
position, an initial heading and a map. The inputs are resolved as ``pdr analyze`` resolves
its options, so that the result is the object ``pdr analyze --json`` prints for the same
recording (``recording.source`` is the recording's name):

1. settings: the preset (or the profile), with the request's settings over it;
2. a recording with a simulator's ground truth (``<stem>.truth.json``, kept beside it) takes
   the site and mounting the truth declares, and its true start and heading where the
   request gives none (``"truth": false`` ignores it); the result then carries the score
   against the truth;
3. a map's north and declination (over the settings, as ``--map``) and its walls for map
   matching;
4. the start: the request's, else a live handset's recording's (where the handset was
   connected, with its initial heading), else the first waypoint the recording declares,
   else the truth's, else (0, 0); with declared waypoints the result carries the Table 4.2
   row;
5. the request's position fixes ``[t, x, y]`` (by default the recording's own).

The result is computed once per recording, effective inputs and map revision, then served
from the store.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import logging
import sqlite3
import weakref
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, Strict, StrictBool

from .. import __version__, maps
from ..analysis_inputs import Inputs, analysis_json, check_fixes
from ..analysis_inputs import resolve as resolve_inputs
from ..calibration import StepLengthFit, fit_step_length
from ..errors import PipelineError
from ..samples import Recording
from ..settings import PRESETS, Settings, preset, with_changes
from ..simulate.truth import GroundTruth, TruthError, load_truth, truth_path
from .catalog import Catalog, dumps
from .problems import ApiError
from .settings_input import parse_settings
from .store import ID_PATTERN, MapRow, RecordingRow, Store

log = logging.getLogger("pdr.server")

#: A JSON number (not a string of digits, not true or false: lax validation reads "90" as
#: 90 and true as 1), finite and within a million.
Finite = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
#: A time on a recording's clock (s): some formats keep the Unix time.
Time = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e10, le=1e10)]
StoreId = Annotated[str, Field(pattern=ID_PATTERN)]


class AnalysisBody(BaseModel):
    """What to run: all optional (defaults: the default preset, the recording's start)."""

    model_config = ConfigDict(extra="forbid")

    settings: dict[str, Any] | None = Field(default=None, description="Partial settings tree.")
    profile: StoreId | None = Field(default=None, description="Profile to start from.")
    start: tuple[Finite, Finite] | None = Field(default=None, description="Start (x, y) in "
                                                "metres; default: where a live handset's "
                                                "recording was connected, else the first "
                                                "waypoint the recording declares, or its "
                                                "ground truth's start, else (0, 0).")
    heading_deg: Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-360.0,
                                                  le=360.0)] | None = \
        Field(default=None, description="Initial heading, degrees clockwise from +y; default: "
              "a live handset's recording's (if it was given one), the ground truth's, else "
              "the compass's.")
    map: StoreId | None = Field(default=None, description="Map whose north, declination and "
                                "walls apply.")
    truth: StrictBool = Field(default=True, description="Use the recording's ground truth "
                              "(site, mounting, start; a score) when it has one.")
    fixes: list[tuple[Time, Finite, Finite]] | None = Field(
        default=None, max_length=10000,
        description="Known positions [t, x, y] (s on the recording's clock, metres): the "
        "first step ending after t starts at x, y (beacons crossed, an operator's word). "
        "Default: the recording's own (a live session's fixes); [] for none.")


def base_settings(store: Store, body: AnalysisBody) -> Settings:
    """The request's settings over the preset or profile (step 1)."""
    base: Settings | None = None
    if body.profile is not None:
        profile = store.profile(body.profile)
        if profile is None:
            raise ApiError(422, f"no profile with id {body.profile!r}", field="profile")
        base = parse_settings(profile.settings)
    changes = dict(body.settings or {})
    if "preset" in changes:
        base = parse_settings({"preset": changes.pop("preset")})
    return parse_settings(changes, base)


def resolve(store: Store, body: AnalysisBody, recording: Recording,
            truth: GroundTruth | None = None) -> Inputs:
    """Every input of a run over ``recording`` (steps 1 to 4 of the module docstring)."""
    floor = _floor(store, body)
    return resolve_inputs(base_settings(store, body), recording, start=body.start,
                          heading_deg=body.heading_deg, floor=floor,
                          truth=truth if body.truth else None, fixes=body.fixes or ())


def _floor(store: Store, body: AnalysisBody) -> maps.Map | None:
    if body.map is None:
        return None
    row = store.map(body.map)
    if row is None:
        raise ApiError(422, f"no map with id {body.map!r}", field="map")
    return map_of(row)


def live_inputs(store: Store, body: AnalysisBody) -> Inputs:
    """The inputs of a live handset: settings (steps 1 and 3), the given start and heading."""
    settings = base_settings(store, body)
    walls = None
    floor = _floor(store, body)
    if floor is not None:
        settings = with_changes(settings, maps.site_settings(floor))
        walls = maps.wall_segments(floor) if floor.walls else None
    return Inputs(settings, body.start or (0.0, 0.0), body.heading_deg, walls)


def map_of(row: MapRow) -> maps.Map:
    try:
        return maps.parse_map(row.doc, source=row.name)
    except maps.MapError as error:
        raise ApiError(422, str(error), field="map") from None


def truth_of(path: Path) -> GroundTruth | None:
    """The ground truth kept beside a stored recording, if there is one."""
    beside = truth_path(path)
    if not beside.is_file():
        return None
    try:
        return load_truth(beside)
    except TruthError:
        return None


#: Raise when the analysis's output changes without a settings change (10: notes on values the
#: site replaced and on fixes that moved nothing, steps before the truth's start unscored;
#: 11: a live handset's recording starts where the handset was connected).
ANALYSIS_REVISION = 11
_PRESET_SETTINGS = {name: preset(name).model_dump(mode="json") for name in sorted(PRESETS)}


def request_key(store: Store, body: AnalysisBody) -> str:
    """The cache key of a request: the request itself, what its profile and map hold now,
    the presets' settings (a changed default invalidates the cache) and the code's version
    and ``ANALYSIS_REVISION`` (a recording's own inputs never change)."""
    profile = store.profile(body.profile) if body.profile is not None else None
    floor = store.map(body.map) if body.map is not None else None
    text = json.dumps({"body": body.model_dump(mode="json"),
                       "profile": None if profile is None else profile.settings,
                       "map": None if floor is None else floor.revision,
                       "presets": _PRESET_SETTINGS,
                       "version": __version__, "key": ANALYSIS_REVISION}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def load_inputs(catalog: Catalog, rec_id: str, body: AnalysisBody
                ) -> tuple[RecordingRow, Recording, Inputs]:
    """The recording (parsed) and the resolved inputs of a request over it."""
    row, recording = catalog.load(rec_id)
    truth = truth_of(catalog.store.recording_path(row))
    if body.fixes is None:  # the recording's own: the fixes of the live session it was
        body = body.model_copy(update={"fixes": [tuple(f) for f in row.info.get("fixes", [])]})
    else:
        checked_fixes(recording, body.fixes)
    return row, recording, resolve(catalog.store, _session_start(body, row), recording, truth)


def _session_start(body: AnalysisBody, row: RecordingRow) -> AnalysisBody:
    """``body`` with a live session's start and initial heading where it gives none: the
    recording of a live handset starts where the handset was connected."""
    session = row.info.get("session") or {}
    start, heading = session.get("start"), session.get("heading_deg")
    changes: dict[str, Any] = {}
    if body.start is None and start is not None:
        changes["start"] = (float(start[0]), float(start[1]))
    if body.heading_deg is None and heading is not None:
        changes["heading_deg"] = float(heading)
    return body.model_copy(update=changes) if changes else body


async def cached_analysis(catalog: Catalog, rec_id: str, body: AnalysisBody
                          ) -> tuple[str, bool]:
    """The analysis as JSON text, and whether it came from the cache. A request waiting for
    one of the :data:`RUNNING_AT_ONCE` slots waits on the event loop, holding no thread."""
    hit = await asyncio.to_thread(_cached, catalog, rec_id, body)
    if hit is not None:
        return hit, True
    async with analysis_slot():
        return await asyncio.to_thread(_analyse, catalog, rec_id, body)


def _cached(catalog: Catalog, rec_id: str, body: AnalysisBody) -> str | None:
    catalog.row(rec_id)  # 404 for a recording that is not there
    # 422 for settings that are not a settings tree, before they are written into the key
    # (a tree nested 256 deep cannot be: a 500)
    base_settings(catalog.store, body)
    return catalog.store.cached_analysis(rec_id, request_key(catalog.store, body))


def _analyse(catalog: Catalog, rec_id: str, body: AnalysisBody) -> tuple[str, bool]:
    """Run the analysis (unless another request made it meanwhile) and keep it, under its
    key only if no profile or map it names changed while it ran."""
    key = request_key(catalog.store, body)
    hit = catalog.store.cached_analysis(rec_id, key)
    if hit is not None:
        return hit, True
    _, recording, inputs = load_inputs(catalog, rec_id, body)
    text = dumps(analysis_json(recording, inputs))
    if request_key(catalog.store, body) == key:
        try:
            catalog.store.cache_analysis(rec_id, key, text)
        except (sqlite3.Error, OSError) as error:  # a full disk: the answer still goes out
            log.warning("analysis of %s not cached: %s", rec_id, error)
    return text, False


def checked_fixes(recording: Recording, fixes: list[tuple[float, float, float]]) -> None:
    """A request's fixes within the recording's time span, else a 422 on ``fixes``."""
    try:
        check_fixes(recording, fixes)
    except PipelineError as error:
        raise ApiError(422, str(error), field="fixes") from None


def fit_step_length_of(catalog: Catalog, rec_id: str, body: AnalysisBody,
                       distance_m: float) -> StepLengthFit:
    """Weinberg's k fitted on the stored walk ``rec_id`` with the request's settings and
    what its ground truth declares (:func:`load_inputs`)."""
    row, recording, inputs = load_inputs(catalog, rec_id, body)
    return fit_step_length(recording, distance_m, inputs.settings, name=row.name)


#: Analyses computed at once (more wait): the pipeline is CPU-bound, and the web server's
#: event loop shares the interpreter with the threads that run it.
RUNNING_AT_ONCE = 2
_SLOTS: weakref.WeakKeyDictionary[asyncio.AbstractEventLoop, asyncio.Semaphore] = \
    weakref.WeakKeyDictionary()


def analysis_slot() -> asyncio.Semaphore:
    """The event loop's semaphore of :data:`RUNNING_AT_ONCE` analyses (one per loop: a
    server, or a test's client, runs on its own)."""
    loop = asyncio.get_running_loop()
    slots = _SLOTS.get(loop)
    if slots is None:
        slots = _SLOTS[loop] = asyncio.Semaphore(RUNNING_AT_ONCE)
    return slots
