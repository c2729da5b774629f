import { describe, expect, it } from "vitest";
import type { Analysis, RecordingRow } from "../api/types";
import { CSV_HEADER, detectorText, meanRow, resultRow, resultsCsv, scoredRecordings } from "./results";

const rec = (id: string, extra: Partial<RecordingRow>): RecordingRow => ({ id, name: `${id}.txt`, format: "inemo-log", ...extra });

const simulated = {
  truth: {
    table_4_2: { distance_m: 90.1, estimated_distance_m: 91.5, distance_error_rate: 0.0155, max_position_error_m: 2.09, max_position_error_rate: 0.0232 },
    detectors: { rate: { disturbed: 21, detected: 10, clean: 96, false_alarms: 0 }, m2: { disturbed: 21, detected: 10, clean: 96, false_alarms: 3 } },
  },
} as unknown as Analysis;

const withWaypoints = {
  table_4_2: { waypoints: 8, steps: 60, distance_m: 48.4, estimated_distance_m: 40.9, distance_error_rate: -0.156, max_position_error_m: 4.25, max_position_error_rate: 0.088, mean: 2.12 },
} as unknown as Analysis;

describe("scoredRecordings", () => {
  it("keeps simulated walks that name a walker and recordings with two or more waypoints", () => {
    const all = [rec("walk", { truth: true, walker: "man-waist" }), rec("turn", { truth: true, walker: null }), rec("comp", { waypoints: 8 }), rec("one", { waypoints: 1 }), rec("plain", {})];
    expect(scoredRecordings(all).map((r) => r.id)).toEqual(["walk", "comp"]);
  });
});

describe("resultRow", () => {
  it("takes a simulated walk's truth score, with both detectors", () => {
    const row = resultRow(simulated)!;
    expect(row.walked_m).toBe(90.1);
    expect(row.max_position_error_rate).toBe(0.0232);
    expect(row.mean_error_m).toBeNull();
    expect(detectorText(row.rate)).toBe("48 % / 0 %");
    expect(detectorText(row.m2)).toBe("48 % / 3 %");
  });
  it("takes the waypoints' row, which has a mean and no detectors", () => {
    const row = resultRow(withWaypoints)!;
    expect(row.mean_error_m).toBe(2.12);
    expect(row.rate).toBeNull();
    expect(detectorText(row.rate)).toBe("");
  });
  it("is null without a Table 4.2", () => {
    expect(resultRow({} as Analysis)).toBeNull();
    expect(resultRow({ truth: {} } as unknown as Analysis)).toBeNull();
  });
  it("says – where a detector has nothing to find", () => {
    expect(detectorText({ disturbed: 0, detected: 0, clean: 50, false_alarms: 1 })).toBe("– / 2 %");
  });
});

describe("meanRow and resultsCsv", () => {
  it("averages the absolute errors", () => {
    const rows = [resultRow(simulated)!, resultRow(withWaypoints)!];
    const mean = meanRow(rows)!;
    expect(mean.distance_error_rate).toBeCloseTo((0.0155 + 0.156) / 2, 9);
    expect(mean.max_position_error_rate).toBeCloseTo((0.0232 + 0.088) / 2, 9);
    expect(meanRow([])).toBeNull();
  });
  it("writes one line a walk, quoting what needs it", () => {
    const csv = resultsCsv([
      { walk: "exp1, building B", settings: "profile: man-waist", row: resultRow(simulated)! },
      { walk: "comp", settings: "(default preset)", row: resultRow(withWaypoints)! },
    ]);
    const lines = csv.trimEnd().split("\n");
    expect(lines[0]).toBe(CSV_HEADER.join(","));
    expect(lines[1]).toBe('"exp1, building B",profile: man-waist,90.1,91.5,1.55,2.09,2.32,,47.619,0,47.619,3.125');
    expect(lines[2]).toBe("comp,(default preset),48.4,40.9,-15.6,4.25,8.8,2.12,,,,");
  });
});
