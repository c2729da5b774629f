// Redraw benchmark: 50 tracks of 10,000 points each on the map canvas, coloured by
// disturbance level, redrawn through the same CanvasView commit the dashboard uses.
// Each timed redraw includes a one-pixel read-back, which forces the rasteriser to finish
// (otherwise only the command submission would be timed). Results land in
// document.body.dataset.result (JSON) for tests/e2e/bench_redraw.py.
import { TrackLayer, type Track } from "../src/map/layers";
import { fitBounds, zoomAt } from "../src/map/scale";
import { CanvasView } from "../src/map/view";

const TRACKS = Number(new URLSearchParams(location.search).get("tracks") ?? 50);
const POINTS = Number(new URLSearchParams(location.search).get("points") ?? 10_000);
const REPEATS = 40;
function randomWalk(seed: number): Track {
  let s = seed * 9301 + 49297;
  const rand = (): number => ((s = (s * 9301 + 49297) % 233280) / 233280);
  const xs = new Float64Array(POINTS);
  const ys = new Float64Array(POINTS);
  const levels = new Uint8Array(POINTS);
  let x = (seed % 10) * 12;
  let y = Math.floor(seed / 10) * 12;
  let heading = rand() * 2 * Math.PI;
  let level = 0;
  for (let i = 0; i < POINTS; i++) {
    heading += (rand() - 0.5) * 0.5;
    x += 0.65 * Math.sin(heading);
    y += 0.65 * Math.cos(heading);
    if (rand() < 0.01) level = rand() < 0.6 ? 0 : rand() < 0.5 ? 1 : 2;
    xs[i] = x;
    ys[i] = y;
    levels[i] = level;
  }
  return { xs, ys, levels, markers: true };
}

function stats(ms: number[]): { median: number; p95: number; max: number } {
  const s = [...ms].sort((a, b) => a - b);
  return { median: s[Math.floor(s.length / 2)]!, p95: s[Math.floor(s.length * 0.95)]!, max: s[s.length - 1]! };
}

function run(): void {
  const host = document.getElementById("host")!;
  const view = new CanvasView(host, { label: "benchmark" });
  const layer = new TrackLayer();
  layer.tracks = Array.from({ length: TRACKS }, (_, i) => randomWalk(i + 1));
  view.layers = [layer];
  let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
  for (const t of layer.tracks) for (let i = 0; i < t.xs.length; i++) {
    xmin = Math.min(xmin, t.xs[i]!); xmax = Math.max(xmax, t.xs[i]!);
    ymin = Math.min(ymin, t.ys[i]!); ymax = Math.max(ymax, t.ys[i]!);
  }
  const fitted = fitBounds(view.vp, { xmin, xmax, ymin, ymax });
  const time = (vp: typeof fitted): { median: number; p95: number; max: number; points: number } => {
    const ms: number[] = [];
    for (let r = 0; r < REPEATS + 3; r++) {
      view.vp = { ...vp, cx: vp.cx + (r % 2) * 1e-6 };
      view.invalidate();
      const t0 = performance.now();
      view.commit();
      view.ctx.getImageData(0, 0, 1, 1); // wait for the raster
      const dt = performance.now() - t0;
      if (r >= 3) ms.push(dt);
    }
    return { ...stats(ms), points: layer.drawnPoints };
  };
  const whole = time(fitted);
  const zoomed = time(zoomAt(fitted, fitted.width / 2, fitted.height / 2, 8));
  const result = {
    tracks: TRACKS,
    points_per_track: POINTS,
    canvas_css_px: [view.vp.width, view.vp.height],
    dpr: view.vp.dpr,
    whole_view_ms: whole,
    zoomed_8x_ms: zoomed,
  };
  document.body.dataset.result = JSON.stringify(result);
  document.getElementById("out")!.textContent = JSON.stringify(result, null, 2);
}

requestAnimationFrame(() => run());
