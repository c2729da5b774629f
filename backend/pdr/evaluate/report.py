"""A self-contained HTML report of ``pdr evaluate``: tables, tracks on the real floor map
beside the true waypoints, and the pocket walks' heading plots.

Everything is inline (the floor image as a data URI, the figures as SVG), so the one file can
be mailed or archived.
"""

from __future__ import annotations

import base64
import html
import io
import json
from contextlib import redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import PdrError

SITE = Path("msft-indoor-2020") / "site1-F1"
COLOURS = {"truth": "#111", "filter": "#d62728", "compass": "#1f77b4", "gyro": "#2ca02c",
           "smoothed": "#7c3aed"}


def write_report(report: dict[str, Any], datasets: Path, out_dir: Path) -> Path:
    """Write ``index.html`` into ``out_dir`` (created) and return its path."""
    from .runner import print_report

    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise PdrError(f"{out_dir}: cannot create the report folder: {error}") from None
    text = io.StringIO()
    with redirect_stdout(text):
        print_report(report)
    parts = [f"<h1>PDR evaluation, preset {html.escape(report['preset'])}</h1>",
             f"<pre>{html.escape(text.getvalue())}</pre>"]
    sets = report["sets"]
    if "msft-indoor-2020" in sets:
        parts.append("<h2>Competition walks on the floor map</h2>")
        floor = _floor(datasets / SITE)
        parts.append(floor.definition)
        matched = {r["walk"]: r for r in
                   sets["msft-indoor-2020"].get("map_matched", {}).get("rows", [])}
        parts += [_track_figure(row, floor, matched.get(row["walk"]))
                  for row in sets["msft-indoor-2020"]["rows"]]
    if "tyrex-pocket" in sets:
        parts.append("<h2>Pocket walks: walking heading</h2>")
        parts += [_heading_figure(row) for row in sets["tyrex-pocket"]["rows"]]
    page = out_dir / "index.html"
    page.write_text(_page("\n".join(parts)), encoding="utf-8")
    return page


def _page(body: str) -> str:
    style = ("body{font-family:system-ui,sans-serif;margin:2em;max-width:1100px}"
             "figure{display:inline-block;margin:1em}pre{background:#f6f6f6;padding:1em;"
             "overflow:auto}figcaption{font-size:.9em}")
    return (f"<!doctype html><html lang=en><meta charset=utf-8><title>PDR evaluation</title>"
            f"<style>{style}</style><body>{body}</body></html>\n")


@dataclass(frozen=True)
class _Floor:
    width: float
    height: float
    definition: str  # an invisible SVG holding the image once, for <use> by every figure


def _floor(site: Path) -> _Floor:
    """The floor image (embedded once) and its size in metres."""
    info = json.loads((site / "floor_info.json").read_text(encoding="utf-8"))["map_info"]
    width, height = float(info["width"]), float(info["height"])
    image = base64.b64encode((site / "floor_image.png").read_bytes()).decode("ascii")
    definition = (f'<svg width="0" height="0" style="position:absolute"><defs>'
                  f'<image id="floor" href="data:image/png;base64,{image}" width="{width:.1f}" '
                  f'height="{height:.1f}" preserveAspectRatio="none"/></defs></svg>')
    return _Floor(width, height, definition)


def _track_figure(row: dict[str, Any], floor: _Floor, matched: dict[str, Any] | None) -> str:
    """The estimated tracks (dead reckoning, and matched to the walls when there is one) and
    the true waypoints over the floor image (metres, y up)."""
    height = floor.height
    track = [(x, height - y) for _, x, y in row["detail"]["track"]]
    snapped = [] if matched is None else [(x, height - y) for _, x, y in
                                          matched["detail"]["track"]]
    hindsight = [] if matched is None else [(x, height - y) for _, x, y in
                                            matched["detail"].get("smoothed", [])]
    truth = [(x, height - y) for _, x, y in row["detail"]["waypoints"]]
    marks = "".join(f'<circle cx="{x:.2f}" cy="{y:.2f}" r="0.6" fill="{COLOURS["truth"]}"/>'
                    for x, y in truth)
    xs = [x for x, _ in track + truth]
    ys = [y for _, y in track + truth]
    margin = 8.0  # metres around the walk, so the figure shows the corridors it used
    left, top = min(xs) - margin, min(ys) - margin
    span_x, span_y = max(xs) - min(xs) + 2 * margin, max(ys) - min(ys) + 2 * margin
    svg = (f'<svg viewBox="{left:.1f} {top:.1f} {span_x:.1f} {span_y:.1f}" width="480">'
           f'<use href="#floor" opacity="0.6"/>'
           f'{_polyline(truth, COLOURS["truth"], 0.4)}{_polyline(track, COLOURS["filter"], 0.4)}'
           f'{_polyline(snapped, COLOURS["gyro"], 0.4) if snapped else ""}'
           f'{_polyline(hindsight, COLOURS["smoothed"], 0.4, dash="1 0.6") if hindsight else ""}'
           f"{marks}</svg>")
    caption = (f"{html.escape(row['walk'])}: mean waypoint error {row['mean']:.2f} m, max "
               f"{row['max_position_error_m']:.2f} m (black: waypoints, red: dead reckoning")
    if matched is not None:
        caption += f"; green: matched to the walls, mean {matched['mean']:.2f} m"
        if matched.get("smoothed_mean") is not None:
            caption += (f"; dashed purple: matched with hindsight, mean "
                        f"{matched['smoothed_mean']:.2f} m")
    caption += ")"
    return f"<figure>{svg}<figcaption>{caption}</figcaption></figure>"


def _heading_figure(row: dict[str, Any]) -> str:
    """Headings against time, each with its constant offset removed, as an SVG plot."""
    detail = row["detail"]
    t = detail["t"]
    if not t:
        return ""
    t0, t1 = t[0], t[-1] if t[-1] > t[0] else t[0] + 1.0
    width, height = 700.0, 220.0

    def points(values: list[float]) -> list[tuple[float, float]]:
        return [(width * (ti - t0) / (t1 - t0), height * (1 - ((v % 360.0) / 360.0)))
                for ti, v in zip(t, values, strict=True) if v == v]

    lines = "".join(_dots(points(detail[k]), COLOURS[k]) for k in ("truth", "gyro", "compass",
                                                                   "filter"))
    svg = (f'<svg viewBox="0 0 {width:.0f} {height:.0f}" width="{width:.0f}" '
           f'style="background:#fafafa">{lines}</svg>')
    caption = (f"{html.escape(row['walk'])}: RMSE filter {row['filter_rmse_deg']:.1f}°, "
               f"compass {row['compass_rmse_deg']:.1f}°, gyro {row['gyro_rmse_deg']:.1f}°, "
               f"floor of an exact orientation {row['attitude_floor_rmse_deg']:.1f}° "
               "(0-360° against time; black truth, red filter, blue compass, green gyro)")
    return f"<figure>{svg}<figcaption>{caption}</figcaption></figure>"


def _polyline(points: list[tuple[float, float]], colour: str, width: float,
              dash: str | None = None) -> str:
    coords = " ".join(f"{x:.2f},{y:.2f}" for x, y in points)
    dashes = "" if dash is None else f' stroke-dasharray="{dash}"'
    return (f'<polyline points="{coords}" fill="none" stroke="{colour}" '
            f'stroke-width="{width}"{dashes}/>')


def _dots(points: list[tuple[float, float]], colour: str) -> str:
    return "".join(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="1.6" fill="{colour}"/>'
                   for x, y in points)
