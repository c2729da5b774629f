import { describe, expect, it } from "vitest";
import type { MapDoc } from "../api/types";
import { bearingDeg, blankDoc, fromPixel, nearestDrawn, safeName, scaleFromTwoPoints, toPixel, uniqueName, withoutDrawn } from "./geo";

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

describe("erasing what is drawn", () => {
  const doc: Pick<MapDoc, "checkpoints" | "disturbance_zones" | "walls"> = {
    checkpoints: [{ name: "door", x: 10, y: 10 }],
    walls: [{ points: [[0, 0], [20, 0], [20, 20]] }],
    disturbance_zones: [
      { shape: "circle", id: "pillar", center: [5, 5], radius_m: 1, strength_uT: 20 },
      { shape: "polygon", id: "lift", points: [[30, 0], [40, 0], [40, 10], [30, 10]], strength_uT: 20 },
    ],
  };
  it("finds the nearest item within the tolerance, zones by their edge and inside", () => {
    expect(nearestDrawn(doc, [10.3, 10], 0.5)).toMatchObject({ kind: "checkpoints", index: 0 });
    expect(nearestDrawn(doc, [20.2, 10], 0.5)).toMatchObject({ kind: "walls", index: 0 });
    expect(nearestDrawn(doc, [6.2, 5], 0.5)).toMatchObject({ kind: "disturbance_zones", index: 0 });
    expect(nearestDrawn(doc, [35, 5], 0.5)).toMatchObject({ kind: "disturbance_zones", index: 1, label: "zone lift" });
    expect(nearestDrawn(doc, [10, 15], 0.5)).toBeNull();
  });
  it("erases a checkpoint or a wall inside a zone, not the zone around it", () => {
    const inZone: typeof doc = { ...doc, checkpoints: [{ name: "lift-door", x: 35, y: 5 }], walls: [{ points: [[32, 2], [32, 8]] }] };
    expect(nearestDrawn(inZone, [35.2, 5], 0.5)).toMatchObject({ kind: "checkpoints", index: 0 });
    expect(nearestDrawn(inZone, [32.1, 6], 0.5)).toMatchObject({ kind: "walls", index: 0 });
    expect(nearestDrawn({ ...doc, checkpoints: [{ name: "p", x: 5.2, y: 5 }] }, [5.3, 5], 0.5)).toMatchObject({ kind: "checkpoints" });
    // nothing else near: the zone itself, inside it or at its edge
    expect(nearestDrawn(inZone, [38, 5], 0.5)).toMatchObject({ kind: "disturbance_zones", index: 1 });
    expect(nearestDrawn(inZone, [40.1, 5], 0.5)).toMatchObject({ kind: "disturbance_zones", index: 1 });
  });
  it("takes one item out of its list", () => {
    expect(withoutDrawn(doc, { kind: "disturbance_zones", index: 0, label: "" })).toEqual({ disturbance_zones: [doc.disturbance_zones![1]] });
    expect(withoutDrawn(doc, { kind: "walls", index: 0, label: "" })).toEqual({ walls: [] });
  });
});
