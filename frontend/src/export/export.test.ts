import { describe, expect, it } from "vitest";
import type { Analysis } from "../api/types";
import { baseName, trackCsv, trackGeoJson } from "./export";

const a = {
  recording: { source: "walk.csv", t0: 0 },
  start: [0, 0],
  summary: { steps: 2, distance_m: 1.2 },
  steps: [
    { index: 0, t: 1, t_start: 0.5, x: 0, y: 0.6, length_m: 0.6, heading_deg: 0, compass_deg: null, gyro_deg: 1, disturbance_level: "low", disturbed: false, rate_difference_dps: 2, m2_deviation_uT: 0, closed_by: "crossing" },
    { index: 1, t: 1.5, t_start: 1, x: 0, y: 1.2, length_m: 0.6, heading_deg: 0, compass_deg: 2, gyro_deg: 1, disturbance_level: "high", disturbed: true, rate_difference_dps: 40, m2_deviation_uT: 12, closed_by: "crossing" },
  ],
} as unknown as Analysis;

describe("exports", () => {
  it("GeoJSON has the track line and one point per step", () => {
    const g = trackGeoJson(a, "campus") as { features: { geometry: { type: string; coordinates: unknown } ; properties: Record<string, unknown> }[] };
    expect(g.features.length).toBe(3);
    // the line starts at the start, as the map draws it
    expect(g.features[0]!.geometry).toEqual({ type: "LineString", coordinates: [[0, 0], [0, 0.6], [0, 1.2]] });
    expect(g.features[2]!.properties.disturbance_level).toBe("high");
  });
  it("CSV has a header and a row per step, empty cells for nulls", () => {
    const lines = trackCsv(a).trim().split("\n");
    expect(lines.length).toBe(4);
    expect(lines[0]!.startsWith("index,t,t_start,x,y,dr_x,dr_y")).toBe(true);
    expect(lines[1]!.split(",").slice(0, 7)).toEqual(["", "0", "", "0", "0", "0", "0"]);  // the start
    expect(lines[2]!.split(",")[9]).toBe("");  // compass_deg null
    expect(lines[2]!.split(",")[5]).toBe("");  // no dr_x in this fake step
  });
  it("CSV numbers carry no binary noise", () => {
    const noisy = { ...a, steps: [{ ...a.steps[0]!, x: 3.0220000000000002, y: 0.1 + 0.2 }] } as unknown as Analysis;
    const row = trackCsv(noisy).trim().split("\n")[2]!.split(",");
    expect(row.slice(3, 5)).toEqual(["3.022", "0.3"]);
  });
  it("with a hindsight track both carry it; without one neither has its columns", () => {
    const matched = { ...a, smoothed_track: [[0.1, 0.5], [0.2, 1.1]] } as unknown as Analysis;
    const g = trackGeoJson(matched) as { features: { geometry: { coordinates: unknown }; properties: Record<string, unknown> }[] };
    expect(g.features[1]!.properties.kind).toBe("hindsight");
    expect(g.features[1]!.geometry.coordinates).toEqual([[0, 0], [0.1, 0.5], [0.2, 1.1]]);
    expect(g.features.length).toBe(4);
    const lines = trackCsv(matched).trim().split("\n");
    expect(lines[0]!.endsWith(",closed_by,hindsight_x,hindsight_y")).toBe(true);
    expect(lines[1]!.split(",").slice(-2)).toEqual(["0", "0"]);  // the start
    expect(lines[3]!.split(",").slice(-2)).toEqual(["0.2", "1.1"]);
    expect(trackCsv(a).split("\n")[0]!.includes("hindsight")).toBe(false);
  });
  it("file names are safe", () => {
    expect(baseName("my walk (1).csv")).toBe("my_walk_1_");
  });
});
