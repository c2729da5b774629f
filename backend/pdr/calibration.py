"""Calibrations that produce settings: Weinberg's k (section 3.1.2) and the compass (2.2.4)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from . import settings as settings_mod
from .errors import PipelineError
from .formats import read_recording
from .pipeline import compass
from .pipeline.analyze import analyze
from .pipeline.step_length import fit_k_to_sums
from .samples import FloatArray, Recording
from .settings import MAX_K, Settings

#: The shortest mean step a walk of known length may give (m): shuffling steps on the spot
#: are 0.17 m and more on the lower-back bouts; less is a mistyped distance.
MIN_STEP_M = 0.1


@dataclass(frozen=True)
class StepLengthFit:
    """Weinberg's k fitted on a walk of known length (section 3.1.2)."""

    k: float
    previous_k: float
    steps: int
    estimated_m: float  # the distance the walk's steps gave with ``previous_k``
    distance_m: float  # the distance walked

    def report(self) -> str:
        return (f"k = {self.k:.4f} from {self.steps} steps over {self.distance_m:g} m "
                f"(was {self.previous_k:.4f}, which gave {self.estimated_m:.1f} m)")


def fit_step_length(recording: Recording, distance_m: float, base: Settings, *,
                    name: str = "the walk") -> StepLengthFit:
    """Fit k on ``recording``, a walk of ``distance_m`` analysed with ``base``: the least
    squares of section 3.1.2, the distance per unit k being the sum of Weinberg's fourth
    roots (eq. 2.1), with each step's turn factor if on."""
    if not (math.isfinite(distance_m) and distance_m > 0):
        raise PipelineError(f"the distance walked must be a positive number of metres, not "
                            f"{distance_m:g}")
    result = analyze(recording, base)
    k = fit_k_to_sums([result.distance_m / base.step_length.k], [distance_m])
    if not 0.0 < k <= MAX_K:
        raise PipelineError(f"{name}: {len(result.steps)} steps cannot have walked "
                            f"{distance_m:g} m (k would be {k:.3g}, above {MAX_K:g}): check "
                            "the distance, or that the recording is the whole walk")
    if result.steps and distance_m / len(result.steps) < MIN_STEP_M:
        raise PipelineError(f"{name}: {len(result.steps)} steps over {distance_m:g} m would "
                            f"be {distance_m / len(result.steps):.2g} m a step, under "
                            f"{MIN_STEP_M:g} m: check the distance (metres, start to end)")
    return StepLengthFit(k, base.step_length.k, len(result.steps), result.distance_m,
                         distance_m)


def calibrate_step_length(path: str | Path, distance_m: float, base: Settings,
                          fmt: str = "auto") -> tuple[Settings, str]:
    """Fit k on a walk of known length; returns the updated settings and a report line."""
    fitted = fit_step_length(read_recording(path, fmt), distance_m, base, name=str(path))
    updated = settings_mod.with_changes(base, {"step_length": {"k": fitted.k}})
    return updated, fitted.report()


def fit_compass(recording: Recording, method: str, *, name: str = "the recording"
                ) -> compass.IronCalibration:
    """Hard and soft iron fitted by ``method`` (:data:`compass.FITS`) on a recording of the
    device turned through 360°; PipelineError (naming ``name``) when it cannot be.

    ``caruso`` (eqs. 2.11-2.14) and ``ellipse`` assume the turn was about the device's z
    axis, held level; ``ellipsoid`` needs the device turned through many orientations.
    """
    if method not in compass.FITS:
        raise PipelineError(f"unknown compass fit {method!r}; one of "
                            f"{', '.join(sorted(compass.FITS))}")
    mag = magnetometer(recording, name)
    try:
        return compass.FITS[method](mag)
    except PipelineError as error:
        raise PipelineError(f"{name}: {error}") from None


def magnetometer(recording: Recording, name: str = "the recording") -> FloatArray:
    """The recording's field samples, to fit a compass calibration on; PipelineError
    naming ``name`` when it has none."""
    if recording.mag is None:
        raise PipelineError(f"{name} has no magnetometer: a compass calibration is a "
                            "recording of its field while the device turns")
    return recording.mag


def calibrate_compass(path: str | Path, method: str, base: Settings,
                      fmt: str = "auto") -> tuple[Settings, str]:
    """Fit hard and soft iron from a recording of the device turned through 360°
    (:func:`fit_compass`); returns the updated settings and a report."""
    recording = read_recording(path, fmt)
    fitted = fit_compass(recording, method, name=str(path))
    assert recording.mag is not None
    updated = settings_mod.with_changes(base, {"compass": fitted.as_settings()})
    hard = ", ".join(f"{v:.2f}" for v in fitted.hard_iron_uT)
    warnings = "".join(f"\nwarning: {w}" for w in compass.fit_warnings(recording.mag, fitted))
    return updated, (f"{fitted.method} fit on {len(recording)} samples: hard iron ({hard}) µT,"
                     f" field {fitted.field_uT:.1f} µT{warnings}")
