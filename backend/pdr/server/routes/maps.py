"""Maps: list, get (JSON and image), upload an image, georeference it, edit its contents.

A map is a ``pdr-map`` document (:mod:`pdr.maps`) and its image. An uploaded image starts as
a map with a provisional scale (``georeferenced: false``); ``POST .../georeference`` sets
metres per pixel from two clicked points and the distance between them, the origin and
north. ``PATCH`` edits walls, zones, checkpoints, routes and the other descriptive fields;
every change is validated as a whole map and bumps the revision (send ``revision`` to be
refused with 409 when someone else changed it first).
"""

from __future__ import annotations

import asyncio
import math
from typing import Annotated, Any

from fastapi import APIRouter, File, Form, UploadFile, status
from fastapi.responses import FileResponse
from pydantic import BaseModel, ConfigDict, Field, Strict, StrictFloat, StrictInt, ValidationError

from ... import maps
from ..auth import Operator
from ..catalog import discard, staging_dir
from ..images import inspect_image
from ..problems import ApiError, responses
from ..services import Services
from ..store import MapRow, StoreConflict
from .common import StoreIdPath, check_id, save_upload, stored_file

router = APIRouter(prefix="/maps", tags=["maps"])

#: Provisional scale of a map that is not georeferenced yet (m per px).
PROVISIONAL_MPP = 0.05

Pixel = tuple[Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)],
              Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]]


class MapSummary(BaseModel):
    id: str
    name: str
    title: str
    floor: str
    revision: int
    georeferenced: bool
    media_type: str
    image_size_px: list[int] = Field(description="Width and height (px).")
    metres_per_pixel: float

    @classmethod
    def of(cls, row: MapRow) -> MapSummary:
        doc = row.doc
        return cls(id=row.id, name=row.name, title=doc.get("title", ""),
                   floor=doc.get("floor", ""), revision=row.revision,
                   georeferenced=row.georeferenced, media_type=row.media_type,
                   image_size_px=list(doc["image_size_px"]),
                   metres_per_pixel=doc["metres_per_pixel"])


class MapOut(MapSummary):
    map: dict[str, Any] = Field(description="The pdr-map document.")
    image_url: str

    @classmethod
    def of(cls, row: MapRow) -> MapOut:
        summary = MapSummary.of(row).model_dump()
        return cls(**summary, map=row.doc, image_url=f"/api/maps/{row.id}/image")


class Georeference(BaseModel):
    """Scale from two image points a known distance apart; origin and north."""

    model_config = ConfigDict(extra="forbid")

    points_px: tuple[Pixel, Pixel] = Field(description="Two clicked image points (px).")
    distance_m: StrictFloat = Field(gt=0.0, le=1e5, allow_inf_nan=False,
                                    description="Their distance on the ground (m).")
    origin_px: Pixel | None = Field(default=None, description="Image point of the map's (0, "
                                    "0); default: the first point.")
    north_deg: StrictFloat | None = Field(default=None, ge=-360.0, le=360.0,
                                    description="True north, clockwise from the image's up.")
    declination_deg: StrictFloat | None = Field(default=None, ge=-180.0, le=180.0)
    revision: StrictInt | None = None


class MapEdit(BaseModel):
    """Fields to replace; those left out stay as they are."""

    model_config = ConfigDict(extra="forbid")

    title: str | None = Field(default=None, max_length=200)
    floor: str | None = Field(default=None, max_length=40)
    walls: list[maps.Wall] | None = None
    disturbance_zones: list[maps.Zone] | None = None
    checkpoints: list[maps.Checkpoint] | None = None
    routes: list[maps.Route] | None = None
    buildings: list[maps.Building] | None = None
    earth_field: maps.EarthField | None = None
    revision: StrictInt | None = Field(default=None, description="Refuse (409) unless the map is "
                                 "still at this revision.")


def _row(services: Services, map_id: str) -> MapRow:
    row = services.store.map(check_id(map_id, "map"))
    if row is None:
        raise ApiError.not_found("map", map_id)
    return row


def _save(services: Services, row: MapRow, doc: dict[str, Any], *, georeferenced: bool,
          revision: int | None) -> MapRow:
    if revision is not None and revision != row.revision:
        raise ApiError(409, f"the map is at revision {row.revision}, not {revision}; fetch it "
                       "again", field="revision")
    valid = _validated(doc)
    try:
        updated = services.store.update_map(row.id, valid, georeferenced=georeferenced,
                                            revision=row.revision)
    except StoreConflict as error:
        raise ApiError(409, str(error)) from None
    if updated is None:
        raise ApiError.not_found("map", row.id)
    return updated


def _validated(doc: dict[str, Any]) -> dict[str, Any]:
    """The document as a whole map; 422 naming the field when it is not one (a repeated
    checkpoint name, a title set to null)."""
    try:
        valid: dict[str, Any] = maps.Map.model_validate(doc).model_dump(mode="json")
    except ValidationError as error:
        where = ".".join(str(p) for p in error.errors()[0]["loc"]) or None
        raise ApiError(422, maps.describe(error), field=where) from None
    return valid


@router.get("", summary="List the maps")
def list_maps(services: Services) -> list[MapSummary]:
    return [MapSummary.of(row) for row in services.store.maps()]


@router.get("/{map_id}", summary="One map: its pdr-map JSON", responses=responses(404))
def get_map(services: Services, map_id: StoreIdPath) -> MapOut:
    return MapOut.of(_row(services, map_id))


@router.get("/{map_id}/image", summary="A map's image", response_class=FileResponse,
            responses=responses(404))
def get_map_image(services: Services, map_id: StoreIdPath) -> FileResponse:
    row = _row(services, map_id)
    # an SVG may hold scripts: never let it run in our origin
    headers = {"Content-Security-Policy": "default-src 'none'; style-src 'unsafe-inline'; "
               "img-src data:", "X-Content-Type-Options": "nosniff"}
    path = stored_file(services.store.map_image_path(row), f"image of map {row.name!r}")
    return FileResponse(path, media_type=row.media_type, headers=headers)


@router.post("", status_code=status.HTTP_201_CREATED, summary="Upload a map image",
             responses=responses(401, 409, 413, 415, 422))
async def upload_map(services: Services, _: Operator,
                     image: Annotated[UploadFile, File(description="SVG, PNG or JPEG.")],
                     name: Annotated[str, Form(min_length=1, max_length=80,
                                               pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")],
                     title: Annotated[str, Form(max_length=200)] = "",
                     floor: Annotated[str, Form(max_length=40)] = "") -> MapOut:
    """A new map on the image, with a provisional scale until it is georeferenced."""
    folder = staging_dir(services.store)
    try:
        target = folder / "upload"
        await save_upload(image, target, services.config.max_image_bytes, "image")
        # in a thread: a large SVG takes a while to check, and the event loop serves all
        info = await asyncio.to_thread(lambda: inspect_image(target.read_bytes()))
        image_name = f"image.{info.extension}"
        doc = _validated({
            "format": maps.FORMAT, "version": maps.VERSION, "name": name, "title": title,
            "floor": floor, "image": image_name, "image_size_px": [info.width, info.height],
            "metres_per_pixel": PROVISIONAL_MPP, "origin_px": [0.0, float(info.height)],
            "north_deg": 0.0, "declination_deg": 0.0})
        try:
            row = services.store.add_map(target, name=name, doc=doc, image_name=image_name,
                                         media_type=info.media_type, georeferenced=False)
        except StoreConflict as error:
            raise ApiError(409, str(error), field="name") from None
    finally:
        discard(folder)
    return MapOut.of(row)


@router.post("/{map_id}/georeference", summary="Set scale, origin and north",
             responses=responses(401, 404, 409, 422))
def georeference(services: Services, _: Operator, map_id: StoreIdPath,
                 body: Georeference) -> MapOut:
    """Metres per pixel = ``distance_m`` / the pixel distance between ``points_px``; walls,
    zones, checkpoints, buildings and routes move with the new scale and origin, so they stay
    where they are drawn on the plan."""
    row = _row(services, map_id)
    (x1, y1), (x2, y2) = body.points_px
    pixels = math.hypot(x2 - x1, y2 - y1)
    if pixels < 1.0:
        raise ApiError(422, "the two points must be at least one pixel apart",
                       field="points_px")
    scale = body.distance_m / pixels
    if scale > maps.MAX_METRES_PER_PIXEL:
        raise ApiError(422, f"{body.distance_m:g} m over {pixels:.1f} px is {scale:.4g} m per "
                       f"pixel; a map has at most {maps.MAX_METRES_PER_PIXEL:g}",
                       field="distance_m")
    # what is drawn stays on its pixels
    doc = maps.redrawn(row.doc, scale, body.origin_px or body.points_px[0])
    if body.north_deg is not None:
        doc["north_deg"] = body.north_deg
    if body.declination_deg is not None:
        doc["declination_deg"] = body.declination_deg
    return MapOut.of(_save(services, row, doc, georeferenced=True, revision=body.revision))


@router.patch("/{map_id}", summary="Edit walls, zones, checkpoints and more",
              responses=responses(401, 404, 409, 422))
def edit_map(services: Services, _: Operator, map_id: StoreIdPath, body: MapEdit) -> MapOut:
    row = _row(services, map_id)
    changes = body.model_dump(mode="json", exclude_unset=True, exclude={"revision"})
    doc = {**row.doc, **changes}
    return MapOut.of(_save(services, row, doc, georeferenced=row.georeferenced,
                           revision=body.revision))


@router.delete("/{map_id}", status_code=status.HTTP_204_NO_CONTENT, summary="Delete a map",
               responses=responses(401, 404, 409))
def delete_map(services: Services, _: Operator, map_id: StoreIdPath) -> None:
    """409 while a connected handset was connected with the map: its walls, checkpoints and
    re-runs use it (disconnect it first)."""
    check_id(map_id, "map")
    users = [name for name in services.live.names
             if services.live.facts(name).map_id == map_id]
    if users and services.store.map(map_id) is not None:
        listed = ", ".join(repr(name) for name in users)
        raise ApiError(409, f"the map is in use by the connected handset{'s' * (len(users) > 1)}"
                       f" {listed}: disconnect {'them' if len(users) > 1 else 'it'} first")
    if not services.store.delete_map(map_id):
        raise ApiError.not_found("map", map_id)
