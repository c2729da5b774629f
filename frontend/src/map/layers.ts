// What the map draws, one layer each: the floor plan (image, walls, zones, checkpoints),
// tracks coloured by disturbance level with step markers, the time cursor, live handsets
// with their trails, and the scale bar with the north arrow. Layers only read their
// data; views change it and invalidate the CanvasView.
import type { MapDoc, Point } from "../api/types";
import { projectPolyline, type Affine } from "./decimate";
import { placeLabels } from "./labels";
import { type Viewport, deviceTransform, niceLength, toDevice } from "./scale";
import type { Layer } from "./view";

export const LEVEL_COLOURS = ["#1f6fb2", "#e69a00", "#d1293d"] as const;
export const LEVELS = ["low", "medium", "high"] as const;
export const levelIndex = (level: string): number => Math.max(0, LEVELS.indexOf(level as (typeof LEVELS)[number]));

export interface Track {
  xs: Float64Array;
  ys: Float64Array;
  /** Disturbance level index per point (0 low, 1 medium, 2 high); colours the segment into it. */
  levels?: Uint8Array;
  /** One colour for the whole track instead of the level colours. */
  colour?: string;
  width?: number;
  alpha?: number;
  dash?: number[];
  /** Draw a dot at each step when zoomed in enough. */
  markers?: boolean;
  /** Only the first ``upto`` points (the played part); the rest faint. */
  upto?: number;
}

function trackFromSteps(steps: readonly { x: number; y: number; disturbance_level?: string }[], start: Point | null): Track {
  const n = steps.length + (start ? 1 : 0);
  const xs = new Float64Array(n);
  const ys = new Float64Array(n);
  const levels = new Uint8Array(n);
  let k = 0;
  if (start) {
    xs[0] = start[0];
    ys[0] = start[1];
    k = 1;
  }
  for (const s of steps) {
    xs[k] = s.x;
    ys[k] = s.y;
    levels[k] = levelIndex(s.disturbance_level ?? "low");
    k++;
  }
  if (start && n > 1) levels[0] = levels[1]!;
  return { xs, ys, levels };
}

export { trackFromSteps };

const scratch = { xy: new Float32Array(0), index: new Uint32Array(0) };

function ensureScratch(n: number): void {
  if (scratch.index.length < n) {
    scratch.xy = new Float32Array(2 * n);
    scratch.index = new Uint32Array(n);
  }
}

/** Above this many points in view, tracks are drawn as 1-device-pixel lines with bevel
 * joins: Skia's hairline path is about five times faster than a wide stroke, and dense
 * tracks read better thin. */
export const DENSE_POINTS = 40_000;
/** Decimation tolerance of dense tracks (device px). */
export const DENSE_TOLERANCE = 1.5;

interface Stroke {
  alpha: number;
  width: number;
  dash: string;
  join: CanvasLineJoin;
}

/**
 * Strokes batched by style: every run of one colour, of every track of the same style, is
 * added to one path per colour, so a frame makes a handful of stroke calls, not thousands.
 */
class Batch {
  private paths = new Map<string, Path2D>();
  private style: Stroke | null = null;
  private key = "";

  constructor(private readonly ctx: CanvasRenderingContext2D) {}

  path(style: Stroke, colour: string): Path2D {
    const key = `${style.alpha}|${style.width}|${style.dash}|${style.join}`;
    if (key !== this.key) {
      this.flush();
      this.key = key;
      this.style = style;
    }
    let p = this.paths.get(colour);
    if (!p) {
      p = new Path2D();
      this.paths.set(colour, p);
    }
    return p;
  }

  flush(): void {
    const { ctx, style } = this;
    if (style && this.paths.size) {
      ctx.save();
      ctx.globalAlpha = style.alpha;
      ctx.lineWidth = style.width;
      ctx.lineJoin = style.join;
      ctx.lineCap = style.join === "round" ? "round" : "butt";
      ctx.setLineDash(style.dash ? style.dash.split(",").map(Number) : []);
      for (const [colour, path] of this.paths) {
        ctx.strokeStyle = colour;
        ctx.stroke(path);
      }
      ctx.restore();
    }
    this.paths.clear();
  }
}

/** Add a projected polyline to the batch, one sub-path per run of equal colour. */
function addTrack(batch: Batch, style: Stroke, t: Track, affine: Affine, w: number, h: number, from: number, to: number, dpr: number, tolerance: number): number {
  const n = to - from;
  if (n < 2) return 0;
  ensureScratch(n);
  const whole = from === 0 && to === t.xs.length;
  const xs = whole ? t.xs : t.xs.subarray(from, to);
  const ys = whole ? t.ys : t.ys.subarray(from, to);
  const groups = t.levels && !t.colour ? (whole ? t.levels : t.levels.subarray(from, to)) : undefined;
  const { xy, index, count } = projectPolyline(xs, ys, affine, w, h, tolerance * dpr, scratch, groups);
  if (!groups) {
    const path = batch.path(style, t.colour ?? LEVEL_COLOURS[0]);
    path.moveTo(xy[0]!, xy[1]!);
    for (let k = 1; k < count; k++) path.lineTo(xy[2 * k]!, xy[2 * k + 1]!);
    return count;
  }
  let k = 1;
  while (k < count) {
    const level = groups[index[k]!]!;
    const path = batch.path(style, LEVEL_COLOURS[level] ?? LEVEL_COLOURS[0]);
    path.moveTo(xy[2 * k - 2]!, xy[2 * k - 1]!);
    while (k < count && groups[index[k]!] === level) {
      path.lineTo(xy[2 * k]!, xy[2 * k + 1]!);
      k++;
    }
  }
  return count;
}

export class TrackLayer implements Layer {
  tracks: Track[] = [];
  /** Points drawn at the last redraw (after decimation). */
  drawnPoints = 0;

  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    const affine = deviceTransform(vp);
    const w = vp.width * vp.dpr;
    const h = vp.height * vp.dpr;
    let total = 0;
    for (const t of this.tracks) total += t.xs.length;
    const dense = total > DENSE_POINTS;
    const batch = new Batch(ctx);
    this.drawnPoints = 0;
    for (const t of this.tracks) {
      const n = Math.min(t.xs.length, t.ys.length);
      const upto = Math.min(n, t.upto ?? n);
      const width = dense ? 1 : (t.width ?? 2.5) * vp.dpr;
      const style = (alpha: number): Stroke => ({ alpha, width, dash: (t.dash ?? []).map((d) => d * vp.dpr).join(","), join: dense ? "bevel" : "round" });
      const tolerance = dense ? DENSE_TOLERANCE : 0.5;
      if (upto < n) this.drawnPoints += addTrack(batch, style(0.3 * (t.alpha ?? 1)), t, affine, w, h, Math.max(0, upto - 1), n, vp.dpr, tolerance);
      this.drawnPoints += addTrack(batch, style(t.alpha ?? 1), t, affine, w, h, 0, upto, vp.dpr, tolerance);
      if (t.markers && vp.ppm >= 12 && !dense) {
        batch.flush();
        this.markers(ctx, t, vp, affine, upto);
      }
    }
    batch.flush();
  }

  private markers(ctx: CanvasRenderingContext2D, t: Track, vp: Viewport, [a, d, e, f]: Affine, upto: number): void {
    const r = Math.min(4, vp.ppm / 10) * vp.dpr;
    ctx.fillStyle = "#ffffff";
    ctx.lineWidth = 1.25 * vp.dpr;
    for (let i = 1; i < upto; i++) {
      const x = a * t.xs[i]! + e;
      const y = d * t.ys[i]! + f;
      if (x < -r || y < -r || x > vp.width * vp.dpr + r || y > vp.height * vp.dpr + r) continue;
      ctx.strokeStyle = t.colour ?? LEVEL_COLOURS[t.levels?.[i] ?? 0] ?? LEVEL_COLOURS[0];
      ctx.beginPath();
      ctx.arc(x, y, r, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
    }
  }
}

/** A marker with a heading wedge (heading clockwise from +y, degrees). */
export function drawMarker(ctx: CanvasRenderingContext2D, vp: Viewport, x: number, y: number, heading: number | null, colour: string, radius = 7, ring = false): void {
  const [px, py] = toDevice(vp, x, y);
  const r = radius * vp.dpr;
  if (heading != null && Number.isFinite(heading)) {
    const a = (heading * Math.PI) / 180;
    ctx.fillStyle = colour;
    ctx.globalAlpha = 0.35;
    ctx.beginPath();
    ctx.moveTo(px, py);
    ctx.arc(px, py, r * 2.6, a - Math.PI / 2 - 0.45, a - Math.PI / 2 + 0.45);
    ctx.closePath();
    ctx.fill();
    ctx.globalAlpha = 1;
  }
  ctx.beginPath();
  ctx.arc(px, py, r, 0, 2 * Math.PI);
  ctx.fillStyle = colour;
  ctx.fill();
  ctx.lineWidth = 2 * vp.dpr;
  ctx.strokeStyle = "#ffffff";
  ctx.stroke();
  if (ring) {
    ctx.beginPath();
    ctx.arc(px, py, r + 4 * vp.dpr, 0, 2 * Math.PI);
    ctx.strokeStyle = colour;
    ctx.stroke();
  }
}

export class CursorLayer implements Layer {
  position: Point | null = null;
  heading: number | null = null;
  hover: Point | null = null;

  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    if (this.hover) drawMarker(ctx, vp, this.hover[0], this.hover[1], null, "#6b7280", 5);
    if (this.position) drawMarker(ctx, vp, this.position[0], this.position[1], this.heading, "#111827", 7);
  }
}

export class FloorPlanLayer implements Layer {
  doc: MapDoc | null = null;
  image: HTMLImageElement | null = null;
  showRoutes = false;
  /** Draw in image pixels (y = −py) instead of metres, for a plan not yet georeferenced. */
  pixelFrame = false;
  /** Draw the map's walls over its image too (the editor: which walls map matching knows). */
  wallsOverImage = false;

  private pt(p: Point): Point {
    if (!this.pixelFrame || !this.doc) return p;
    const d = this.doc;
    return [d.origin_px[0] + p[0] / d.metres_per_pixel, -(d.origin_px[1] - p[1] / d.metres_per_pixel)];
  }

  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    const d = this.doc;
    if (!d) return;
    const [a, dd, e, f] = deviceTransform(vp);
    const imageReady = Boolean(this.image?.complete && this.image.naturalWidth > 0);
    if (this.image && imageReady) {
      const [w, h] = d.image_size_px;
      const k = this.pixelFrame ? 1 : d.metres_per_pixel;
      const x0 = this.pixelFrame ? 0 : -d.origin_px[0] * k;
      const y1 = this.pixelFrame ? 0 : d.origin_px[1] * k;
      ctx.imageSmoothingEnabled = true;
      ctx.drawImage(this.image, a * x0 + e, dd * y1 + f, a * w * k, a * h * k);
    }
    const line = (points: Point[], close = false): void => {
      ctx.beginPath();
      points.forEach((p, i) => {
        const [x, y] = this.pt(p);
        if (i === 0) ctx.moveTo(a * x + e, dd * y + f);
        else ctx.lineTo(a * x + e, dd * y + f);
      });
      if (close) ctx.closePath();
    };
    const mpp = this.pixelFrame ? 1 / d.metres_per_pixel : 1;
    for (const z of d.disturbance_zones ?? []) {
      ctx.fillStyle = "rgba(209, 41, 61, 0.12)";
      ctx.strokeStyle = "rgba(209, 41, 61, 0.7)";
      ctx.lineWidth = 1.5 * vp.dpr;
      ctx.setLineDash([4 * vp.dpr, 3 * vp.dpr]);
      if (z.shape === "circle") {
        const [cx, cy] = this.pt(z.center);
        ctx.beginPath();
        ctx.arc(a * cx + e, dd * cy + f, a * z.radius_m * mpp, 0, 2 * Math.PI);
      } else line(z.points, true);
      ctx.fill();
      ctx.stroke();
      ctx.setLineDash([]);
    }
    if (!imageReady || this.wallsOverImage) {
      for (const w of d.walls ?? []) {
        ctx.strokeStyle = imageReady ? "rgba(124, 58, 237, 0.85)" : w.kind === "glass" ? "#7fb3d5" : "#374151";
        ctx.lineWidth = (w.kind === "outer" ? 2.5 : 1.5) * vp.dpr * (imageReady ? 1.6 : 1);
        line(w.points);
        ctx.stroke();
      }
    }
    if (this.showRoutes) {
      for (const r of d.routes ?? []) {
        ctx.strokeStyle = "rgba(16, 122, 87, 0.6)";
        ctx.lineWidth = 1.5 * vp.dpr;
        ctx.setLineDash([6 * vp.dpr, 4 * vp.dpr]);
        line(r.waypoints);
        ctx.stroke();
        ctx.setLineDash([]);
      }
    }
    ctx.font = `${11 * vp.dpr}px system-ui, sans-serif`;
    const marks = (d.checkpoints ?? []).map((c) => {
      const [x, y] = this.pt([c.x, c.y]);
      return { name: c.name, x: a * x + e, y: dd * y + f };
    });
    for (const { x: px, y: py } of marks) {
      ctx.fillStyle = "#107a57";
      ctx.beginPath();
      ctx.moveTo(px, py - 6 * vp.dpr);
      ctx.lineTo(px + 5 * vp.dpr, py);
      ctx.lineTo(px, py + 6 * vp.dpr);
      ctx.lineTo(px - 5 * vp.dpr, py);
      ctx.closePath();
      ctx.fill();
    }
    drawNames(ctx, vp, marks, { size: 11, gap: 6, clearance: 12, colour: "#064e3b" });
  }
}

/** Scale bar (bottom left) and north arrow (top right). */
export class ScaleBarLayer implements Layer {
  north_deg = 0;
  /** Units per metre of the frame (1 in metres; 1/mpp in image pixels). */
  unitsPerMetre = 1;

  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    const dpr = vp.dpr;
    const metres = niceLength(100 / (vp.ppm * this.unitsPerMetre));
    const len = metres * vp.ppm * this.unitsPerMetre * dpr;
    const x = 12 * dpr;
    const y = (vp.height - 14) * dpr;
    ctx.fillStyle = "rgba(255,255,255,0.85)";
    ctx.fillRect(x - 6 * dpr, y - 18 * dpr, len + 12 * dpr, 26 * dpr);
    ctx.strokeStyle = "#111827";
    ctx.lineWidth = 2 * dpr;
    ctx.beginPath();
    ctx.moveTo(x, y - 5 * dpr);
    ctx.lineTo(x, y);
    ctx.lineTo(x + len, y);
    ctx.lineTo(x + len, y - 5 * dpr);
    ctx.stroke();
    ctx.fillStyle = "#111827";
    ctx.font = `${11 * dpr}px system-ui, sans-serif`;
    ctx.fillText(`${metres} m`, x + 2 * dpr, y - 7 * dpr);
    const cx = (vp.width - 26) * dpr;
    const cy = 30 * dpr;
    const r = 14 * dpr;
    const ang = (this.north_deg * Math.PI) / 180;
    ctx.save();
    ctx.translate(cx, cy);
    ctx.fillStyle = "rgba(255,255,255,0.85)";
    ctx.beginPath();
    ctx.arc(0, 0, r + 4 * dpr, 0, 2 * Math.PI);
    ctx.fill();
    ctx.rotate(ang);
    ctx.fillStyle = "#d1293d";
    ctx.beginPath();
    ctx.moveTo(0, -r);
    ctx.lineTo(5 * dpr, 4 * dpr);
    ctx.lineTo(-5 * dpr, 4 * dpr);
    ctx.closePath();
    ctx.fill();
    ctx.fillStyle = "#111827";
    ctx.font = `bold ${10 * dpr}px system-ui, sans-serif`;
    ctx.textAlign = "center";
    ctx.fillText("N", 0, 14 * dpr);
    ctx.restore();
  }
}

export interface HandsetMark {
  name: string;
  x: number;
  y: number;
  heading: number | null;
  status: string;
  alarm: boolean;
  followed: boolean;
  trail: { xs: Float64Array; ys: Float64Array };
}

export const STATUS_COLOURS: Record<string, string> = { online: "#107a57", stale: "#e69a00", offline: "#6b7280", connecting: "#1f6fb2", closed: "#9ca3af" };

/** The longest handset name drawn on the map in full (the card shows the whole). */
const NAME_CHARS = 20;

export class HandsetLayer implements Layer {
  handsets: HandsetMark[] = [];

  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    const affine = deviceTransform(vp);
    for (const h of this.handsets) {
      const colour = h.alarm ? "#d1293d" : (STATUS_COLOURS[h.status] ?? "#1f6fb2");
      const batch = new Batch(ctx);
      addTrack(batch, { alpha: 0.8, width: 2 * vp.dpr, dash: "", join: "round" }, { xs: h.trail.xs, ys: h.trail.ys, colour }, affine, vp.width * vp.dpr, vp.height * vp.dpr, 0, h.trail.xs.length, vp.dpr, 0.5);
      batch.flush();
      drawMarker(ctx, vp, h.x, h.y, h.heading, colour, h.followed ? 9 : 7, h.alarm || h.followed);
    }
    this.drawNames(ctx, vp);
  }

  /** Each handset's name beside it (the cards name them all), those in alarm and the
   * followed one placed first; a long name shortened. */
  private drawNames(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    ctx.font = `${12 * vp.dpr}px system-ui, sans-serif`;
    const first = (h: HandsetMark): number => (h.alarm ? 0 : h.followed ? 1 : 2);
    const marks = [...this.handsets].sort((a, b) => first(a) - first(b)).map((h) => {
      const [x, y] = toDevice(vp, h.x, h.y);
      return { name: h.name.length > NAME_CHARS ? `${h.name.slice(0, NAME_CHARS - 1)}…` : h.name, x, y };
    });
    drawNames(ctx, vp, marks, { size: 12, gap: 9, clearance: 9, colour: "#111827" });
  }
}

/** Names beside their marks (device pixels, in the context's font of ``size`` CSS px), none
 * over another name or mark, inside the view; a crowded one is left out until zoomed in, the
 * first ones placed first. */
function drawNames(ctx: CanvasRenderingContext2D, vp: Viewport, marks: readonly { name: string; x: number; y: number }[], o: { size: number; gap: number; clearance: number; colour: string }): void {
  const area = { w: vp.width * vp.dpr, h: vp.height * vp.dpr };
  const boxes = marks.map((m) => ({ x: m.x, y: m.y, w: ctx.measureText(m.name).width, h: o.size * vp.dpr }));
  const spots = placeLabels(boxes, o.gap * vp.dpr, { area, clearance: o.clearance * vp.dpr });
  ctx.fillStyle = o.colour;
  ctx.textBaseline = "top";
  marks.forEach((m, i) => {
    const spot = spots[i];
    if (spot) ctx.fillText(m.name, spot.x, spot.y);
  });
  ctx.textBaseline = "alphabetic";
}

/** A "+" of half-size ``half`` at device pixel (x, y), in the current stroke style. */
export function drawCross(ctx: CanvasRenderingContext2D, x: number, y: number, half: number): void {
  ctx.beginPath();
  ctx.moveTo(x - half, y);
  ctx.lineTo(x + half, y);
  ctx.moveTo(x, y - half);
  ctx.lineTo(x, y + half);
  ctx.stroke();
}

/** Points clicked while georeferencing or drawing (image-pixel frame). */
export class PickLayer implements Layer {
  points: { p: Point; label: string; colour: string }[] = [];
  lines: { a: Point; b: Point; colour: string }[] = [];

  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    for (const l of this.lines) {
      const [ax, ay] = toDevice(vp, l.a[0], l.a[1]);
      const [bx, by] = toDevice(vp, l.b[0], l.b[1]);
      ctx.strokeStyle = l.colour;
      ctx.lineWidth = 2 * vp.dpr;
      ctx.setLineDash([5 * vp.dpr, 3 * vp.dpr]);
      ctx.beginPath();
      ctx.moveTo(ax, ay);
      ctx.lineTo(bx, by);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    ctx.font = `bold ${12 * vp.dpr}px system-ui, sans-serif`;
    for (const { p, label, colour } of this.points) {
      const [x, y] = toDevice(vp, p[0], p[1]);
      ctx.strokeStyle = colour;
      ctx.lineWidth = 2 * vp.dpr;
      drawCross(ctx, x, y, 8 * vp.dpr);
      ctx.fillStyle = colour;
      ctx.fillText(label, x + 6 * vp.dpr, y - 6 * vp.dpr);
    }
  }
}
