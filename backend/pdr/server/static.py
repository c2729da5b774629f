"""The dashboard at ``/``: the built front end (``frontend/dist``) if there is one.

Without a build, ``/`` answers a plain page that says so and how to build it; the API and
its documentation (``/api/docs``) work either way. Unknown paths under the dashboard fall
back to its ``index.html`` (the front end routes on the client).
"""

from __future__ import annotations

from pathlib import Path

from fastapi import FastAPI
from fastapi.responses import FileResponse, HTMLResponse
from starlette.exceptions import HTTPException
from starlette.staticfiles import StaticFiles
from starlette.types import Scope

NOT_BUILT = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>PDR console</title></head>
<body style="font-family: sans-serif; max-width: 40em; margin: 3em auto">
<h1>PDR console</h1>
<p>The dashboard is not built. Build it with <code>npm ci &amp;&amp; npm run build</code> in
<code>frontend/</code> and restart the server (or set <code>PDR_FRONTEND_DIST</code>).</p>
<p>The API works without it: see <a href="/api/docs">/api/docs</a>.</p>
</body></html>
"""


class _SinglePage(StaticFiles):
    """Static files with ``index.html`` for paths that are not files (client routing)."""

    async def get_response(self, path: str, scope: Scope):  # type: ignore[no-untyped-def]
        try:
            return await super().get_response(path, scope)
        except HTTPException as error:
            if error.status_code != 404 or path.startswith(("api/", "ws/")):
                raise
            return FileResponse(Path(str(self.directory)) / "index.html")


def mount_dashboard(app: FastAPI, dist: Path | None) -> bool:
    """Serve ``dist`` at ``/`` (True), or the not-built page (False)."""
    if dist is not None and (dist / "index.html").is_file():
        app.mount("/", _SinglePage(directory=dist, html=True), name="dashboard")
        return True

    @app.get("/", include_in_schema=False)
    def not_built() -> HTMLResponse:
        return HTMLResponse(NOT_BUILT)

    return False
