"""The embedded store: one SQLite file (stdlib ``sqlite3``) and two folders of files.

Layout of the data folder::

    DATA/pdr.sqlite3             recordings, maps, profiles, the analysis cache
    DATA/recordings/<id>/<name>  an uploaded or recorded file, under a sanitised name
    DATA/maps/<id>/<name>        a map's image
    DATA/tmp/                    uploads being validated

Ids are generated here (16 hex digits), never taken from a client, and every file path is
built from an id and a name that :func:`safe_name` has cleaned, so no request can reach a
path outside the data folder. One connection is shared by the server's threads behind a
lock; SQLite runs in WAL mode so readers are not blocked by the cache's writes.
"""

from __future__ import annotations

import contextlib
import json
import logging
import re
import secrets
import shutil
import sqlite3
import threading
import time
import unicodedata
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import PdrError

#: The pattern of every id the store hands out.
ID_PATTERN = r"^[0-9a-f]{16}$"
_ID = re.compile(ID_PATTERN)
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS recordings (
    id TEXT PRIMARY KEY, name TEXT NOT NULL, file_name TEXT NOT NULL, format TEXT NOT NULL,
    size_bytes INTEGER NOT NULL, sha256 TEXT NOT NULL, created_at REAL NOT NULL,
    origin TEXT NOT NULL, info TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS maps (
    id TEXT PRIMARY KEY, name TEXT NOT NULL UNIQUE, doc TEXT NOT NULL, image_name TEXT NOT NULL,
    media_type TEXT NOT NULL, georeferenced INTEGER NOT NULL, revision INTEGER NOT NULL,
    created_at REAL NOT NULL, updated_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS profiles (
    id TEXT PRIMARY KEY, name TEXT NOT NULL UNIQUE, settings TEXT NOT NULL,
    created_at REAL NOT NULL, updated_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS analyses (
    recording_id TEXT NOT NULL REFERENCES recordings(id) ON DELETE CASCADE,
    key TEXT NOT NULL, result TEXT NOT NULL, created_at REAL NOT NULL,
    PRIMARY KEY (recording_id, key));
"""


class StoreConflict(Exception):
    """A name that is already taken."""


def new_id() -> str:
    """A fresh id: 16 random hex digits."""
    return secrets.token_hex(8)


def is_id(text: str) -> bool:
    return bool(_ID.fullmatch(text))


log = logging.getLogger("pdr.server")

#: The write-ahead log is cut back to this after a checkpoint (bytes).
JOURNAL_LIMIT_BYTES = 8 * 2**20


def safe_name(name: str, default: str = "file") -> str:
    """A file name made of ``[A-Za-z0-9._-]`` only, not hidden, at most 100 characters."""
    base = name.replace("\\", "/").rsplit("/", 1)[-1]
    # accents come off (É → E) rather than taking their letter with them
    plain = "".join(c for c in unicodedata.normalize("NFKD", base)
                    if not unicodedata.combining(c))
    cleaned = _UNSAFE.sub("_", plain).strip("._")[:100]
    return cleaned or default


@dataclass(frozen=True)
class RecordingRow:
    id: str
    name: str
    file_name: str
    format: str
    size_bytes: int
    sha256: str
    created_at: float
    origin: str  # "upload", "bundled", "live"
    info: dict[str, Any]


@dataclass(frozen=True)
class MapRow:
    id: str
    name: str
    doc: dict[str, Any]
    image_name: str
    media_type: str
    georeferenced: bool
    revision: int
    created_at: float
    updated_at: float


@dataclass(frozen=True)
class ProfileRow:
    id: str
    name: str
    settings: dict[str, Any]
    created_at: float
    updated_at: float


class Store:
    """The database and the file folders under one data directory."""

    def __init__(self, data_dir: Path, *, cache_entries: int = 500,
                 cache_bytes: int = 256 * 2**20) -> None:
        """Open (or create) the data folder; PdrError, saying what is wrong, when it
        cannot be used (a file where a folder belongs, a database that is not one)."""
        self.root = data_dir.resolve()
        self.cache_entries = cache_entries
        self.cache_bytes = cache_bytes
        self._cache_size: tuple[int, int] | None = None  # entries and bytes, once counted
        self._lock = threading.RLock()
        database = self.root / "pdr.sqlite3"
        try:
            for sub in ("recordings", "maps", "tmp"):
                (self.root / sub).mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(database, check_same_thread=False,
                                       isolation_level=None)
            self._db.row_factory = sqlite3.Row
            # pages the cache frees go back to the disk (a new database; an old one keeps
            # its mode), and the write-ahead log is cut back after each checkpoint
            self._db.execute("PRAGMA auto_vacuum=INCREMENTAL")
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute(f"PRAGMA journal_size_limit={JOURNAL_LIMIT_BYTES}")
            self._db.execute("PRAGMA foreign_keys=ON")
            self._db.executescript(_SCHEMA)
        except OSError as error:
            raise PdrError(f"the data folder {self.root} cannot be used: {error}") from None
        except sqlite3.DatabaseError as error:
            raise PdrError(f"the data folder's database {database} cannot be read ({error}); "
                           "move it away to start afresh") from None

    def close(self) -> None:
        with self._lock:
            self._db.close()

    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            try:
                self._db.execute("COMMIT")
            except sqlite3.Error:  # a full disk: SQLite may leave the transaction open
                if self._db.in_transaction:
                    with contextlib.suppress(sqlite3.Error):
                        self._db.execute("ROLLBACK")
                raise

    def _rows(self, sql: str, *args: object) -> list[sqlite3.Row]:
        with self._lock:
            return list(self._db.execute(sql, args).fetchall())

    # --- meta -------------------------------------------------------------------------------

    def get_meta(self, key: str) -> str | None:
        rows = self._rows("SELECT value FROM meta WHERE key = ?", key)
        return str(rows[0]["value"]) if rows else None

    def set_meta(self, key: str, value: str) -> None:
        with self._tx() as db:
            db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, value))

    # --- files ------------------------------------------------------------------------------

    def temp_path(self) -> Path:
        """A fresh path under ``tmp/`` for an upload being validated."""
        return self.root / "tmp" / new_id()

    def recording_dir(self, rec_id: str) -> Path:
        return self.root / "recordings" / _checked(rec_id)

    def recording_path(self, row: RecordingRow) -> Path:
        return self.recording_dir(row.id) / row.file_name

    def map_dir(self, map_id: str) -> Path:
        return self.root / "maps" / _checked(map_id)

    def map_image_path(self, row: MapRow) -> Path:
        return self.map_dir(row.id) / row.image_name

    # --- recordings -------------------------------------------------------------------------

    def add_recording(self, source: Path, *, name: str, file_name: str, format: str,
                      sha256: str, origin: str, info: dict[str, Any], move: bool = True
                      ) -> RecordingRow:
        """Store the file at ``source`` (moved, or copied) as a new recording. When the row
        cannot be written (a full disk), a moved file goes back where it was and the error
        is raised: nothing is left half stored."""
        rec_id = new_id()
        folder = self.recording_dir(rec_id)
        folder.mkdir(parents=True)
        target = folder / safe_name(file_name, "recording")
        try:
            if move:
                shutil.move(str(source), target)
            else:
                shutil.copyfile(source, target)
            row = RecordingRow(rec_id, name, target.name, format, target.stat().st_size,
                               sha256, time.time(), origin, info)
            with self._tx() as db:
                db.execute("INSERT INTO recordings VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                           (row.id, row.name, row.file_name, row.format, row.size_bytes,
                            row.sha256, row.created_at, row.origin, json.dumps(row.info)))
        except BaseException:
            if move and target.exists() and not source.exists():
                shutil.move(str(target), source)
            shutil.rmtree(folder, ignore_errors=True)
            raise
        return row

    def recordings(self) -> list[RecordingRow]:
        return [_recording(r) for r in self._rows(
            "SELECT * FROM recordings ORDER BY created_at, id")]

    def recording(self, rec_id: str) -> RecordingRow | None:
        rows = self._rows("SELECT * FROM recordings WHERE id = ?", rec_id)
        return _recording(rows[0]) if rows else None

    def update_recording_info(self, rec_id: str, changes: dict[str, Any]) -> RecordingRow:
        """The recording with ``changes`` laid over its info (KeyError when it is gone)."""
        with self._tx() as db:
            found = db.execute("SELECT info FROM recordings WHERE id = ?", (rec_id,)).fetchone()
            if found is None:
                raise KeyError(rec_id)
            info = {**json.loads(found["info"]), **changes}
            db.execute("UPDATE recordings SET info = ? WHERE id = ?", (json.dumps(info), rec_id))
        row = self.recording(rec_id)
        assert row is not None
        return row

    def delete_recording(self, rec_id: str) -> bool:
        with self._tx() as db:
            gone = db.execute("DELETE FROM recordings WHERE id = ?", (rec_id,)).rowcount > 0
            if gone:
                self._cache_size = None  # its cached analyses went with it: counted again
        if gone:
            shutil.rmtree(self.recording_dir(rec_id), ignore_errors=True)
            self._reclaim()
        return gone

    # --- analysis cache ---------------------------------------------------------------------

    def cached_analysis(self, rec_id: str, key: str) -> str | None:
        rows = self._rows("SELECT result FROM analyses WHERE recording_id = ? AND key = ?",
                          rec_id, key)
        return str(rows[0]["result"]) if rows else None

    def cache_analysis(self, rec_id: str, key: str, result: str) -> None:
        """Keep ``result``; beyond ``cache_entries``, or ``cache_bytes`` in all, the oldest
        entries go (one larger than the budget is not kept). The total is counted once and
        then kept up to date, so an insert reads only the rows it removes."""
        if self.cache_entries <= 0 or len(result) > self.cache_bytes:
            return
        with self._lock:  # the total and the table change together, or the total is unknown
            with self._tx() as db:
                if db.execute("SELECT 1 FROM recordings WHERE id = ?",
                              (rec_id,)).fetchone() is None:
                    return  # deleted meanwhile
                if self._cache_size is None:
                    self._cache_size = tuple(db.execute(
                        "SELECT COUNT(*), COALESCE(SUM(length(result)), 0) FROM analyses"
                    ).fetchone())
                count, total = self._cache_size
                replaced = db.execute("SELECT length(result) FROM analyses WHERE "
                                      "recording_id = ? AND key = ?", (rec_id, key)).fetchone()
                if replaced is not None:
                    count, total = count - 1, total - replaced[0]
                db.execute("INSERT OR REPLACE INTO analyses VALUES (?, ?, ?, ?)",
                           (rec_id, key, result, time.time()))
                count, total = count + 1, total + len(result)
                while count > self.cache_entries or total > self.cache_bytes:
                    # the oldest by insertion: the table's own order, no scan of the results
                    oldest = db.execute("SELECT rowid, length(result) FROM analyses "
                                        "ORDER BY rowid LIMIT 1").fetchone()
                    db.execute("DELETE FROM analyses WHERE rowid = ?", (oldest[0],))
                    count, total = count - 1, total - oldest[1]
                self._cache_size = None  # should the commit fail: counted again
            self._cache_size = (count, total)
        self._reclaim()

    def _reclaim(self) -> None:
        """Give the pages deleted rows left back to the disk (incremental auto-vacuum; as a
        script, which runs it to its end: a statement frees one page a step, and Python's
        sqlite3 takes only the first). Best effort: on a disk too full for its log, the
        pages stay free inside the file and are used again."""
        with self._lock:
            try:
                self._db.executescript("PRAGMA incremental_vacuum;")
            except sqlite3.Error as error:
                log.warning("the database's free pages were not given back: %s", error)

    # --- maps -------------------------------------------------------------------------------

    def add_map(self, image: Path, *, name: str, doc: dict[str, Any], image_name: str,
                media_type: str, georeferenced: bool, move: bool = True) -> MapRow:
        """Store a new map with its image (moved, or copied); StoreConflict on a taken name."""
        map_id = new_id()
        now = time.time()
        row = MapRow(map_id, name, doc, safe_name(image_name, "image"), media_type,
                     georeferenced, 1, now, now)
        # the image first, then the row: a row never points at a missing image
        folder = self.map_dir(map_id)
        folder.mkdir(parents=True)
        if move:
            shutil.move(str(image), folder / row.image_name)
        else:
            shutil.copyfile(image, folder / row.image_name)
        try:
            with self._tx() as db:
                db.execute("INSERT INTO maps VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                           (row.id, row.name, json.dumps(row.doc), row.image_name,
                            row.media_type, int(row.georeferenced), row.revision, now, now))
        except sqlite3.IntegrityError:
            shutil.rmtree(folder, ignore_errors=True)
            raise StoreConflict(f"a map named {name!r} exists already") from None
        return row

    def maps(self) -> list[MapRow]:
        return [_map(r) for r in self._rows("SELECT * FROM maps ORDER BY name")]

    def map(self, map_id: str) -> MapRow | None:
        rows = self._rows("SELECT * FROM maps WHERE id = ?", map_id)
        return _map(rows[0]) if rows else None

    def update_map(self, map_id: str, doc: dict[str, Any], *, georeferenced: bool,
                   revision: int) -> MapRow | None:
        """Replace the map's document if its revision is still ``revision``."""
        with self._tx() as db:
            changed = db.execute(
                "UPDATE maps SET doc = ?, georeferenced = ?, revision = revision + 1, "
                "updated_at = ? WHERE id = ? AND revision = ?",
                (json.dumps(doc), int(georeferenced), time.time(), map_id, revision)).rowcount
        if not changed:
            raise StoreConflict("the map was changed meanwhile; fetch it again")
        return self.map(map_id)

    def delete_map(self, map_id: str) -> bool:
        with self._tx() as db:
            gone = db.execute("DELETE FROM maps WHERE id = ?", (map_id,)).rowcount > 0
        if gone:
            shutil.rmtree(self.map_dir(map_id), ignore_errors=True)
        return gone

    # --- profiles ---------------------------------------------------------------------------

    def add_profile(self, name: str, settings: dict[str, Any]) -> ProfileRow:
        now = time.time()
        row = ProfileRow(new_id(), name, settings, now, now)
        try:
            with self._tx() as db:
                _profile_name_free(db, name, row.id)
                db.execute("INSERT INTO profiles VALUES (?, ?, ?, ?, ?)",
                           (row.id, row.name, json.dumps(settings), now, now))
        except sqlite3.IntegrityError:
            raise StoreConflict(f"a profile named {name!r} exists already") from None
        return row

    def profiles(self) -> list[ProfileRow]:
        return [_profile(r) for r in self._rows("SELECT * FROM profiles ORDER BY name")]

    def profile(self, profile_id: str) -> ProfileRow | None:
        rows = self._rows("SELECT * FROM profiles WHERE id = ?", profile_id)
        return _profile(rows[0]) if rows else None

    def update_profile(self, profile_id: str, name: str, settings: dict[str, Any]
                       ) -> ProfileRow | None:
        try:
            with self._tx() as db:
                _profile_name_free(db, name, profile_id)
                changed = db.execute(
                    "UPDATE profiles SET name = ?, settings = ?, updated_at = ? WHERE id = ?",
                    (name, json.dumps(settings), time.time(), profile_id)).rowcount
        except sqlite3.IntegrityError:
            raise StoreConflict(f"a profile named {name!r} exists already") from None
        return self.profile(profile_id) if changed else None

    def delete_profile(self, profile_id: str) -> bool:
        with self._tx() as db:
            return db.execute("DELETE FROM profiles WHERE id = ?", (profile_id,)).rowcount > 0


def _profile_name_free(db: sqlite3.Connection, name: str, own_id: str) -> None:
    """StoreConflict when another profile's name is ``name`` but for case ("Anna" beside
    "anna" read as the same profile in every list). A profile keeping its own name is not
    refused, though an older server let another take it in another case."""
    own = db.execute("SELECT name FROM profiles WHERE id = ?", (own_id,)).fetchone()
    if own is not None and own[0] == name:
        return
    taken = db.execute("SELECT name FROM profiles WHERE lower(name) = lower(?) AND id != ? "
                       "AND name != ?", (name, own_id, name)).fetchone()
    if taken is not None:
        raise StoreConflict(f"a profile named {taken[0]!r} exists already, which differs from "
                            f"{name!r} only in case")


def _checked(ident: str) -> str:
    if not is_id(ident):
        raise ValueError(f"not a store id: {ident!r}")
    return ident


def _recording(r: sqlite3.Row) -> RecordingRow:
    return RecordingRow(r["id"], r["name"], r["file_name"], r["format"], r["size_bytes"],
                        r["sha256"], r["created_at"], r["origin"], json.loads(r["info"]))


def _map(r: sqlite3.Row) -> MapRow:
    return MapRow(r["id"], r["name"], json.loads(r["doc"]), r["image_name"], r["media_type"],
                  bool(r["georeferenced"]), r["revision"], r["created_at"], r["updated_at"])


def _profile(r: sqlite3.Row) -> ProfileRow:
    return ProfileRow(r["id"], r["name"], json.loads(r["settings"]), r["created_at"],
                      r["updated_at"])
