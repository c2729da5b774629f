// A drawing re-applied on a map someone else saved meanwhile: what was drawn, erased and
// moved or renamed since the map was opened, laid over their version. Additions and moves
// go on at the same pixels of the plan (their version may have another scale or origin);
// an erase or a move of what is no longer there as it was is skipped, and a name theirs
// already has is given another one.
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
  | { readonly op: "add" | "erase"; readonly kind: "walls"; readonly item: Wall }
  /** A checkpoint moved or renamed: ``before`` is what it was. */
  | { readonly op: "change"; readonly kind: "checkpoints"; readonly item: Checkpoint; readonly before: Checkpoint };

/** What was erased from ``base`` and drawn on it to make ``mine``: a checkpoint erased and
 * one drawn with its name (moved) or at its place (renamed) are one checkpoint changed. */
export function drawingChanges(base: Drawing, mine: Drawing): DrawingChange[] {
  const out: DrawingChange[] = [];
  for (const kind of ["checkpoints", "disturbance_zones", "walls"] as const) {
    const before: readonly unknown[] = base[kind] ?? [];
    const after: readonly unknown[] = mine[kind] ?? [];
    const erased = notIn(before, after);
    const added = notIn(after, before);
    const changed = kind === "checkpoints" ? pairedCheckpoints(erased as Checkpoint[], added as Checkpoint[]) : [];
    for (const item of erased) out.push({ op: "erase", kind, item } as DrawingChange);
    out.push(...changed);
    for (const item of added) out.push({ op: "add", kind, item } as DrawingChange);
  }
  return out;
}

/** The checkpoints of ``erased`` that ``added`` holds again, as changes (taken out of both
 * lists): by place first (a rename keeps the place), then by name (a move keeps the name).
 * By name first, erasing B and renaming A to B paired B with A's place: A's own rename was
 * lost and, when their version had moved B, A was erased. */
function pairedCheckpoints(erased: Checkpoint[], added: Checkpoint[]): DrawingChange[] {
  const out: DrawingChange[] = [];
  const samePlace = (a: Checkpoint, b: Checkpoint): boolean => a.x === b.x && a.y === b.y;
  const sameName = (a: Checkpoint, b: Checkpoint): boolean => a.name === b.name;
  for (const matches of [samePlace, sameName]) {
    for (const before of [...erased]) {
      const at = added.findIndex((c) => matches(c, before));
      if (at < 0) continue;
      out.push({ op: "change", kind: "checkpoints", item: added[at]!, before });
      added.splice(at, 1);
      erased.splice(erased.indexOf(before), 1);
    }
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
    const next = applied(doc, reframed(change, from, latest), notes);
    if (next) docs.push((doc = next));
  }
  return { docs, notes };
}

function applied(doc: MapDoc, change: DrawingChange, notes: string[]): MapDoc | null {
  if (change.op === "change") return changed(doc, change, notes);
  return change.op === "erase" ? erased(doc, change, notes) : added(doc, change, notes);
}

/** ``doc`` with the checkpoint ``change.before`` made ``change.item`` in its place in the
 * list, or null (noted) when their version no longer has it as it was. */
function changed(doc: MapDoc, change: DrawingChange & { op: "change" }, notes: string[]): MapDoc | null {
  const list = doc.checkpoints ?? [];
  const at = list.findIndex((c) => near(c, change.before));
  if (at < 0) {
    notes.push(`Your change to checkpoint ${change.before.name} is skipped: their version moved, renamed or erased it.`);
    return null;
  }
  const taken = list.filter((_, i) => i !== at).map((c) => c.name);
  let item = change.item;
  if (taken.includes(item.name)) {
    item = { ...item, name: uniqueName(item.name, taken) };
    notes.push(`Your checkpoint ${change.item.name} is now ${item.name}: their version has a checkpoint ${change.item.name}.`);
  }
  return { ...doc, checkpoints: list.map((c, i) => (i === at ? item : c)) };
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
  if (change.op === "change") return `checkpoint ${change.before.name}`;
  if (change.kind === "checkpoints") return `checkpoint ${change.item.name}`;
  if (change.kind === "disturbance_zones") return `zone ${change.item.id}`;
  return `the ${change.item.kind ?? "inner"} wall`;
}

/** The change in the frame ``to``, on the same pixels as in ``from``. */
function reframed(change: DrawingChange, from: Frame, to: Frame): DrawingChange {
  if (from.metres_per_pixel === to.metres_per_pixel && from.origin_px[0] === to.origin_px[0] && from.origin_px[1] === to.origin_px[1]) return change;
  const move = (p: Point): Point => {
    const [px, py] = toPixel(from, p[0], p[1]);
    return fromPixel(to, px, py);
  };
  const checkpoint = (c: Checkpoint): Checkpoint => {
    const [x, y] = move([c.x, c.y]);
    return { ...c, x, y };
  };
  if (change.op === "change") return { ...change, item: checkpoint(change.item), before: checkpoint(change.before) };
  if (change.kind === "checkpoints") return { ...change, item: checkpoint(change.item) };
  if (change.kind === "walls") return { ...change, item: { ...change.item, points: change.item.points.map(move) } };
  return { ...change, item: reframedZone(change.item, from, to, move) };
}

function reframedZone(zone: Zone, from: Frame, to: Frame, move: (p: Point) => Point): Zone {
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
