"""What the routes and endpoints share, built once per app: config, store, catalog, hub, live.

Routes take ``services: Services`` (an ``Annotated`` dependency) instead of reaching for
globals, so a test can build an app on a temporary data folder and nothing leaks between
apps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends
from starlette.requests import HTTPConnection

from .catalog import Catalog
from .config import ServerConfig
from .hub import Hub
from .live import LiveManager
from .store import Store


@dataclass
class AppServices:
    config: ServerConfig
    store: Store
    catalog: Catalog
    hub: Hub
    live: LiveManager


def get_services(connection: HTTPConnection) -> AppServices:
    services: AppServices = connection.app.state.services
    return services


#: A route parameter ``services: Services`` receives the app's services.
Services = Annotated[AppServices, Depends(get_services)]
