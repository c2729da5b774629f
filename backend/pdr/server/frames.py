"""Writing several waiting messages to a WebSocket in one go.

Through ASGI every message is a ``send`` through Starlette's and uvicorn's layers and a
write to the socket of its own: with 200 handsets and 20 viewers, some 13,000 a second and
most of the server's event loop. :func:`frame_writer` finds, behind the server's ``send``
(as :mod:`.abort` does), uvicorn's sans-I/O WebSocket protocol, and returns a function that
frames a list of texts with it (the same frames, per-message deflate included) and hands
them to the transport in one write. It declines (returns False) whenever a plain ``send``
would do anything else than frame and write: before the handshake, after a close, while
the transport asks the writer to wait (the sender then waits in ``send``, and the client's
queue fills, drops and stalls as before). Where that protocol is not found (another
server, another WebSocket implementation) there is no writer and every message goes
through ASGI.
"""

from __future__ import annotations

from collections.abc import Callable

from starlette.types import Send
from websockets.protocol import State

#: The scope key of a connection's frame writer (or None), set by :class:`.abort.AbortHandle`.
SCOPE_KEY = "pdr.frames"

FrameWriter = Callable[[list[str]], bool]

_PROTOCOL_STATE = ("conn", "transport", "writable", "disconnected", "handshake_complete",
                   "close_sent", "initial_response")


def frame_writer(send: Send) -> FrameWriter | None:
    """A function writing texts as WebSocket data frames behind ``send``, if it can."""
    protocol = getattr(send, "__self__", None)
    if protocol is None or not all(hasattr(protocol, name) for name in _PROTOCOL_STATE):
        return None
    conn = protocol.conn
    if not (callable(getattr(conn, "send_text", None))
            and callable(getattr(conn, "data_to_send", None))):
        return None

    def write(texts: list[str]) -> bool:
        """Frame and write ``texts`` (True), or do nothing (False: send them by ASGI)."""
        if (not protocol.writable.is_set() or protocol.disconnected
                or not protocol.handshake_complete or protocol.close_sent
                or protocol.initial_response is not None or conn.state is not State.OPEN):
            return False
        for text in texts:
            conn.send_text(text.encode())
        protocol.transport.write(b"".join(conn.data_to_send()))
        return True

    return write
