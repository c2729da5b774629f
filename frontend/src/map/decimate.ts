// Decimation: never send the canvas more points than it has pixels.
//
// Tracks are 2-D polylines: ``projectPolyline`` maps them to device pixels and drops a
// point that lies within ``tolerance`` device pixels of the last kept one (the drawn
// line moves by at most that much), keeps the first and last points, and drops runs of
// points outside the visible rectangle except the ones that enter or leave it. With
// ``groups`` (e.g. disturbance levels), the first point of each new group is always kept,
// so a one-step disturbance never vanishes at a small zoom.
// Time series keep the minimum and maximum of each pixel column (``minMaxDecimate``), so
// spikes survive.

export interface Projected {
  /** Interleaved device-pixel coordinates x0, y0, x1, y1, … (first ``count`` points). */
  readonly xy: Float32Array;
  /** Source index of each kept point. */
  readonly index: Uint32Array;
  readonly count: number;
}

/** Map → device transform [a, d, e, f] (see ``deviceTransform``). */
export type Affine = readonly [number, number, number, number];

export function projectPolyline(
  xs: ArrayLike<number>,
  ys: ArrayLike<number>,
  t: Affine,
  width: number,
  height: number,
  tolerance = 0.5,
  out?: { xy: Float32Array; index: Uint32Array },
  groups?: ArrayLike<number>,
): Projected {
  const n = Math.min(xs.length, ys.length);
  const xy = out && out.xy.length >= 2 * n ? out.xy : new Float32Array(2 * n);
  const index = out && out.index.length >= n ? out.index : new Uint32Array(n);
  const [a, d, e, f] = t;
  const tol2 = tolerance * tolerance;
  const margin = 2;
  let count = 0;
  let lx = NaN;
  let ly = NaN;
  let lastCode = 0;
  let pendingX = 0;
  let pendingY = 0;
  let pendingI = -1;
  let lastGroup = NaN;
  for (let i = 0; i < n; i++) {
    const x = a * xs[i]! + e;
    const y = d * ys[i]! + f;
    if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
    // Cohen-Sutherland outcode: a segment whose ends share an outside side is invisible
    const code = (x < -margin ? 1 : x > width + margin ? 2 : 0) | (y < -margin ? 4 : y > height + margin ? 8 : 0);
    if (count > 0 && (code & lastCode) !== 0 && i !== n - 1) {
      pendingX = x;
      pendingY = y;
      pendingI = i;
      lastCode = code;
      continue;
    }
    lastCode = code;
    if (pendingI >= 0) {
      xy[2 * count] = pendingX;
      xy[2 * count + 1] = pendingY;
      index[count++] = pendingI;
      lx = pendingX;
      ly = pendingY;
      pendingI = -1;
    }
    const dx = x - lx;
    const dy = y - ly;
    const group = groups ? groups[i]! : 0;
    if (count > 0 && i !== n - 1 && dx * dx + dy * dy < tol2 && group === lastGroup) continue;
    lastGroup = group;
    xy[2 * count] = x;
    xy[2 * count + 1] = y;
    index[count++] = i;
    lx = x;
    ly = y;
  }
  return { xy, index, count };
}

/**
 * Min/max decimation of a time series sorted by x into ``buckets`` columns over
 * [x0, x1]: per column the first, minimum, maximum and last points, in x order.
 * Returns the input unchanged when it already has no more points than 4 × buckets.
 */
export function minMaxDecimate(
  xs: ArrayLike<number>,
  ys: ArrayLike<number | null>,
  buckets: number,
): { xs: number[]; ys: (number | null)[] } {
  const n = Math.min(xs.length, ys.length);
  if (n <= 4 * buckets || buckets < 1) return { xs: Array.from(xs).slice(0, n), ys: Array.from(ys).slice(0, n) };
  const x0 = xs[0]!;
  const span = xs[n - 1]! - x0 || 1;
  const outX: number[] = [];
  const outY: (number | null)[] = [];
  let i = 0;
  while (i < n) {
    const b = Math.min(buckets - 1, Math.floor(((xs[i]! - x0) / span) * buckets));
    const start = i;
    let iMin = -1;
    let iMax = -1;
    while (i < n && Math.min(buckets - 1, Math.floor(((xs[i]! - x0) / span) * buckets)) === b) {
      const v = ys[i];
      if (v != null && Number.isFinite(v)) {
        if (iMin < 0 || v < ys[iMin]!) iMin = i;
        if (iMax < 0 || v > ys[iMax]!) iMax = i;
      }
      i++;
    }
    const keep = [...new Set([start, iMin, iMax, i - 1].filter((k) => k >= 0))].sort((p, q) => p - q);
    for (const k of keep) {
      outX.push(xs[k]!);
      outY.push(ys[k] ?? null);
    }
  }
  return { xs: outX, ys: outY };
}
