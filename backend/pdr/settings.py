"""The one settings tree: every threshold and constant of the pipeline, typed and frozen.

Each field carries its unit in its description and its allowed range as bounds, so the
tuning panel, the JSON files and the error messages all come from one place. Unknown keys
are errors (``extra="forbid"``): a misspelt setting never silently falls back to a default.

Two presets: ``thesis`` reproduces the choices of Quiroga Garcia & Li (2011); ``default``
is the most accurate configuration on the real recordings in ``../shared/datasets`` (the
README says what differs and why).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import SettingsError
from .jsonfile import JsonFileError, read_json
from .pipeline.mounting import MOUNTINGS

#: The largest Weinberg constant accepted (m per (m/s²)^(1/4)): 3 m steps at 1 m/s².
MAX_K = 3.0


class _Frozen(BaseModel):
    # NaN and infinities are refused everywhere: no threshold or matrix can be one
    # strict: a JSON string or boolean is no number ("k": "0.5", "k": true), a number no
    # boolean ("enabled": 1); trees are validated as JSON (:func:`validate_tree`), where an
    # array is a tuple and an integer a float
    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True,
                              allow_inf_nan=False, strict=True)


#: One element of a mounting matrix: a rotation or reflection has them within ±1.
AxisElement = Annotated[float, Field(ge=-1.0, le=1.0)]
#: One component of a hard-iron offset (µT): within any magnetometer's range.
FieldComponent = Annotated[float, Field(ge=-5000.0, le=5000.0)]
#: One element of a soft-iron matrix (dimensionless; a fitted one is near the identity).
SoftIronElement = Annotated[float, Field(ge=-100.0, le=100.0)]
Row = tuple[AxisElement, AxisElement, AxisElement]
SoftIronRow = tuple[SoftIronElement, SoftIronElement, SoftIronElement]


#: What ``mounting.preset`` may name: the recording's own, a matrix, or a named mounting.
MOUNTING_CHOICES = ("auto", "matrix", *MOUNTINGS)


class Mounting(_Frozen):
    """How the device's axes sit on the body (body frame: x forward, y right, z up)."""

    preset: str = Field(
        default="auto",
        description="Named device-to-body mounting, or 'auto' to use "
        "what the recording declares, or 'matrix' to use `matrix`.",
        json_schema_extra={"enum": list(MOUNTING_CHOICES)},
    )
    matrix: tuple[Row, Row, Row] | None = Field(
        default=None,
        description="Device-to-body rotation or reflection (rows: body x, y, z in device "
        "axes, |det| = 1); used when preset is 'matrix'.",
    )

    @field_validator("preset")
    @classmethod
    def _known_preset(cls, value: str) -> str:
        if value not in MOUNTING_CHOICES:
            raise ValueError(f"unknown mounting {value!r}; one of {', '.join(MOUNTING_CHOICES)}")
        return value

    @model_validator(mode="after")
    def _usable_matrix(self) -> Mounting:
        if self.preset == "matrix" and self.matrix is None:
            raise ValueError("preset is 'matrix' but matrix is not set")
        # |det| = 1 is not enough: a shear has it too, and would stretch the body's axes
        if self.matrix is not None and not np.allclose(
                np.matmul(self.matrix, np.transpose(self.matrix)), np.eye(3), rtol=0.0,
                atol=1e-6):
            raise ValueError("matrix must be a rotation or reflection (orthonormal rows, "
                             "|det| = 1)")
        return self


class Smoothing(_Frozen):
    """Moving average of the vertical acceleration (eq. 3.1)."""

    window_s: float = Field(
        default=0.25,
        ge=0.0,
        le=1.0,
        description="Moving-average length (s); the "
        "thesis's 8 samples at its 50 Hz. Converted once to samples.",
    )
    signal: Literal["body_z", "gravity", "norm"] = Field(
        default="gravity",
        description="Which acceleration is 'vertical': body z (thesis), the "
        "projection on a running gravity estimate, or the norm of the 3-axis vector.",
    )
    offset_tau_s: float = Field(
        default=1.0,
        gt=0.0,
        le=30.0,
        description="Time constant (s) of the running mean that is removed as the signal's offset.",
    )


class StepDetection(_Frozen):
    """Negative-to-positive zero crossings and the checks that reject false ones (3.1.1)."""

    min_interval_s: float = Field(
        default=0.3,
        ge=0.05,
        le=2.0,
        description="A crossing sooner than "
        "this after the step's start is a fast false crossing (s).",
    )
    max_duration_s: float = Field(
        default=1.5,
        ge=0.2,
        le=5.0,
        description="A step longer than this is closed by time-out (s).",
    )
    min_amplitude: float = Field(
        default=1.0,
        ge=0.0,
        le=50.0,
        description="Least Amax-Amin of a step (m/s²); below it the body was not walking.",
    )

    @model_validator(mode="after")
    def _room_for_a_step(self) -> StepDetection:
        if self.min_interval_s >= self.max_duration_s:
            raise ValueError(f"min_interval_s ({self.min_interval_s:g} s) must be shorter "
                             f"than max_duration_s ({self.max_duration_s:g} s)")
        return self


class StepLength(_Frozen):
    """Weinberg's step length L = k (Amax - Amin)^(1/4) (eq. 2.1)."""

    k: float = Field(
        default=0.42,
        gt=0.0,
        le=MAX_K,
        description="Weinberg constant (m per (m/s²)^(1/4)), fitted by `pdr calibrate`.",
    )
    turn_scale_deg: float = Field(
        default=0.0,
        ge=0.0,
        le=1000.0,
        description="A step whose gyro heading turned by θ since the step before is shortened "
        "to 1 / (1 + θ / this) of its Weinberg length (deg); 0: off.",
    )


class Tilt(_Frozen):
    """Tilt compensation of the magnetometer (eqs. 2.4-2.10)."""

    mode: Literal["initial", "continuous", "gyro"] = Field(
        default="gyro",
        description="'initial': roll and pitch from the first seconds at rest, "
        "then fixed (thesis); 'continuous': from a running gravity estimate; 'gyro': "
        "from a gravity estimate carried through rotations by the 3-axis gyro.",
    )
    method: Literal["caruso", "projection"] = Field(
        default="projection",
        description="'caruso': roll/pitch matrices of eqs. 2.5-2.10; "
        "'projection': exact projection of the field on the horizontal plane.",
    )
    initial_s: float = Field(
        default=1.0,
        gt=0.0,
        le=30.0,
        description="Length of the initial rest period used by mode 'initial' (s).",
    )
    gravity_tau_s: float = Field(
        default=2.0,
        gt=0.0,
        le=10.0,
        description="Time constant of the running gravity estimate (s).",
    )
    gyro_tau_s: float = Field(
        default=8.0,
        gt=0.0,
        le=60.0,
        description="With mode 'gyro': time constant of the accelerometer's correction (s).",
    )
    gyro_bias_tau_s: float = Field(
        default=10.0,
        ge=0.0,
        le=600.0,
        description="With mode 'gyro': time constant of the gyro-bias estimate (s); 0: none. "
        "Damping ≈ this / (2 × gyro_tau_s): keep it near gyro_tau_s or above.",
    )


class Compass(_Frozen):
    """Static hard/soft-iron calibration (eqs. 2.11-2.16) and heading (eq. 2.3)."""

    declination_deg: float = Field(
        default=0.0,
        ge=-180.0,
        le=180.0,
        description="Magnetic declination (deg, east positive): true = magnetic + this.",
    )
    hard_iron_uT: tuple[FieldComponent, FieldComponent, FieldComponent] = Field(
        default=(0.0, 0.0, 0.0), description="Offset subtracted from the device-frame field (µT)."
    )
    soft_iron: tuple[SoftIronRow, SoftIronRow, SoftIronRow] = Field(
        default=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
        description="Matrix applied after the offset (dimensionless).",
    )

    @model_validator(mode="after")
    def _invertible_soft_iron(self) -> Compass:
        if abs(np.linalg.det(self.soft_iron)) < 1e-6:
            raise ValueError("soft_iron must be invertible (it flattens the field otherwise)")
        return self


class Continuity(_Frozen):
    """The three-step heading adjustment of section 3.2.2."""

    method: Literal["thesis", "circular"] = Field(
        default="circular",
        description="'thesis': variance tests with the thresholds below; "
        "'circular': circular mean per step and nearest-turn unwrapping.",
    )
    within_step_variance_rad2: float = Field(
        default=1.0,
        gt=0.0,
        le=20.0,
        description="Step 1: a step whose heading variance exceeds this wraps across north (rad²).",
    )
    closeness_rad: float = Field(
        default=1.5707963267948966,
        gt=0.0,
        le=6.3,
        description="Step 1: values below this get 2π added (rad).",
    )
    between_step_variance_rad2: float = Field(
        default=4.0,
        gt=0.0,
        le=40.0,
        description="Step 2 (a): heading variance of neighbouring steps (rad²).",
    )
    between_step_sine_variance: float = Field(
        default=0.1,
        gt=0.0,
        le=1.0,
        description="Step 2 (b): variance of the sine of neighbouring steps.",
    )


class Disturbance(_Frozen):
    """Magnetic disturbance detectors (eq. 2.17 and the m2 detector of section 3.3)."""

    rate_threshold_dps: float = Field(
        default=20.0,
        gt=0.0,
        le=1000.0,
        description="Compass-vs-gyro angular-rate difference that flags a step (deg/s).",
    )
    m2_reference_uT: float | None = Field(
        default=None,
        gt=0.0,
        le=200.0,
        description="Undisturbed field magnitude (µT); None: median of past steps.",
    )
    m2_medium_uT: float = Field(
        default=5.0,
        gt=0.0,
        le=200.0,
        description="Deviation of the step's mean field magnitude for level 'medium' (µT).",
    )
    m2_high_uT: float = Field(
        default=10.0, gt=0.0, le=200.0, description="Deviation for level 'high' (µT)."
    )
    gate: Literal["rate", "m2", "either", "none"] = Field(
        default="rate",
        description="Which detector keeps the compass out of the filter (thesis: rate).",
    )
    m2_gate_level: Literal["medium", "high"] = Field(
        default="high",
        description="With gate 'm2' or 'either': the level from which a step counts as disturbed.",
    )
    posture_rate_dps: float = Field(
        default=8.0,
        ge=0.0,
        le=1000.0,
        description="Keep the compass out of the filter at a step where the device's tilt "
        "(the running gravity direction in its axes, mean over the step) turned faster than "
        "this since the step before (deg/s): the phone is being put away or re-gripped; "
        "0: off.",
    )

    @model_validator(mode="after")
    def _ordered_levels(self) -> Disturbance:
        if self.m2_medium_uT > self.m2_high_uT:
            raise ValueError(f"m2_medium_uT ({self.m2_medium_uT:g}) must not exceed "
                             f"m2_high_uT ({self.m2_high_uT:g})")
        return self


class Kalman(_Frozen):
    """One-state heading filter (eqs. 3.2-3.3 with 2.22-2.26)."""

    q_deg2_per_s: float = Field(
        default=0.3,
        gt=0.0,
        le=1e4,
        description="Process noise of the gyro heading per second of integration (deg²/s).",
    )
    q_bias_read_deg2_per_s: float = Field(
        default=0.05,
        gt=0.0,
        le=1e4,
        description="The same, at a step after a rest has read the gyro's bias "
        "(gyro.rest_window_s) (deg²/s).",
    )
    r_deg2: float = Field(
        default=400.0, gt=0.0, le=1e5, description="Compass measurement noise per step (deg²)."
    )
    initial_variance_deg2: float = Field(
        default=1.0,
        gt=0.0,
        le=1e5,
        description="Variance of a given initial heading (deg²); one taken from the compass "
        "has the variance r_deg2.",
    )


class Gyro(_Frozen):
    """Which angular rate drives the filter."""

    yaw: Literal["body_z", "gravity", "forward"] = Field(
        default="forward",
        description="'body_z': the single yaw gyro of the iNEMO (thesis); "
        "'gravity': the 3-axis rate projected on the running gravity estimate; "
        "'forward': the heading of the forward axis in the attitude the 3-axis gyro "
        "carries, levelled by the tilt estimate (no coning on a swinging thigh; meant for "
        "tilt.mode 'gyro').",
    )
    rest_window_s: float = Field(
        default=2.0,
        ge=0.0,
        le=10.0,
        description="The gyro's bias is measured whenever a window this long is at rest, "
        "and taken off every rate (s); 0: off (thesis: the GUI's power-on calibration only).",
    )
    rest_acc_range: float = Field(
        default=0.5,
        gt=0.0,
        le=5.0,
        description="A window is at rest when the acceleration's magnitude spans less than "
        "this (m/s²) ...",
    )
    rest_max_rate_dps: float = Field(
        default=3.0,
        gt=0.0,
        le=30.0,
        description="... and no rate on any axis exceeds this (deg/s).",
    )
    rest_memory_s: float = Field(
        default=30.0,
        gt=0.0,
        le=3600.0,
        description="The bias is the mean over up to this much rest, the latest (s).",
    )


class Tracking(_Frozen):
    """Positions per step from a start position and heading (section 1.2)."""

    north_deg: float = Field(
        default=0.0,
        ge=-360.0,
        le=360.0,
        description="Direction of true north in the map, clockwise from the map's +y axis (deg).",
    )
    align_compass_to_start: bool = Field(
        default=True,
        description="With a given initial heading: "
        "treat the difference to the first compass heading "
        "as the device-to-walking offset.",
    )


class MapMatching(_Frozen):
    """Particle filter against the map's walls (beyond the thesis; used when a map has walls)."""

    enabled: bool = Field(
        default=True, description="Match the track to the map's walls when the map has some."
    )
    particles: int = Field(default=300, ge=10, le=20000, description="Number of particles.")
    start_spread_m: float = Field(
        default=0.5,
        ge=0.0,
        le=20.0,
        description="Spread of the particles around the start position (m).",
    )
    heading_offset_deg: float = Field(
        default=5.0,
        ge=0.0,
        le=90.0,
        description="Spread of each particle's constant heading offset (deg).",
    )
    heading_walk_deg: float = Field(
        default=1.0,
        ge=0.0,
        le=30.0,
        description="Per-step random walk of a particle's heading offset (deg).",
    )
    heading_noise_deg: float = Field(
        default=5.0, ge=0.0, le=60.0, description="Heading noise of each particle's step (deg)."
    )
    length_scale_sigma: float = Field(
        default=0.1,
        ge=0.0,
        le=1.0,
        description="Spread of each particle's step-length scale (fraction).",
    )
    length_noise: float = Field(
        default=0.1,
        ge=0.0,
        le=1.0,
        description="Step-length noise of each particle's step (fraction).",
    )
    seed: int = Field(default=1, ge=0, le=2**31 - 1, description="Random seed (runs repeat).")


class Settings(_Frozen):
    """Every setting of the pipeline."""

    preset: str = Field(
        default="default", description="Name of the preset these settings start from."
    )
    mounting: Mounting = Mounting()
    smoothing: Smoothing = Smoothing()
    steps: StepDetection = StepDetection()
    step_length: StepLength = StepLength()
    tilt: Tilt = Tilt()
    compass: Compass = Compass()
    continuity: Continuity = Continuity()
    disturbance: Disturbance = Disturbance()
    kalman: Kalman = Kalman()
    gyro: Gyro = Gyro()
    tracking: Tracking = Tracking()
    map_matching: MapMatching = MapMatching()


_THESIS_OVERRIDES: dict[str, Any] = {
    "preset": "thesis",
    "smoothing": {"signal": "body_z", "window_s": 0.16},
    "tilt": {"mode": "initial", "method": "caruso"},
    "continuity": {"method": "thesis"},
    "disturbance": {"gate": "rate", "rate_threshold_dps": 30.0, "posture_rate_dps": 0.0},
    "gyro": {"yaw": "body_z", "rest_window_s": 0.0},
    "map_matching": {"enabled": False},
}

#: The default preset's k is the least-squares k (section 3.1.2) over the 21 walks and bouts
#: of known length in the shared data, with this preset (``pdr evaluate``: 0.413; the
#: thesis preset keeps the field's 0.42, an earlier fit).
_DEFAULT_OVERRIDES: dict[str, Any] = {"preset": "default", "step_length": {"k": 0.413}}

PRESETS: dict[str, dict[str, Any]] = {"default": _DEFAULT_OVERRIDES, "thesis": _THESIS_OVERRIDES}


def merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """``override`` laid over ``base``, nested dicts merged key by key."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def error_message(item: Any) -> str:
    """A validation error's message; a check across fields says it all, without pydantic's
    "Value error, " before it."""
    return str(item["msg"]).removeprefix("Value error, ")


def _describe(error: ValidationError) -> str:
    parts = []
    for item in error.errors():
        where = ".".join(str(p) for p in item["loc"])
        parts.append(f"{where}: {error_message(item)}")
    return "; ".join(parts)


def validate_tree(tree: dict[str, Any]) -> Settings:
    """Settings from a whole tree of JSON values, validated as the JSON it came as
    (ValidationError otherwise; TypeError for a value JSON cannot hold)."""
    return Settings.model_validate_json(json.dumps(tree))


def from_dict(data: dict[str, Any], *, preset: str | None = None) -> Settings:
    """Settings from a (partial) dict laid over a preset (its own ``preset`` key, or ``preset``)."""
    name = preset or data.get("preset") or "default"
    if not isinstance(name, str) or name not in PRESETS:
        raise SettingsError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
    base = Settings().model_dump(mode="json")
    merged = merge(merge(base, PRESETS[name]), data)
    merged["preset"] = name
    try:
        return validate_tree(merged)
    except ValidationError as error:
        raise SettingsError(f"invalid settings: {_describe(error)}") from None


@functools.cache
def preset(name: str) -> Settings:
    """The named preset (built once: settings are frozen)."""
    return from_dict({}, preset=name)


def with_changes(settings: Settings, changes: dict[str, Any]) -> Settings:
    """A copy of ``settings`` with a nested dict of changes applied and validated."""
    merged = merge(settings.model_dump(mode="json"), changes)
    try:
        return validate_tree(merged)
    except ValidationError as error:
        raise SettingsError(f"invalid settings: {_describe(error)}") from None


def load(path: str | Path, *, preset: str | None = None) -> Settings:
    """Settings from a JSON file (a partial tree is laid over its preset, or over
    ``preset``, which the file may not contradict); errors name the file."""
    tree = load_tree(path)
    named = tree.get("preset")
    if preset is not None and named is not None and named != preset:
        raise SettingsError(f"{path} lies over preset {named!r}, not {preset!r}: leave the "
                            "preset out of one of them")
    try:
        return from_dict(tree, preset=preset)
    except SettingsError as error:
        raise SettingsError(f"{path}: {error}") from None


def load_tree(path: str | Path) -> dict[str, Any]:
    """The (partial) settings tree of a JSON file, as written, not yet validated."""
    try:
        data = read_json(path, "settings")
    except JsonFileError as error:
        raise SettingsError(f"{path}: {error}") from None
    if not isinstance(data, dict):
        raise SettingsError(f"{path}: settings must be a JSON object")
    if data.get("format") == "pdr-map":
        raise SettingsError(f"{path}: a map (pdr-map), not settings; give it with --map")
    return data


def save(settings: Settings | dict[str, Any], path: str | Path) -> None:
    """Write settings as JSON: the full tree of ``settings``, or a partial tree as given
    (validated first). SettingsError when it is invalid or cannot be written."""
    tree = settings.model_dump(mode="json") if isinstance(settings, Settings) else settings
    if not isinstance(settings, Settings):
        from_dict(tree)
    try:
        Path(path).write_text(json.dumps(tree, indent=2) + "\n", encoding="utf-8")
    except OSError as error:
        raise SettingsError(f"{path}: cannot write the settings "
                            f"({error.strerror or error})") from None


def markdown_table() -> str:
    """Every setting with its default, the thesis preset's value, range and description."""
    default, thesis = preset("default").model_dump(), preset("thesis").model_dump()
    lines = ["| setting | default | thesis | range | meaning |", "|---|---|---|---|---|"]
    for group_name, group_field in Settings.model_fields.items():
        annotation = group_field.annotation
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            continue
        for name, field in annotation.model_fields.items():
            lines.append(
                f"| `{group_name}.{name}` | {_cell(default[group_name][name])} | "
                f"{_cell(thesis[group_name][name])} | {_range(field)} | "
                f"{field.description or ''} |"
            )
    return "\n".join(lines)


def _cell(value: Any) -> str:
    text = json.dumps(value)
    return f"`{text}`" if len(text) < 40 else "(matrix)"


def _range(field: Any) -> str:
    low = high = None
    for item in field.metadata:
        low = getattr(item, "ge", None) if getattr(item, "ge", None) is not None else low
        low = getattr(item, "gt", None) if getattr(item, "gt", None) is not None else low
        high = getattr(item, "le", None) if getattr(item, "le", None) is not None else high
    if low is None and high is None:
        return ""
    exclusive = any(getattr(item, "gt", None) is not None for item in field.metadata)
    start = "" if low is None else f"{'> ' if exclusive else ''}{low}"
    return f"{start} … {'' if high is None else high}"
