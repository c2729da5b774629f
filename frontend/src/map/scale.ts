// One scale for the map: data units (metres, x right, y up) → CSS pixels (y down) →
// device pixels (CSS × devicePixelRatio). Pure functions over a plain viewport, so pan,
// zoom and pinch are tested without a browser.

export interface Viewport {
  /** Canvas size in CSS pixels. */
  readonly width: number;
  readonly height: number;
  /** Device pixels per CSS pixel. */
  readonly dpr: number;
  /** Map point (m) at the canvas centre. */
  readonly cx: number;
  readonly cy: number;
  /** CSS pixels per metre. */
  readonly ppm: number;
}

export interface Bounds {
  readonly xmin: number;
  readonly ymin: number;
  readonly xmax: number;
  readonly ymax: number;
}

export const MIN_PPM = 0.05;
export const MAX_PPM = 2000;

export function viewport(width: number, height: number, dpr = 1): Viewport {
  return { width, height, dpr, cx: 0, cy: 0, ppm: 10 };
}

/** CSS pixel of map point (x, y). */
export function toCss(vp: Viewport, x: number, y: number): [number, number] {
  return [vp.width / 2 + (x - vp.cx) * vp.ppm, vp.height / 2 - (y - vp.cy) * vp.ppm];
}

/** Device pixel of map point (x, y). */
export function toDevice(vp: Viewport, x: number, y: number): [number, number] {
  const [px, py] = toCss(vp, x, y);
  return [px * vp.dpr, py * vp.dpr];
}

/** Map point of CSS pixel (px, py). */
export function fromCss(vp: Viewport, px: number, py: number): [number, number] {
  return [vp.cx + (px - vp.width / 2) / vp.ppm, vp.cy - (py - vp.height / 2) / vp.ppm];
}

/** The affine map → device transform as [a, d, e, f]: dx = a·x + e, dy = d·y + f. */
export function deviceTransform(vp: Viewport): [number, number, number, number] {
  const a = vp.ppm * vp.dpr;
  return [a, -a, (vp.width / 2 - vp.cx * vp.ppm) * vp.dpr, (vp.height / 2 + vp.cy * vp.ppm) * vp.dpr];
}

export function clampPpm(ppm: number): number {
  return Math.min(MAX_PPM, Math.max(MIN_PPM, ppm));
}

/** Zoom by ``factor`` keeping the map point under CSS pixel (px, py) where it is. */
export function zoomAt(vp: Viewport, px: number, py: number, factor: number): Viewport {
  const [x, y] = fromCss(vp, px, py);
  const ppm = clampPpm(vp.ppm * factor);
  const dx = px - vp.width / 2;
  const dy = py - vp.height / 2;
  return { ...vp, ppm, cx: x - dx / ppm, cy: y + dy / ppm };
}

/** Move the content by (dx, dy) CSS pixels (a drag). */
export function panBy(vp: Viewport, dx: number, dy: number): Viewport {
  return { ...vp, cx: vp.cx - dx / vp.ppm, cy: vp.cy + dy / vp.ppm };
}

/**
 * A two-finger gesture: the midpoint moved from ``m0`` to ``m1`` and the finger distance
 * went from ``d0`` to ``d1`` (CSS px). The map point under m0 ends under m1.
 */
export function pinch(vp: Viewport, m0: [number, number], m1: [number, number], d0: number, d1: number): Viewport {
  const factor = d0 > 0 && d1 > 0 ? d1 / d0 : 1;
  const zoomed = zoomAt(vp, m0[0], m0[1], factor);
  return panBy(zoomed, m1[0] - m0[0], m1[1] - m0[1]);
}

/** A view showing ``bounds`` whole, with ``pad`` CSS pixels of margin (at most a quarter
 * of the view's side, so a small view still shows them). */
export function fitBounds(vp: Viewport, b: Bounds, pad = 24): Viewport {
  const w = Math.max(b.xmax - b.xmin, 1e-6);
  const h = Math.max(b.ymax - b.ymin, 1e-6);
  const padX = Math.min(pad, vp.width / 4);
  const padY = Math.min(pad, vp.height / 4);
  const ppm = clampPpm(Math.min((vp.width - 2 * padX) / w, (vp.height - 2 * padY) / h));
  return { ...vp, ppm: Number.isFinite(ppm) && ppm > 0 ? ppm : vp.ppm, cx: (b.xmin + b.xmax) / 2, cy: (b.ymin + b.ymax) / 2 };
}

/** The map rectangle visible in the viewport. */
export function visibleBounds(vp: Viewport): Bounds {
  const [xmin, ymax] = fromCss(vp, 0, 0);
  const [xmax, ymin] = fromCss(vp, vp.width, vp.height);
  return { xmin, ymin, xmax, ymax };
}

/** ``b`` grown by ``margin`` (map units) on every side. */
export function grown(b: Bounds, margin: number): Bounds {
  return { xmin: b.xmin - margin, ymin: b.ymin - margin, xmax: b.xmax + margin, ymax: b.ymax + margin };
}

/** Smallest bounds holding all points (null when there are none). */
export function boundsOf(xs: ArrayLike<number>, ys: ArrayLike<number>, into: Bounds | null = null): Bounds | null {
  let { xmin, ymin, xmax, ymax } = into ?? { xmin: Infinity, ymin: Infinity, xmax: -Infinity, ymax: -Infinity };
  for (let i = 0; i < xs.length; i++) {
    const x = xs[i]!;
    const y = ys[i]!;
    if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
    if (x < xmin) xmin = x;
    if (x > xmax) xmax = x;
    if (y < ymin) ymin = y;
    if (y > ymax) ymax = y;
  }
  return xmin <= xmax ? { xmin, ymin, xmax, ymax } : into;
}

/** A 1-D linear scale from ``[d0, d1]`` to ``[r0, r1]``, with its inverse. */
export function linear(d0: number, d1: number, r0: number, r1: number): { (v: number): number; invert(p: number): number } {
  const k = d1 === d0 ? 0 : (r1 - r0) / (d1 - d0);
  const f = (v: number): number => r0 + (v - d0) * k;
  f.invert = (p: number): number => (k === 0 ? d0 : d0 + (p - r0) / k);
  return f;
}

/** A "nice" scale-bar length (1, 2 or 5 × 10^n metres) close to ``target`` metres. */
export function niceLength(target: number): number {
  if (!(target > 0)) return 1;
  const p = Math.pow(10, Math.floor(Math.log10(target)));
  const m = target / p;
  return (m >= 5 ? 5 : m >= 2 ? 2 : 1) * p;
}
