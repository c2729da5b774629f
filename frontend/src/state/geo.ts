// Georeferencing a floor plan (backend/pdr/maps.py frames): the image's pixel frame has
// y down; the map frame is metres, x right, y up, with pixel ``origin_px`` at (0, 0):
// px = ox + x / mpp, py = oy − y / mpp. Two clicked pixels and their distance give the
// scale; one click gives the origin; north is typed or given by two clicks.
import type { MapDoc, Point } from "../api/types";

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
