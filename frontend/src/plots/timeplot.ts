// A time-series plot on uPlot: columnar data, one shared time cursor. Hovering one plot
// moves the cursor of every plot of the same sync group (uPlot's cursor sync) and reports
// the time to the view (which moves the map marker); the replay's position is a vertical
// line drawn by a draw hook, so moving it costs a redraw from cached paths only.
// Thresholds are horizontal dashed lines on a scale, whose range always takes them in.
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { minMaxDecimate } from "../map/decimate";

export interface SeriesSpec {
  label: string;
  stroke: string;
  scale?: string;
  /** Points only (no line), e.g. candidates. */
  points?: boolean;
  width?: number;
  dash?: number[];
}

export interface Threshold {
  scale: string;
  value: number;
  colour: string;
  label: string;
}

export interface PlotSpec {
  title: string;
  /** Accessible name of the plot's figure. */
  label: string;
  series: SeriesSpec[];
  /** Scale name → axis label (left for the first, right for the second), and the tick
   * steps to choose from (e.g. degrees: 45, 90), else uPlot's own. */
  axes: { scale: string; label: string; steps?: readonly number[] }[];
  height?: number;
  sync?: string;
}

export type Columns = [number[], ...(number | null)[][]];

/** A line does not bridge two of its points further apart than this (s): a gap in the
 *  recording, or no step for that long, is drawn as a gap. */
export const MAX_BRIDGE_S = 2;

/** The x ranges (data units) between consecutive non-null points of ``ys`` (from ``idx0``
 *  to ``idx1``) that lie more than ``maxStep`` apart. */
export function timeGaps(xs: ArrayLike<number>, ys: ArrayLike<number | null | undefined>, idx0: number, idx1: number, maxStep: number): [number, number][] {
  const gaps: [number, number][] = [];
  let previous: number | null = null;
  for (let i = idx0; i <= idx1; i++) {
    const x = xs[i];
    if (ys[i] == null || x === undefined) continue;
    if (previous !== null && x - previous > maxStep) gaps.push([previous, x]);
    previous = x;
  }
  return gaps;
}

/** Ticks at the multiples of the finest of ``steps`` that puts at most ``most`` of them
 * between ``min`` and ``max`` (the coarsest when none does). */
export function stepTicks(min: number, max: number, steps: readonly number[], most: number): number[] {
  const count = (step: number): number => Math.floor(max / step) - Math.ceil(min / step) + 1;
  const step = steps.find((s) => count(s) <= most) ?? steps[steps.length - 1]!;
  const out: number[] = [];
  for (let k = Math.ceil(min / step); k * step <= max; k++) out.push(k * step + 0); // + 0: no "-0"
  return out;
}

/** A scale's range: the data's (``min`` … ``max``, null without data) and ``values`` (its
 * thresholds) in it, padded as uPlot pads. */
export function rangeIncluding(min: number | null, max: number | null, values: readonly number[]): [number, number] {
  const all = [min, max, ...values].filter((v): v is number => v != null && Number.isFinite(v));
  if (!all.length) return [0, 1];
  const [lo, hi] = uPlot.rangeNum(Math.min(...all), Math.max(...all), 0.1, true);
  return [lo ?? 0, hi ?? 1];
}

/** Least room (CSS px) between two ticks of a stepped axis. */
const TICK_SPACE_PX = 22;

export class TimePlot {
  readonly figure: HTMLElement;
  private plot: uPlot | null = null;
  private data: Columns;
  private cursorT: number | null = null;
  thresholds: Threshold[] = [];
  onHover: ((t: number | null) => void) | null = null;
  private resizeObserver: ResizeObserver;
  private body: HTMLElement;

  /** The plot's title and its series' colours, for an exported picture. */
  get legend(): { title: string; entries: { label: string; colour: string }[] } {
    return { title: this.spec.title, entries: this.spec.series.map((x) => ({ label: x.label, colour: x.stroke })) };
  }

  constructor(
    host: HTMLElement,
    private readonly spec: PlotSpec,
  ) {
    this.figure = document.createElement("figure");
    this.figure.className = "plot";
    this.figure.setAttribute("role", "figure");
    this.figure.setAttribute("aria-label", spec.label);
    const caption = document.createElement("figcaption");
    caption.textContent = spec.title;
    this.body = document.createElement("div");
    this.body.className = "plot-body";
    this.figure.append(caption, this.body);
    host.append(this.figure);
    this.data = [[], ...spec.series.map(() => [])] as Columns;
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(this.body);
  }

  private options(width: number): uPlot.Options {
    const axes: uPlot.Axis[] = [{ label: "t (s)", stroke: "#4b5563", grid: { stroke: "#eceef1" }, ticks: { stroke: "#d1d5db" } }];
    this.spec.axes.forEach((a, i) => {
      const steps = a.steps;
      const splits: uPlot.Axis.Splits | undefined = steps ? (u, _axis, min, max) => this.ticked(a.scale, stepTicks(min, max, steps, Math.max(2, Math.floor(u.bbox.height / uPlot.pxRatio / TICK_SPACE_PX)))) : undefined;
      axes.push({ scale: a.scale, label: a.label, side: i === 0 ? 3 : 1, stroke: "#4b5563", grid: { show: i === 0, stroke: "#eceef1" }, ticks: { stroke: "#d1d5db" }, size: 52, splits });
    });
    const scales: uPlot.Scales = { x: { time: false } };
    for (const a of this.spec.axes) scales[a.scale] = { auto: true, range: (_u, min, max) => this.ranged(a.scale, rangeIncluding(min, max, this.thresholds.filter((t) => t.scale === a.scale).map((t) => t.value))) };
    return {
      width,
      height: this.spec.height ?? 170,
      scales,
      axes,
      legend: { show: true, live: true },
      cursor: { sync: { key: this.spec.sync ?? "replay", setSeries: false }, drag: { x: true, y: false, setScale: true }, points: { size: 6 } },
      series: [
        { label: "t (s)", value: (_u, v) => (v == null ? "–" : v.toFixed(2)) },
        ...this.spec.series.map(
          (s): uPlot.Series => ({
            label: s.label,
            stroke: s.stroke,
            scale: s.scale ?? this.spec.axes[0]?.scale ?? "y",
            width: s.width ?? 1.5,
            dash: s.dash,
            // a series' nulls are where other series have points (the x is shared): the
            // line bridges them, but not a stretch of time without points (uPlot calls the
            // gaps refiner only without spanGaps; its null gaps are dropped for ours)
            spanGaps: false,
            gaps: s.points ? undefined : (u, sidx, idx0, idx1) => {
              const out: uPlot.Series.Gaps = [];
              for (const [a, b] of timeGaps(u.data[0], u.data[sidx] ?? [], idx0, idx1, MAX_BRIDGE_S)) {
                uPlot.addGap(out, Math.round(u.valToPos(a, "x", true)), Math.round(u.valToPos(b, "x", true)));
              }
              return out;
            },
            paths: s.points ? () => null : undefined,
            points: s.points ? { show: true, size: 6, stroke: s.stroke, fill: s.stroke } : { show: false },
            value: (_u, v) => (v == null ? "–" : v.toFixed(2)),
          }),
        ),
      ],
      hooks: {
        draw: [(u) => this.drawOverlay(u)],
        setCursor: [
          (u) => {
            const left = u.cursor.left;
            this.onHover?.(left == null || left < 0 ? null : u.posToVal(left, "x"));
          },
        ],
      },
    };
  }

  /** ``ticks`` of ``scale``, noted on the figure (``data-ticks-<scale>``, lower case) for a
   * reader of the page. */
  private ticked(scale: string, ticks: number[]): number[] {
    this.figure.setAttribute(`data-ticks-${scale.toLowerCase()}`, ticks.join(" "));
    return ticks;
  }

  /** ``range`` of ``scale``, noted on the figure likewise (``data-range-<scale>``). */
  private ranged(scale: string, range: [number, number]): [number, number] {
    this.figure.setAttribute(`data-range-${scale.toLowerCase()}`, range.map((v) => +v.toFixed(3)).join(" "));
    return range;
  }

  private drawOverlay(u: uPlot): void {
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    ctx.save();
    ctx.lineWidth = uPlot.pxRatio;
    // labels side by side when their lines are close (two scales' thresholds can meet)
    const placed: { y: number; right: number }[] = [];
    for (const th of this.thresholds) {
      if (!u.scales[th.scale]) continue;
      const y = u.valToPos(th.value, th.scale, true);
      if (!(y >= top && y <= top + height)) continue;
      ctx.strokeStyle = th.colour;
      ctx.setLineDash([6 * uPlot.pxRatio, 4 * uPlot.pxRatio]);
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = th.colour;
      ctx.font = `${10 * uPlot.pxRatio}px system-ui, sans-serif`;
      // uPlot leaves the alignment of its last axis (right-aligned for a left axis)
      ctx.textAlign = "left";
      ctx.textBaseline = "alphabetic";
      const gap = 12 * uPlot.pxRatio;
      const x = Math.max(left + 4 * uPlot.pxRatio, ...placed.filter((p) => Math.abs(p.y - y) < gap).map((p) => p.right + 8 * uPlot.pxRatio));
      ctx.fillText(th.label, x, y - 3 * uPlot.pxRatio);
      placed.push({ y, right: x + ctx.measureText(th.label).width });
    }
    if (this.cursorT != null) {
      const x = u.valToPos(this.cursorT, "x", true);
      if (x >= left && x <= left + width) {
        ctx.strokeStyle = "#111827";
        ctx.lineWidth = 2 * uPlot.pxRatio;
        ctx.beginPath();
        ctx.moveTo(x, top);
        ctx.lineTo(x, top + height);
        ctx.stroke();
      }
    }
    ctx.restore();
  }

  /** New columns: x (s) then one per series; decimated to the plot's width. */
  setData(columns: Columns): void {
    const width = Math.max(50, this.body.clientWidth || 600);
    const n = columns[0].length;
    if (n > 4 * width && columns.length === 2) {
      const d = minMaxDecimate(columns[0], columns[1]!, width);
      this.data = [d.xs, d.ys];
    } else this.data = columns;
    if (this.plot) this.plot.setData(this.data as uPlot.AlignedData);
    else this.resize();
  }

  /** No data (an analysis that failed). */
  clear(): void {
    this.thresholds = [];
    this.setData([[], ...this.spec.series.map(() => [])] as Columns);
  }

  /** The replay's position (s), drawn as a vertical line. */
  setCursor(t: number | null): void {
    if (t === this.cursorT) return;
    this.cursorT = t;
    this.figure.dataset.cursor = t == null ? "" : t.toFixed(3);
    this.plot?.redraw(false, false);
  }

  redraw(): void {
    this.plot?.redraw(false, false);
  }

  private resize(): void {
    const width = Math.floor(this.body.clientWidth);
    if (width < 10) return;
    if (!this.plot) {
      this.plot = new uPlot(this.options(width), this.data as uPlot.AlignedData, this.body);
    } else if (this.plot.width !== width) this.plot.setSize({ width, height: this.spec.height ?? 170 });
  }

  destroy(): void {
    this.resizeObserver.disconnect();
    this.plot?.destroy();
    this.figure.remove();
  }
}

/** Align several (t, values) series on one sorted x (uPlot's join), nulls elsewhere.
 * Every part gives the same series (``values[k]`` is series k); uPlot's join appends each
 * table's columns, so the k-th columns of all parts are merged into one. */
export function joinSeries(parts: { t: readonly number[]; values: readonly (number | null)[][] }[]): Columns {
  const tables = parts.map((p) => [Array.from(p.t), ...p.values.map((v) => Array.from(v))] as uPlot.AlignedData);
  if (!tables.length) return [[]];
  const joined = uPlot.join(tables) as unknown as (number | null | undefined)[][];
  const xs = joined[0] as number[];
  const n = parts[0]!.values.length;
  const out: Columns = [xs];
  for (let k = 0; k < n; k++) {
    const col: (number | null)[] = new Array<number | null>(xs.length).fill(null);
    for (let j = 0; j < parts.length; j++) {
      const src = joined[1 + j * n + k];
      if (!src) continue;
      for (let i = 0; i < xs.length; i++) if (src[i] != null) col[i] = src[i]!;
    }
    out.push(col);
  }
  return out;
}
