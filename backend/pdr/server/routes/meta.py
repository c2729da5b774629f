"""About the server: health, the operator token check, and the WebSocket message schema."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Response, status
from pydantic import BaseModel

from ... import __version__
from ..auth import Operator
from ..messages import VERSION, json_schema
from ..problems import responses
from ..services import Services

router = APIRouter(tags=["server"])


class Health(BaseModel):
    """Up, and counts: handsets, live viewers, viewers cut off (too slow, or flooding)."""

    status: str
    version: str
    message_version: int
    handsets: int
    live_clients: int
    disconnected: dict[str, int]


@router.get("/health", summary="Whether the server is up")
def health(services: Services) -> Health:
    from ..live import TOPIC

    return Health(status="ok", version=__version__, message_version=VERSION,
                  handsets=len(services.live.names),
                  live_clients=services.hub.clients(TOPIC),
                  disconnected=dict(services.hub.disconnected))


@router.get("/operator", status_code=status.HTTP_204_NO_CONTENT, responses=responses(401),
            summary="Whether the request carries the operator token")
def operator(_: Operator) -> Response:
    """204 with the right token, 401 without it or with another: a client checks the token
    it was given before the first change needs it."""
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get("/messages/schema", summary="JSON Schema of every WebSocket message")
def messages_schema() -> dict[str, Any]:
    return json_schema()
