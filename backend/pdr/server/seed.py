"""Bundled data: the demo recordings, settings profiles and maps shipped with the project.

On start, whatever this data folder has not seen before is copied in:

* every recording file under the bundled recordings folder (its subfolders too) whose
  format is recognised, with its simulator ground truth (``<stem>.truth.json``) when there
  is one beside it; other files (READMEs) are passed by;
* every settings file in its ``profiles/`` subfolder, as a profile named after the file;
* every map (``*.json`` in the pdr-map format, its image beside it) in the maps folder.

What was seen is remembered by relative path in the store's ``meta`` table, so a demo the
operator deleted does not come back at the next start, and a newer release's additions
still arrive.
"""

from __future__ import annotations

import json
import logging
import mimetypes
from pathlib import Path

from .. import maps
from ..errors import FormatError
from ..formats import detect_format
from ..simulate.truth import truth_path
from .analysis import truth_of
from .catalog import Catalog
from .problems import ApiError
from .settings_input import parse_settings
from .store import Store, StoreConflict

log = logging.getLogger("pdr.server")
_KEY = "seeded"
PROFILES = "profiles"


def seed(catalog: Catalog, recordings: Path | None, maps_dir: Path | None) -> list[str]:
    """Load what is new in the bundled folders; returns what was loaded."""
    store = catalog.store
    seen: set[str] = set(json.loads(store.get_meta(_KEY) or "[]"))
    loaded: list[str] = []
    if recordings is not None and recordings.is_dir():
        for path in _files(recordings):
            relative = path.relative_to(recordings).as_posix()
            if relative.startswith(f"{PROFILES}/"):
                key, load = f"profile:{relative}", _seed_profile
            else:
                key, load = f"recording:{relative}", _seed_recording
            if key not in seen:
                if load(catalog, path):
                    loaded.append(relative)
                seen.add(key)
    if maps_dir is not None and maps_dir.is_dir():
        for path in sorted(maps_dir.glob("*.json")):
            key = f"map:{path.name}"
            if key not in seen:
                if _seed_map(store, path):
                    loaded.append(path.name)
                seen.add(key)
    store.set_meta(_KEY, json.dumps(sorted(seen)))
    return loaded


def _files(folder: Path) -> list[Path]:
    """The folder's files, its own before its subfolders' (the demo walks are listed before
    the calibration walks under ``calibration/``), each group by name."""
    files = (p for p in folder.rglob("*") if p.is_file() and not any(
        part.startswith(".") for part in p.relative_to(folder).parts))
    return sorted(files, key=lambda p: (len(p.relative_to(folder).parts), p.as_posix()))


def _seed_recording(catalog: Catalog, path: Path) -> bool:
    try:
        detect_format(path)
    except FormatError:
        return False  # not a recording: a README, a ground truth file
    try:
        catalog.import_file(path, name=path.name, origin="bundled", move=False,
                            truth=_walk_truth(path))
    except ApiError as error:
        log.warning("bundled recording %s not loaded: %s", path, error.problem.detail)
        return False
    return True


def _walk_truth(recording: Path) -> Path | None:
    """The walk's ground truth beside ``recording``; None when there is none, or when it is
    another kind of truth (the compass-calibration turn's), which the recording goes without."""
    return truth_path(recording) if truth_of(recording) is not None else None


def _seed_profile(catalog: Catalog, path: Path) -> bool:
    if path.suffix != ".json":
        return False
    try:
        settings = parse_settings(json.loads(path.read_text(encoding="utf-8")))
        catalog.store.add_profile(path.stem, settings.model_dump(mode="json"))
    except (OSError, ValueError, ApiError, StoreConflict) as error:
        detail = error.problem.detail if isinstance(error, ApiError) else str(error)
        log.warning("bundled profile %s not loaded: %s", path, detail)
        return False
    return True


def _seed_map(store: Store, path: Path) -> bool:
    try:
        map_ = maps.load_map(path)
    except maps.MapError as error:
        log.warning("bundled map %s not loaded: %s", path, error)
        return False
    image = maps.image_path(path, map_)
    media_type = mimetypes.guess_type(image.name)[0] or "application/octet-stream"
    try:
        store.add_map(image, name=map_.name, doc=map_.model_dump(mode="json"),
                      image_name=map_.image, media_type=media_type, georeferenced=True,
                      move=False)
    except StoreConflict:
        log.warning("bundled map %s not loaded: a map named %r exists", path, map_.name)
        return False
    return True
