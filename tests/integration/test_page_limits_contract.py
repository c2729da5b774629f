"""The page's number limits are the server's: the map editor's (frontend/src/state/geo.ts,
MAP_LIMITS) the map format's and the georeference route's, the step-length panel's distance
(frontend/src/views/steplength.ts) the fit route's. A drift would refuse in the page what
the server takes, or send what it refuses."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from pydantic import BaseModel

from pdr.maps import CircleZone, Map
from pdr.server.routes.analysis import StepLengthBody
from pdr.server.routes.maps import Georeference

FRONTEND = Path(__file__).resolve().parents[2] / "frontend" / "src"
GEO_TS = FRONTEND / "state" / "geo.ts"
STEP_LENGTH_TS = FRONTEND / "views" / "steplength.ts"


def page_limits(source: Path = GEO_TS) -> dict[str, dict[str, Any]]:
    """Each ``name: { min: …, minExclusive: …, max: …, maxExclusive: … }`` of a source file
    (an object's member or a ``const``)."""
    text = source.read_text(encoding="utf-8")
    limits = {}
    pattern = r"^\s*(?:const\s+)?(\w+)(?::\s*\w+)?\s*[:=]\s*\{ (min: [^}]*)\},?;?$"
    for name, body in re.findall(pattern, text, flags=re.M):
        fields = dict(re.findall(r"(\w+): ([^,]+)", body))
        limits[name] = {k: v.strip().strip('"') for k, v in fields.items()}
    return limits


def server_limits(model: type[BaseModel], field: str) -> tuple[float, bool, float, bool]:
    """(min, exclusive, max, exclusive) of a model's number field, from its JSON Schema."""
    schema = model.model_json_schema()["properties"][field]
    schema = next((s for s in schema.get("anyOf", [schema]) if s.get("type") == "number"),
                  schema)
    low = schema.get("exclusiveMinimum", schema.get("minimum"))
    high = schema.get("exclusiveMaximum", schema.get("maximum"))
    return low, "exclusiveMinimum" in schema, high, "exclusiveMaximum" in schema


@pytest.mark.parametrize(("source", "name", "model", "field"), [
    (GEO_TS, "strength", CircleZone, "strength_uT"), (GEO_TS, "radius", CircleZone, "radius_m"),
    (GEO_TS, "distance", Georeference, "distance_m"), (GEO_TS, "north", Map, "north_deg"),
    (STEP_LENGTH_TS, "DISTANCE", StepLengthBody, "distance_m")])
def test_the_pages_limits_are_the_servers(source: Path, name: str, model: type[BaseModel],
                                          field: str) -> None:
    page = page_limits(source)[name]
    shown = (float(page["min"]), page["minExclusive"] == "true", float(page["max"]),
             page["maxExclusive"] == "true")
    assert shown == server_limits(model, field)


@pytest.mark.parametrize(("name", "good"), [
    ("man-waist", True), ("Anna 2.b_c", True), ("-lead", False), ("trail ", False),
    ("a/b", False), ("x" * 80, True)])
def test_the_pages_profile_name_rule_is_the_servers(name: str, good: bool) -> None:
    """frontend/src/ui/text.ts checks a profile's name before saving, as routes/profiles.py
    will: the same pattern, and both take and refuse the same names."""
    from pydantic import TypeAdapter, ValidationError

    from pdr.server.routes.profiles import ProfileName

    page = re.search(r"const PROFILE_NAME = /(.+)/;", (FRONTEND / "ui" / "text.ts").read_text())
    assert page is not None
    assert bool(re.fullmatch(page.group(1), name)) == good
    try:
        TypeAdapter(ProfileName).validate_python(name)
        taken = True
    except ValidationError:
        taken = False
    assert taken == good
