import { describe, expect, it } from "vitest";
import { minMaxDecimate, projectPolyline } from "./decimate";

const ID = [1, 1, 0, 0] as const;

describe("projectPolyline", () => {
  it("test_empty", () => {
    expect(projectPolyline([], [], ID, 100, 100).count).toBe(0);
  });
  it("keeps points further apart than the tolerance", () => {
    const p = projectPolyline([0, 10, 20], [0, 0, 0], ID, 100, 100, 0.5);
    expect(p.count).toBe(3);
    expect(Array.from(p.xy.slice(0, 6))).toEqual([0, 0, 10, 0, 20, 0]);
  });
  it("drops sub-pixel moves but keeps the last point", () => {
    const xs = Array.from({ length: 1001 }, (_, i) => i / 100); // 0 … 10 px in 0.01 px steps
    const p = projectPolyline(xs, xs.map(() => 5), ID, 100, 100, 0.5);
    expect(p.count).toBeLessThanOrEqual(22);
    expect(p.index[p.count - 1]).toBe(1000);
    // no kept neighbour closer than the tolerance, except the forced last one
    for (let k = 1; k < p.count - 1; k++) expect(p.xy[2 * k]! - p.xy[2 * k - 2]!).toBeGreaterThanOrEqual(0.5);
  });
  it("culls runs outside the view but keeps the points where the line leaves and re-enters", () => {
    const xs = [50, 150, 160, 170, 50];
    const p = projectPolyline(xs, [50, 50, 50, 50, 50], ID, 100, 100);
    expect(Array.from(p.index.slice(0, p.count))).toEqual([0, 1, 3, 4]);
  });
  it("keeps a segment that crosses the view from outside to outside", () => {
    const p = projectPolyline([-50, 150], [50, 50], ID, 100, 100);
    expect(p.count).toBe(2);
  });
  it("keeps the first point of each group even when it is close", () => {
    const p = projectPolyline([0, 0.1, 0.2, 10], [0, 0, 0, 0], ID, 100, 100, 1, undefined, [0, 0, 1, 1]);
    expect(Array.from(p.index.slice(0, p.count))).toEqual([0, 2, 3]);
  });
  it("applies the affine transform (y flipped)", () => {
    const p = projectPolyline([1], [1], [10, -10, 50, 50], 100, 100);
    expect(Array.from(p.xy.slice(0, 2))).toEqual([60, 40]);
  });
});

describe("minMaxDecimate", () => {
  it("leaves short series alone", () => {
    expect(minMaxDecimate([0, 1, 2], [5, 6, 7], 10)).toEqual({ xs: [0, 1, 2], ys: [5, 6, 7] });
  });
  it("keeps each column's extremes, so a spike survives", () => {
    const n = 10_000;
    const xs = Array.from({ length: n }, (_, i) => i);
    const ys = xs.map((i) => (i === 4321 ? 100 : Math.sin(i / 50)));
    const d = minMaxDecimate(xs, ys, 100);
    expect(d.xs.length).toBeLessThanOrEqual(400);
    expect(Math.max(...(d.ys as number[]))).toBe(100);
    expect(d.xs).toEqual([...d.xs].sort((a, b) => a - b));
  });
  it("keeps nulls as gaps", () => {
    const xs = Array.from({ length: 100 }, (_, i) => i);
    const d = minMaxDecimate(xs, xs.map(() => null), 5);
    expect(d.ys.every((v) => v === null)).toBe(true);
  });
});
