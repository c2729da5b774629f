import { describe, expect, it } from "vitest";
import type { MapDoc } from "../api/types";
import { bearingDeg, blankDoc, fromPixel, safeName, scaleFromTwoPoints, toPixel, uniqueName } from "./geo";

describe("georeferencing", () => {
  const doc: MapDoc = { ...blankDoc("plan", "plan.png", [1000, 500]), metres_per_pixel: 0.1, origin_px: [100, 400] };
  it("pixel ↔ map as maps.py defines it", () => {
    expect(toPixel(doc, 10, 5)).toEqual([200, 350]);
    expect(fromPixel(doc, 200, 350)).toEqual([10, 5]);
  });
  it("two points and their distance give the scale", () => {
    expect(scaleFromTwoPoints([0, 0], [300, 400], 25)).toBeCloseTo(0.05, 12);
    expect(() => scaleFromTwoPoints([1, 1], [1, 1], 5)).toThrow(/same pixel/);
    expect(() => scaleFromTwoPoints([0, 0], [1, 1], -1)).toThrow(/positive/);
  });
  it("bearings are clockwise from image up", () => {
    expect(bearingDeg([0, 0], [0, -10])).toBeCloseTo(0);
    expect(bearingDeg([0, 0], [10, 0])).toBeCloseTo(90);
    expect(bearingDeg([0, 0], [0, 10])).toBeCloseTo(180);
    expect(bearingDeg([0, 0], [-10, 0])).toBeCloseTo(-90);
  });
  it("names follow the map format's pattern", () => {
    expect(safeName("  Main door #1 ")).toBe("Main-door-1");
    expect(safeName("!!!")).toBe("item");
    expect(safeName("Étage 2 — ouest")).toBe("Etage-2-ouest");
    expect(uniqueName("cp", ["cp", "cp-2"])).toBe("cp-3");
  });
});
