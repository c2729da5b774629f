"""What becomes of a live handset's log: a stored recording once the handset is done.

A handset records into ``<data>/live/<name>/`` while it is connected. When it is
disconnected, by an operator or because the server stops, its log is imported as a
recording (origin ``live``) and leaves that folder; a log that cannot be read as one (too
short to hold a sample) is left where it is. Whatever a server that died could not import
is imported at the next start (:func:`recover`), so no session is lost to a restart; so is
one that could not be stored (a full disk). The handset's position fixes
(:mod:`.fix_log`) become the recording's own, and so does where its track began (the
start, initial heading and map it was connected with) and the profile it ran with last:
the recording's analyses and replays start from them, so they draw the track the operator
saw live.
"""

from __future__ import annotations

import logging
import sqlite3
from pathlib import Path

from . import fix_log
from .catalog import Catalog
from .handset import HandsetFacts
from .problems import ApiError
from .store import RecordingRow

log = logging.getLogger("pdr.server.live")


def keep(catalog: Catalog, facts: HandsetFacts,
         fixes: list[tuple[float, float, float]] | None = None, *, profile: str | None = None
         ) -> tuple[RecordingRow | None, str | None]:
    """The handset's log as a stored recording (with the mounting its board was worn in,
    which a GUI log does not say, its ``fixes``: by default those kept beside the log, where
    its track began and the saved ``profile`` it ran with), or None and why not (too short
    to keep, or it cannot be stored now)."""
    path = facts.log_path
    if path is None or not Path(path).is_file():
        return None, None
    session: dict[str, object] = {"mounting": facts.mounting, "start": facts.start,
                                  "heading_deg": facts.heading0_deg, "map_id": facts.map_id}
    return _import(catalog, Path(path), facts.name, session, fixes, profile)


def recover(catalog: Catalog, live_dir: Path) -> list[str]:
    """Import the logs a previous server left in ``live_dir``; returns their names."""
    if not live_dir.is_dir():
        return []
    kept = []
    for path in sorted(p for p in live_dir.glob("*/*")
                       if p.is_file() and not fix_log.is_beside(p)):
        row, _ = _import(catalog, path, path.parent.name)
        if row is not None:
            kept.append(row.name)
    return kept


def _import(catalog: Catalog, path: Path, handset: str,
            session: dict[str, object] | None = None,
            fixes: list[tuple[float, float, float]] | None = None,
            profile: str | None = None) -> tuple[RecordingRow | None, str | None]:
    """The log of ``handset`` at ``path``, stored as ``<handset>-<log file name>``, with
    its ``session`` (else what the session file beside it says) and its position fixes
    (else those kept beside it); or None and why not."""
    if session is None:  # a log left by a server that died: what its session file says
        session = fix_log.read_session(path)
        found = session.get("profile")
        profile = found if isinstance(found, str) else None
    extra = _info(catalog, session, profile)
    if fixes is not None:  # the server's own list: beside the log too, should it stay
        fix_log.rewrite(path, fixes)
    else:
        fixes = fix_log.read(path)
    if fixes:
        extra["fixes"] = [list(f) for f in fixes]
    try:
        row = catalog.import_file(path, name=f"{handset}-{path.name}", origin="live",
                                  extra=extra)
    except ApiError as error:  # too short to be a recording: nothing worth keeping
        log.info("the live log %s is not kept: %s", path, error.problem.detail)
        fix_log.forget(path)
        return None, f"the session's log was not kept: {error.problem.detail}"
    except (sqlite3.Error, OSError) as error:  # a full disk: it stays, for the next start
        log.warning("the live log %s could not be stored (%s); it stays in the live "
                    "folder and is stored at the next start", path, error)
        return None, ("the session's log could not be stored now (the server's disk may be "
                      "full); it stays in the live folder and is stored at the next start")
    fix_log.forget(path)
    return row, None


def _info(catalog: Catalog, session: dict[str, object], profile: str | None
          ) -> dict[str, object]:
    """The recording's info from its live session: the mounting, and under ``session``
    the start, initial heading, map and profile; ``site_map`` names the map (as a
    simulated walk's truth names its site), while the map is there."""
    info: dict[str, object] = {}
    if "mounting" in session:
        info["mounting"] = session["mounting"]
    start = session.get("start")
    kept: dict[str, object] = {
        "start": [float(v) for v in start] if isinstance(start, list | tuple) else None,
        "heading_deg": session.get("heading_deg"), "map_id": session.get("map_id"),
        "profile": profile}
    info["session"] = kept
    map_id = session.get("map_id")
    row = catalog.store.map(map_id) if isinstance(map_id, str) else None
    if row is not None:
        info["site_map"] = row.name
    return info
