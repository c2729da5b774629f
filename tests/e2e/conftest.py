"""Browser tests: the real server (``pdr serve``) on a free port and a temporary data folder,
serving the built dashboard (``frontend/dist``), driven by Playwright in Debian's Chromium.

The dashboard must be built first (``cd frontend && npm ci && npm run build``); without a
build these tests are skipped, or fail under CI (``CI`` set), saying so. Screenshots of
every flow go to ``tests/e2e/artifacts/`` (not kept in git).
"""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from e2e_support import (
    ARTIFACTS,
    CHROMIUM,
    DIST,
    LIVE_ENV,
    ROOT,
    TOKEN,
    Server,
    free_port,
    need_build,
    need_chromium,
    serve_command,
)


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """The real server with the bundled maps and recordings, for the whole session."""
    need_build()
    need_chromium()
    data = tmp_path_factory.mktemp("pdr-data")
    port = free_port()
    log = data / "server.log"
    env = {**os.environ, "PDR_OPERATOR_TOKEN": TOKEN, "PDR_FRONTEND_DIST": str(DIST),
           **LIVE_ENV}
    with log.open("w") as out:
        process = subprocess.Popen([*serve_command(), "--host", "127.0.0.1", "--port",
                                    str(port), "--data", str(data), "--log-level", "warning"],
                                   stdout=out, stderr=subprocess.STDOUT, env=env, text=True,
                                   cwd=ROOT)
    url = f"http://127.0.0.1:{port}"
    server = Server(url, data, process, log)
    deadline = time.monotonic() + 30
    while True:
        try:
            server.api("GET", "/api/health")
            break
        except Exception:
            if process.poll() is not None or time.monotonic() > deadline:
                process.kill()
                pytest.fail(f"the server did not start:\n{log.read_text()[-3000:]}")
            time.sleep(0.2)
    yield server
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()


@pytest.fixture(scope="session")
def base_url(server: Server) -> str:
    """The server's URL (replaces pytest-base-url's fixture, which pytest 9 warns about)."""
    return server.url


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args: dict[str, Any]) -> dict[str, Any]:
    """Debian's Chromium, headless, without network side traffic."""
    need_chromium()
    return {**browser_type_launch_args, "executable_path": CHROMIUM, "headless": True,
            "args": ["--no-sandbox", "--headless", "--disable-gpu",
                     "--disable-background-networking", "--disable-component-update",
                     "--disable-sync", "--no-first-run", "--disable-quic"]}


@pytest.fixture(scope="session")
def browser_context_args(browser_context_args: dict[str, Any]) -> dict[str, Any]:
    return {**browser_context_args, "viewport": {"width": 1400, "height": 1000},
            "accept_downloads": True}


@pytest.fixture(scope="session", autouse=True)
def _artifacts() -> None:
    ARTIFACTS.mkdir(exist_ok=True)


@pytest.fixture
def shot(page: Any, request: pytest.FixtureRequest) -> Callable[[str], Path]:
    """Save a full-page screenshot ``<test>-<step>.png`` into the artifacts folder."""
    def take(step: str) -> Path:
        path = ARTIFACTS / f"{request.node.name}-{step}.png"
        page.screenshot(path=str(path), full_page=True)
        return path

    return take


@pytest.fixture
def page_errors(page: Any) -> list[str]:
    """Uncaught errors of the page (a test asserts there are none)."""
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    return errors


