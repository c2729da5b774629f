"""Server fixtures: an app on a temporary data folder, a TestClient, a real uvicorn server."""

from __future__ import annotations

import socket
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path

import pytest

with warnings.catch_warnings():
    # pytest runs with -W error, and importing this stack warns twice about things that are
    # not ours: FastAPI imports opentelemetry._logs (deprecated in opentelemetry 1.46), and
    # Starlette 1.x's TestClient asks for httpx2 (the pinned httpx still works).
    warnings.simplefilter("ignore", DeprecationWarning)
    from starlette.exceptions import StarletteDeprecationWarning

    warnings.simplefilter("ignore", StarletteDeprecationWarning)
    import uvicorn
    from fastapi import FastAPI
    from fastapi.testclient import TestClient
    from pydantic import SecretStr

    from pdr.server import ServerConfig, create_app

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "recordings" / "demo-synthetic-walk.csv"
TOKEN = "test-operator-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
#: The TestClient's address: a loopback name, which the default config answers to.
LOCAL = "http://127.0.0.1"


def make_config(data_dir: Path, **changes: object) -> ServerConfig:
    """A config on ``data_dir`` with the test token, no bundled maps and no dashboard."""
    values: dict[str, object] = {
        "data_dir": data_dir, "operator_token": SecretStr(TOKEN), "bundled_maps": None,
        "bundled_recordings": None, "frontend_dist": None, "stall_timeout_s": 2.0}
    values.update(changes)
    return ServerConfig(**values)  # type: ignore[arg-type]


@pytest.fixture
def config(tmp_path: Path) -> ServerConfig:
    return make_config(tmp_path / "data")


@pytest.fixture
def configure(tmp_path: Path) -> Callable[..., ServerConfig]:
    """Make a config on a fresh data folder, with changes: ``configure(max_body_bytes=1024)``."""
    count = 0

    def make(**changes: object) -> ServerConfig:
        nonlocal count
        count += 1
        return make_config(tmp_path / f"data{count}", **changes)

    return make


@pytest.fixture
def open_client() -> Iterator[Callable[[ServerConfig], TestClient]]:
    """Open a TestClient on an app for a config; all are closed after the test."""
    opened: list[TestClient] = []

    def make(config: ServerConfig) -> TestClient:
        test_client = TestClient(create_app(config), base_url=LOCAL)
        test_client.__enter__()
        opened.append(test_client)
        return test_client

    yield make
    for test_client in reversed(opened):
        test_client.__exit__(None, None, None)


@pytest.fixture
def client(config: ServerConfig) -> Iterator[TestClient]:
    with TestClient(create_app(config), base_url=LOCAL) as test_client:
        yield test_client


@pytest.fixture
def demo_id(client: TestClient) -> str:
    """The demo walk, uploaded."""
    with DEMO.open("rb") as handle:
        answer = client.post("/api/recordings", headers=AUTH,
                             files={"file": (DEMO.name, handle, "text/csv")})
    assert answer.status_code == 201, answer.text
    rec_id: str = answer.json()["id"]
    return rec_id


@dataclass
class LiveServer:
    """A uvicorn server in a thread, on a free port."""

    app: FastAPI
    host: str
    port: int

    @property
    def http(self) -> str:
        return f"http://{self.host}:{self.port}"

    @property
    def ws(self) -> str:
        return f"ws://{self.host}:{self.port}"


def free_socket() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("127.0.0.1", 0))
    return sock


@contextmanager
def serving(config: ServerConfig) -> Iterator[LiveServer]:
    """Run the real server (uvicorn, real sockets) for ``config`` until the block ends."""
    app = create_app(config)
    sock = free_socket()
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", lifespan="on",
                                           ws_max_size=config.max_ws_message_bytes,
                                           ws_per_message_deflate=config.ws_compression,
                                           timeout_graceful_shutdown=2))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 10.0
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("uvicorn did not start")
        time.sleep(0.01)
    try:
        yield LiveServer(app, "127.0.0.1", sock.getsockname()[1])
    finally:
        server.should_exit = True
        thread.join(10.0)
        sock.close()


@pytest.fixture
def live_server(config: ServerConfig) -> Iterator[LiveServer]:
    """The real server on the test's config, stopped after the test."""
    with serving(config) as server:
        yield server


@pytest.fixture
def live_server_for() -> Iterator[Callable[[ServerConfig], LiveServer]]:
    """Start real servers on other configs; all are stopped after the test."""
    with ExitStack() as stack:
        yield lambda config: stack.enter_context(serving(config))


@pytest.fixture
def demo_id_live(live_server: LiveServer) -> str:
    """The demo walk, uploaded to the live server."""
    import httpx

    with DEMO.open("rb") as handle:
        answer = httpx.post(f"{live_server.http}/api/recordings", headers=AUTH,
                            files={"file": (DEMO.name, handle, "text/csv")}, timeout=10)
    assert answer.status_code == 201, answer.text
    rec_id: str = answer.json()["id"]
    return rec_id


@pytest.fixture
def auth() -> dict[str, str]:
    """The operator's Authorization header."""
    return dict(AUTH)


@pytest.fixture
def demo_path() -> Path:
    """The bundled demo walk (90 s, 50 Hz, 9 axes, pdr-csv)."""
    return DEMO
