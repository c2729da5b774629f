"""What a live handset's log does not say, kept beside it: the session and its fixes.

``<log stem>.session.json`` holds how the board is worn (its mounting) and where its track
began (its start, initial heading and map), written when the handset connects;
``<log stem>.fixes.jsonl`` one JSON line ``[t, x, y]`` per position fix, appended as it is
given. Both outlive the session (and the server): when the log becomes a stored recording
(:mod:`.live_logs`) they become the recording's own, which its analyses and replays take,
so the live track and the analysis of its recording stay one.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

log = logging.getLogger("pdr.server.live")

SUFFIX = ".fixes.jsonl"
SESSION_SUFFIX = ".session.json"


def _beside(log_path: str | Path, suffix: str) -> Path:
    path = Path(log_path)
    return path.with_name(path.stem + suffix)


def path_for(log_path: str | Path) -> Path:
    """Where the fixes of the log at ``log_path`` are kept."""
    return _beside(log_path, SUFFIX)


def _session_path(log_path: str | Path) -> Path:
    return _beside(log_path, SESSION_SUFFIX)


def is_beside(path: Path) -> bool:
    """Whether ``path`` is one of the files kept beside a log (not a log)."""
    return path.name.endswith((SUFFIX, SESSION_SUFFIX))


def write_session(log_path: str | Path, mounting: str, *,
                  start: tuple[float, float] = (0.0, 0.0), heading_deg: float | None = None,
                  map_id: str | None = None) -> None:
    """Note how the board of the log at ``log_path`` is worn and where its track began (a
    failure is logged)."""
    session = {"mounting": mounting, "start": list(start), "heading_deg": heading_deg,
               "map_id": map_id}
    try:
        _session_path(log_path).write_text(json.dumps(session), encoding="utf-8")
    except OSError as error:
        log.warning("the session of %s was not noted: %s", Path(log_path).name, error)


def read_session(log_path: str | Path) -> dict[str, object]:
    """What was noted of the log's session ({} when nothing was; a value of the wrong kind
    is left out)."""
    try:
        data = json.loads(_session_path(log_path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    out: dict[str, object] = {}
    if isinstance(data.get("mounting"), str):
        out["mounting"] = data["mounting"]
    start = data.get("start")
    if isinstance(start, list) and len(start) == 2 and all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in start):
        out["start"] = (float(start[0]), float(start[1]))
    heading = data.get("heading_deg")
    if isinstance(heading, int | float) and not isinstance(heading, bool):
        out["heading_deg"] = float(heading)
    if isinstance(data.get("map_id"), str):
        out["map_id"] = data["map_id"]
    if isinstance(data.get("profile"), str):
        out["profile"] = data["profile"]
    return out


def note_profile(log_path: str | Path, profile: str | None) -> None:
    """Note in the session the saved profile the handset runs with from now on (a failure
    is logged), so a log kept after a crash knows it too."""
    path = _session_path(log_path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict):
            data = {}
    except (OSError, ValueError):
        data = {}
    data["profile"] = profile
    try:
        path.write_text(json.dumps(data), encoding="utf-8")
    except OSError as error:
        log.warning("the profile of %s was not noted: %s", Path(log_path).name, error)


def forget(log_path: str | Path) -> None:
    """Remove what was kept beside a log that is now stored."""
    path_for(log_path).unlink(missing_ok=True)
    _session_path(log_path).unlink(missing_ok=True)


def append(log_path: str | Path, fix: tuple[float, float, float]) -> None:
    """Keep one more fix (a failure is logged: the live fix itself still holds, and the
    server passes its own list when the session ends)."""
    path = path_for(log_path)
    try:
        with path.open("a+b") as out:  # appends go to the end, wherever it has read
            size = out.seek(0, 2)
            cut = False
            if size:
                out.seek(size - 1)
                cut = out.read(1) != b"\n"
            # a line a full disk cut short stays alone on its line, where read skips it
            out.write((b"\n" if cut else b"") + json.dumps(list(fix)).encode() + b"\n")
    except OSError as error:
        log.warning("the fix %s of %s was not kept: %s", fix, Path(log_path).name, error)


def rewrite(log_path: str | Path, fixes: list[tuple[float, float, float]]) -> None:
    """Keep exactly ``fixes`` (best effort, as :func:`append`)."""
    try:
        path_for(log_path).write_text("".join(json.dumps(list(f)) + "\n" for f in fixes),
                                      encoding="utf-8")
    except OSError as error:
        log.warning("the fixes of %s were not kept: %s", Path(log_path).name, error)


def read(log_path: str | Path) -> list[tuple[float, float, float]]:
    """The fixes kept for the log at ``log_path`` (a line cut short by a crash is left
    out)."""
    path = path_for(log_path)
    if not path.is_file():
        return []
    fixes = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            t, x, y = (float(v) for v in json.loads(line))
        except (ValueError, TypeError):
            continue
        fixes.append((t, x, y))
    return fixes
