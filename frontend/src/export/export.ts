// Exports: the track as GeoJSON (map-frame metres, as the pdr-map format defines the
// frame) and CSV, and the view as PNG (the map canvas with the plots beneath it).
import type { Analysis } from "../api/types";

const STEP_COLUMNS = ["index", "t", "t_start", "x", "y", "dr_x", "dr_y", "length_m", "heading_deg", "compass_deg", "gyro_deg", "disturbance_level", "disturbed", "rate_difference_dps", "m2_deviation_uT", "closed_by"] as const;

/** ``points`` from the start, as the map draws a track. */
function fromStart(a: Analysis, points: number[][]): number[][] {
  return a.start ? [[a.start[0], a.start[1]], ...points] : points;
}

/** The track's points: the start, then each step's end (the map draws the same line). */
function trackPoints(a: Analysis): number[][] {
  return fromStart(a, a.steps.map((s) => [s.x, s.y]));
}

/** The map-matched track smoothed with hindsight (one point per step), when there is one. */
function hindsight(a: Analysis): readonly [number, number][] | null {
  const track = a.smoothed_track;
  return track && track.length === a.steps.length && track.length ? track : null;
}

/** A FeatureCollection: the track as a LineString (from the start), the hindsight track
 * when the analysis has one (a map with walls), and each step as a
 * Point; ``mapName`` is the pdr map's name, which the frame refers to. */
export function trackGeoJson(a: Analysis, mapName: string | null = null): object {
  const coordinates = trackPoints(a);
  const smoothed = hindsight(a);
  return {
    type: "FeatureCollection",
    // Not WGS84: indoor map-frame metres (x right, y up) of the named pdr map.
    properties: { frame: "pdr-map metres: x right, y up", map: mapName, recording: a.recording.source, steps: a.summary.steps, distance_m: a.summary.distance_m },
    features: [
      { type: "Feature", geometry: { type: "LineString", coordinates }, properties: { kind: "track", recording: a.recording.source } },
      ...(smoothed ? [{ type: "Feature", geometry: { type: "LineString", coordinates: fromStart(a, smoothed.map(([x, y]) => [x, y])) }, properties: { kind: "hindsight", recording: a.recording.source } }] : []),
      ...a.steps.map((s) => ({
        type: "Feature",
        geometry: { type: "Point", coordinates: [s.x, s.y] },
        properties: Object.fromEntries(STEP_COLUMNS.map((k) => [k, s[k]])),
      })),
    ],
  };
}

function csvCell(v: unknown): string {
  if (v == null) return "";
  // twelve significant digits: 3.022, not the binary noise of 3.0220000000000002
  const text = typeof v === "number" && Number.isFinite(v) ? String(Number(v.toPrecision(12))) : String(v);
  return /[",\n]/.test(text) ? `"${text.replace(/"/g, '""')}"` : text;
}

/** A row for the start (index empty, t of the recording's first sample), then one per
 * step, with a header; x, y are the reported (map-matched) track, dr_x, dr_y dead
 * reckoning, and hindsight_x, hindsight_y (with a map's walls) the map-matched track
 * smoothed with hindsight. */
export function trackCsv(a: Analysis): string {
  const smoothed = hindsight(a);
  const columns: readonly string[] = smoothed ? [...STEP_COLUMNS, "hindsight_x", "hindsight_y"] : STEP_COLUMNS;
  const lines = [columns.join(",")];
  const row = (values: Record<string, unknown>): string => columns.map((k) => csvCell(values[k])).join(",");
  if (a.start) {
    const [x, y] = a.start;
    lines.push(row({ t: a.recording.t0, x, y, dr_x: x, dr_y: y, hindsight_x: x, hindsight_y: y }));
  }
  a.steps.forEach((s, i) => lines.push(row({ ...s, hindsight_x: smoothed?.[i]?.[0], hindsight_y: smoothed?.[i]?.[1] })));
  return lines.join("\n") + "\n";
}

export function download(name: string, data: Blob | string, type = "text/plain"): void {
  const blob = typeof data === "string" ? new Blob([data], { type }) : data;
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 5000);
}

/** One part of an exported view: a canvas, the caption above it, the legend below. */
export interface PngPart {
  readonly canvas: HTMLCanvasElement;
  readonly caption?: string;
  readonly legend?: readonly { readonly label: string; readonly colour: string }[];
}

const TITLE_PX = 34;
const LINE_PX = 22;

/** The parts stacked into one PNG under ``title`` (what the view shows: the recording,
 * the map, when), each with its caption and legend, so the picture stands on its own. */
export async function composePng(title: string, parts: readonly PngPart[]): Promise<Blob> {
  const visible = parts.filter((p) => p.canvas.width > 0 && p.canvas.height > 0);
  const lines = (p: PngPart): number => (p.caption ? 1 : 0) + (p.legend?.length ? 1 : 0);
  const width = Math.max(1, ...visible.map((p) => p.canvas.width));
  const height = TITLE_PX + visible.reduce((s, p) => s + p.canvas.height + lines(p) * LINE_PX, 0);
  const out = document.createElement("canvas");
  out.width = width;
  out.height = height;
  const ctx = out.getContext("2d")!;
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, width, height);
  ctx.textBaseline = "middle";
  ctx.fillStyle = "#111827";
  ctx.font = "bold 16px system-ui, sans-serif";
  ctx.fillText(title, 10, TITLE_PX / 2);
  let y = TITLE_PX;
  for (const p of visible) {
    if (p.caption) {
      ctx.fillStyle = "#111827";
      ctx.font = "600 13px system-ui, sans-serif";
      ctx.fillText(p.caption, 10, y + LINE_PX / 2);
      y += LINE_PX;
    }
    ctx.drawImage(p.canvas, 0, y);
    y += p.canvas.height;
    if (p.legend?.length) {
      let x = 10;
      ctx.font = "12px system-ui, sans-serif";
      for (const entry of p.legend) {
        ctx.fillStyle = entry.colour;
        ctx.fillRect(x, y + LINE_PX / 2 - 5, 10, 10);
        ctx.fillStyle = "#374151";
        ctx.fillText(entry.label, x + 14, y + LINE_PX / 2);
        x += 24 + ctx.measureText(entry.label).width;
      }
      y += LINE_PX;
    }
  }
  return new Promise((resolve, reject) => out.toBlob((b) => (b ? resolve(b) : reject(new Error("the view cannot be made into a PNG"))), "image/png"));
}

export function baseName(name: string): string {
  return name.replace(/\.[^.]+$/, "").replace(/[^A-Za-z0-9_.-]+/g, "_") || "track";
}
