"""The dashboard's copies of the server's contracts are current (no browser needed):
the settings JSON Schema the tuning panel falls back to, and the TypeScript message types
generated from the WebSocket message schema."""

from __future__ import annotations

import json
import shutil
import subprocess
import warnings
from pathlib import Path

import pytest

from pdr.settings import Settings

with warnings.catch_warnings():
    # pytest runs with -W error; importing the server's stack warns about things that are
    # not ours (FastAPI importing a deprecated opentelemetry module): as tests/integration
    warnings.simplefilter("ignore", DeprecationWarning)
    from pdr.server.messages import json_schema

FRONTEND = Path(__file__).resolve().parents[2] / "frontend"


def test_the_bundled_settings_schema_is_the_settings_tree() -> None:
    bundled = json.loads((FRONTEND / "src/api/settings.schema.json").read_text(encoding="utf-8"))
    assert bundled == Settings.model_json_schema(), (
        "frontend/src/api/settings.schema.json is out of date: cd frontend && npm run "
        "settings-schema")


def test_the_message_types_are_generated_from_the_message_schema(tmp_path: Path) -> None:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    schema = tmp_path / "messages.schema.json"
    schema.write_text(json.dumps(json_schema(), indent=2, sort_keys=True) + "\n")
    out = tmp_path / "messages.ts"
    subprocess.run([node, str(FRONTEND / "scripts/schema-types.mjs"), str(schema), str(out)],
                   check=True, capture_output=True)
    assert out.read_text() == (FRONTEND / "src/api/messages.ts").read_text(), (
        "frontend/src/api/messages.ts is out of date with pdr.server.messages: cd frontend "
        "&& npm run types (after the server writes src/api/messages.schema.json)")
