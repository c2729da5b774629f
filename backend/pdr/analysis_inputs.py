"""What an analysis runs with, resolved one way for the command line and the server.

1. settings: the caller's (a preset, a profile, a partial tree over them);
2. a simulated walk's ground truth (``<stem>.truth.json``) declares its site and mounting,
   and gives the true start and heading where the caller gives none; the result then carries
   the score against the truth;
3. a map declares its north and declination, and its walls turn on map matching;
4. the start: the caller's, else the first waypoint the recording declares, else the truth's,
   else (0, 0); with declared waypoints the result carries the Table 4.2 row;
5. position fixes ``(t, x, y)`` the caller knows (beacons crossed, an operator's word).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import maps
from .errors import PipelineError
from .pipeline.analyze import Analysis, analyze, to_json
from .samples import FloatArray, Recording
from .settings import Settings, merge, with_changes
from .settings import preset as settings_preset
from .simulate.truth import GroundTruth


@dataclass(frozen=True)
class Inputs:
    """The resolved inputs of one run over one recording."""

    settings: Settings
    start: tuple[float, float]
    heading_deg: float | None
    walls: FloatArray | None = None  # wall segments (x0, y0, x1, y1) of the map, metres
    truth: GroundTruth | None = None
    fixes: tuple[tuple[float, float, float], ...] = ()  # known positions (t, x, y)
    #: What the truth and the map set over the caller's settings (north, declination,
    #: mounting): a later change of the settings keeps them, as its analysis would.
    site: dict[str, Any] = field(default_factory=dict)
    #: Notes on the caller's values the site replaced ("north 20° from the map, ...").
    overrides: tuple[str, ...] = ()


def declared_waypoints(recording: Recording) -> FloatArray | None:
    """Ground-truth waypoints ``[[t, x, y], ...]`` the recording carries, or None."""
    points = recording.meta.get("waypoints")
    if not points:
        return None
    array: FloatArray = np.asarray(points, dtype=float)
    return array if array.ndim == 2 and array.shape[1] == 3 else None


def resolve(settings: Settings, recording: Recording, *, start: tuple[float, float] | None,
            heading_deg: float | None, floor: maps.Map | None = None,
            truth: GroundTruth | None = None,
            fixes: Sequence[tuple[float, float, float]] = ()) -> Inputs:
    """Every input of a run over ``recording`` (steps 2 to 4 of the module docstring)."""
    waypoints = declared_waypoints(recording)
    if start is None and waypoints is not None:
        start = (float(waypoints[0, 1]), float(waypoints[0, 2]))
    site: dict[str, Any] = {}
    sources: list[tuple[str, dict[str, Any]]] = []
    if truth is not None:
        from .simulate.score import site_settings, start_of

        site = site_settings(truth)
        sources.append(("the walk's ground truth", site))
        true_start, true_heading = start_of(truth)
        start = start or true_start
        heading_deg = true_heading if heading_deg is None else heading_deg
    walls = None
    if floor is not None:
        sources.append(("the map", maps.site_settings(floor)))
        site = merge(site, sources[-1][1])
        walls = maps.wall_segments(floor) if floor.walls else None
    overrides = _overrides(settings, sources)
    if floor is not None and truth is not None and floor.name != truth.site.map:
        overrides += (f"The map {floor.name!r} is not the one the walk's ground truth was "
                      f"made on ({truth.site.map!r}): its north, declination and walls "
                      "apply all the same.",)
    if site:
        settings = with_changes(settings, site)
    # as given: the tracker orders them by time (of two at one time, the later given wins)
    return Inputs(settings, start or (0.0, 0.0), heading_deg, walls, truth, tuple(fixes),
                  site, overrides)


#: The site's values a note names when they replace the caller's.
_SITE_VALUES = (("tracking", "north_deg", "North"), ("compass", "declination_deg",
                                                      "Declination"))


def _overrides(settings: Settings, sources: Sequence[tuple[str, dict[str, Any]]]
               ) -> tuple[str, ...]:
    """A note for each of north and declination that the caller set (away from its
    preset's value) and the site (the last source that sets it: the map over the truth)
    holds at another value."""
    notes = []
    preset = settings_preset(settings.preset)
    for group, name, label in _SITE_VALUES:
        setting = getattr(getattr(settings, group), name)
        if setting == getattr(getattr(preset, group), name):
            continue
        chosen = [(who, values[group][name]) for who, values in sources
                  if name in values.get(group, {})]
        if chosen and chosen[-1][1] != setting:
            who, value = chosen[-1]
            notes.append(f"{label} {value:g}° from {who}, not the settings' {setting:g}°.")
    return tuple(notes)


def check_fixes(recording: Recording, fixes: Sequence[tuple[float, float, float]]) -> None:
    """Refuse a caller's fix outside the recording's time span: one before its first sample
    would move the start (it applies to the first step), one after its last would be
    dropped, and either is most likely a mistyped time."""
    if not len(recording.t):
        return
    first, last = float(recording.t[0]), float(recording.t[-1])
    for number, (t, _, _) in enumerate(fixes, start=1):
        if not first <= t <= last:
            raise PipelineError(
                f"fix {number} is at t = {t:g} s, outside the recording, which runs from "
                f"{first:.3f} to {last:.3f} s on its clock (give the start as the start "
                "position instead of a fix before it)")


def _untaken_fixes(fixes: Sequence[tuple[float, float, float]], result: Analysis
                   ) -> list[str]:
    """A note for each fix given that no step started from: one after the last step, or
    one a later fix replaced before the next step."""
    taken = {(f.t, f.x, f.y) for f in result.fixes}
    last = result.steps[-1].t if result.steps else None
    notes = []
    for t, x, y in fixes:
        if (t, x, y) in taken:
            continue
        why = "no step ends after it" if last is None else \
            f"it comes after the last step (which ends at {last:.2f} s)" if t >= last else \
            "a later fix before the next step replaced it"
        notes.append(f"The fix at t = {t:g} s ({x:g}, {y:g}) m moved nothing: {why}.")
    return notes


def analysis_json(recording: Recording, inputs: Inputs) -> dict[str, Any]:
    """What ``pdr analyze --json`` prints for these inputs."""
    chosen_by = "the walk's ground truth" if "mounting" in inputs.site else "the settings"
    result = analyze(recording, inputs.settings, start=inputs.start,
                     heading_deg=inputs.heading_deg, walls=inputs.walls, fixes=inputs.fixes,
                     mounting_from=chosen_by)
    data = to_json(result)
    data["summary"]["notes"].extend(inputs.overrides)
    data["summary"]["notes"].extend(_untaken_fixes(inputs.fixes, result))
    waypoints = declared_waypoints(recording)
    if waypoints is not None and len(waypoints) >= 2:
        from .evaluate.metrics import path_length
        from .evaluate.runner import waypoint_score

        if path_length(waypoints[:, 1:3]) > 0:
            data["table_4_2"], _ = waypoint_score(result, waypoints)
            outside = int(np.sum((waypoints[:, 0] < recording.t[0])
                                 | (waypoints[:, 0] > recording.t[-1])))
            if outside:
                data["summary"]["notes"].append(
                    f"{outside} of the {len(waypoints)} waypoints lie outside the recording's "
                    "time; they are scored against the track's ends.")
        else:
            data["summary"]["notes"].append("The recording's waypoints cover no distance: "
                                            "no Table 4.2 row.")
    if inputs.truth is not None:
        from .simulate.score import score, score_json, score_lines

        verdict = score(result, inputs.truth)
        data["truth"] = score_json(verdict)
        data["truth_lines"] = score_lines(verdict)
    return data
