"""The replay and monitoring server (issue 5): FastAPI routes, WebSocket endpoints, the hub.

:func:`~.app.create_app` builds it; ``pdr serve`` (:mod:`.cli`) runs it under uvicorn.
Modules, one concept each: :mod:`.config` deployment settings; :mod:`.store` SQLite and
files; :mod:`.catalog` recordings in and out; :mod:`.analysis` analysis requests and their
cache; :mod:`.auth` the operator token; :mod:`.problems` user errors as 4xx answers;
:mod:`.settings_input` settings from clients; :mod:`.routes` one module per resource;
:mod:`.messages` every WebSocket message; :mod:`.events` pipeline events as messages;
:mod:`.hub` fan-out with bounded queues (the broker seam); :mod:`.replay` replay sessions;
:mod:`.handset` and :mod:`.live` live handsets; :mod:`.ws` the WebSocket endpoints;
:mod:`.seed` bundled data; :mod:`.limits` request sizes; :mod:`.images` map images;
:mod:`.static` the dashboard; :mod:`.bench` the load benchmark.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ServerConfig", "create_app"]


def __getattr__(name: str) -> Any:
    """``create_app`` and ``ServerConfig``, imported on first use (the live worker process
    imports this package and needs neither FastAPI nor pydantic-settings)."""
    if name == "create_app":
        from .app import create_app

        return create_app
    if name == "ServerConfig":
        from .config import ServerConfig

        return ServerConfig
    raise AttributeError(name)
