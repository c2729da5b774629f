"""The REST API under ``/api``: one module per resource, each exporting ``router``."""

from __future__ import annotations

from fastapi import APIRouter

from . import analysis, devices, maps, meta, profiles, recordings


def api_router() -> APIRouter:
    """Every resource's routes, under ``/api``."""
    router = APIRouter(prefix="/api")
    for module in (meta, recordings, analysis, maps, profiles, devices):
        router.include_router(module.router)
    return router
