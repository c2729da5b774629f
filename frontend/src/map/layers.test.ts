import { describe, expect, it } from "vitest";
import { type HandsetMark, HandsetLayer } from "./layers";

/** A 2-D context that draws nothing and keeps the texts written. */
function recordingContext(texts: string[], boxes: { x: number; y: number; w: number }[] = []): CanvasRenderingContext2D {
  const target: Record<string, unknown> = {
    measureText: (t: string) => ({ width: 7 * t.length }),
    fillText: (t: string, x: number, y: number) => {
      texts.push(t);
      boxes.push({ x, y, w: 7 * t.length });
    },
  };
  return new Proxy(target, {
    get: (obj, key: string) => (key in obj ? obj[key] : () => undefined),
    set: (obj, key: string, value) => {
      obj[key] = value;
      return true;
    },
  }) as unknown as CanvasRenderingContext2D;
}

const mark = (name: string, x: number, extra: Partial<HandsetMark> = {}): HandsetMark => ({
  name, x, y: 0, heading: 0, status: "online", alarm: false, followed: false,
  trail: { xs: new Float64Array(), ys: new Float64Array() }, ...extra,
});

describe("HandsetLayer's names", () => {
  const vp = { width: 800, height: 600, dpr: 1, cx: 0, cy: 0, ppm: 10 };

  it("draws names that do not cover one another, the one in alarm first, a crowd's left out", () => {
    const texts: string[] = [];
    const boxes: { x: number; y: number; w: number }[] = [];
    const layer = new HandsetLayer();
    // six handsets on one spot (they had six names written over each other) and one apart
    layer.handsets = [...["a1", "a2", "a3", "a4", "a5"].map((n) => mark(n, 0)), mark("nurse", 0, { alarm: true }), mark("guard", 20)];
    layer.draw(recordingContext(texts, boxes), vp);
    expect(texts[0]).toBe("nurse");
    expect(texts).toContain("guard");
    expect(texts.length).toBeLessThan(7);
    const overlap = (a: (typeof boxes)[number], b: (typeof boxes)[number]): boolean => a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + 12 && b.y < a.y + 12;
    for (const [i, a] of boxes.entries()) for (const b of boxes.slice(i + 1)) expect(overlap(a, b)).toBe(false);
  });

  it("shortens a long name", () => {
    const texts: string[] = [];
    const layer = new HandsetLayer();
    layer.handsets = [mark("night-shift-security-guard-west-wing", 0)];
    layer.draw(recordingContext(texts), vp);
    expect(texts).toEqual(["night-shift-securit…"]);
  });
});
