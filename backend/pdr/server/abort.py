"""Cutting off a stalled WebSocket client for real.

ASGI has no way to drop a connection: a close frame waits behind the data the client does
not read, and so does the server's ``transport.close()``. :class:`AbortHandle`, the outermost
middleware, keeps for each WebSocket connection a function that aborts its transport, found
on the server's ``send`` callable (uvicorn passes its protocol's bound method, whose
protocol holds the asyncio transport). Where that is not found (another server), the
endpoint falls back to an ordinary close. The abort is a TCP reset (linger 0).
"""

from __future__ import annotations

import contextlib
import socket
import struct
from collections.abc import Callable

from starlette.types import ASGIApp, Receive, Scope, Send

from . import frames

SCOPE_KEY = "pdr.abort"


class AbortHandle:
    """Put ``scope["pdr.abort"]``: a callable that aborts the connection, or None; and
    ``scope["pdr.frames"]``: the connection's :func:`.frames.frame_writer`, or None."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "websocket":
            scope[SCOPE_KEY] = aborter(send)
            scope[frames.SCOPE_KEY] = frames.frame_writer(send)
        await self.app(scope, receive, send)


def aborter(send: Send) -> Callable[[], None] | None:
    """A function that resets the connection behind a server's ``send``, if it can be found."""
    protocol = getattr(send, "__self__", None)
    transport = getattr(protocol, "transport", None)
    abort = getattr(transport, "abort", None)
    if transport is None or not callable(abort):
        return None

    def reset() -> None:
        # linger 0: the kernel drops what the client did not read and sends a reset, so an
        # unread backlog does not keep the socket alive after the transport is gone
        sock = transport.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        abort()

    return reset
