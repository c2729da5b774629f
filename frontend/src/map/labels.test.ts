import { describe, expect, it } from "vitest";
import { placeLabels } from "./labels";

describe("placeLabels", () => {
  it("puts a lone label above right of its point", () => {
    expect(placeLabels([{ x: 10, y: 50, w: 30, h: 10 }], 2)).toEqual([{ x: 12, y: 38 }]);
  });

  it("moves a label that would cover an earlier one to a free corner", () => {
    const [first, second] = placeLabels([{ x: 10, y: 50, w: 60, h: 10 }, { x: 30, y: 50, w: 60, h: 10 }], 2);
    expect(first).toEqual({ x: 12, y: 38 });
    expect(second).toEqual({ x: 32, y: 52 });  // below right: above right is taken
  });

  it("leaves a label out where every corner is taken", () => {
    const at = { x: 100, y: 100, w: 40, h: 10 };
    const placed = placeLabels([at, at, at, at, at], 2);
    expect(placed.slice(0, 4).every((p) => p !== null)).toBe(true);
    expect(placed[4]).toBeNull();
  });
});
