"""``pdr evaluate``: the pipeline scored on the shared real recordings, set by set.

Each set is scored against its own independent ground truth (see :mod:`.groundtruth`):

- ``oxford-step-counter``: step count per walk against the foot-pad steps, and precision
  and recall of step times within ±0.25 s;
- ``mobgap-lowerback``: steps (from one initial contact to the next) and distance per
  walking bout of the INDIP reference;
- ``msft-indoor-2020``: position error at the waypoints of the real floor-map walks,
  started at the first waypoint, with the heading from the compass.

Parameters are the preset's, shared across all recordings. What a data set declares
about its site (the competition building's magnetic declination) is passed as such, like a
map's north; it is not tuned.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError, PdrError
from ..formats import read_recording
from ..pipeline.analyze import Analysis, analyze
from ..pipeline.tracker import StepEvent
from ..settings import Settings, with_changes
from . import groundtruth, metrics, sites

#: Site facts the data sets declare (README of ../shared/datasets): the competition site in
#: Hangzhou had a magnetic declination of about −5° to −6° in 2019; its map is north-up.
MSFT_SITE = {"compass": {"declination_deg": -5.5}, "tracking": {"north_deg": 0.0}}

#: Tolerance of step-time matching (s).
STEP_TOLERANCE_S = 0.25


def _timed(recording_path: Path, settings: Settings, **kwargs: Any) -> tuple[Analysis, float]:
    started = time.perf_counter()
    recording = read_recording(recording_path)
    result = analyze(recording, settings, **kwargs)
    return result, time.perf_counter() - started


def evaluate_oxford(folder: Path, settings: Settings) -> dict[str, Any]:
    """Step counts and step-time matching on the Oxford walks."""
    rows = []
    data = folder / "data"
    for walk in sorted(p for p in data.iterdir() if p.is_dir()) if data.is_dir() else []:
        result, seconds = _timed(walk, settings)
        truth = groundtruth.oxford_steps(walk)
        detected = np.array([s.t for s in result.steps])  # a step ends at its footfall
        match = metrics.match_step_times(detected, truth.times_s, STEP_TOLERANCE_S)
        rows.append({"walk": walk.name, "steps": len(result.steps), "true_steps": truth.count,
                     "count_error": metrics.step_count_error(len(result.steps), truth.count),
                     "precision": match.precision, "recall": match.recall,
                     "seconds": seconds})
    _require_rows(rows, folder, "data/<walk>/ folders")
    errors = np.abs(np.array([r["count_error"] for r in rows], dtype=float))
    return {"rows": rows, "mean_abs_count_error": float(errors.mean()),
            "max_abs_count_error": float(errors.max()),
            "mean_precision": float(np.mean([r["precision"] for r in rows])),
            "mean_recall": float(np.mean([r["recall"] for r in rows]))}


def evaluate_mobgap(folder: Path, settings: Settings) -> dict[str, Any]:
    """Steps and distance per INDIP walking bout of the lower-back recordings."""
    rows = []
    for reference in sorted(folder.glob("*_reference.json")):
        result, seconds = _timed(groundtruth.mobgap_imu_for(reference), settings)
        ends = np.array([s.t for s in result.steps])
        lengths = np.array([s.length_m for s in result.steps])
        for bout in groundtruth.mobgap_bouts(reference, "INDIP"):
            # a step runs from one initial contact to the next and ends at a footfall: count
            # the steps ending at the second to the last contact of the bout
            inside = (ends > bout.start_s + STEP_TOLERANCE_S) & \
                (ends <= bout.end_s + STEP_TOLERANCE_S)
            true_steps = len(bout.initial_contacts_s) - 1  # contacts, timed or not, minus one
            steps, distance = int(inside.sum()), float(lengths[inside].sum())
            rows.append({"recording": reference.name.removesuffix("_reference.json"),
                         "bout": [bout.start_s, bout.end_s], "steps": steps,
                         "true_steps": true_steps,
                         "count_error": metrics.step_count_error(steps, true_steps),
                         "distance_m": distance, "true_distance_m": bout.length_m,
                         "distance_error": (distance - bout.length_m) / bout.length_m
                         if bout.length_m > 0 else math.nan, "seconds": seconds})
    _require_rows(rows, folder, "*_reference.json files with walking bouts")
    count = np.abs(np.array([r["count_error"] for r in rows], dtype=float))
    dist = np.array([r["distance_error"] for r in rows], dtype=float)
    dist = dist[np.isfinite(dist)]
    return {"rows": rows, "mean_abs_count_error": float(count.mean()),
            "bouts_within_3pct_steps": int(np.sum(count <= 0.03)),
            "mean_abs_distance_error": float(np.abs(dist).mean()),
            "bouts_within_8pct_distance": int(np.sum(np.abs(dist) <= 0.08)),
            "bouts": len(rows)}


def waypoint_score(result: Analysis, waypoints: np.ndarray) -> tuple[dict[str, Any], list[float]]:
    """Table 4.2 row and error statistics of a track started at the first waypoint.

    ``waypoints`` are rows ``[t_s, x_m, y_m]``; the true distance is the polyline through
    them, the estimated distance the steps walked between the first and the last.
    """
    steps = [s for s in result.steps if s.t >= waypoints[0, 0]]
    errors = metrics.waypoint_errors(waypoints, [s.t for s in steps], [s.x for s in steps],
                                     [s.y for s in steps])
    true_distance = metrics.path_length(waypoints[:, 1:3])
    walked = sum(s.length_m for s in steps if s.t <= waypoints[-1, 0])
    row = {"waypoints": len(waypoints), "steps": len(steps),
           **metrics.table_row(true_distance, walked, errors),
           **metrics.error_stats(errors[1:]),
           "end_error_rate": float(errors[-1] / true_distance)}
    return row, errors[1:].tolist()


def evaluate_msft(folder: Path, settings: Settings) -> dict[str, Any]:
    """Waypoint errors of the competition walks, dead reckoning alone and matched to the
    floor map's walls."""
    plain = score_msft(folder, settings)
    if not settings.map_matching.enabled:  # the walls would change nothing
        return plain
    matched = score_msft(folder, settings, map_matching=True)
    plain["map_matched"] = {
        "rows": [{"walk": r["walk"], "mean": r["mean"], "p75": r["p75"],
                  "max": r["max_position_error_m"], "smoothed_mean": r.get("smoothed_mean"),
                  "detail": r["detail"]}
                 for r in matched["rows"]],
        **{k: v for k, v in matched.items() if k.startswith("overall_")}}
    return plain


def score_msft(folder: Path, settings: Settings, *, map_matching: bool = False
               ) -> dict[str, Any]:
    """Waypoint errors of the competition walks on the real floor map (optionally matched to
    the map's walls)."""
    site_settings = with_changes(settings, MSFT_SITE)
    walls = sites.msft_walls(folder / "site1-F1") if map_matching else None
    rows, all_errors, all_smoothed = [], [], []
    for path in sorted((folder / "site1-F1" / "path_data_files").glob("*.txt")):
        waypoints = groundtruth.msft_waypoints(path)
        _require_waypoints(waypoints, path)
        result, seconds = _timed(path, site_settings, walls=walls,
                                 start=(float(waypoints[0, 1]), float(waypoints[0, 2])))
        row, errors = waypoint_score(result, waypoints)
        detail = {"track": [[s.t, s.x, s.y] for s in result.steps],
                  "waypoints": waypoints.tolist()}
        rows.append({"walk": path.stem, **row, "seconds": seconds, "detail": detail})
        all_errors.extend(errors)
        smoothed = result.hindsight()
        if smoothed is not None:
            smoothed_row, smoothed_errors = waypoint_score(smoothed, waypoints)
            rows[-1]["smoothed_mean"] = smoothed_row["mean"]
            detail["smoothed"] = [[s.t, s.x, s.y] for s in smoothed.steps]
            all_smoothed.extend(smoothed_errors)
    _require_rows(rows, folder, "site1-F1/path_data_files/*.txt walks")
    overall = {f"overall_{k}": v for k, v in metrics.error_stats(np.array(all_errors)).items()}
    if all_smoothed:
        overall |= {f"overall_smoothed_{k}": v
                    for k, v in metrics.error_stats(np.array(all_smoothed)).items()}
    return {"rows": rows, **overall}


def _require_waypoints(waypoints: np.ndarray, path: Path) -> None:
    """FormatError unless ``waypoints`` can score a walk: two or more, some distance apart."""
    if len(waypoints) < 2 or metrics.path_length(waypoints[:, 1:3]) <= 0:
        raise FormatError(f"{len(waypoints)} waypoints; scoring a walk needs at least 2 "
                          "TYPE_WAYPOINT lines some distance apart", path=str(path))


def evaluate_tyrex(folder: Path, settings: Settings) -> dict[str, Any]:
    """Walking-heading error of the pocket walks against the optical track.

    At each step (its middle), the step's heading is compared with the direction of
    horizontal motion of the optical track over ±0.6 s; the RMSE is taken after removing the
    constant phone-to-body offset, for the filter, the compass alone and the gyro alone.
    """
    rows = []
    for walk in sorted(p for p in folder.iterdir() if p.is_dir() and "Dist" in p.name):
        result, seconds = _timed(walk, settings)
        track = groundtruth.tyrex_optical(walk)
        mids = np.array([0.5 * (s.t_start + s.t) for s in result.steps])
        truth = metrics.walking_direction_deg(track, mids)
        row: dict[str, Any] = {"walk": walk.name, "disturbed": "_Dist_" in walk.name,
                               "steps": len(result.steps),
                               "scored_steps": int(np.isfinite(truth).sum()),
                               "seconds": seconds}
        detail: dict[str, list[float]] = {"t": mids.tolist(), "truth": truth.tolist()}
        for key, attr in (("filter", "heading_deg"), ("compass", "compass_deg"),
                          ("gyro", "gyro_deg")):
            values = np.array([getattr(s, attr) for s in result.steps], dtype=float)
            row[f"{key}_rmse_deg"] = metrics.heading_rmse_deg(values, truth)
            detail[key] = (values - _offset_deg(values, truth)).tolist()
        row["attitude_floor_rmse_deg"], axis = metrics.best_axis_rmse_deg(
            _step_rotations(track, result.steps), truth)
        row["attitude_floor_axis"] = axis.round(3).tolist()
        row["detail"] = detail
        rows.append(row)

    _require_rows(rows, folder, "<walk>_Dist_… / _NoDist_… recording folders")

    def mean_of(key: str, disturbed: bool) -> float:
        values = [r[key] for r in rows if r["disturbed"] == disturbed]
        return float(np.mean(values)) if values else math.nan

    summary = {f"{kind}_{key}_rmse_deg": mean_of(f"{key}_rmse_deg", kind == "dist")
               for kind in ("dist", "nodist")
               for key in ("filter", "compass", "gyro", "attitude_floor")}
    return {"rows": rows, **summary}


def _step_rotations(track: groundtruth.OpticalTrack,
                    steps: Sequence[StepEvent]) -> np.ndarray:
    """The optical attitude averaged over each step (NaN for a step without mocap rows)."""
    out = np.full((len(steps), 3, 3), np.nan)
    t = track.t_phone_s
    starts = np.searchsorted(t, [s.t_start for s in steps], side="left")
    ends = np.searchsorted(t, [s.t for s in steps], side="left")
    for i, (lo, hi) in enumerate(zip(starts, ends, strict=True)):
        if hi > lo:
            out[i] = track.rotation[lo:hi].mean(axis=0)
    return out


class EmptySet(PdrError):
    """A data set's folder holds nothing this evaluation can score."""


def _require_rows(rows: list[dict[str, Any]], folder: Path, expected: str) -> None:
    if not rows:
        raise EmptySet(f"{folder}: nothing to score (expected {expected})")


def _offset_deg(estimated: np.ndarray, truth: np.ndarray) -> float:
    """Circular mean of estimated − true (the constant phone-to-body offset), degrees."""
    keep = np.isfinite(estimated) & np.isfinite(truth)
    if not keep.any():
        return 0.0
    diff = np.radians(estimated[keep] - truth[keep])
    return math.degrees(math.atan2(float(np.sin(diff).mean()), float(np.cos(diff).mean())))


SETS = {"oxford-step-counter": evaluate_oxford, "mobgap-lowerback": evaluate_mobgap,
        "msft-indoor-2020": evaluate_msft, "tyrex-pocket": evaluate_tyrex}


def evaluate(datasets: Path, settings: Settings) -> dict[str, Any]:
    """Every known set found under ``datasets``; sets that are absent are listed as such."""
    if not datasets.is_dir():
        what = "a file, not the folder holding the data sets" if datasets.exists() else \
            "no such folder of data sets"
        raise PdrError(f"{datasets}: {what}")
    report: dict[str, Any] = {"preset": settings.preset, "sets": {}, "missing": [],
                              "empty": {}}
    for name, scorer in SETS.items():
        if not (datasets / name).is_dir():
            report["missing"].append(name)
            continue
        try:
            report["sets"][name] = scorer(datasets / name, settings)
        except EmptySet as empty:
            report["empty"][name] = str(empty)
    if not report["sets"]:
        if report["empty"]:
            raise PdrError(f"{datasets}: no data set could be scored: "
                           + "; ".join(report["empty"].values()))
        raise PdrError(f"{datasets}: none of the data sets {sorted(SETS)} is there")
    report["leave_one_out_k"] = leave_one_out_k(report["sets"], settings.step_length.k)
    return report


def _known_distances(sets: dict[str, Any]) -> list[tuple[str, float, float]]:
    """(walk, estimated, true) distances of every walk or bout with a known length."""
    walks = []
    for r in sets.get("msft-indoor-2020", {}).get("rows", []):
        walks.append((r["walk"], r["estimated_distance_m"], r["distance_m"]))
    for r in sets.get("mobgap-lowerback", {}).get("rows", []):
        if math.isfinite(r["true_distance_m"]) and r["true_distance_m"] > 0:
            walks.append((f"{r['recording']}@{r['bout'][0]:.0f}s", r["distance_m"],
                          r["true_distance_m"]))
    return walks


def leave_one_out_k(sets: dict[str, Any], k: float) -> dict[str, Any]:
    """Weinberg's k fitted by least squares (section 3.1.2) on all walks of known length but
    one, and scored on that one, for every walk: the distance error a walker would see with a
    k that never saw their walk. ``S_j`` (Σ of fourth roots) is the estimated distance / k.
    """
    walks = _known_distances(sets)
    if len(walks) < 2:
        return {"walks": len(walks)}
    sums = np.array([est / k for _, est, _ in walks])
    truth = np.array([true for _, _, true in walks])
    errors_in, errors_out, ks = [], [], []
    k_all = float(truth @ sums / (sums @ sums))
    for j in range(len(walks)):
        others = np.arange(len(walks)) != j
        k_j = float(truth[others] @ sums[others] / (sums[others] @ sums[others]))
        ks.append(k_j)
        errors_out.append(abs(k_j * sums[j] - truth[j]) / truth[j])
        errors_in.append(abs(k_all * sums[j] - truth[j]) / truth[j])
    out = {"walks": len(walks), "k_all": k_all, "k_min": min(ks), "k_max": max(ks),
           "mean_abs_distance_error_fitted": float(np.mean(errors_in)),
           "mean_abs_distance_error_left_out": float(np.mean(errors_out))}
    competition = sets.get("msft-indoor-2020", {}).get("rows", [])
    if competition and all("detail" in row for row in competition):  # first in ``walks``
        out["msft_mean_waypoint_error_left_out"] = _waypoints_left_out(competition, ks, k)
    return out


def _waypoints_left_out(rows: list[dict[str, Any]], ks: list[float], k: float) -> float:
    """Mean waypoint error of the competition walks, each with the k fitted without it
    (``ks[j]`` for ``rows[j]``). Their tracks are dead reckoning from the first waypoint,
    so another k scales every position's offset from it by the ratio of the two."""
    errors: list[float] = []
    for row, k_j in zip(rows, ks[:len(rows)], strict=True):
        track = np.asarray(row["detail"]["track"], dtype=float).reshape(-1, 3)
        waypoints = np.asarray(row["detail"]["waypoints"], dtype=float)
        track = track[track[:, 0] >= waypoints[0, 0]]
        start = waypoints[0, 1:3]
        moved = start + (track[:, 1:3] - start) * (k_j / k)
        errors.extend(metrics.waypoint_errors(waypoints, track[:, 0].tolist(),
                                              moved[:, 0].tolist(),
                                              moved[:, 1].tolist())[1:].tolist())
    return float(np.mean(errors))


def without_detail(report: dict[str, Any]) -> dict[str, Any]:
    """The report without the per-walk tracks and series (for a compact JSON)."""
    def strip(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if k != "detail"}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    stripped: dict[str, Any] = strip(report)
    return stripped


def print_report(report: dict[str, Any]) -> None:
    """Tables like the thesis's Table 4.2, set by set."""
    print(f"preset: {report['preset']}")
    for why in report.get("empty", {}).values():
        print(f"skipped: {why}")
    sets = report["sets"]
    if "oxford-step-counter" in sets:
        ox = sets["oxford-step-counter"]
        print("\nOxford step counter (foot-pad truth)")
        print(f"{'walk':36s} {'steps':>6s} {'true':>6s} {'error':>7s} {'prec':>5s} {'rec':>5s}")
        for r in ox["rows"]:
            print(f"{r['walk']:36s} {r['steps']:6d} {r['true_steps']:6d} "
                  f"{100 * r['count_error']:+6.1f}% {r['precision']:5.2f} {r['recall']:5.2f}")
        print(f"mean absolute step-count error {100 * ox['mean_abs_count_error']:.2f} %, "
              f"precision {ox['mean_precision']:.2f}, recall {ox['mean_recall']:.2f}")
    if "mobgap-lowerback" in sets:
        mg = sets["mobgap-lowerback"]
        print("\nMobilise-D lower back (INDIP bouts)")
        print(f"{'recording':36s} {'bout (s)':>13s} {'steps':>5s} {'true':>5s} "
              f"{'dist':>6s} {'true':>6s} {'error':>7s}")
        for r in mg["rows"]:
            print(f"{r['recording'][:36]:36s} {r['bout'][0]:6.1f}-{r['bout'][1]:6.1f} "
                  f"{r['steps']:5d} {r['true_steps']:5d} {r['distance_m']:6.1f} "
                  f"{r['true_distance_m']:6.1f} {100 * r['distance_error']:+6.1f}%")
        print(f"mean absolute step-count error {100 * mg['mean_abs_count_error']:.1f} % "
              f"({mg['bouts_within_3pct_steps']}/{mg['bouts']} bouts within 3 %); distance "
              f"{100 * mg['mean_abs_distance_error']:.1f} % "
              f"({mg['bouts_within_8pct_distance']}/{mg['bouts']} within 8 %)")
    if "msft-indoor-2020" in sets:
        ms = sets["msft-indoor-2020"]
        print("\nMicrosoft indoor 2020, site1 F1 (waypoints; Table 4.2 columns)")
        print(f"{'walk':26s} {'dist':>6s} {'est':>6s} {'d.err':>6s} {'mean':>5s} "
              f"{'p75':>5s} {'max':>5s} {'max%':>5s} {'end%':>5s}")
        for r in ms["rows"]:
            print(f"{r['walk']:26s} {r['distance_m']:6.1f} {r['estimated_distance_m']:6.1f} "
                  f"{100 * r['distance_error_rate']:5.1f}% {r['mean']:5.2f} {r['p75']:5.2f} "
                  f"{r['max_position_error_m']:5.2f} {100 * r['max_position_error_rate']:4.1f}%"
                  f" {100 * r['end_error_rate']:4.1f}%")
        print(f"waypoint error: mean {ms['overall_mean']:.2f} m, 75th percentile "
              f"{ms['overall_p75']:.2f} m, max {ms['overall_max']:.2f} m")
        mm = ms.get("map_matched")
        if mm:
            print(f"matched to the map's walls: mean {mm['overall_mean']:.2f} m, 75th "
                  f"percentile {mm['overall_p75']:.2f} m, max {mm['overall_max']:.2f} m")
            if "overall_smoothed_mean" in mm:
                print(f"  smoothed with hindsight: mean {mm['overall_smoothed_mean']:.2f} m, 75th"
                      f" percentile {mm['overall_smoothed_p75']:.2f} m, max "
                      f"{mm['overall_smoothed_max']:.2f} m")
    if "tyrex-pocket" in sets:
        ty = sets["tyrex-pocket"]
        print("\nTyrex pocket walks (walking heading vs optical track, RMSE after offset, deg)")
        print(f"{'walk':36s} {'steps':>5s} {'filter':>7s} {'compass':>8s} {'gyro':>6s} "
              f"{'floor':>6s}")
        for r in ty["rows"]:
            print(f"{r['walk']:36s} {r['scored_steps']:5d} {r['filter_rmse_deg']:7.1f} "
                  f"{r['compass_rmse_deg']:8.1f} {r['gyro_rmse_deg']:6.1f} "
                  f"{r['attitude_floor_rmse_deg']:6.1f}")
        for kind, label in (("dist", "with disturbance"), ("nodist", "without")):
            print(f"{label:17s} filter {ty[f'{kind}_filter_rmse_deg']:.1f}, compass "
                  f"{ty[f'{kind}_compass_rmse_deg']:.1f}, gyro {ty[f'{kind}_gyro_rmse_deg']:.1f}"
                  f", floor {ty[f'{kind}_attitude_floor_rmse_deg']:.1f}")
        print("floor: the best any phone-fixed axis does, turned by the optical attitude "
              "(what a perfect\norientation estimate would score)")
    loo = report.get("leave_one_out_k", {})
    if loo.get("walks", 0) >= 2:
        print(f"\nWeinberg k over {loo['walks']} walks of known length: least squares "
              f"{loo['k_all']:.3f} (leaving one out: {loo['k_min']:.3f} … {loo['k_max']:.3f}); "
              f"distance error {100 * loo['mean_abs_distance_error_fitted']:.1f} % fitted, "
              f"{100 * loo['mean_abs_distance_error_left_out']:.1f} % left out")
        if "msft_mean_waypoint_error_left_out" in loo:
            print(f"competition walks, each with the k fitted without it: mean waypoint error "
                  f"{loo['msft_mean_waypoint_error_left_out']:.2f} m")
    for name in report["missing"]:
        print(f"\n{name}: not found, skipped")
