"""Request size limits, enforced before a route reads the body (pure ASGI middleware).

A request declaring a ``Content-Length`` over its limit is answered 413 at once; one that
streams more than its limit (chunked) is cut off with 413 when the limit is passed. Uploads
of recordings and map images have their own, larger limits.
"""

from __future__ import annotations

import json
from collections.abc import Callable

from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: Room for the multipart framing around an uploaded file (bytes).
MULTIPART_OVERHEAD = 64 * 1024


class BodyLimit:
    """413 for a request body larger than ``limit_for(method, path)`` bytes."""

    def __init__(self, app: ASGIApp, limit_for: Callable[[str, str], int]) -> None:
        self.app = app
        self.limit_for = limit_for

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.limit_for(scope["method"], scope["path"])
        declared = _content_length(scope)
        if declared is not None and declared > limit:
            await _too_large(send, limit)
            return
        seen = 0

        async def limited() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    raise HTTPException(413, "the request body is larger than the limit of "
                                        f"{size_text(limit)}")
            return message

        await self.app(scope, limited, send)


def size_text(limit: int) -> str:
    """A size limit as an operator reads it: ``64.1 MiB (67174400 bytes)``."""
    if limit < 1 << 20:
        return f"{limit} bytes"
    return f"{limit / (1 << 20):.1f} MiB ({limit} bytes)"


def _content_length(scope: Scope) -> int | None:
    for name, value in scope.get("headers", ()):
        if name == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None
    return None


async def _too_large(send: Send, limit: int) -> None:
    body = json.dumps({"detail": "the request body is larger than the limit of "
                       f"{size_text(limit)}"}).encode()
    await send({"type": "http.response.start", "status": 413,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": body})
