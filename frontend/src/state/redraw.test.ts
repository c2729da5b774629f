import { describe, expect, it } from "vitest";
import type { MapDoc } from "../api/types";
import { blankDoc, fromPixel, toPixel } from "./geo";
import { drawingChanges, reapplied, reappliedText } from "./redraw";

const opened: MapDoc = {
  ...blankDoc("plan", "plan.svg", [800, 400]),
  checkpoints: [{ name: "old", x: 1, y: 1 }],
  walls: [{ points: [[0, 0], [5, 0]], kind: "outer" }],
};

describe("drawingChanges", () => {
  it("finds what was erased and what was drawn", () => {
    const mine: MapDoc = { ...opened, checkpoints: [{ name: "door", x: 2, y: 3 }], walls: [...opened.walls!, { points: [[1, 1], [2, 2]], kind: "inner" }] };
    expect(drawingChanges(opened, mine)).toEqual([
      { op: "erase", kind: "checkpoints", item: { name: "old", x: 1, y: 1 } },
      { op: "add", kind: "checkpoints", item: { name: "door", x: 2, y: 3 } },
      { op: "add", kind: "walls", item: { points: [[1, 1], [2, 2]], kind: "inner" } },
    ]);
    expect(drawingChanges(opened, opened)).toEqual([]);
  });
});

describe("reapply", () => {
  it("lays additions over their version and skips an erase of what is gone", () => {
    const theirs: MapDoc = { ...opened, checkpoints: [{ name: "lift", x: 4, y: 4 }] };
    const mine: MapDoc = { ...opened, checkpoints: [{ name: "door", x: 2, y: 3 }], walls: [] };
    const result = reapplied(theirs, opened, drawingChanges(opened, mine));
    const last = result.docs.at(-1)!;
    expect(last.checkpoints).toEqual([{ name: "lift", x: 4, y: 4 }, { name: "door", x: 2, y: 3 }]);
    expect(last.walls).toEqual([]);
    expect(result.docs).toHaveLength(2); // the wall erased, the door added
    expect(result.notes).toEqual(["Erasing checkpoint old is skipped: it is no longer on the map."]);
    expect(reappliedText(result)).toBe("Someone else saved this map meanwhile: your 2 unsaved changes are re-applied on their version; check and save again. Erasing checkpoint old is skipped: it is no longer on the map.");
  });
  it("gives a name theirs has another one, and says so", () => {
    const theirs: MapDoc = { ...opened, checkpoints: [...opened.checkpoints!, { name: "door", x: 9, y: 9 }], disturbance_zones: [{ shape: "circle", id: "zone", center: [0, 0], radius_m: 1, strength_uT: 20 }] };
    const mine: MapDoc = { ...opened, checkpoints: [...opened.checkpoints!, { name: "door", x: 2, y: 3 }], disturbance_zones: [{ shape: "circle", id: "zone", center: [5, 5], radius_m: 2, strength_uT: 30 }] };
    const result = reapplied(theirs, opened, drawingChanges(opened, mine));
    const last = result.docs.at(-1)!;
    expect(last.checkpoints!.map((c) => c.name)).toEqual(["old", "door", "door-2"]);
    expect(last.disturbance_zones!.map((z) => z.id)).toEqual(["zone", "zone-2"]);
    expect(result.notes).toEqual(["Your checkpoint door is now door-2: their version has a checkpoint door.", "Your zone zone is now zone-2: their version has a zone zone."]);
  });
  it("keeps what is drawn on its pixels when theirs has another scale and origin", () => {
    const theirs: MapDoc = { ...opened, metres_per_pixel: 0.1, origin_px: [100, 100], checkpoints: [], walls: [] };
    const mine: MapDoc = { ...opened, checkpoints: [...opened.checkpoints!, { name: "door", x: 10, y: 10 }], disturbance_zones: [{ shape: "circle", id: "zone", center: [10, 10], radius_m: 2, strength_uT: 20 }] };
    const last = reapplied(theirs, opened, drawingChanges(opened, mine)).docs.at(-1)!;
    const door = last.checkpoints![0]!;
    const [px, py] = toPixel(theirs, door.x, door.y);
    const [ex, ey] = toPixel(opened, 10, 10);
    expect(px).toBeCloseTo(ex, 9);
    expect(py).toBeCloseTo(ey, 9);
    const zone = last.disturbance_zones![0]!;
    expect(zone.shape === "circle" && zone.radius_m).toBeCloseTo(4, 9);
  });
});

const xy = ([x, y]: [number, number]): { x: number; y: number } => ({ x, y });

describe("a checkpoint moved or renamed", () => {
  const base: MapDoc = { ...opened, checkpoints: [{ name: "old", x: 1, y: 1 }, { name: "lift", x: 4, y: 4 }] };
  it("is one change, not an erase and an addition", () => {
    const mine: MapDoc = { ...base, checkpoints: [{ name: "old", x: 2, y: 2 }, { name: "stairs", x: 4, y: 4 }] };
    expect(drawingChanges(base, mine)).toEqual([
      { op: "change", kind: "checkpoints", item: { name: "stairs", x: 4, y: 4 }, before: { name: "lift", x: 4, y: 4 } },
      { op: "change", kind: "checkpoints", item: { name: "old", x: 2, y: 2 }, before: { name: "old", x: 1, y: 1 } },
    ]);
  });
  it("pairs by place before name: erasing one and renaming another to its name", () => {
    // lift erased, old renamed lift; they moved lift meanwhile
    const mine: MapDoc = { ...base, checkpoints: [{ name: "lift", x: 1, y: 1 }] };
    expect(drawingChanges(base, mine)).toEqual([
      { op: "erase", kind: "checkpoints", item: { name: "lift", x: 4, y: 4 } },
      { op: "change", kind: "checkpoints", item: { name: "lift", x: 1, y: 1 }, before: { name: "old", x: 1, y: 1 } },
    ]);
    const theirs: MapDoc = { ...base, checkpoints: [{ name: "old", x: 1, y: 1 }, { name: "lift", x: 5, y: 5 }] };
    const result = reapplied(theirs, opened, drawingChanges(base, mine));
    // their moved lift stays, and old is renamed, not erased
    expect(result.docs.at(-1)!.checkpoints).toEqual([{ name: "lift-2", x: 1, y: 1 }, { name: "lift", x: 5, y: 5 }]);
    expect(result.notes[0]).toBe("Erasing checkpoint lift is skipped: it is no longer on the map.");
  });
  it("is changed in its place on their version, and skipped when they erased it", () => {
    const theirs: MapDoc = { ...base, checkpoints: [{ name: "lift", x: 4, y: 4 }, { name: "door", x: 9, y: 9 }] };
    const mine: MapDoc = { ...base, checkpoints: [{ name: "old", x: 2, y: 2 }, { name: "door", x: 4, y: 4 }] };
    const result = reapplied(theirs, opened, drawingChanges(base, mine));
    // old is gone from theirs: not brought back; lift renamed door, which theirs has
    expect(result.docs.at(-1)!.checkpoints).toEqual([{ name: "door-2", x: 4, y: 4 }, { name: "door", x: 9, y: 9 }]);
    expect(result.notes).toEqual([
      "Your checkpoint door is now door-2: their version has a checkpoint door.",
      "Your change to checkpoint old is skipped: their version moved, renamed or erased it.",
    ]);
  });
  it("moves to the same pixels when theirs has another scale and origin", () => {
    const frame = { metres_per_pixel: 0.1, origin_px: [100, 100] as [number, number] };
    const theirs: MapDoc = { ...base, ...frame, checkpoints: base.checkpoints!.map((c) => ({ ...c, ...xy(fromPixel(frame, ...toPixel(opened, c.x, c.y))) })) };
    const mine: MapDoc = { ...base, checkpoints: [{ name: "old", x: 10, y: 10 }, base.checkpoints![1]!] };
    const result = reapplied(theirs, opened, drawingChanges(base, mine));
    expect(result.notes).toEqual([]);
    const moved = result.docs.at(-1)!.checkpoints![0]!;
    expect(moved.name).toBe("old");
    const [px, py] = toPixel(theirs, moved.x, moved.y);
    const [ex, ey] = toPixel(opened, 10, 10);
    expect(px).toBeCloseTo(ex, 9);
    expect(py).toBeCloseTo(ey, 9);
  });
});
