"""Pieces the route modules share: typed path parameters, and reading an upload to disk."""

from __future__ import annotations

import errno
from pathlib import Path
from typing import Annotated

from fastapi import Path as PathParam
from fastapi import UploadFile

from ..limits import size_text
from ..problems import ApiError
from ..store import is_id

#: A path parameter that must look like a store id (anything else cannot exist: 404).
StoreIdPath = Annotated[str, PathParam(description="Id (16 hex digits).", max_length=40)]

#: Chunk size when copying an upload (bytes).
_CHUNK = 1 << 20


def check_id(ident: str, what: str) -> str:
    """``ident`` if it can be a store id; else the thing cannot exist (404)."""
    if not is_id(ident):
        raise ApiError.not_found(what, ident)
    return ident


def stored_file(path: Path, what: str) -> Path:
    """``path`` if the data folder still holds it; else a 404 saying it is missing."""
    if not path.is_file():
        raise ApiError(404, f"the {what} is missing from the data folder")
    return path


async def save_upload(upload: UploadFile, target: Path, limit: int, field: str) -> int:
    """Copy ``upload`` (the form's ``field``) to ``target``; 413 beyond ``limit`` bytes, 422
    when it is empty, 507 when the server's disk is full."""
    size = 0
    try:
        with target.open("wb") as out:
            while block := await upload.read(_CHUNK):
                size += len(block)
                if size > limit:
                    raise ApiError(413, "the upload is larger than the limit of "
                                   f"{size_text(limit)}")
                out.write(block)
    except OSError as error:
        if error.errno not in (errno.ENOSPC, errno.EDQUOT):
            raise
        raise ApiError(507, "the server's disk is full: the upload was not stored") from None
    if size == 0:
        raise ApiError(422, f"the uploaded {field} is empty", field=field)
    return size
