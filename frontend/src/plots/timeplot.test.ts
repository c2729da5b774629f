import { describe, expect, it } from "vitest";
import { joinSeries, rangeIncluding, stepTicks, timeGaps } from "./timeplot";

describe("joinSeries", () => {
  it("merges the parts' columns into one per series, on one sorted x", () => {
    const cols = joinSeries([
      { t: [0, 1, 2], values: [[5, 6, 7], []] },
      { t: [1.5], values: [[null], [9]] },
    ]);
    expect(cols).toEqual([
      [0, 1, 1.5, 2],
      [5, 6, null, 7],
      [null, null, 9, null],
    ]);
  });
});

describe("timeGaps", () => {
  it("finds the stretches between points further apart than the bridge, skipping nulls", () => {
    const xs = [0, 0.5, 1, 5, 5.5, 9, 9.5];
    const ys = [1, null, 2, 3, null, null, 4];
    expect(timeGaps(xs, ys, 0, xs.length - 1, 2)).toEqual([[1, 5], [5, 9.5]]);
    expect(timeGaps(xs, ys, 3, xs.length - 1, 2)).toEqual([[5, 9.5]]);
    expect(timeGaps(xs, ys, 0, 2, 2)).toEqual([]);
  });
});

describe("stepTicks", () => {
  const degrees = [15, 30, 45, 90, 180, 360];
  it("puts degree ticks at round multiples, as many as there is room for", () => {
    expect(stepTicks(80, 295, degrees, 4)).toEqual([90, 180, 270]);
    expect(stepTicks(80, 295, degrees, 5)).toEqual([90, 135, 180, 225, 270]);
    expect(stepTicks(-10, 40, degrees, 4)).toEqual([0, 15, 30]);
    expect(stepTicks(-180, 180, degrees, 4)).toEqual([-180, 0, 180]);
  });
});

describe("rangeIncluding", () => {
  it("takes the thresholds in when the data stay below them", () => {
    const [lo, hi] = rangeIncluding(0, 1, [5, 10]);
    expect(lo).toBeLessThanOrEqual(0);
    expect(hi).toBeGreaterThan(10);
  });
  it("is the data's when they reach past the thresholds, and has a range without data", () => {
    const [lo, hi] = rangeIncluding(-3, 40, [5, 10]);
    expect(lo).toBeLessThan(-3);
    expect(hi).toBeGreaterThanOrEqual(40);
    expect(hi).toBeLessThan(60);
    expect(rangeIncluding(null, null, [])).toEqual([0, 1]);
    const [a, b] = rangeIncluding(null, null, [5, 10]);
    expect(a).toBeLessThanOrEqual(5);
    expect(b).toBeGreaterThan(10);
  });
});
