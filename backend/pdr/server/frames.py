"""Writing several waiting messages to a WebSocket in one go.

Through ASGI every message is a ``send`` through Starlette's and uvicorn's layers and a
write to the socket of its own: with 200 handsets and 20 viewers, some 13,000 a second and
most of the server's event loop. :func:`frame_writer` finds, behind the server's ``send``
(as :mod:`.abort` does), uvicorn's sans-I/O WebSocket protocol, and returns a
:class:`FrameWriter` that frames a list of texts with it (the same frames, per-message
deflate included) and hands them to the transport in one write. It is used only when a
plain ``send`` would do nothing else than frame and write: not before the handshake, after
a close, or while the transport asks the writer to wait (the sender then takes one message
and waits in ``send``, and the client's queue fills, drops and stalls as before). Where
that protocol is not found (another server, another WebSocket implementation) there is no
writer and every message goes through ASGI.
"""

from __future__ import annotations

from typing import Any

from starlette.types import Send
from websockets.protocol import State

#: The scope key of a connection's frame writer (or None), set by :class:`.abort.AbortHandle`.
SCOPE_KEY = "pdr.frames"

_PROTOCOL_STATE = ("conn", "transport", "writable", "disconnected", "handshake_complete",
                   "close_sent", "initial_response")


class FrameWriter:
    """Frames texts with uvicorn's sans-I/O WebSocket protocol and writes them at once."""

    def __init__(self, protocol: Any) -> None:
        self._protocol = protocol

    def ready(self) -> bool:
        """Whether a plain ``send`` would only frame and write now (else: send by ASGI)."""
        protocol = self._protocol
        return (protocol.writable.is_set() and not protocol.disconnected
                and protocol.handshake_complete and not protocol.close_sent
                and protocol.initial_response is None and protocol.conn.state is State.OPEN)

    def write(self, texts: list[str]) -> None:
        """Frame ``texts`` (call it only just after :meth:`ready` said True) and write them
        to the transport in one go."""
        conn = self._protocol.conn
        for text in texts:
            conn.send_text(text.encode())
        self._protocol.transport.write(b"".join(conn.data_to_send()))


def frame_writer(send: Send) -> FrameWriter | None:
    """A writer of texts as WebSocket data frames behind ``send``, if it can be found."""
    protocol = getattr(send, "__self__", None)
    if protocol is None or not all(hasattr(protocol, name) for name in _PROTOCOL_STATE):
        return None
    conn = protocol.conn
    if not (callable(getattr(conn, "send_text", None))
            and callable(getattr(conn, "data_to_send", None)) and hasattr(conn, "state")):
        return None
    return FrameWriter(protocol)
