import { describe, expect, it } from "vitest";
import schema from "../api/settings.schema.json";
import type { Analysis } from "../api/types";
import { changesOf, checkValue, fieldProblems, leaves, metricDeltas, overlay, overridden, rangeText, settingsFields, unitOf, valueAt, withoutValue, withValue } from "./settings";

const fields = settingsFields(schema);
const byPath = (p: string) => fields.find((f) => f.path === p)!;

describe("settingsFields", () => {
  it("lists every setting of every group with default and range", () => {
    const f = byPath("steps.min_amplitude");
    expect(f).toMatchObject({ kind: "number", unit: "m/s²", default: 1, min: 0, max: 50, minExclusive: false });
    expect(rangeText(f)).toBe("0 … 50");
    expect(fields.length).toBeGreaterThanOrEqual(30);
    expect(fields.some((x) => x.path === "preset")).toBe(false);
  });
  it("knows units, choices, flags and optional numbers", () => {
    expect(byPath("steps.min_interval_s").unit).toBe("s");
    expect(byPath("disturbance.rate_threshold_dps")).toMatchObject({ unit: "deg/s", minExclusive: true });
    expect(byPath("kalman.q_deg2_per_s").unit).toBe("deg²/s");
    expect(byPath("smoothing.signal")).toMatchObject({ kind: "choice", choices: ["body_z", "gravity", "norm"] });
    expect(byPath("tracking.align_compass_to_start").kind).toBe("flag");
    expect(byPath("disturbance.m2_reference_uT")).toMatchObject({ kind: "optional-number", unit: "µT", max: 200 });
    expect(byPath("compass.soft_iron").kind).toBe("fixed");
    expect(byPath("step_length.k").unit).toBe("m per (m/s²)^(1/4)");
  });
  it("unitOf falls back to the name's suffix", () => {
    expect(unitOf("window_s", "no unit here")).toBe("s");
    expect(unitOf("x", "Step 2 (a): variance (rad²).")).toBe("rad²");
  });
});

describe("checkValue", () => {
  const f = byPath("steps.min_interval_s");
  it("accepts values in range and refuses others with the bound", () => {
    expect(checkValue(f, "0.4")).toEqual({ ok: true, value: 0.4 });
    expect(checkValue(f, "0.01")).toEqual({ ok: false, error: "must be at least 0.05 s" });
    expect(checkValue(f, "3")).toEqual({ ok: false, error: "must be at most 2 s" });
    expect(checkValue(f, "abc")).toEqual({ ok: false, error: "enter a number" });
    expect(checkValue(f, "1e400")).toEqual({ ok: false, error: "is too large a number for any setting" });
  });
  it("integers refuse fractions, and every number refuses non-decimal text", () => {
    const particles = byPath("map_matching.particles");
    expect(particles).toMatchObject({ kind: "number", integer: true, min: 10, max: 20000 });
    expect(f.integer).toBe(false);
    expect(checkValue(particles, "300")).toEqual({ ok: true, value: 300 });
    expect(checkValue(particles, "300.5")).toEqual({ ok: false, error: "enter a whole number" });
    expect(checkValue(particles, "0x1F4")).toEqual({ ok: false, error: "enter a whole number" });
    expect(checkValue(f, "0x1")).toEqual({ ok: false, error: "enter a number" });
    expect(checkValue(f, "Infinity")).toEqual({ ok: false, error: "enter a number" });
    expect(checkValue(f, ".5")).toEqual({ ok: true, value: 0.5 });
    expect(checkValue(f, "5e-1")).toEqual({ ok: true, value: 0.5 });
  });
  it("exclusive bounds and empty optional numbers", () => {
    expect(checkValue(byPath("disturbance.rate_threshold_dps"), "0")).toMatchObject({ ok: false });
    expect(checkValue(byPath("disturbance.m2_reference_uT"), "")).toEqual({ ok: true, value: null });
  });
});

describe("fieldProblems", () => {
  it("points at the rows the server refused, with its message and range", () => {
    const marks = fieldProblems(
      {
        detail: "settings.map_matching.particles: Input should be a valid integer (allowed: ≥ 10 and ≤ 20000)",
        field: "settings.map_matching.particles",
        errors: [{ field: "settings.map_matching.particles", message: "Input should be a valid integer", range: "≥ 10 and ≤ 20000" }],
      },
      fields,
    );
    expect([...marks]).toEqual([["map_matching.particles", "Input should be a valid integer (allowed: ≥ 10 and ≤ 20000)"]]);
  });
  it("a check across fields marks the fields it names; other places are not rows", () => {
    const message = "min_interval_s (0.3 s) must be shorter than max_duration_s (0.25 s)";
    expect([...fieldProblems({ detail: `settings.steps: ${message}`, field: "settings.steps" }, fields).keys()].sort()).toEqual(["steps.max_duration_s", "steps.min_interval_s"]);
    expect(fieldProblems({ detail: "no map with id 'x'", field: "map" }, fields).size).toBe(0);
    expect(fieldProblems({ detail: "the server answered 500" }, fields).size).toBe(0);
  });
});

describe("trees", () => {
  it("sets and reads nested values and lists only what changed", () => {
    const base = { preset: "default", steps: { min_amplitude: 1, min_interval_s: 0.3 }, kalman: { r_deg2: 400 } };
    const edited = withValue(base, "steps.min_amplitude", 2.5);
    expect(valueAt(edited, "steps.min_amplitude")).toBe(2.5);
    expect(valueAt(base, "steps.min_amplitude")).toBe(1);
    expect(changesOf(base, edited)).toEqual({ steps: { min_amplitude: 2.5 } });
    expect(changesOf(base, base)).toEqual({});
  });
  it("keeps the operator's edits as a partial tree and lays it over any baseline", () => {
    let edits = withValue({}, "steps.min_amplitude", 3.25);
    edits = withValue(edits, "kalman.r_deg2", 100);
    expect(edits).toEqual({ steps: { min_amplitude: 3.25 }, kalman: { r_deg2: 100 } });
    edits = withoutValue(edits, "kalman.r_deg2");
    expect(edits).toEqual({ steps: { min_amplitude: 3.25 } });
    expect(withoutValue(edits, "tilt.x")).toBe(edits);
    const other = { preset: "thesis", steps: { min_amplitude: 1, min_interval_s: 0.4 }, tracking: { north_deg: 20 } };
    expect(overlay(other, edits)).toEqual({ preset: "thesis", steps: { min_amplitude: 3.25, min_interval_s: 0.4 }, tracking: { north_deg: 20 } });
    expect(other.steps.min_amplitude).toBe(1);
    expect(overlay(other, { mounting: { matrix: [[1, 0, 0]] } }).mounting).toEqual({ matrix: [[1, 0, 0]] });
    expect(leaves({ steps: { min_amplitude: 3.25 }, mounting: { matrix: [[1]] } })).toEqual([
      ["steps.min_amplitude", 3.25],
      ["mounting.matrix", [[1]]],
    ]);
  });
});

describe("overridden", () => {
  it("lists the edits the run's settings do not hold, with the value used instead", () => {
    const edits = { steps: { min_amplitude: 1.5 }, tracking: { north_deg: 45 }, mounting: { preset: "pocket" } };
    const ran = { steps: { min_amplitude: 1.5 }, tracking: { north_deg: 20.0, align_compass_to_start: true }, mounting: { preset: "matrix", matrix: [[1, 0, 0]] } };
    expect(overridden(edits, ran)).toEqual([
      { path: "tracking.north_deg", requested: 45, effective: 20 },
      { path: "mounting.preset", requested: "pocket", effective: "matrix" },
    ]);
    expect(overridden({ tracking: { north_deg: 20 } }, ran)).toEqual([]);
    expect(overridden({}, ran)).toEqual([]);
  });
});

describe("metricDeltas", () => {
  const analysis = (steps: number, distance: number, t42?: number): Analysis =>
    ({
      summary: { steps, distance_m: distance, mean_step_length_m: distance / steps, disturbed_steps: 0, rejected_candidates: { too_weak: 2 } },
      ...(t42 !== undefined ? { table_4_2: { distance_error_rate: t42, max_position_error_m: 3, mean: 1 } } : {}),
    }) as unknown as Analysis;
  it("gives before, after and the difference", () => {
    const d = metricDeltas(analysis(100, 60), analysis(90, 54));
    expect(d[0]).toEqual({ label: "steps", unit: "", before: 100, after: 90, delta: -10, verdict: null });
    expect(d[1]!.delta).toBeCloseTo(-6);
    expect(d.length).toBe(5);
  });
  it("adds the Table 4.2 errors when there is ground truth", () => {
    const d = metricDeltas(analysis(100, 60, 0.1), analysis(100, 66, 0.05));
    expect(d.find((x) => x.label === "distance error")!.delta).toBeCloseTo(-5);
    expect(d.find((x) => x.label === "distance error")!.verdict).toBe("better"); // an error fell
    const worse = metricDeltas(analysis(100, 60, 0.05), analysis(100, 66, 0.1));
    expect(worse.find((x) => x.label === "distance error")!.verdict).toBe("worse");
    expect(metricDeltas(analysis(100, 60, 0.1), analysis(100, 60, 0.1)).every((x) => x.verdict === null)).toBe(true);
  });
  it("takes a simulated walk's score against its truth (no mean error there)", () => {
    const simulated = (rate: number, max: number): Analysis =>
      ({ ...analysis(100, 60), truth: { table_4_2: { distance_error_rate: rate, max_position_error_m: max } } }) as unknown as Analysis;
    const d = metricDeltas(simulated(0.22, 5.6), simulated(0.1, 4.1));
    expect(d.find((x) => x.label === "distance error")).toMatchObject({ before: 22, after: 10 });
    expect(d.find((x) => x.label === "max position error")!.delta).toBeCloseTo(-1.5);
    expect(d.some((x) => x.label === "mean position error")).toBe(false);
  });
});
