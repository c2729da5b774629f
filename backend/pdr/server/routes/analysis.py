"""Analysis of a stored recording: the JSON of ``pdr analyze --json``, cached."""

from __future__ import annotations

import asyncio
import dataclasses
from typing import Annotated, Any

from fastapi import APIRouter, Body
from fastapi.responses import Response
from pydantic import BaseModel, ConfigDict, Field

from ..analysis import (
    AnalysisBody,
    StoreId,
    analysis_slot,
    cached_analysis,
    fit_step_length_of,
)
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


class StepLengthBody(BaseModel):
    """A walk of known length, and the settings it is analysed with."""

    model_config = ConfigDict(extra="forbid")

    distance_m: float = Field(gt=0.0, le=1e5, allow_inf_nan=False,
                              description="The distance walked, start to end (m).")
    profile: StoreId | None = Field(default=None, description="Profile to start from.")
    settings: dict[str, Any] | None = Field(default=None, description="Partial settings "
                                            "tree (over the preset, or over ``profile``).")


class StepLengthOut(BaseModel):
    """Weinberg's k that makes the walk's steps add up to the distance (section 3.1.2)."""

    k: float
    previous_k: float = Field(description="The k of the settings the walk was analysed "
                              "with.")
    steps: int
    estimated_m: float = Field(description="The distance with ``previous_k``.")
    distance_m: float
    report: str


@router.post("/recordings/{rec_id}/step-length-fit", summary="Fit Weinberg's k on a walk",
             response_model=StepLengthOut, responses=responses(404, 422))
async def fit_step_length(services: Services, rec_id: StoreIdPath,
                          body: StepLengthBody) -> StepLengthOut:
    """Fit k on the recording, a walk of ``distance_m`` (what ``pdr calibrate --distance``
    does), analysed with the profile and settings given and what its ground truth declares
    (mounting, site)."""
    request = AnalysisBody(profile=body.profile, settings=body.settings)
    async with analysis_slot():
        fitted = await asyncio.to_thread(fit_step_length_of, services.catalog,
                                         check_id(rec_id, "recording"), request,
                                         body.distance_m)
    return StepLengthOut(**dataclasses.asdict(fitted), report=fitted.report())
