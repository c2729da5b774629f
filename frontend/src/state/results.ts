// The results table (the thesis's Table 4.2 for every walk with ground truth): which
// recordings have a row, the row of one analysis, the mean row, and the table as CSV.
import type { Analysis, RecordingRow, Table42Row } from "../api/types";

/** One detector's verdicts against a simulated walk's truth (``truth.detectors``). */
export interface DetectorRates {
  readonly disturbed: number;
  readonly detected: number;
  readonly clean: number;
  readonly false_alarms: number;
}

/** A walk's row: its Table 4.2 columns, and on a simulated walk both detectors' rates. */
export interface ResultRow {
  readonly walked_m: number;
  readonly estimated_m: number;
  readonly distance_error_rate: number;
  readonly max_position_error_m: number;
  readonly max_position_error_rate: number;
  /** Mean error at the declared waypoints (m); a simulated walk's row has none. */
  readonly mean_error_m: number | null;
  readonly rate: DetectorRates | null;
  readonly m2: DetectorRates | null;
}

/** Recordings that have ground truth to be scored against: a simulated walk's (one that
 * names its walker: a calibration turn names none) or two or more declared waypoints. */
export function scoredRecordings(recordings: readonly RecordingRow[]): RecordingRow[] {
  return recordings.filter((r) => (r.truth && r.walker) || (r.waypoints ?? 0) >= 2);
}

type Scored = Analysis & { readonly truth?: { readonly table_4_2?: Partial<Table42Row>; readonly detectors?: { readonly rate?: DetectorRates; readonly m2?: DetectorRates } } };

/** The row of an analysis, or null when it has no Table 4.2 (no truth, no waypoints). */
export function resultRow(a: Analysis): ResultRow | null {
  const scored = a as Scored;
  const t = scored.table_4_2 ?? scored.truth?.table_4_2;
  if (!t || t.distance_m === undefined || t.estimated_distance_m === undefined || t.distance_error_rate === undefined || t.max_position_error_m === undefined || t.max_position_error_rate === undefined) return null;
  const detectors = scored.truth?.detectors;
  return {
    walked_m: t.distance_m,
    estimated_m: t.estimated_distance_m,
    distance_error_rate: t.distance_error_rate,
    max_position_error_m: t.max_position_error_m,
    max_position_error_rate: t.max_position_error_rate,
    mean_error_m: typeof t.mean === "number" ? t.mean : null,
    rate: detectors?.rate ?? null,
    m2: detectors?.m2 ?? null,
  };
}

/** Found / false alarms of a detector, as percentages ("–" where there is nothing to find). */
export function detectorText(r: DetectorRates | null): string {
  if (!r) return "";
  const pct = (n: number, d: number): string => (d ? `${((100 * n) / d).toFixed(0)} %` : "–");
  return `${pct(r.detected, r.disturbed)} / ${pct(r.false_alarms, r.clean)}`;
}

/** The mean absolute distance error and max position error rate over the rows given. */
export function meanRow(rows: readonly ResultRow[]): { distance_error_rate: number; max_position_error_rate: number } | null {
  if (!rows.length) return null;
  const mean = (f: (r: ResultRow) => number): number => rows.reduce((s, r) => s + Math.abs(f(r)), 0) / rows.length;
  return { distance_error_rate: mean((r) => r.distance_error_rate), max_position_error_rate: mean((r) => r.max_position_error_rate) };
}

export const CSV_HEADER = ["walk", "settings", "walked_m", "estimated_m", "distance_error_pct", "max_position_error_m", "max_position_error_pct", "mean_waypoint_error_m", "rate_found_pct", "rate_false_alarm_pct", "m2_found_pct", "m2_false_alarm_pct"];

function csvCell(v: string | number | null): string {
  if (v === null) return "";
  const text = typeof v === "number" ? String(Math.round(v * 1000) / 1000) : v;
  return /[",\n]/.test(text) ? `"${text.replace(/"/g, '""')}"` : text;
}

const share = (n: number | undefined, d: number | undefined): number | null => (d ? (100 * (n ?? 0)) / d : null);

/** The table as CSV: one line a walk with a row, the settings it ran with named. */
export function resultsCsv(rows: readonly { walk: string; settings: string; row: ResultRow }[]): string {
  const lines = [CSV_HEADER.join(",")];
  for (const { walk, settings, row } of rows) {
    lines.push(
      [
        walk,
        settings,
        row.walked_m,
        row.estimated_m,
        100 * row.distance_error_rate,
        row.max_position_error_m,
        100 * row.max_position_error_rate,
        row.mean_error_m,
        share(row.rate?.detected, row.rate?.disturbed),
        share(row.rate?.false_alarms, row.rate?.clean),
        share(row.m2?.detected, row.m2?.disturbed),
        share(row.m2?.false_alarms, row.m2?.clean),
      ]
        .map(csvCell)
        .join(","),
    );
  }
  return `${lines.join("\n")}\n`;
}
