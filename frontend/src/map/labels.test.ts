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

  it("puts the label of a point near the right edge on its left, inside the area", () => {
    const area = { w: 200, h: 100 };
    expect(placeLabels([{ x: 190, y: 50, w: 60, h: 10 }], 2, { area })).toEqual([{ x: 128, y: 38 }]);
  });

  it("puts the label of a point near the top below it", () => {
    expect(placeLabels([{ x: 10, y: 5, w: 60, h: 10 }], 2, { area: { w: 200, h: 100 } })).toEqual([{ x: 12, y: 7 }]);
  });

  it("pushes a label inside when no corner fits whole, and gives a point outside none", () => {
    const area = { w: 50, h: 100 };
    expect(placeLabels([{ x: 25, y: 50, w: 40, h: 10 }], 2, { area })).toEqual([{ x: 10, y: 38 }]);
    expect(placeLabels([{ x: 210, y: 50, w: 10, h: 10 }, { x: 25, y: -3, w: 10, h: 10 }], 2, { area })).toEqual([null, null]);
  });

  it("keeps a label clear of the other points", () => {
    // below right, the long label would run just under the next point (as calibration-spot
    // under A-lobby), above right is that point's own label: it goes above left
    const items = [{ x: 60, y: 50, w: 30, h: 10 }, { x: 10, y: 50, w: 90, h: 10 }];
    expect(placeLabels(items, 6)[1]).toEqual({ x: 16, y: 56 });
    expect(placeLabels(items, 6, { clearance: 12 })).toEqual([{ x: 66, y: 34 }, { x: -86, y: 34 }]);
  });
});
