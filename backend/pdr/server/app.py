"""The app factory: ``create_app(config)`` builds the whole server as one FastAPI app.

The lifespan opens the store, loads the bundled maps and demo recordings that are new to
this data folder, binds the hub to the event loop and starts the live monitor; on shutdown
it disconnects every handset and closes the store. The API is under ``/api`` (OpenAPI at
``/api/openapi.json``, docs at ``/api/docs``), the WebSocket endpoints under ``/ws``, the
dashboard at ``/``.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from starlette.middleware.trustedhost import TrustedHostMiddleware

from .. import __version__
from ..pipeline.compiled import warm_up
from . import live_logs, openapi, problems, ws
from .abort import AbortHandle
from .catalog import Catalog
from .config import ServerConfig
from .hub import Broker, Hub
from .limits import MULTIPART_OVERHEAD, BodyLimit
from .live import LiveManager
from .routes import api_router
from .seed import seed
from .services import AppServices
from .static import mount_dashboard
from .store import Store

log = logging.getLogger("pdr.server")

DESCRIPTION = """Replay and monitoring server of the PDR console.

Reading needs no login. Every request that changes something (uploads, deletes, settings,
devices, maps) needs the operator token: `Authorization: Bearer <PDR_OPERATOR_TOKEN>`.
Errors are JSON `{"detail": message, "field"?, "range"?, "line"?, "column"?}`.
WebSocket messages: `GET /api/messages/schema`.
"""


def create_app(config: ServerConfig | None = None, *, broker: Broker | None = None) -> FastAPI:
    """The server for ``config`` (default: from the environment); a token is generated
    when none is set (read it from ``app.state.operator_token``)."""
    config, _ = (config or ServerConfig()).with_token()
    services = _services(config, broker)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        services.hub.bind(asyncio.get_running_loop())
        await asyncio.to_thread(warm_up)  # the compiled per-sample loops, off the event loop
        if config.seed_bundled:
            loaded = await asyncio.to_thread(seed, services.catalog, config.bundled_recordings,
                                             config.bundled_maps)
            if loaded:
                log.info("loaded bundled data: %s", ", ".join(loaded))
        await asyncio.to_thread(services.catalog.backfill_truth_facts)
        recovered = await asyncio.to_thread(live_logs.recover, services.catalog,
                                            services.live.recordings_dir)
        if recovered:
            log.info("kept the live logs of the last run: %s", ", ".join(recovered))
        await services.live.start()
        try:
            yield
        finally:
            for facts, profile in await services.live.close():
                await asyncio.to_thread(live_logs.keep, services.catalog, facts,
                                        profile=profile)
            services.store.close()

    app = FastAPI(title="PDR console", version=__version__, description=DESCRIPTION,
                  lifespan=lifespan, openapi_url="/api/openapi.json", docs_url="/api/docs",
                  redoc_url=None)
    app.state.services = services
    app.state.operator_token = config.token()
    problems.install(app)
    openapi.install(app)
    app.include_router(api_router())
    app.include_router(ws.router)
    mount_dashboard(app, config.frontend_dist)
    app.add_middleware(BodyLimit, limit_for=_limits(config))
    app.add_middleware(CORSMiddleware, allow_origins=list(config.cors_origins),
                       allow_methods=["GET", "POST", "PUT", "PATCH", "DELETE"],
                       allow_headers=["Authorization", "Content-Type"],
                       expose_headers=["X-PDR-Cache"])
    app.add_middleware(TrustedHostMiddleware, allowed_hosts=config.trusted_hosts(),
                       www_redirect=False)
    app.add_middleware(AbortHandle)
    return app


def _services(config: ServerConfig, broker: Broker | None) -> AppServices:
    store = Store(config.data_dir, cache_entries=config.analysis_cache_entries,
                  cache_bytes=int(config.analysis_cache_mb * 2**20))
    hub = Hub(broker, queue_size=config.client_queue, stall_timeout_s=config.stall_timeout_s)
    return AppServices(config=config, store=store, catalog=Catalog(store), hub=hub,
                       live=LiveManager(hub, config))


def _limits(config: ServerConfig) -> Callable[[str, str], int]:
    def limit_for(method: str, path: str) -> int:
        if method == "POST" and path.rstrip("/") == "/api/recordings":
            return config.max_upload_bytes + MULTIPART_OVERHEAD
        if method == "POST" and path.rstrip("/") == "/api/maps":
            return config.max_image_bytes + MULTIPART_OVERHEAD
        return config.max_body_bytes

    return limit_for

