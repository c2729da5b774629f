// A drawing re-applied on a map someone else saved meanwhile: what was drawn and erased
// since the map was opened, laid over their version. Additions go on at the same pixels
// of the plan (their version may have another scale or origin); an erase of what is no
// longer there is skipped, and a name theirs already has is given another one.
import type { MapDoc, Point, Zone } from "../api/types";
import { counted } from "../ui/text";
import { fromPixel, toPixel, uniqueName } from "./geo";

type Drawing = Pick<MapDoc, "checkpoints" | "disturbance_zones" | "walls">;
type Frame = Pick<MapDoc, "origin_px" | "metres_per_pixel">;
type Checkpoint = NonNullable<MapDoc["checkpoints"]>[number];
type Wall = NonNullable<MapDoc["walls"]>[number];

export type DrawingChange =
  | { readonly op: "add" | "erase"; readonly kind: "checkpoints"; readonly item: Checkpoint }
  | { readonly op: "add" | "erase"; readonly kind: "disturbance_zones"; readonly item: Zone }
  | { readonly op: "add" | "erase"; readonly kind: "walls"; readonly item: Wall };

/** What was erased from ``base`` and drawn on it to make ``mine``. */
export function drawingChanges(base: Drawing, mine: Drawing): DrawingChange[] {
  const out: DrawingChange[] = [];
  for (const kind of ["checkpoints", "disturbance_zones", "walls"] as const) {
    const before: readonly unknown[] = base[kind] ?? [];
    const after: readonly unknown[] = mine[kind] ?? [];
    for (const item of notIn(before, after)) out.push({ op: "erase", kind, item } as DrawingChange);
    for (const item of notIn(after, before)) out.push({ op: "add", kind, item } as DrawingChange);
  }
  return out;
}

/** The items of ``list`` that ``others`` does not hold (each of ``others`` matches once). */
function notIn<T>(list: readonly T[], others: readonly T[]): T[] {
  const left = others.map((o) => JSON.stringify(o));
  return list.filter((item) => {
    const i = left.indexOf(JSON.stringify(item));
    if (i >= 0) left.splice(i, 1);
    return i < 0;
  });
}

export interface Reapplied {
  /** The document after each change that applied, in order (the last is the result). */
  readonly docs: MapDoc[];
  /** What did not apply as it was, in the operator's words. */
  readonly notes: string[];
}

/** ``changes`` (made on a map in the frame ``from``) laid over ``latest``. */
export function reapplied(latest: MapDoc, from: Frame, changes: readonly DrawingChange[]): Reapplied {
  const docs: MapDoc[] = [];
  const notes: string[] = [];
  let doc = latest;
  for (const change of changes) {
    const moved = { ...change, item: reframed(change, from, latest) } as DrawingChange;
    const next = change.op === "erase" ? erased(doc, moved, notes) : added(doc, moved, notes);
    if (next) docs.push((doc = next));
  }
  return { docs, notes };
}

function erased(doc: MapDoc, change: DrawingChange, notes: string[]): MapDoc | null {
  const list: readonly unknown[] = doc[change.kind] ?? [];
  const at = list.findIndex((item) => near(item, change.item));
  if (at < 0) {
    notes.push(`Erasing ${labelOf(change)} is skipped: it is no longer on the map.`);
    return null;
  }
  return { ...doc, [change.kind]: list.filter((_, i) => i !== at) };
}

function added(doc: MapDoc, change: DrawingChange, notes: string[]): MapDoc {
  const list: readonly unknown[] = doc[change.kind] ?? [];
  let item: unknown = change.item;
  if (change.kind !== "walls") {
    const key = change.kind === "checkpoints" ? "name" : "id";
    const taken = (list as { name?: string; id?: string }[]).map((x) => x[key] ?? "");
    const name = change.kind === "checkpoints" ? change.item.name : change.item.id;
    if (taken.includes(name)) {
      const renamed = uniqueName(name, taken);
      notes.push(`Your ${labelOf(change)} is now ${renamed}: their version has a ${change.kind === "checkpoints" ? "checkpoint" : "zone"} ${name}.`);
      item = { ...change.item, [key]: renamed };
    }
  }
  return { ...doc, [change.kind]: [...list, item] };
}

function labelOf(change: DrawingChange): string {
  if (change.kind === "checkpoints") return `checkpoint ${change.item.name}`;
  if (change.kind === "disturbance_zones") return `zone ${change.item.id}`;
  return `the ${change.item.kind ?? "inner"} wall`;
}

/** The change's item in the frame ``to``, on the same pixels as in ``from``. */
function reframed(change: DrawingChange, from: Frame, to: Frame): unknown {
  if (from.metres_per_pixel === to.metres_per_pixel && from.origin_px[0] === to.origin_px[0] && from.origin_px[1] === to.origin_px[1]) return change.item;
  const move = (p: Point): Point => {
    const [px, py] = toPixel(from, p[0], p[1]);
    return fromPixel(to, px, py);
  };
  if (change.kind === "checkpoints") {
    const [x, y] = move([change.item.x, change.item.y]);
    return { ...change.item, x, y };
  }
  if (change.kind === "walls") return { ...change.item, points: change.item.points.map(move) };
  const zone = change.item;
  if (zone.shape === "polygon") return { ...zone, points: zone.points.map(move) };
  return { ...zone, center: move(zone.center), radius_m: (zone.radius_m * to.metres_per_pixel) / from.metres_per_pixel };
}

/** Whether two items are the same, their numbers equal to a micrometre's rounding. */
function near(a: unknown, b: unknown): boolean {
  if (typeof a === "number" && typeof b === "number") return Math.abs(a - b) <= 1e-6 * Math.max(1, Math.abs(a));
  if (Array.isArray(a) && Array.isArray(b)) return a.length === b.length && a.every((x, i) => near(x, b[i]));
  if (a && b && typeof a === "object" && typeof b === "object") {
    const keys = new Set([...Object.keys(a), ...Object.keys(b)]);
    return [...keys].every((k) => near((a as Record<string, unknown>)[k], (b as Record<string, unknown>)[k]));
  }
  return a === b;
}

/** What the editor says after re-applying: how many changes, and what did not go as made. */
export function reappliedText(result: Reapplied): string {
  const n = result.docs.length;
  if (!n && !result.notes.length) return "Someone else saved this map meanwhile: their version is shown.";
  const head = n
    ? `Someone else saved this map meanwhile: your ${counted(n, "unsaved change")} ${n === 1 ? "is" : "are"} re-applied on their version; check and save again.`
    : "Someone else saved this map meanwhile: their version is shown, and none of your unsaved changes is left to apply.";
  return [head, ...result.notes].join(" ");
}
