import { describe, expect, it } from "vitest";
import type { MapDoc } from "../api/types";
import { bearingDeg, blankDoc, fromPixel, georeference, safeName, scaleFromTwoPoints, toPixel, uniqueName } from "./geo";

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
  it("a new scale and origin keep drawn features on their pixels", () => {
    const drawn: MapDoc = { ...doc, checkpoints: [{ name: "door", x: 10, y: 5 }], disturbance_zones: [{ shape: "circle", id: "col", center: [0, 0], radius_m: 1, strength_uT: 20 }] };
    const next = georeference(drawn, { metres_per_pixel: 0.05, origin_px: [200, 350], north_deg: 30 });
    expect(next.north_deg).toBe(30);
    const c = next.checkpoints![0]!;
    expect(toPixel(next, c.x, c.y)).toEqual([200, 350]);
    const z = next.disturbance_zones![0]!;
    expect(z.shape === "circle" && toPixel(next, z.center[0], z.center[1])).toEqual([100, 400]);
    expect(z.shape === "circle" && z.radius_m).toBeCloseTo(0.5);
  });
  it("names follow the map format's pattern", () => {
    expect(safeName("  Main door #1 ")).toBe("Main-door-1");
    expect(safeName("!!!")).toBe("item");
    expect(uniqueName("cp", ["cp", "cp-2"])).toBe("cp-3");
  });
});
