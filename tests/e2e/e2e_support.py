"""What the browser tests share besides fixtures (conftest.py): where things are, the
server process and its API, and page helpers (enter the token, read canvas pixels).

A module of its own, not conftest.py, so that tests import it by a name no other test
folder uses.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import expect

ROOT = Path(__file__).resolve().parents[2]
DIST = ROOT / "frontend" / "dist"
ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
CHROMIUM = os.environ.get("PDR_CHROMIUM", "/usr/bin/chromium")
TOKEN = "e2e-operator-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}

#: Live timings short enough for a test: stale after 1.5 s, offline after 4 s, and the
#: no-movement alarm after 3 s without a step.
LIVE_ENV = {"PDR_STALE_AFTER_S": "1.5", "PDR_OFFLINE_AFTER_S": "4", "PDR_NO_MOVEMENT_S": "3"}


def need_build() -> None:
    if (DIST / "index.html").is_file():
        return
    reason = ("the dashboard is not built: run `cd frontend && npm ci && npm run build` "
              "before the browser tests")
    if os.environ.get("CI"):
        pytest.fail(reason)
    pytest.skip(reason)


def need_chromium() -> None:
    if Path(CHROMIUM).is_file():
        return
    reason = f"no Chromium at {CHROMIUM}: apt-get install chromium (or set PDR_CHROMIUM)"
    if os.environ.get("CI"):
        pytest.fail(reason)
    pytest.skip(reason)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def serve_command() -> list[str]:
    """``pdr serve`` when the command has it, else the server's own entry point."""
    pdr = Path(sys.executable).with_name("pdr")
    probe = subprocess.run([str(pdr), "serve", "--help"], capture_output=True, text=True,
                           check=False)
    if probe.returncode == 0:
        return [str(pdr), "serve"]
    return [sys.executable, "-m", "pdr.server.cli"]


@dataclass
class Server:
    url: str
    data: Path
    process: subprocess.Popen[str]
    log: Path

    def api(self, method: str, path: str, **kwargs: Any) -> Any:
        """Call the REST API (with the operator token); the decoded JSON answer."""
        import httpx

        response = httpx.request(method, f"{self.url}{path}", headers=AUTH, timeout=30,
                                 **kwargs)
        response.raise_for_status()
        return response.json() if response.content else None

    def recording_id(self, name: str) -> str:
        for row in self.api("GET", "/api/recordings"):
            if row["name"] == name:
                return str(row["id"])
        raise AssertionError(f"no recording named {name!r} on the server")


def open_dashboard(page: Any, server: Server, view: str = "replay") -> None:
    """Open the dashboard on ``view`` and enter the operator token as an operator would."""
    page.goto(f"{server.url}/#/{view}")
    page.get_by_label("Operator token", exact=True).fill(TOKEN)
    page.get_by_role("button", name="Save operator token").click()
    # the server takes it (checked at once, not at the first change)
    expect(page.get_by_label("Operator token state", exact=True)).to_have_text("accepted")


def canvas_stats(page: Any, label: str) -> dict[str, Any]:
    """Pixels of the canvas named ``label``: how many are track blue, and a checksum."""
    return page.get_by_role("img", name=label).evaluate("""(c) => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let blue = 0, sum = 0;
        for (let i = 0; i < d.length; i += 4) {
            const r = d[i], g = d[i + 1], b = d[i + 2];
            if (b > r + 40 && b > g + 15) blue++;
            sum = (sum * 31 + r + 7 * g + 13 * b) % 1000000007;
        }
        const view = JSON.parse(c.dataset.view || '{}');
        return {blue, sum, width: c.width, height: c.height, view};
    }""")


def pdr_analyze(path: Path, *args: str) -> dict[str, Any]:
    """What ``pdr analyze --json`` (with ``args``) says about ``path``."""
    pdr = shutil.which("pdr", path=str(Path(sys.executable).parent)) or "pdr"
    out = subprocess.run([pdr, "analyze", str(path), "--json", *args], capture_output=True,
                         text=True, check=True)
    return dict(json.loads(out.stdout))


def answer_next_dialog(page: Any, asked: list[str], *, accept: bool) -> None:
    """The page's next dialog (a confirm) is answered, its message kept in ``asked``."""
    def answer(dialog: Any) -> None:
        asked.append(dialog.message)
        if accept:
            dialog.accept()
        else:
            dialog.dismiss()

    page.once("dialog", answer)


def requests_sent(page: Any, methods: set[str], containing: str = "") -> list[tuple[str, str]]:
    """From now on, every request of ``methods`` the page sends (whose URL holds
    ``containing``), as (method, URL) in order: what a declined confirm must not send."""
    sent: list[tuple[str, str]] = []
    page.on("request", lambda r: sent.append((r.method, r.url))
            if r.method in methods and containing in r.url else None)
    return sent
