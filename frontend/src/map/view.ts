// The canvas view: a canvas that fills its box, crisp at any devicePixelRatio, with pan
// and zoom by wheel, drag, pinch and keys, and layers drawn in order. Nothing is drawn
// until something changes: invalidate() sets a dirty flag and asks for one animation
// frame, whose commit redraws every layer once.
import { button } from "../ui/dom";
import { drawCross } from "./layers";
import { type Bounds, type Viewport, fitBounds, fromCss, panBy, pinch, viewport, zoomAt } from "./scale";

export interface Layer {
  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void;
}

export interface ViewOptions {
  label: string;
  /** A click (not a drag) at map point (x, y); from the keyboard (Enter on the focused view),
   * at the centre, which a crosshair marks while the view has the focus (Space stays the
   * replay's play key). */
  onClick?: (x: number, y: number, event: PointerEvent | KeyboardEvent) => void;
  /** Called when the pointer moves over the map (null when it leaves). */
  onHover?: (point: [number, number] | null) => void;
  /** Arrow keys pan (default true); a view whose arrows mean something else turns it off. */
  arrowKeysPan?: boolean;
}

const CLICK_SLOP_PX = 4;

export class CanvasView {
  readonly canvas: HTMLCanvasElement;
  readonly ctx: CanvasRenderingContext2D;
  vp: Viewport = viewport(300, 150, 1);
  layers: Layer[] = [];
  /** Milliseconds the last commit took (printed by the benchmark). */
  lastDrawMs = 0;
  draws = 0;
  /** True once the user panned or zoomed (auto-fit stops then). */
  userMoved = false;
  private dirty = false;
  private frame = 0;
  private pointers = new Map<number, [number, number]>();
  private downAt: [number, number] | null = null;
  private dragged = false;
  private gesture: { mid: [number, number]; dist: number } | null = null;
  private resizeObserver: ResizeObserver;
  private dprQuery: MediaQueryList | null = null;
  private fitTarget: Bounds | null = null;
  private fitPad: number | undefined;
  private background: string | null = null;

  constructor(
    readonly host: HTMLElement,
    private readonly options: ViewOptions,
  ) {
    this.canvas = document.createElement("canvas");
    this.canvas.tabIndex = 0;
    this.canvas.setAttribute("role", "img");
    this.canvas.setAttribute("aria-label", options.label);
    this.canvas.className = "map-canvas";
    if (options.onClick) {
      // the crosshair where Enter clicks shows while the view has the keyboard's focus
      this.canvas.setAttribute("aria-keyshortcuts", "Enter");
      this.canvas.title = "Arrows pan, + and − zoom, 0 fits; Enter clicks at the centre";
      this.canvas.addEventListener("focus", () => this.invalidate());
      this.canvas.addEventListener("blur", () => this.invalidate());
    }
    host.append(this.canvas);
    const ctx = this.canvas.getContext("2d", { alpha: false });
    if (!ctx) throw new Error("this browser cannot draw on a canvas");
    this.ctx = ctx;
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(host);
    this.watchDpr();
    this.bindInput();
    this.resize();
  }

  /** Mark the view dirty; the next animation frame redraws it once. */
  invalidate(): void {
    this.dirty = true;
    if (!this.frame) this.frame = requestAnimationFrame(() => this.commit());
  }

  /** Redraw now if dirty (also what the animation frame calls). */
  commit(): void {
    this.frame = 0;
    if (!this.dirty) return;
    this.dirty = false;
    const start = performance.now();
    const { ctx, vp } = this;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    this.background ??= getComputedStyle(this.canvas).getPropertyValue("--map-bg").trim() || "#f7f8fa";
    ctx.fillStyle = this.background;
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    for (const layer of this.layers) {
      ctx.save();
      layer.draw(ctx, vp);
      ctx.restore();
    }
    // the keyboard's focus only: after a mouse click the mark at the centre looked like a
    // position the click had set
    if (this.options.onClick && this.canvas.matches(":focus-visible")) this.drawCrosshair();
    this.lastDrawMs = performance.now() - start;
    this.draws++;
    // the view, for tests and tools that click on map points: CSS px = centre + (p − c)·ppm
    this.canvas.dataset.view = JSON.stringify({ width: vp.width, height: vp.height, cx: vp.cx, cy: vp.cy, ppm: vp.ppm, dpr: vp.dpr, draws: this.draws });
  }

  setView(vp: Viewport): void {
    this.vp = vp;
    this.invalidate();
  }

  /** Show ``bounds`` with ``pad`` CSS pixels around (default: fitBounds'); unless
   * ``force``, only while the user has not moved the view. */
  fit(bounds: Bounds | null, force = false, pad?: number): void {
    if (!bounds) return;
    this.fitTarget = bounds;
    this.fitPad = pad;
    if (force) this.userMoved = false;
    if (!this.userMoved) this.setView(fitBounds(this.vp, bounds, pad));
  }

  /** Keep the map point (x, y) in the middle (following a handset). */
  centreOn(x: number, y: number): void {
    this.setView({ ...this.vp, cx: x, cy: y });
  }

  zoomBy(factor: number): void {
    this.userMoved = true;
    this.setView(zoomAt(this.vp, this.vp.width / 2, this.vp.height / 2, factor));
  }

  destroy(): void {
    this.resizeObserver.disconnect();
    if (this.frame) cancelAnimationFrame(this.frame);
    this.canvas.remove();
  }

  private resize(): void {
    const rect = this.host.getBoundingClientRect();
    const width = Math.max(1, Math.round(rect.width));
    const height = Math.max(1, Math.round(rect.height));
    const dpr = window.devicePixelRatio || 1;
    this.canvas.style.width = `${width}px`;
    this.canvas.style.height = `${height}px`;
    this.canvas.width = Math.round(width * dpr);
    this.canvas.height = Math.round(height * dpr);
    this.vp = { ...this.vp, width, height, dpr };
    if (!this.userMoved && this.fitTarget) this.vp = fitBounds(this.vp, this.fitTarget, this.fitPad);
    this.dirty = true;
    this.commit(); // a resized canvas is blank until drawn: draw it in the same frame
  }

  private watchDpr(): void {
    this.dprQuery?.removeEventListener("change", this.onDpr);
    this.dprQuery = window.matchMedia(`(resolution: ${window.devicePixelRatio || 1}dppx)`);
    this.dprQuery.addEventListener("change", this.onDpr);
  }

  private onDpr = (): void => {
    this.watchDpr();
    this.resize();
  };

  private local(e: { clientX: number; clientY: number }): [number, number] {
    const r = this.canvas.getBoundingClientRect();
    return [e.clientX - r.left, e.clientY - r.top];
  }

  private bindInput(): void {
    const c = this.canvas;
    c.style.touchAction = "none";
    c.addEventListener("wheel", (e) => {
      e.preventDefault();
      const [px, py] = this.local(e);
      const delta = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaY;
      this.userMoved = true;
      this.setView(zoomAt(this.vp, px, py, Math.exp(-delta * 0.0015)));
    }, { passive: false });
    c.addEventListener("pointerdown", (e) => {
      c.setPointerCapture(e.pointerId);
      this.pointers.set(e.pointerId, this.local(e));
      if (this.pointers.size === 1) {
        this.downAt = this.local(e);
        this.dragged = false;
      }
      this.gesture = this.pointers.size === 2 ? this.twoFingers() : null;
    });
    c.addEventListener("pointermove", (e) => {
      const p = this.local(e);
      this.options.onHover?.(fromCss(this.vp, p[0], p[1]));
      const last = this.pointers.get(e.pointerId);
      if (!last) return;
      this.pointers.set(e.pointerId, p);
      if (this.pointers.size === 2 && this.gesture) {
        const next = this.twoFingers();
        this.userMoved = true;
        this.dragged = true;
        this.setView(pinch(this.vp, this.gesture.mid, next.mid, this.gesture.dist, next.dist));
        this.gesture = next;
      } else if (this.pointers.size === 1) {
        if (this.downAt && Math.hypot(p[0] - this.downAt[0], p[1] - this.downAt[1]) > CLICK_SLOP_PX) this.dragged = true;
        if (this.dragged) {
          this.userMoved = true;
          this.setView(panBy(this.vp, p[0] - last[0], p[1] - last[1]));
        }
      }
    });
    const up = (e: PointerEvent): void => {
      const was = this.pointers.size;
      this.pointers.delete(e.pointerId);
      if (was === 1 && !this.dragged && e.type === "pointerup" && this.options.onClick) {
        const [px, py] = this.local(e);
        const [x, y] = fromCss(this.vp, px, py);
        this.options.onClick(x, y, e);
      }
      this.gesture = this.pointers.size === 2 ? this.twoFingers() : null;
      if (!this.pointers.size) this.downAt = null;
    };
    c.addEventListener("pointerup", up);
    c.addEventListener("pointercancel", up);
    c.addEventListener("pointerleave", () => this.options.onHover?.(null));
    c.addEventListener("keydown", (e) => {
      const step = 40;
      const arrows = this.options.arrowKeysPan !== false;
      const moves: Record<string, [number, number]> = arrows ? { ArrowLeft: [step, 0], ArrowRight: [-step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] } : {};
      const move = moves[e.key];
      if (move) {
        this.userMoved = true;
        this.setView(panBy(this.vp, move[0], move[1]));
      } else if (e.key === "+" || e.key === "=") this.zoomBy(1.25);
      else if (e.key === "-" || e.key === "_") this.zoomBy(0.8);
      else if (e.key === "0") this.fit(this.fitTarget, true, this.fitPad);
      else if (e.key === "Enter" && this.options.onClick) this.options.onClick(this.vp.cx, this.vp.cy, e);
      else return;
      e.preventDefault();
      e.stopPropagation();
    });
  }

  /** The centre, where Enter clicks: a crosshair in the accent colour. */
  private drawCrosshair(): void {
    const { ctx, vp } = this;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.strokeStyle = "#f59e0b";
    ctx.lineWidth = 2 * vp.dpr;
    drawCross(ctx, (vp.width / 2) * vp.dpr, (vp.height / 2) * vp.dpr, 10 * vp.dpr);
  }

  private twoFingers(): { mid: [number, number]; dist: number } {
    const [a, b] = [...this.pointers.values()] as [[number, number], [number, number]];
    return { mid: [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2], dist: Math.hypot(a[0] - b[0], a[1] - b[1]) };
  }
}

/** Zoom-in, zoom-out and fit buttons for a view (so mouse-less and touch users can zoom). */
export function zoomControls(view: CanvasView, onFit: () => void): HTMLElement {
  const box = document.createElement("div");
  box.className = "zoom-controls";
  const zoomButton = (label: string, text: string, act: () => void): HTMLButtonElement => button(text, act, { "aria-label": label, title: label });
  box.append(zoomButton("Zoom in", "+", () => view.zoomBy(1.25)), zoomButton("Zoom out", "−", () => view.zoomBy(0.8)), zoomButton("Fit to view", "⤢", onFit));
  return box;
}
