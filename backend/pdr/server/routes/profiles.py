"""Settings profiles (named, stored settings trees) and the presets they start from."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, status
from pydantic import BaseModel, ConfigDict, Field

from ... import settings as settings_mod
from ...settings import Settings
from ..auth import Operator
from ..problems import ApiError, responses
from ..services import Services
from ..settings_input import parse_settings
from ..store import ProfileRow, StoreConflict
from .common import StoreIdPath, check_id

router = APIRouter(tags=["settings"])

#: Letters, digits, spaces, '_', '.' and '-', with no space at either end ("Anna " beside
#: "Anna" would be two profiles that read the same).
ProfileName = Annotated[str, Field(min_length=1, max_length=80,
                                   pattern=r"^[A-Za-z0-9]([A-Za-z0-9 _.\-]*[A-Za-z0-9_.\-])?$")]


class ProfileBody(BaseModel):
    """A profile: a name and a (partial) settings tree laid over its preset."""

    model_config = ConfigDict(extra="forbid")

    name: ProfileName
    settings: dict[str, Any] = Field(default_factory=dict)


class ProfileOut(BaseModel):
    id: str
    name: str
    settings: dict[str, Any] = Field(description="The full settings tree.")
    created_at: float
    updated_at: float

    @classmethod
    def of(cls, row: ProfileRow) -> ProfileOut:
        return cls(id=row.id, name=row.name, settings=row.settings, created_at=row.created_at,
                   updated_at=row.updated_at)


def _profile(services: Services, profile_id: str) -> ProfileRow:
    row = services.store.profile(check_id(profile_id, "profile"))
    if row is None:
        raise ApiError.not_found("profile", profile_id)
    return row


def _full(body: ProfileBody) -> dict[str, Any]:
    full: dict[str, Any] = parse_settings(body.settings).model_dump(mode="json")
    return full


@router.get("/settings/presets", summary="The presets, as full settings trees")
def presets() -> dict[str, dict[str, Any]]:
    return {name: settings_mod.preset(name).model_dump(mode="json")
            for name in sorted(settings_mod.PRESETS)}


@router.get("/settings/schema", summary="JSON Schema of the settings tree (units, ranges)")
def settings_schema() -> dict[str, Any]:
    return Settings.model_json_schema()


@router.get("/profiles", summary="List the profiles")
def list_profiles(services: Services) -> list[ProfileOut]:
    return [ProfileOut.of(row) for row in services.store.profiles()]


@router.get("/profiles/{profile_id}", summary="One profile", responses=responses(404))
def get_profile(services: Services, profile_id: StoreIdPath) -> ProfileOut:
    return ProfileOut.of(_profile(services, profile_id))


@router.post("/profiles", status_code=status.HTTP_201_CREATED, summary="Create a profile",
             responses=responses(401, 409, 422))
def create_profile(services: Services, _: Operator, body: ProfileBody) -> ProfileOut:
    """Invalid settings are refused with 422 naming the field and its allowed range."""
    try:
        return ProfileOut.of(services.store.add_profile(body.name, _full(body)))
    except StoreConflict as error:
        raise ApiError(409, str(error), field="name") from None


@router.put("/profiles/{profile_id}", summary="Replace a profile",
            responses=responses(401, 404, 409, 422))
def update_profile(services: Services, _: Operator, profile_id: StoreIdPath,
                   body: ProfileBody) -> ProfileOut:
    _profile(services, profile_id)
    try:
        row = services.store.update_profile(profile_id, body.name, _full(body))
    except StoreConflict as error:
        raise ApiError(409, str(error), field="name") from None
    if row is None:
        raise ApiError.not_found("profile", profile_id)
    return ProfileOut.of(row)


@router.delete("/profiles/{profile_id}", status_code=status.HTTP_204_NO_CONTENT,
               summary="Delete a profile", responses=responses(401, 404))
def delete_profile(services: Services, _: Operator, profile_id: StoreIdPath) -> None:
    if not services.store.delete_profile(check_id(profile_id, "profile")):
        raise ApiError.not_found("profile", profile_id)
