"""Analysis of a stored recording: the JSON of ``pdr analyze --json``, cached."""

from __future__ import annotations

import asyncio
import dataclasses
import math
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body
from fastapi.responses import Response
from pydantic import BaseModel, ConfigDict, Field, StrictFloat

from ...calibration import magnetometer
from ...errors import PipelineError
from ...pipeline import compass
from ...samples import FloatArray
from ..analysis import (
    AnalysisBody,
    StoreId,
    analysis_slot,
    cached_analysis,
    fit_step_length_of,
)
from ..catalog import Catalog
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

    distance_m: StrictFloat = Field(gt=0.0, le=1e5, allow_inf_nan=False,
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


#: At most this many magnetometer samples are sent for the plot (evenly spaced).
PLOT_SAMPLES = 4000

#: A vector in the device's axes (a list, not a tuple: the tuple's OpenAPI ``prefixItems``
#: trips schemathesis's response validation).
Vector = Annotated[list[float], Field(min_length=3, max_length=3)]


class CompassFitBody(BaseModel):
    """Which fit (``pdr calibrate --compass --method``)."""

    model_config = ConfigDict(extra="forbid")

    method: Literal["caruso", "ellipse", "ellipsoid"] = Field(
        default="ellipsoid", description="'ellipsoid': the device turned through all "
        "orientations; 'ellipse' (least squares) and 'caruso' (eqs. 2.11-2.14): one level "
        "turn about its z axis.")


class CompassFitOut(BaseModel):
    """The recording's magnetometer samples and the hard and soft iron fitted on them
    (``m_cal = soft_iron (m − hard_iron_uT)``), or why no fit is to be had."""

    method: str
    samples: int = Field(description="Magnetometer samples the fit used.")
    raw_uT: list[Vector] = Field(description=f"At most {PLOT_SAMPLES} of the samples, evenly "
                                 "spaced, in the device's axes (µT).")
    calibrated_uT: list[Vector] | None = Field(description="The same samples calibrated.")
    hard_iron_uT: Vector | None
    soft_iron: Annotated[list[Vector], Field(min_length=3, max_length=3)] | None
    field_uT: float | None = Field(description="The calibrated field's radius (a level "
                                   "turn's: its horizontal part).")
    warnings: list[str] = Field(description="Why a fit that was made may still be wrong.")
    refused: str | None = Field(description="Why no fit was made (the samples are still "
                                "there to look at).")


def _points(rows: FloatArray) -> list[list[float]]:
    return [[round(float(x), 3), round(float(y), 3), round(float(z), 3)] for x, y, z in rows]


def compass_fit_of(catalog: Catalog, rec_id: str, method: str) -> CompassFitOut:
    """The fit of ``pdr calibrate --compass --method METHOD`` on a stored recording."""
    row, recording = catalog.load(rec_id)
    mag = magnetometer(recording, row.name)
    shown = mag[::max(1, math.ceil(len(mag) / PLOT_SAMPLES))]
    samples = {"method": method, "samples": len(mag), "raw_uT": _points(shown)}
    try:
        fitted = compass.FITS[method](mag)
    except PipelineError as error:
        return CompassFitOut(**samples, calibrated_uT=None, hard_iron_uT=None, soft_iron=None,
                             field_uT=None, warnings=[], refused=str(error))
    return CompassFitOut(**samples, calibrated_uT=_points(fitted.apply(shown)),
                         hard_iron_uT=list(fitted.hard_iron_uT),
                         soft_iron=[list(row) for row in fitted.soft_iron],
                         field_uT=fitted.field_uT,
                         warnings=compass.fit_warnings(mag, fitted), refused=None)


@router.post("/recordings/{rec_id}/compass-fit", summary="Fit hard and soft iron on a turn",
             response_model=CompassFitOut, responses=responses(404, 422))
async def fit_compass(services: Services, rec_id: StoreIdPath,
                      body: Annotated[CompassFitBody | None, Body()] = None) -> CompassFitOut:
    """Fit the compass calibration on the recording, a device turned through 360° (what
    ``pdr calibrate --compass`` does), with the samples for a plot. A fit the samples do
    not allow (no full turn, a field that is not the Earth's) is ``refused`` with the
    reason; a recording without a magnetometer is a 422."""
    method = (body or CompassFitBody()).method
    async with analysis_slot():
        return await asyncio.to_thread(compass_fit_of, services.catalog,
                                       check_id(rec_id, "recording"), method)
