"""Recordings as the server knows them: validated on the way in, parsed once on the way out.

:meth:`Catalog.import_file` is the one way a recording enters the store (an upload, a bundled
demo, a finished live session): the file is read with :func:`pdr.formats.read_recording`
before it is kept, so every stored recording is known to be readable. :meth:`Catalog.load`
returns the parsed :class:`~pdr.samples.Recording` from a small in-memory LRU cache, with
``source`` set to the recording's name (never a server path).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
import shutil
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from ..errors import FormatError
from ..formats import read_recording
from ..samples import Recording
from ..simulate.truth import GroundTruth, TruthError, load_truth, truth_path
from .problems import ApiError
from .store import RecordingRow, Store, safe_name

log = logging.getLogger("pdr.server")


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def json_safe(value: Any) -> Any:
    """``value`` with everything JSON cannot hold turned into strings (NaN into None)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, str | int | bool):
        return value
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    try:
        return json_safe(value.tolist())  # numpy arrays and scalars
    except AttributeError:
        return str(value)


def recording_info(recording: Recording) -> dict[str, Any]:
    """What the listing shows about a recording (the ``recording`` part of the analysis)."""
    info: dict[str, Any] = json_safe({
        "t0": float(recording.t[0]), "duration_s": recording.duration_s,
        "sample_rate_hz": recording.sample_rate_hz, "sensors": recording.sensors,
        "samples": len(recording), "notes": list(recording.notes),
        "declared": {k: v for k, v in recording.meta.items() if k != "waypoints"},
        "waypoints": len(recording.meta.get("waypoints") or ()),
    })
    return info


def check_readable(path: Path, format: str, shown_as: str) -> Recording:
    """Read ``path`` fully; a bad file is a 422 saying what is wrong and where."""
    try:
        # "auto" detects the format as it reads (once: a zip archive is unpacked to detect it)
        recording = read_recording(path, format)
    except FormatError as error:
        where = ", ".join(part for part in (
            f"line {error.line}" if error.line is not None else "",
            f"column {error.column}" if error.column is not None else "") if part)
        text = f"{shown_as}, {where}: {error.reason}" if where else f"{shown_as}: {error.reason}"
        raise ApiError(422, text, line=error.line, column=error.column) from None
    except (ValueError, ArithmeticError, LookupError, UnicodeError) as error:
        # a reader should raise FormatError; whatever it raised, the file is the cause
        log.warning("reader error on %s: %r", shown_as, error)
        raise ApiError(422, f"{shown_as}: cannot be read ({type(error).__name__}: "
                       f"{error})") from None
    if len(recording) < 2:
        raise ApiError(422, f"{shown_as}: the recording has fewer than two samples")
    return recording


def _as_stored(row: RecordingRow, recording: Recording) -> Recording:
    """The recording as the store knows it: named as stored; what its reader found when it
    was stored (a name or placement from the folder it came from: the store's own folder
    says nothing), and worn as its live session said (a GUI log does not say how)."""
    meta = {**recording.meta, **row.info.get("declared", {})}
    if "mounting" in row.info:
        meta["mounting"] = row.info["mounting"]
    notes = tuple(row.info.get("notes", recording.notes))
    return dataclasses.replace(recording, source=row.name, meta=meta, notes=notes)


def check_truth(path: Path) -> dict[str, str]:
    """What a readable simulator ground truth tells of its recording (:func:`truth_facts`);
    422 saying why it cannot be read otherwise."""
    try:
        return truth_facts(load_truth(path))
    except TruthError as error:
        reason = str(error).split(": ", 1)[-1]
        raise ApiError(422, f"truth: {reason}", field="truth") from None


def truth_facts(truth: GroundTruth) -> dict[str, str]:
    """A simulated walk's facts kept with the recording: ``site_map``, the name of the map
    it was made on, and ``walker``, its walker and placement (``man-waist``), the name the
    bundled settings profile for that walker and placement has."""
    return {"site_map": truth.site.map, "walker": f"{truth.person.name}-{truth.device.placement}"}


class Catalog:
    """Stored recordings: import (validated), look up, load (cached), delete."""

    def __init__(self, store: Store, *, loaded: int = 4) -> None:
        self.store = store
        self._loaded: OrderedDict[str, Recording] = OrderedDict()
        self._capacity = loaded
        self._lock = threading.Lock()

    def row(self, rec_id: str) -> RecordingRow:
        row = self.store.recording(rec_id)
        if row is None:
            raise ApiError.not_found("recording", rec_id)
        return row

    def backfill_truth_facts(self) -> int:
        """Recordings stored by an older version, which did not note the map a simulated
        walk was made on or its walker, get them from their ground truth; returns how many."""
        done = 0
        for row in self.store.recordings():
            if "walker" in row.info or not row.info.get("truth"):
                continue
            try:
                facts: dict[str, str | None] = {
                    **truth_facts(load_truth(truth_path(self.store.recording_path(row))))}
            except (TruthError, OSError):
                facts = {"site_map": None, "walker": None}
            self.store.update_recording_info(row.id, facts)
            done += 1
        return done

    def import_file(self, path: Path, *, name: str, format: str = "auto",
                    origin: str = "upload", move: bool = True,
                    truth: Path | None = None,
                    extra: dict[str, Any] | None = None) -> RecordingRow:
        """Validate the file at ``path`` (and its simulator ``truth``, if given) and keep
        them, with ``extra`` facts (a live session's mounting and fixes) in the row's info;
        a bad file is a 422 (and nothing is kept)."""
        shown = safe_name(name, "recording")
        recording = check_readable(path, format, shown)
        facts = check_truth(truth) if truth is not None else {}
        info = {**recording_info(recording), "truth": truth is not None, "site_map": None,
                "walker": None, **facts, **(extra or {})}
        row = self.store.add_recording(path, name=shown, file_name=shown,
                                       format=recording.format, sha256=sha256_of(path),
                                       origin=origin, info=info, move=move)
        if truth is not None:
            shutil.copyfile(truth, truth_path(self.store.recording_path(row)))
        self._remember(row.id, _as_stored(row, recording))
        return row

    def load(self, rec_id: str) -> tuple[RecordingRow, Recording]:
        """The row and the parsed recording (from the cache when it is there)."""
        row = self.row(rec_id)
        with self._lock:
            cached = self._loaded.get(rec_id)
            if cached is not None:
                self._loaded.move_to_end(rec_id)
                return row, cached
        recording = _as_stored(row, check_readable(self.store.recording_path(row), row.format,
                                                   row.name))
        self._remember(rec_id, recording)
        return row, recording

    def delete(self, rec_id: str) -> None:
        with self._lock:
            self._loaded.pop(rec_id, None)
        if not self.store.delete_recording(rec_id):
            raise ApiError.not_found("recording", rec_id)

    def _remember(self, rec_id: str, recording: Recording) -> None:
        with self._lock:
            self._loaded[rec_id] = recording
            self._loaded.move_to_end(rec_id)
            while len(self._loaded) > self._capacity:
                self._loaded.popitem(last=False)


def staging_dir(store: Store) -> Path:
    """A fresh private folder under ``tmp/`` (format sniffers look at a file's neighbours)."""
    folder = store.temp_path()
    folder.mkdir(parents=True)
    return folder


def discard(folder: Path) -> None:
    shutil.rmtree(folder, ignore_errors=True)


def dumps(data: Any) -> str:
    """Compact JSON, as the analysis cache stores it."""
    return json.dumps(data, allow_nan=False, separators=(",", ":"))
