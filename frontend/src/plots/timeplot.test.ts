import { describe, expect, it } from "vitest";
import { joinSeries, timeGaps } from "./timeplot";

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
