// Georeferencing a floor plan (backend/pdr/maps.py frames): the image's pixel frame has
// y down; the map frame is metres, x right, y up, with pixel ``origin_px`` at (0, 0):
// px = ox + x / mpp, py = oy − y / mpp. Two clicked pixels and their distance give the
// scale; one click gives the origin; north is typed or given by two clicks.
import type { MapDoc, Point } from "../api/types";
import type { NumberRange } from "../ui/number";

/** What the map format allows for the numbers the editor takes (backend/pdr/maps.py: a
 * zone's strength_uT and radius_m, the map's north_deg; server/routes/maps.py: the
 * georeference's distance_m). */
export const MAP_LIMITS = {
  strength: { min: 0, minExclusive: true, max: 500, maxExclusive: false, unit: "µT" },
  radius: { min: 0, minExclusive: true, max: 100, maxExclusive: false, unit: "m" },
  distance: { min: 0, minExclusive: true, max: 1e5, maxExclusive: false, unit: "m" },
  north: { min: -360, minExclusive: false, max: 360, maxExclusive: false, unit: "deg" },
} as const satisfies Record<string, NumberRange>;

export function toPixel(doc: Pick<MapDoc, "origin_px" | "metres_per_pixel">, x: number, y: number): Point {
  return [doc.origin_px[0] + x / doc.metres_per_pixel, doc.origin_px[1] - y / doc.metres_per_pixel];
}

export function fromPixel(doc: Pick<MapDoc, "origin_px" | "metres_per_pixel">, px: number, py: number): Point {
  return [(px - doc.origin_px[0]) * doc.metres_per_pixel, (doc.origin_px[1] - py) * doc.metres_per_pixel];
}

/** Metres per pixel from two pixels ``distance_m`` apart. */
export function scaleFromTwoPoints(a: Point, b: Point, distanceM: number): number {
  const px = Math.hypot(b[0] - a[0], b[1] - a[1]);
  if (!(px > 0)) throw new Error("the two points are the same pixel: click two different points");
  if (!(distanceM > 0) || !Number.isFinite(distanceM)) throw new Error("the distance must be a positive number of metres");
  return distanceM / px;
}

/** Direction from pixel ``a`` to ``b``, clockwise from the map's +y (image up), in (−180, 180]. */
export function bearingDeg(a: Point, b: Point): number {
  const dx = b[0] - a[0];
  const dy = -(b[1] - a[1]);
  const deg = (Math.atan2(dx, dy) * 180) / Math.PI;
  return deg <= -180 ? deg + 360 : deg;
}

/** A name the map format accepts (letters, digits, ``_.-``, starting with a letter or digit). */
export function safeName(text: string, fallback = "item"): string {
  // accents come off (É → E) rather than taking their letter with them
  const plain = text.normalize("NFKD").replace(/[\u0300-\u036f]/g, "");
  const cleaned = plain.trim().replace(/[^A-Za-z0-9_.-]+/g, "-").replace(/^[^A-Za-z0-9]+/, "").slice(0, 80);
  return cleaned || fallback;
}

/** The first of ``base``, ``base-2``, ``base-3`` … not in ``taken``. */
export function uniqueName(base: string, taken: readonly string[]): string {
  if (!taken.includes(base)) return base;
  for (let i = 2; ; i++) if (!taken.includes(`${base}-${i}`)) return `${base}-${i}`;
}

/** A fresh map document for an image of ``size`` px (1 px = 1 m until georeferenced). */
export function blankDoc(name: string, image: string, size: [number, number]): MapDoc {
  return { format: "pdr-map", version: 1, name, title: name, image, image_size_px: size, metres_per_pixel: 0.05, origin_px: [0, size[1]], north_deg: 0, declination_deg: 0, walls: [], disturbance_zones: [], checkpoints: [], routes: [] };
}

/** Something drawn on a map: a checkpoint, a zone or a wall, by its place in the list. */
export interface DrawnItem {
  readonly kind: "checkpoints" | "disturbance_zones" | "walls";
  readonly index: number;
  readonly label: string;
}

/** Distance (m) from ``p`` to the segment ``a``-``b``. */
function toSegment(p: Point, a: Point, b: Point): number {
  const [dx, dy] = [b[0] - a[0], b[1] - a[1]];
  const len2 = dx * dx + dy * dy;
  const t = len2 > 0 ? Math.max(0, Math.min(1, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2)) : 0;
  return Math.hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
}

function inside(p: Point, polygon: readonly Point[]): boolean {
  let odd = false;
  for (let i = 0, j = polygon.length - 1; i < polygon.length; j = i++) {
    const [xi, yi] = polygon[i]!;
    const [xj, yj] = polygon[j]!;
    if (yi > p[1] !== yj > p[1] && p[0] < ((xj - xi) * (p[1] - yi)) / (yj - yi) + xi) odd = !odd;
  }
  return odd;
}

function toPolyline(p: Point, points: readonly Point[], closed: boolean): number {
  let best = Infinity;
  const n = points.length;
  for (let i = 0; i + 1 < n + (closed ? 1 : 0); i++) best = Math.min(best, toSegment(p, points[i]!, points[(i + 1) % n]!));
  return n === 1 ? Math.hypot(p[0] - points[0]![0], p[1] - points[0]![1]) : best;
}

/** The drawn item nearest to map point ``p`` (m) within ``tolerance`` (m), or null: a
 * checkpoint by its distance, a zone by its edge, a wall by its line. A point inside a zone
 * is at most ``tolerance`` from it: the zone is found when nothing drawn in it is nearer
 * (a checkpoint or a wall inside a zone can be erased without erasing the zone first). Of
 * items equally near, a checkpoint before a wall before a zone (the smaller thing). */
export function nearestDrawn(doc: Pick<MapDoc, "checkpoints" | "disturbance_zones" | "walls">, p: Point, tolerance: number): DrawnItem | null {
  const found: { item: DrawnItem; d: number; rank: number }[] = [];
  (doc.checkpoints ?? []).forEach((c, index) => found.push({ item: { kind: "checkpoints", index, label: `checkpoint ${c.name}` }, d: Math.hypot(p[0] - c.x, p[1] - c.y), rank: 0 }));
  (doc.walls ?? []).forEach((w, index) => found.push({ item: { kind: "walls", index, label: `wall ${index + 1}` }, d: toPolyline(p, w.points, false), rank: 1 }));
  (doc.disturbance_zones ?? []).forEach((z, index) => {
    const r = z.shape === "circle" ? Math.hypot(p[0] - z.center[0], p[1] - z.center[1]) : 0;
    const edge = z.shape === "circle" ? Math.abs(r - z.radius_m) : toPolyline(p, z.points, true);
    const within = z.shape === "circle" ? r <= z.radius_m : inside(p, z.points);
    const d = within ? Math.min(edge, tolerance) : edge;
    found.push({ item: { kind: "disturbance_zones", index, label: `zone ${z.id}` }, d, rank: 2 });
  });
  const near = found.filter((f) => f.d <= tolerance).sort((a, b) => a.d - b.d || a.rank - b.rank);
  return near[0]?.item ?? null;
}

/** The map's list that held ``item``, without it (a change for the drawing). */
export function withoutDrawn(doc: Pick<MapDoc, "checkpoints" | "disturbance_zones" | "walls">, item: DrawnItem): Partial<MapDoc> {
  const list = (doc[item.kind] ?? []) as readonly unknown[];
  return { [item.kind]: list.filter((_, i) => i !== item.index) } as Partial<MapDoc>;
}
