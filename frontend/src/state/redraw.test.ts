import { describe, expect, it } from "vitest";
import type { MapDoc } from "../api/types";
import { blankDoc, toPixel } from "./geo";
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
