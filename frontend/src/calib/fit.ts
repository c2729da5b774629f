// Compass calibration in the horizontal plane (thesis section 2.2.4): the raw field of a
// device turned through 360° traces an ellipse; hard iron shifts its centre, soft iron
// stretches it. Two fits, as backend/pdr/pipeline/compass.py names them:
//   caruso  — scale factors and offsets from the extremes (eqs. 2.11-2.14);
//   ellipse — least-squares conic A x² + B xy + C y² + D x + E y = 1, mapped to a circle by
//             W = r·√M, so that m_cal = W (m − b).

export interface Fit2D {
  readonly method: "caruso" | "ellipse";
  /** Hard iron b (µT). */
  readonly hard: [number, number];
  /** Soft iron W, row-major 2×2 (m_cal = W (m − b)). */
  readonly soft: [number, number, number, number];
  /** Radius of the calibrated circle (µT). */
  readonly radius: number;
}

export interface MagSamples {
  readonly x: number[];
  readonly y: number[];
  readonly z: number[];
}

const MAG_UNITS: [RegExp, number][] = [
  [/mgauss|mga\b|mg\)|milligauss/i, 0.1],
  [/\bgauss\b|\[g\]|\(g\)/i, 100],
  [/nt\b|\[nt\]/i, 0.001],
];

/** Factor to µT from a magnetometer column header (µT when it names no unit). */
export function magScale(header: string): number {
  for (const [re, k] of MAG_UNITS) if (re.test(header)) return k;
  return 1;
}

/**
 * The magnetometer columns of a text recording, in µT: the project's pdr-csv (``mag_x``…,
 * µT) or an iNEMO GUI log (``MagX[mGauss]``…). The header is the last line before the
 * first numeric row; columns are found by name.
 */
export function parseMagCsv(text: string): MagSamples {
  const lines = text.split(/\r?\n/);
  let i = 0;
  let header: string[] = [];
  for (; i < lines.length; i++) {
    const line = lines[i]!.trim();
    if (!line || line.startsWith("#")) continue;
    if (/^[-+\d.]/.test(line)) break;
    header = line.split(/[,;\t]/).map((c) => c.trim());
  }
  const find = (axis: string): number => header.findIndex((c) => new RegExp(`^mag(netometer)?[_ ]?${axis}\\b|^mag[_ ]?${axis}[\\[( _]`, "i").test(c));
  const cx = find("x");
  const cy = find("y");
  const cz = find("z");
  if (cx < 0 || cy < 0) throw new Error("this recording has no magnetometer columns (mag_x, mag_y …) in its header");
  const kx = magScale(header[cx]!);
  const ky = magScale(header[cy]!);
  const kz = cz >= 0 ? magScale(header[cz]!) : 1;
  const out: MagSamples = { x: [], y: [], z: [] };
  for (; i < lines.length; i++) {
    const cells = lines[i]!.split(/[,;\t]/);
    const x = Number(cells[cx]);
    const y = Number(cells[cy]);
    const z = cz >= 0 ? Number(cells[cz]) : 0;
    if (Number.isFinite(x) && Number.isFinite(y) && cells[cx]!.trim() !== "" && cells[cy]!.trim() !== "") {
      out.x.push(x * kx);
      out.y.push(y * ky);
      out.z.push(Number.isFinite(z) ? z * kz : 0);
    }
  }
  return out;
}

function requireTurn(x: number[], y: number[]): void {
  if (x.length < 10) throw new Error("a compass calibration needs at least 10 magnetometer samples");
  const span = (v: number[]): number => Math.max(...v) - Math.min(...v);
  if (span(x) < 1e-6 || span(y) < 1e-6) throw new Error("the magnetometer did not turn during the calibration recording");
}

/** Caruso's 2-D method (eqs. 2.11-2.14), as fit_caruso in the backend. */
export function fitCaruso(x: number[], y: number[]): Fit2D {
  requireTurn(x, y);
  const xMax = Math.max(...x);
  const xMin = Math.min(...x);
  const yMax = Math.max(...y);
  const yMin = Math.min(...y);
  const xSf = Math.max(1, (yMax - yMin) / (xMax - xMin)); // eq. 2.11
  const ySf = Math.max(1, (xMax - xMin) / (yMax - yMin)); // eq. 2.12
  const xOff = ((xMax - xMin) / 2 - xMax) * xSf; // eq. 2.13
  const yOff = ((yMax - yMin) / 2 - yMax) * ySf; // eq. 2.14
  const hard: [number, number] = [-xOff / xSf, -yOff / ySf];
  const radii = x.map((v, i) => Math.hypot(xSf * v + xOff, ySf * y[i]! + yOff)).sort((a, b) => a - b);
  return { method: "caruso", hard, soft: [xSf, 0, 0, ySf], radius: radii[radii.length >> 1]! };
}

/** Solve the n×n system A v = b (Gaussian elimination, partial pivoting). */
export function solve(a: number[][], b: number[]): number[] {
  const n = b.length;
  const m = a.map((row, i) => [...row, b[i]!]);
  for (let c = 0; c < n; c++) {
    let p = c;
    for (let r = c + 1; r < n; r++) if (Math.abs(m[r]![c]!) > Math.abs(m[p]![c]!)) p = r;
    [m[c], m[p]] = [m[p]!, m[c]!];
    const pivot = m[c]![c]!;
    if (Math.abs(pivot) < 1e-300) throw new Error("singular system");
    for (let r = 0; r < n; r++) {
      if (r === c) continue;
      const f = m[r]![c]! / pivot;
      for (let k = c; k <= n; k++) m[r]![k]! -= f * m[c]![k]!;
    }
  }
  return m.map((row, i) => row[n]! / row[i]!);
}

/** √S of a symmetric positive-definite 2×2 matrix [a b; b c]. */
export function sqrt2x2(a: number, b: number, c: number): [number, number, number, number] {
  const det = a * c - b * b;
  if (!(det > 0) || !(a + c > 0)) throw new Error("not positive definite");
  const s = Math.sqrt(det);
  const t = Math.sqrt(a + c + 2 * s);
  return [(a + s) / t, b / t, b / t, (c + s) / t];
}

/** Least-squares ellipse, centred and scaled first for conditioning (as fit_ellipsoid). */
export function fitEllipse(x: number[], y: number[]): Fit2D {
  requireTurn(x, y);
  const n = x.length;
  const mx = x.reduce((s, v) => s + v, 0) / n;
  const my = y.reduce((s, v) => s + v, 0) / n;
  let scale = 0;
  for (let i = 0; i < n; i++) scale = Math.max(scale, Math.abs(x[i]! - mx), Math.abs(y[i]! - my));
  scale ||= 1;
  const ata = Array.from({ length: 5 }, () => new Array<number>(5).fill(0));
  const atb = new Array<number>(5).fill(0);
  for (let i = 0; i < n; i++) {
    const u = (x[i]! - mx) / scale;
    const v = (y[i]! - my) / scale;
    const row = [u * u, 2 * u * v, v * v, 2 * u, 2 * v];
    for (let r = 0; r < 5; r++) {
      atb[r]! += row[r]!;
      for (let c = 0; c < 5; c++) ata[r]![c]! += row[r]! * row[c]!;
    }
  }
  const [A, B, C, D, E] = solve(ata, atb) as [number, number, number, number, number];
  if (!(A * C - B * B > 0)) throw new Error("the samples do not lie on an ellipse; turn the device through a full circle, held level");
  // centre: M c = −(D, E) with M = [A B; B C]
  const det = A * C - B * B;
  const cu = -(C * D - B * E) / det;
  const cv = -(A * E - B * D) / det;
  const k = 1 + A * cu * cu + 2 * B * cu * cv + C * cv * cv;
  const [a, b, c] = [A / k / scale ** 2, B / k / scale ** 2, C / k / scale ** 2];
  const radius = Math.pow(a * c - b * b, -0.25);
  const w = sqrt2x2(a, b, c).map((v) => v * radius) as [number, number, number, number];
  return { method: "ellipse", hard: [mx + scale * cu, my + scale * cv], soft: w, radius };
}

/** Apply a fit: W (m − b) for each sample. */
export function applyFit(fit: Fit2D, x: number[], y: number[]): { x: number[]; y: number[] } {
  const [w00, w01, w10, w11] = fit.soft;
  const ox: number[] = [];
  const oy: number[] = [];
  for (let i = 0; i < x.length; i++) {
    const u = x[i]! - fit.hard[0];
    const v = y[i]! - fit.hard[1];
    ox.push(w00 * u + w01 * v);
    oy.push(w10 * u + w11 * v);
  }
  return { x: ox, y: oy };
}

/** The settings ``compass`` part for a 2-D fit (z untouched). */
export function asSettings(fit: Fit2D): { hard_iron_uT: number[]; soft_iron: number[][] } {
  const [a, b, c, d] = fit.soft;
  return { hard_iron_uT: [fit.hard[0], fit.hard[1], 0], soft_iron: [[a, b, 0], [c, d, 0], [0, 0, 1]] };
}

export interface Fit3D {
  readonly method: "ellipsoid";
  readonly hard: [number, number, number];
  /** Row-major 3×3 W, m_cal = W (m − b). */
  readonly soft: number[][];
  readonly radius: number;
}

/** Eigen-decomposition of a symmetric 3×3 matrix (cyclic Jacobi): values and column vectors. */
export function eigSym3(m: number[][]): { values: number[]; vectors: number[][] } {
  const a = m.map((r) => [...r]);
  const v = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  for (let sweep = 0; sweep < 50; sweep++) {
    const off = a[0]![1]! ** 2 + a[0]![2]! ** 2 + a[1]![2]! ** 2;
    if (off < 1e-30) break;
    for (const [p, q] of [[0, 1], [0, 2], [1, 2]] as const) {
      if (Math.abs(a[p]![q]!) < 1e-300) continue;
      const theta = (a[q]![q]! - a[p]![p]!) / (2 * a[p]![q]!);
      const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
      const c = 1 / Math.sqrt(t * t + 1);
      const s = t * c;
      for (let k = 0; k < 3; k++) {
        const akp = a[k]![p]!;
        const akq = a[k]![q]!;
        a[k]![p] = c * akp - s * akq;
        a[k]![q] = s * akp + c * akq;
      }
      for (let k = 0; k < 3; k++) {
        const apk = a[p]![k]!;
        const aqk = a[q]![k]!;
        a[p]![k] = c * apk - s * aqk;
        a[q]![k] = s * apk + c * aqk;
      }
      for (let k = 0; k < 3; k++) {
        const vkp = v[k]![p]!;
        const vkq = v[k]![q]!;
        v[k]![p] = c * vkp - s * vkq;
        v[k]![q] = s * vkp + c * vkq;
      }
    }
  }
  return { values: [a[0]![0]!, a[1]![1]!, a[2]![2]!], vectors: v };
}

/**
 * Least-squares ellipsoid (m − b)ᵀ M (m − b) = 1 and W = B·√M mapping it onto a sphere of
 * radius B, as fit_ellipsoid in backend/pdr/pipeline/compass.py (centred and scaled first).
 */
export function fitEllipsoid(x: number[], y: number[], z: number[]): Fit3D {
  requireTurn(x, y);
  const n = x.length;
  const mean = [x, y, z].map((c) => c.reduce((s, v) => s + v, 0) / n) as [number, number, number];
  let scale = 0;
  for (let i = 0; i < n; i++) scale = Math.max(scale, Math.abs(x[i]! - mean[0]), Math.abs(y[i]! - mean[1]), Math.abs(z[i]! - mean[2]));
  scale ||= 1;
  const ata = Array.from({ length: 9 }, () => new Array<number>(9).fill(0));
  const atb = new Array<number>(9).fill(0);
  for (let i = 0; i < n; i++) {
    const u = (x[i]! - mean[0]) / scale;
    const v = (y[i]! - mean[1]) / scale;
    const w = (z[i]! - mean[2]) / scale;
    const row = [u * u, v * v, w * w, 2 * u * v, 2 * u * w, 2 * v * w, 2 * u, 2 * v, 2 * w];
    for (let r = 0; r < 9; r++) {
      atb[r]! += row[r]!;
      for (let c = 0; c < 9; c++) ata[r]![c]! += row[r]! * row[c]!;
    }
  }
  let coef: number[];
  try {
    coef = solve(ata, atb);
  } catch {
    throw new Error("the magnetometer samples do not determine an ellipsoid; turn the device through all orientations");
  }
  const quad = [[coef[0]!, coef[3]!, coef[4]!], [coef[3]!, coef[1]!, coef[5]!], [coef[4]!, coef[5]!, coef[2]!]];
  const { values } = eigSym3(quad);
  if (values.some((l) => l <= 0)) throw new Error("the magnetometer samples do not lie on an ellipsoid; turn the device through all orientations for a full calibration");
  const c = solve(quad, [coef[6]!, coef[7]!, coef[8]!]).map((v) => -v);
  let cqc = 0;
  for (let r = 0; r < 3; r++) for (let k = 0; k < 3; k++) cqc += c[r]! * quad[r]![k]! * c[k]!;
  const shape = quad.map((row) => row.map((v) => v / (1 + cqc) / scale ** 2));
  const eig = eigSym3(shape);
  const det = eig.values.reduce((p, v) => p * v, 1);
  const field = Math.pow(det, -1 / 6);
  const root = eig.values.map(Math.sqrt);
  const soft = [0, 1, 2].map((r) => [0, 1, 2].map((k) => field * [0, 1, 2].reduce((s, j) => s + eig.vectors[r]![j]! * root[j]! * eig.vectors[k]![j]!, 0)));
  return { method: "ellipsoid", hard: [mean[0] + scale * c[0]!, mean[1] + scale * c[1]!, mean[2] + scale * c[2]!], soft, radius: field };
}

/** Apply a 3-D fit: W (m − b). */
export function applyFit3(fit: Fit3D, m: MagSamples): MagSamples {
  const out: MagSamples = { x: [], y: [], z: [] };
  const W = fit.soft;
  for (let i = 0; i < m.x.length; i++) {
    const d = [m.x[i]! - fit.hard[0], m.y[i]! - fit.hard[1], m.z[i]! - fit.hard[2]];
    out.x.push(W[0]![0]! * d[0]! + W[0]![1]! * d[1]! + W[0]![2]! * d[2]!);
    out.y.push(W[1]![0]! * d[0]! + W[1]![1]! * d[1]! + W[1]![2]! * d[2]!);
    out.z.push(W[2]![0]! * d[0]! + W[2]![1]! * d[1]! + W[2]![2]! * d[2]!);
  }
  return out;
}

/** The calibrated field's plausible radius (µT), as backend/pdr/pipeline/compass.py checks
 * it: the Earth's field is 22-67 µT; a level turn sees only its horizontal part. */
export const FIELD_RANGE_UT = { ellipsoid: [15, 150], ellipse: [3, 150], caruso: [3, 150] } as const;
/** A calibration must sweep this much of the circle (degrees, in 10° bins). */
export const MIN_TURN_DEG = 270;

/** An ellipsoid fit whose calibrated field's magnitude varies by more than this (relative
 * standard deviation) is not reliable: MAX_FIELD_SPREAD of backend/pdr/pipeline/compass.py. */
export const MAX_FIELD_SPREAD = 0.05;
/** ... nor one whose calibrated directions span less than this in their narrowest
 * direction (smallest eigenvalue of their covariance): MIN_DIRECTION_SPREAD there. */
export const MIN_DIRECTION_SPREAD = 0.01;

/** Why a fit should not be trusted (empty: none): a field that is not the Earth's, a
 * turn that did not go round (a straight walk fits an ellipse of a few µT), and for an
 * ellipsoid a field that changed during the recording or orientations about one axis only
 * (a walk fits an ellipsoid of a plausible radius), as fit_warnings in compass.py. */
export function fitWarnings(method: keyof typeof FIELD_RANGE_UT, radius: number, calibrated: MagSamples): string[] {
  const out: string[] = [];
  const [low, high] = FIELD_RANGE_UT[method];
  if (!(radius >= low && radius <= high)) {
    out.push(`The fitted field is ${radius.toFixed(1)} µT, not the Earth's (${low}-${high} µT): the device did not turn through a full circle, or sat next to iron.`);
  }
  const bins = new Set<number>();
  calibrated.x.forEach((x, i) => bins.add(Math.floor((Math.atan2(calibrated.y[i]!, x) * 180) / Math.PI / 10 + 18) % 36));
  const swept = 10 * bins.size;
  if (swept < MIN_TURN_DEG) out.push(`The samples cover ${swept}° of the circle, less than ${MIN_TURN_DEG}°: turn the device through a full circle.`);
  if (method === "ellipsoid") out.push(...ellipsoidWarnings(calibrated));
  return out;
}

function ellipsoidWarnings(c: MagSamples): string[] {
  const n = c.x.length;
  if (n < 2) return [];
  const norms = c.x.map((x, i) => Math.hypot(x, c.y[i]!, c.z[i]!));
  const sorted = [...norms].sort((a, b) => a - b);
  const median = sorted[Math.floor(n / 2)]!;
  const mean = norms.reduce((a, b) => a + b, 0) / n;
  const spread = Math.sqrt(norms.reduce((a, b) => a + (b - mean) ** 2, 0) / n) / median;
  const out: string[] = [];
  if (spread > MAX_FIELD_SPREAD) out.push(`The calibrated field's magnitude varies by ${(100 * spread).toFixed(1)} % (a turn in one place: 1-2 %): the recording moved through changing fields (a walk?) or turned near iron; the fit is not reliable.`);
  const units = norms.map((r, i) => [c.x[i]! / (r || 1), c.y[i]! / (r || 1), c.z[i]! / (r || 1)]);
  const centre = [0, 1, 2].map((k) => units.reduce((a, u) => a + u[k]!, 0) / n);
  const cov = [0, 1, 2].map((p) => [0, 1, 2].map((q) => units.reduce((a, u) => a + (u[p]! - centre[p]!) * (u[q]! - centre[q]!), 0) / (n - 1)));
  if (Math.min(...eigSym3(cov).values) < MIN_DIRECTION_SPREAD) out.push("The device was not turned through enough orientations for an ellipsoid (level only?): turn it on its side and on its end too, or fit the level turn with the ellipse or Caruso.");
  return out;
}
