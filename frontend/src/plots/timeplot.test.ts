import { describe, expect, it } from "vitest";
import { joinSeries } from "./timeplot";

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
