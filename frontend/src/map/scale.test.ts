import { describe, expect, it } from "vitest";
import { boundsOf, deviceTransform, fitBounds, grown, fromCss, linear, niceLength, panBy, pinch, toCss, toDevice, viewport, visibleBounds, zoomAt } from "./scale";

const vp = { ...viewport(200, 100, 2), cx: 10, cy: 5, ppm: 4 };

describe("scale", () => {
  it("grown bounds keep a margin on every side", () => {
    expect(grown({ xmin: 0, ymin: -1, xmax: 10, ymax: 4 }, 2)).toEqual({ xmin: -2, ymin: -3, xmax: 12, ymax: 6 });
  });

  it("maps the centre to the middle and y up to screen up", () => {
    expect(toCss(vp, 10, 5)).toEqual([100, 50]);
    expect(toCss(vp, 11, 6)).toEqual([104, 46]);
    expect(toDevice(vp, 11, 6)).toEqual([208, 92]);
  });
  it("inverts", () => {
    const [x, y] = fromCss(vp, 37, 81);
    expect(toCss(vp, x, y)).toEqual([37, 81]);
  });
  it("gives the same device pixels through the affine transform", () => {
    const [a, d, e, f] = deviceTransform(vp);
    const [px, py] = toDevice(vp, 3, -2);
    expect(a * 3 + e).toBeCloseTo(px, 12);
    expect(d * -2 + f).toBeCloseTo(py, 12);
  });
  it("zooms about the cursor", () => {
    const before = fromCss(vp, 30, 20);
    const z = zoomAt(vp, 30, 20, 2.5);
    expect(z.ppm).toBe(10);
    const after = fromCss(z, 30, 20);
    expect(after[0]).toBeCloseTo(before[0], 12);
    expect(after[1]).toBeCloseTo(before[1], 12);
  });
  it("clamps the zoom", () => {
    expect(zoomAt(vp, 0, 0, 1e9).ppm).toBe(2000);
    expect(zoomAt(vp, 0, 0, 1e-9).ppm).toBe(0.05);
  });
  it("pans with the drag", () => {
    const p = panBy(vp, 8, -4);
    expect(toCss(p, 10, 5)).toEqual([108, 46]);
  });
  it("pinches: the point under the fingers follows their midpoint", () => {
    const start = fromCss(vp, 50, 50);
    const p = pinch(vp, [50, 50], [70, 40], 100, 200);
    expect(p.ppm).toBe(8);
    const [px, py] = toCss(p, start[0], start[1]);
    expect(px).toBeCloseTo(70, 9);
    expect(py).toBeCloseTo(40, 9);
  });
  it("fits bounds with margins", () => {
    const f = fitBounds(vp, { xmin: 0, ymin: 0, xmax: 100, ymax: 10 }, 0);
    expect(f.ppm).toBe(2);
    expect([f.cx, f.cy]).toEqual([50, 5]);
    const v = visibleBounds(f);
    expect(v.xmin).toBeCloseTo(0);
    expect(v.xmax).toBeCloseTo(100);
  });
  it("fits with a margin in pixels, at most a quarter of a small view", () => {
    expect(fitBounds(vp, { xmin: 0, ymin: 0, xmax: 100, ymax: 10 }, 20).ppm).toBe(1.6);  // (200 − 40) / 100
    expect(fitBounds(vp, { xmin: 0, ymin: 0, xmax: 100, ymax: 10 }, 500).ppm).toBe(1);  // (200 − 100) / 100
  });
  it("bounds skip non-finite points and an empty set is null", () => {
    expect(boundsOf([1, NaN, 3], [2, 5, -1])).toEqual({ xmin: 1, ymin: -1, xmax: 3, ymax: 2 });
    expect(boundsOf([], [])).toBeNull();
  });
  it("linear scales invert and nice lengths are 1-2-5", () => {
    const s = linear(0, 10, 100, 0);
    expect(s(2.5)).toBe(75);
    expect(s.invert(75)).toBe(2.5);
    expect([niceLength(0.7), niceLength(3), niceLength(7), niceLength(42)]).toEqual([0.5, 2, 5, 20]);
  });
});
