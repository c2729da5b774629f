import { describe, expect, it } from "vitest";
import type { ServerMessage, StepMessage } from "../api/messages";
import { initialReplay, positionAt, reduceReplay, speedLabel, stepSpeed } from "./replay";

const rec = { id: "r1", name: "walk", format: "pdr-csv", t0: 10, duration_s: 20, sample_rate_hz: 50, sensors: ["acc"], samples: 1000 };
const session: ServerMessage = { type: "session", version: 1, recording: rec, run: 1, settings: {}, start: [0, 0], heading_deg: null };

function step(run: number, index: number, t: number, x = index, y = 0): StepMessage {
  return {
    type: "step", version: 1, run, handset: null, catch_up: false, index, t, t_start: t - 0.5, x, y, length_m: 0.6, heading_deg: 90,
    dr_x: null, dr_y: null, compass_deg: 90, gyro_deg: 90, a_max: 2, a_min: -2, closed_by: "crossing", rate_difference_dps: 1, m2_uT: 50, m2_deviation_uT: 0,
    disturbance_level: "low", rate_flag: false, disturbed: false, kalman_gain: 0.1, received_at: null,
  };
}

describe("reduceReplay", () => {
  it("a session resets and sets the span", () => {
    const s = reduceReplay(reduceReplay(initialReplay, [session, step(1, 0, 11)]), [session]);
    expect(s.steps).toEqual([]);
    expect(s.status).toMatchObject({ state: "paused", t0: 10, t_end: 30 });
  });
  it("appends the current run's steps in one batch and ignores other runs", () => {
    const s = reduceReplay(initialReplay, [session, step(1, 0, 11), step(2, 0, 11), step(1, 1, 12)]);
    expect(s.steps.map((x) => x.index)).toEqual([0, 1]);
  });
  it("a rewind drops the track, catch-up refills it", () => {
    let s = reduceReplay(initialReplay, [session, step(1, 0, 11), step(1, 1, 12)]);
    s = reduceReplay(s, [{ type: "rewind", version: 1, run: 1, t: 11.5 }, step(1, 0, 11)]);
    expect(s.steps.map((x) => x.index)).toEqual([0]);
  });
  it("a new run keeps the previous run's track for comparison", () => {
    let s = reduceReplay(initialReplay, [session, step(1, 0, 11)]);
    s = reduceReplay(s, [{ type: "run", version: 1, run: 2, previous: 1, settings: {}, t: 11 }, step(2, 0, 11, 5)]);
    expect(s.run).toBe(2);
    expect(s.previousSteps.map((x) => x.x)).toEqual([0]);
    expect(s.steps.map((x) => x.x)).toEqual([5]);
  });
  it("status moves the cursor; heading messages leave the state alone", () => {
    const s = reduceReplay(initialReplay, [
      session,
      { type: "heading", version: 1, run: 1, handset: null, catch_up: false, t: [10, 10.1], heading_deg: [1, 2], compass_deg: null, gyro_deg: [3, 4] },
      { type: "status", version: 1, state: "playing", t: 12.5, t0: 10, t_end: 30, speed: 2, run: 1, dropped: 0 },
    ]);
    expect(s.status).toEqual({ state: "playing", t: 12.5, t0: 10, t_end: 30, speed: 2 });
    expect(s.steps).toEqual([]);
    const again = reduceReplay(s, [{ type: "heading", version: 1, run: 1, handset: null, catch_up: false, t: [12.6], heading_deg: [3], compass_deg: null, gyro_deg: null }]);
    expect(again).toBe(s);
  });
  it("returns the same state for an empty batch", () => {
    expect(reduceReplay(initialReplay, [])).toBe(initialReplay);
  });
  it("keeps a bounded list of problems", () => {
    const p: ServerMessage = { type: "problem", version: 1, kind: "lost_frames", message: "x", t: null, handset: null, field: null };
    const s = reduceReplay(initialReplay, Array.from({ length: 80 }, () => p));
    expect(s.problems.length).toBe(50);
  });
});

describe("positionAt", () => {
  const steps = [
    { t: 1, t_start: 0.5, x: 1, y: 0 },
    { t: 2, t_start: 1, x: 2, y: 0 },
  ];
  it("test_empty", () => expect(positionAt([], 3)).toBeNull());
  it("interpolates within a step and holds at the ends", () => {
    expect(positionAt(steps, 1.5)).toEqual([1.5, 0]);
    expect(positionAt(steps, 0)).toEqual([0, 0]);
    expect(positionAt(steps, 0.75)).toEqual([0.5, 0]);
    expect(positionAt(steps, 9)).toEqual([2, 0]);
  });
});

describe("speeds", () => {
  it("steps through 0.25× … 100× and as fast as possible", () => {
    expect(stepSpeed(1, 1)).toBe(2);
    expect(stepSpeed(0.25, -1)).toBe(0.25);
    expect(stepSpeed(100, 1)).toBe(0);
    expect(stepSpeed(0, 1)).toBe(0);
    expect(stepSpeed(0, -1)).toBe(100);
    expect(stepSpeed(3, 1)).toBe(10);
    expect(speedLabel(0)).toBe("as fast as possible");
  });
});
