"""The ground truth of a simulated walk (``pdr-sim-truth`` JSON) and how to read it.

Written beside the recording as ``<recording stem>.truth.json``. Times are seconds on the
recording's clock (the host stamps are within a few ms of it). Positions are metres in
the map frame, headings degrees clockwise from the map's +y axis (the pipeline's
conventions). Per step: its start and end (heel strikes), the path length it covered,
where the walker was and which way they walked at its end, which foot struck, and the
magnetic anomaly the device met during it. ``track`` samples the walk at 10 Hz.

A step is *disturbed* when, at some moment of it, the local field turned the horizontal
field by at least ``DISTURBED_DEFLECTION_DEG`` or changed its magnitude by at least
``DISTURBED_MAGNITUDE_UT`` (the m2 detector's "medium" level of the thesis, section 3.3).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..errors import PdrError
from ..jsonfile import JsonFileError, read_json
from ..maps import compact_json
from .person import Person

FORMAT = "pdr-sim-truth"
DISTURBED_DEFLECTION_DEG = 10.0
DISTURBED_MAGNITUDE_UT = 5.0

Matrix = tuple[tuple[float, float, float], tuple[float, float, float],
               tuple[float, float, float]]
Vector = tuple[float, float, float]


class TruthError(PdrError):
    """A ground-truth file that cannot be read."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class TruthStep(_Frozen):
    """One true step."""

    index: int
    t_start: float
    t_end: float
    length_m: float
    x: float
    y: float
    heading_deg: float
    foot: Literal["left", "right"]
    anomaly_uT: float = Field(description="Largest |local field − Earth's field| (µT).")
    magnitude_deviation_uT: float = Field(description="Largest ||B| − |B_earth|| (µT).")
    deflection_deg: float = Field(description="Largest turn of the horizontal field (deg).")
    disturbed: bool
    zone: str | None = Field(default=None, description="Nearest disturbance zone if disturbed.")


class Track(_Frozen):
    """The walk sampled regularly, as columns."""

    rate_hz: float
    t: tuple[float, ...]
    x: tuple[float, ...]
    y: tuple[float, ...]
    heading_deg: tuple[float, ...]
    magnitude_deviation_uT: tuple[float, ...]
    deflection_deg: tuple[float, ...]

    @model_validator(mode="after")
    def _columns(self) -> Track:
        lengths = {len(self.t), len(self.x), len(self.y), len(self.heading_deg),
                   len(self.magnitude_deviation_uT), len(self.deflection_deg)}
        if len(lengths) != 1 or not self.t:
            raise ValueError("the track's columns must be equally long, and not empty")
        return self


class Start(_Frozen):
    """Where and when the walk starts (the pipeline's ``--start`` and ``--heading``)."""

    x: float
    y: float
    heading_deg: float
    t: float = Field(description="Start of the first step (s).")


class Site(_Frozen):
    """The map's facts the pipeline needs: its north, the declination, the Earth's field."""

    map: str
    map_file: str
    north_deg: float
    declination_deg: float
    earth_field_uT: Vector


class Device(_Frozen):
    """The board, where it was worn and how it sat."""

    board: str
    placement: str
    mounting: str = Field(description="The pipeline's mounting name, or 'matrix'.")
    mounting_matrix: Matrix = Field(description="Pipeline convention: rows forward, right, "
                                    "up in device axes (the nominal mounting).")
    tilt_deg: Vector = Field(description="Static tilt drawn for this walk (rotation vector).")
    hard_iron_uT: Vector
    soft_iron: Matrix


class GroundTruth(_Frozen):
    """Everything known about a simulated walk."""

    format: Literal["pdr-sim-truth"] = "pdr-sim-truth"
    version: Literal[1] = 1
    name: str
    recording: str = Field(description="The recording's file name.")
    recording_format: str
    made_by: str = Field(description="The command that made it.")
    seed: int
    route: str
    route_length_m: float
    walked_distance_m: float = Field(gt=0.0)
    duration_s: float
    person: Person
    device: Device
    site: Site
    start: Start
    disturbed_rule: dict[str, float]
    steps: tuple[TruthStep, ...]
    track: Track

    @property
    def disturbed_steps(self) -> int:
        return sum(1 for s in self.steps if s.disturbed)


def truth_path(recording: str | Path) -> Path:
    """Where the ground truth of ``recording`` lies: ``<stem>.truth.json`` beside it (the
    stem without the last suffix only: ``walk.a.txt`` and ``walk.b.txt`` have truths of
    their own, and ``x.truth.json``'s is not itself)."""
    path = Path(recording)
    return path.with_name(path.stem + ".truth.json")


def save_truth(truth: GroundTruth, path: str | Path) -> None:
    """Write the truth as compact JSON (one line per step)."""
    data = truth.model_dump(mode="json")
    steps = data.pop("steps")
    track = data.pop("track")
    head = compact_json(data)[:-2]
    lines = [head + ',\n "steps": [']
    lines.append(",\n".join("  " + json.dumps(s, separators=(",", ":")) for s in steps))
    lines.append(' ],\n "track": ' + json.dumps(track, separators=(",", ":")) + "\n}\n")
    Path(path).write_text("\n".join(lines), encoding="utf-8")


def load_truth(path: str | Path) -> GroundTruth:
    """Read and validate a ground-truth file (TruthError with the reason otherwise)."""
    try:
        data: Any = read_json(path, "the ground truth")
    except JsonFileError as error:
        raise TruthError(f"{path}: {error}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise TruthError(f"{path}: not a simulator ground truth (\"format\": \"{FORMAT}\")")
    try:
        return GroundTruth.model_validate(data)
    except ValidationError as error:
        where = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}"
                          for e in error.errors()[:5])
        raise TruthError(f"{path}: invalid ground truth: {where}") from None


class CalibrationTruth(_Frozen):
    """The truth of a compass-calibration recording: the board's own iron, and the field."""

    format: Literal["pdr-sim-calibration-truth"] = "pdr-sim-calibration-truth"
    version: Literal[1] = 1
    name: str
    recording: str
    recording_format: str
    made_by: str
    seed: int
    device: Device
    site: Site
    position: Vector = Field(description="Where the board was turned (m; z above the floor).")
    field_uT: Vector = Field(description="The field there, map frame (µT).")
    phases: tuple[str, ...] = Field(description="What the board did, in order.")


def save_calibration_truth(truth: CalibrationTruth, path: str | Path) -> None:
    """Write a calibration truth as indented JSON."""
    Path(path).write_text(compact_json(truth.model_dump(mode="json")) + "\n",
                          encoding="utf-8")
