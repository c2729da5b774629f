"""Redraw benchmark of the map canvas: 50 tracks × 10,000 points in headless Chromium.

    .venv/bin/python tests/e2e/bench_redraw.py [--dpr 1] [--json]

Serves ``frontend/dist`` on a loopback port, opens ``bench.html`` in Debian's Chromium
(build first: ``cd frontend && npm run build``), and prints the redraw time (median, 95th
percentile, max over 40 redraws, each forced through the rasteriser) with the whole view
fitted and zoomed in 8×. Target: ≤ 16 ms.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import json
import os
import sys
import threading
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DIST = ROOT / "frontend" / "dist"
CHROMIUM = os.environ.get("PDR_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass


def measure(page: Any, base_url: str, tracks: int = 50, points: int = 10_000) -> dict[str, Any]:
    """Open the benchmark page of the dashboard at ``base_url`` in ``page``; its result."""
    page.goto(f"{base_url}/bench.html?tracks={tracks}&points={points}")
    page.wait_for_function("document.body.dataset.result", timeout=120_000)
    result: dict[str, Any] = json.loads(page.evaluate("document.body.dataset.result"))
    return result


def run(dpr: float = 1.0, tracks: int = 50, points: int = 10_000) -> dict[str, Any]:
    """Serve ``frontend/dist`` on a loopback port and measure in a fresh Chromium."""
    from playwright.sync_api import sync_playwright

    if not (DIST / "bench.html").is_file():
        raise SystemExit("frontend/dist/bench.html is missing: cd frontend && npm run build")
    handler = functools.partial(_Quiet, directory=str(DIST))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 1440, "height": 900},
                                    device_scale_factor=dpr)
            result = measure(page, f"http://127.0.0.1:{httpd.server_address[1]}", tracks,
                             points)
            browser.close()
    finally:
        httpd.shutdown()
        httpd.server_close()
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dpr", type=float, default=1.0, help="devicePixelRatio")
    parser.add_argument("--json", action="store_true", help="print the raw result")
    args = parser.parse_args()
    r = run(args.dpr)
    if args.json:
        print(json.dumps(r))
        return 0
    print(f"{r['tracks']} tracks × {r['points_per_track']} points, canvas "
          f"{r['canvas_css_px'][0]}×{r['canvas_css_px'][1]} CSS px at dpr {r['dpr']}")
    for key, label in (("whole_view_ms", "whole view"), ("zoomed_8x_ms", "zoomed in 8×")):
        s = r[key]
        print(f"  {label:13s} redraw median {s['median']:.1f} ms, p95 {s['p95']:.1f} ms, "
              f"max {s['max']:.1f} ms ({s['points']} points drawn after decimation)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
