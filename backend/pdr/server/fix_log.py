"""A live handset's position fixes, kept beside its log as they are given.

One JSON line ``[t, x, y]`` per fix in ``<log stem>.fixes.jsonl``, appended at once, so the
fixes outlive the handset's session (and the server): when the log becomes a stored
recording (:mod:`.live_logs`) they become the recording's own, which its analyses and
replays take, and the live track and the analysis of its recording stay one.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

log = logging.getLogger("pdr.server.live")

SUFFIX = ".fixes.jsonl"


def path_for(log_path: str | Path) -> Path:
    """Where the fixes of the log at ``log_path`` are kept."""
    path = Path(log_path)
    return path.with_name(path.stem + SUFFIX)


def append(log_path: str | Path, fix: tuple[float, float, float]) -> None:
    """Keep one more fix (a failure is logged: the live fix itself still holds)."""
    try:
        with path_for(log_path).open("a", encoding="utf-8") as out:
            out.write(json.dumps(list(fix)) + "\n")
    except OSError as error:
        log.warning("the fix %s of %s was not kept: %s", fix, Path(log_path).name, error)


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
