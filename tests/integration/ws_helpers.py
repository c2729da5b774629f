"""WebSocket helpers shared by the server's integration tests."""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Callable
from typing import Any

from websockets.asyncio.client import ClientConnection

Message = dict[str, Any]


async def receive(ws: ClientConnection, timeout: float = 10.0) -> Message:
    message: Message = json.loads(await asyncio.wait_for(ws.recv(), timeout))
    return message


async def until(ws: ClientConnection, done: Callable[[Message], bool],
                seen: list[Message] | None = None, timeout: float = 15.0) -> Message:
    """Read until ``done(message)``; every message read goes into ``seen``. A timeout
    fails with the last messages read."""
    seen = [] if seen is None else seen
    deadline = time.monotonic() + timeout
    while True:
        try:
            message = await receive(ws, max(deadline - time.monotonic(), 0.01))
        except TimeoutError:
            raise TimeoutError(f"not seen in {timeout} s; last messages: {seen[-5:]}") from None
        seen.append(message)
        if done(message):
            return message
