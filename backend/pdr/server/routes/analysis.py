"""Analysis of a stored recording: the JSON of ``pdr analyze --json``, cached."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body
from fastapi.responses import Response
from pydantic import BaseModel, Field

from ..analysis import AnalysisBody, cached_analysis
from ..problems import responses
from ..services import Services
from .common import StoreIdPath, check_id

router = APIRouter(tags=["analysis"])


class AnalysisResult(BaseModel):
    """What ``pdr analyze --json`` prints (README: "The command line")."""

    recording: dict[str, Any]
    settings: dict[str, Any] = Field(description="The full effective settings.")
    summary: dict[str, Any]
    steps: list[dict[str, Any]]
    candidates: list[dict[str, Any]]
    headings: dict[str, Any]
    table_4_2: dict[str, Any] | None = Field(default=None, description="With declared "
                                             "waypoints: the thesis's Table 4.2 row.")
    fixes: list[dict[str, Any]] = Field(default_factory=list, description="The position "
                                        "fixes taken: t, the step index, x, y, moved_m.")
    smoothed_track: list[list[float]] | None = Field(
        default=None, description="With a map that has walls: the map-matched positions "
        "with hindsight, one [x, y] per step.")


@router.post("/recordings/{rec_id}/analysis", summary="Analyse a recording",
             response_model=AnalysisResult, responses={
                 **responses(404, 422),
                 200: {"headers": {"X-PDR-Cache": {"description": "'hit' or 'miss'",
                                                   "schema": {"type": "string"}}}}})
async def analyse_recording(services: Services, rec_id: StoreIdPath,
                            body: Annotated[AnalysisBody | None, Body()] = None) -> Response:
    """Run the pipeline over the recording with the given settings (a partial tree over the
    preset, or over ``profile``), start, initial heading and map. The same request again is
    answered from the cache (header ``X-PDR-Cache: hit``)."""
    text, hit = await cached_analysis(services.catalog, check_id(rec_id, "recording"),
                                      body or AnalysisBody())
    return Response(text, media_type="application/json",
                    headers={"X-PDR-Cache": "hit" if hit else "miss"})
