"""Recordings: upload (validated, format detected), list, get, download, delete."""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, File, Form, UploadFile, status
from fastapi.responses import FileResponse
from pydantic import BaseModel, Field

from ...formats import FORMAT_NAMES, format_summaries
from ..auth import Operator
from ..catalog import discard, staging_dir
from ..problems import responses
from ..services import Services
from ..store import RecordingRow, safe_name
from .common import StoreIdPath, check_id, save_upload, stored_file

router = APIRouter(prefix="/recordings", tags=["recordings"])


class RecordingOut(BaseModel):
    """A stored recording and what its reader found in it."""

    id: str
    name: str
    format: str
    origin: str = Field(description="'upload', 'bundled' or 'live'.")
    size_bytes: int
    sha256: str
    created_at: float = Field(description="Unix time (s).")
    t0: float = Field(description="First time stamp (s, the recording's clock).")
    duration_s: float
    sample_rate_hz: float
    sensors: list[str]
    samples: int
    notes: list[str]
    declared: dict[str, Any] = Field(description="What the file declares about itself.")
    waypoints: int = Field(description="Ground-truth waypoints it carries.")
    truth: bool = Field(description="Whether a simulator ground truth is kept with it.")
    site_map: str | None = Field(default=None, description="The name of the map the "
                                 "recording was made on, if its ground truth says.")
    walker: str | None = Field(default=None, description="The walker and placement its "
                               "ground truth names (`man-waist`): the bundled settings "
                               "profile of that name fits it.")
    fixes: int = Field(default=0, description="Position fixes it carries (a live session's), "
                       "which its analyses take unless told otherwise.")
    profile: str | None = Field(default=None, description="The saved profile a live "
                                "handset's session ran with last (its id), which fits it.")
    # a list, not a tuple: the tuple's OpenAPI prefixItems trips schemathesis's response check
    start: Annotated[list[float], Field(min_length=2, max_length=2)] | None = Field(
        default=None, description="Where a live handset's track began [x, y] (m), which its "
        "analyses start from unless told otherwise.")

    @classmethod
    def of(cls, row: RecordingRow) -> RecordingOut:
        info = row.info
        return cls(id=row.id, name=row.name, format=row.format, origin=row.origin,
                   size_bytes=row.size_bytes, sha256=row.sha256, created_at=row.created_at,
                   t0=info["t0"], duration_s=info["duration_s"],
                   sample_rate_hz=info["sample_rate_hz"], sensors=info["sensors"],
                   samples=info["samples"], notes=info["notes"], declared=info["declared"],
                   waypoints=info["waypoints"], truth=info.get("truth", False),
                   site_map=info.get("site_map"), walker=info.get("walker"),
                   fixes=len(info.get("fixes", [])), **_session_facts(info))


def _session_facts(info: dict[str, Any]) -> dict[str, Any]:
    session = info.get("session") or {}
    start = session.get("start")
    return {"profile": session.get("profile"),
            "start": None if start is None else [float(start[0]), float(start[1])]}


FormatName = Annotated[str, Form(description=f"auto, or one of {', '.join(FORMAT_NAMES)}.",
                                 max_length=40)]
FolderName = Annotated[str | None, Form(
    description="The name of the folder the file came from: formats that read the "
    "placement or the walk's name from it (Oxford, Tyrex) see it.", max_length=100)]


class FormatOut(BaseModel):
    """A format an upload may be read as."""

    name: str
    summary: str = Field(description="What its reader expects.")


@router.get("/formats", summary="The formats a recording may be read as")
def list_formats() -> list[FormatOut]:
    """In the order detection tries them (``format`` of an upload: one of these, or auto)."""
    return [FormatOut(name=name, summary=summary)
            for name, summary in format_summaries().items()]


@router.get("", summary="List the recordings")
def list_recordings(services: Services) -> list[RecordingOut]:
    return [RecordingOut.of(row) for row in services.store.recordings()]


@router.post("", status_code=status.HTTP_201_CREATED, summary="Upload a recording",
             responses=responses(401, 413, 422))
async def upload_recording(services: Services, _: Operator,
                           file: Annotated[UploadFile, File(description="The recording.")],
                           format: FormatName = "auto",
                           folder: FolderName = None,
                           truth: Annotated[UploadFile | None, File(
                               description="Optional simulator ground truth (.truth.json)."
                           )] = None) -> RecordingOut:
    """Store a recording after reading it fully: a file that cannot be read is refused
    with 422 and a message saying what is wrong and where (line, column)."""
    name = safe_name(file.filename or "", "recording")
    staging = staging_dir(services.store)
    try:
        # in a folder of the name it came from (a reader may take the placement from it)
        place = staging / safe_name(folder or "", "upload")
        place.mkdir()
        target = place / name
        limit = services.config.max_upload_bytes
        await save_upload(file, target, limit, "file")
        truth_file = None
        if truth is not None:
            # a hidden folder: safe_name never makes a recording's name start with a dot
            truth_file = staging / ".truth" / "upload.truth.json"
            truth_file.parent.mkdir()
            await save_upload(truth, truth_file, limit, "truth")
        row = await asyncio.to_thread(services.catalog.import_file, target, name=name,
                                      format=format, truth=truth_file)
    finally:
        discard(staging)
    return RecordingOut.of(row)


@router.get("/{rec_id}", summary="One recording", responses=responses(404))
def get_recording(services: Services, rec_id: StoreIdPath) -> RecordingOut:
    return RecordingOut.of(services.catalog.row(check_id(rec_id, "recording")))


@router.get("/{rec_id}/file", summary="Download a recording's file",
            response_class=FileResponse, responses=responses(404))
def download_recording(services: Services, rec_id: StoreIdPath) -> FileResponse:
    row = services.catalog.row(check_id(rec_id, "recording"))
    path = stored_file(services.store.recording_path(row), f"file of recording {row.name!r}")
    return FileResponse(path, filename=row.name, media_type="application/octet-stream")


@router.delete("/{rec_id}", status_code=status.HTTP_204_NO_CONTENT,
               summary="Delete a recording (and its cached analyses)",
               responses=responses(401, 404))
def delete_recording(services: Services, _: Operator, rec_id: StoreIdPath) -> None:
    services.catalog.delete(check_id(rec_id, "recording"))
