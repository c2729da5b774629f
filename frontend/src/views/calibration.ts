// Calibration: a compass-calibration recording (the device turned through 360°, held
// level) shown as the raw magnetometer ellipse and the calibrated circle, with the fitted
// hard- and soft-iron values; they can be saved as a settings profile.
// The fit is the server's (POST /api/recordings/{id}/compass-fit, what `pdr calibrate
// --compass` does, on a recording of any format it reads): the 3-D ellipsoid (device turned
// through all orientations) or, for a level turn, the 2-D ellipse or Caruso's method; the
// plot shows one plane at a time. Beside it, the step length's k from a walk of known
// length (steplength.ts).
import type { CompassFit, CompassFitMethod } from "../api/client";
import type { Context } from "../context";
import { drawCross } from "../map/layers";
import { boundsOf, type Viewport, toDevice } from "../map/scale";
import { CanvasView, type Layer, zoomControls } from "../map/view";
import { button, describe, fmt, h, labelled, notify, options } from "../ui/dom";
import { profileNameProblem } from "../ui/text";
import { StepLengthPanel } from "./steplength";

class ScatterLayer implements Layer {
  raw: { x: number[]; y: number[] } = { x: [], y: [] };
  calibrated: { x: number[]; y: number[] } = { x: [], y: [] };
  fit: { hard: number[]; radius: number } | null = null;

  draw(ctx: CanvasRenderingContext2D, vp: Viewport): void {
    const axis = (x0: number, y0: number, x1: number, y1: number): void => {
      const [ax, ay] = toDevice(vp, x0, y0);
      const [bx, by] = toDevice(vp, x1, y1);
      ctx.beginPath();
      ctx.moveTo(ax, ay);
      ctx.lineTo(bx, by);
      ctx.stroke();
    };
    ctx.strokeStyle = "#d1d5db";
    ctx.lineWidth = vp.dpr;
    axis(-1000, 0, 1000, 0);
    axis(0, -1000, 0, 1000);
    const dots = (pts: { x: number[]; y: number[] }, colour: string): void => {
      ctx.fillStyle = colour;
      const r = 1.6 * vp.dpr;
      const step = Math.max(1, Math.floor(pts.x.length / 4000));
      for (let i = 0; i < pts.x.length; i += step) {
        const [px, py] = toDevice(vp, pts.x[i]!, pts.y[i]!);
        ctx.fillRect(px - r, py - r, 2 * r, 2 * r);
      }
    };
    dots(this.raw, "rgba(230, 154, 0, 0.7)");
    dots(this.calibrated, "rgba(31, 111, 178, 0.8)");
    if (this.fit) {
      const [cx, cy] = toDevice(vp, 0, 0);
      ctx.strokeStyle = "#1f6fb2";
      ctx.lineWidth = 1.5 * vp.dpr;
      ctx.setLineDash([5 * vp.dpr, 4 * vp.dpr]);
      ctx.beginPath();
      ctx.arc(cx, cy, this.fit.radius * vp.ppm * vp.dpr, 0, 2 * Math.PI);
      ctx.stroke();
      ctx.setLineDash([]);
      const [hx, hy] = toDevice(vp, this.fit.hard[0] ?? 0, this.fit.hard[1] ?? 0);
      ctx.strokeStyle = "#e69a00";
      drawCross(ctx, hx, hy, 6 * vp.dpr);
    }
  }
}

export class CalibrationView {
  readonly element: HTMLElement;
  private view: CanvasView;
  private layer = new ScatterLayer();
  private recording = h("select", {});
  private method = h("select", {});
  private result = h("div", { className: "calib-result", "aria-label": "Fitted calibration" });
  private error = h("p", { className: "error", role: "alert" });
  private profileName = h("input", { type: "text", value: "compass-calibration", maxlength: 80 });
  private plane = h("select", {});
  private fit: CompassFit | null = null;
  /** The fits asked for, by recording and method (a recording does not change). */
  private fits = new Map<string, Promise<CompassFit>>();
  private shown = "";
  private opened = false;
  private stepLength: StepLengthPanel;

  constructor(private readonly ctx: Context) {
    this.stepLength = new StepLengthPanel(ctx);
    const host = h("div", { className: "map-host square" });
    this.view = new CanvasView(host, { label: "Magnetometer samples: raw ellipse and calibrated circle" });
    this.view.layers = [this.layer];
    options(this.plane, [
      { value: "xy", label: "x–y (level turn)" },
      { value: "xz", label: "x–z" },
      { value: "yz", label: "y–z" },
    ]);
    this.plane.addEventListener("change", () => this.draw());
    options(this.method, [
      { value: "ellipsoid", label: "3-D ellipsoid (all orientations)" },
      { value: "ellipse", label: "2-D ellipse (level turn)" },
      { value: "caruso", label: "Caruso (thesis eqs. 2.11-2.14)" },
    ]);
    const fill = (): void => options(this.recording, ctx.recordings.filter((r) => !r.sensors || r.sensors.includes("magnetometer")).map((r) => ({ value: r.id, label: r.name })));
    ctx.on("recordings", () => {
      fill();
      // the recording shown may have gone: the list chose another, without a change event
      if (!this.element.hidden) void this.load();
    });
    fill();
    this.recording.addEventListener("change", () => void this.load());
    this.method.addEventListener("change", () => void this.load());
    const side = h(
      "aside",
      { className: "side" },
      h(
        "section",
        { className: "panel" },
        h("h2", {}, "Compass calibration"),
        h("p", { className: "muted small" }, "A recording of the device turned slowly through all orientations (the 3-D ellipsoid), or through a full circle held level (the ellipse and Caruso fits)."),
        labelled("Calibration recording", this.recording),
        labelled("Method", this.method),
        labelled("Plane shown", this.plane),
        this.error,
      ),
      h("section", { className: "panel" }, h("h2", {}, "Fitted values"), this.result),
      h("section", { className: "panel" }, h("h2", {}, "Keep it"), labelled("Profile name", this.profileName), button("Save as profile", () => void this.save(), { className: "primary" })),
      this.stepLength.element,
    );
    const legendEl = h(
      "ul",
      { className: "legend" },
      h("li", {}, h("span", { className: "swatch", style: "background:#e69a00" }), "raw field (µT)"),
      h("li", {}, h("span", { className: "swatch", style: "background:#1f6fb2" }), "calibrated"),
      h("li", {}, h("span", { className: "swatch dashed" }), "fitted field radius (the 3-D ellipsoid's sphere: in one plane the calibrated points of a tilted device fall inside it)"),
    );
    this.element = h(
      "section",
      { className: "view two-col", "aria-label": "Calibration" },
      side,
      h("div", { className: "main" }, h("h2", {}, "Calibration"), h("div", { className: "map-pane" }, host, zoomControls(this.view, () => this.fitView())), legendEl),
    );
  }

  show(): void {
    if (!this.opened) {
      this.opened = true;
      // the recording chosen elsewhere if it may be a calibration, else one named so
      const offered = [...this.recording.options].map((o) => ({ id: o.value, name: o.textContent ?? "" }));
      const current = offered.find((o) => o.id === this.ctx.recordingId);
      const chosen = (current && /calib/i.test(current.name) ? current : undefined) ?? offered.find((o) => /calib/i.test(o.name)) ?? current;
      if (chosen) this.recording.value = chosen.id;
    }
    void this.load();
    this.stepLength.show();
    this.view.invalidate();
  }

  hide(): void {}

  /** Ask for the fit of the recording and method chosen (unless it is shown) and show it. */
  private async load(): Promise<void> {
    const id = this.recording.value;
    const method = this.method.value as CompassFitMethod;
    const key = `${id}|${method}`;
    if (!id || key === this.shown) return;
    this.shown = key;
    // the fit shown is of another recording or method from now on: none to save meanwhile
    this.fit = null;
    this.error.textContent = "";
    this.draw();
    let pending = this.fits.get(key);
    if (!pending) {
      pending = this.ctx.client.compassFit(id, method);
      this.fits.set(key, pending);
      pending.catch(() => this.fits.delete(key)); // asked again next time
    }
    try {
      const fit = await pending;
      if (this.shown !== key) return; // another was chosen meanwhile
      this.fit = fit;
      this.error.textContent = fit.refused ? sentence(fit.refused) : "";
    } catch (e) {
      if (this.shown !== key) return;
      this.fit = null;
      this.shown = "";
      this.error.textContent = `This recording cannot be shown: ${describe(e)}`;
    }
    this.draw();
  }

  /** The plane chosen of the fit shown: raw and calibrated samples, the values, warnings. */
  private draw(): void {
    const fit = this.fit;
    const axes = { xy: [0, 1], xz: [0, 2], yz: [1, 2] }[this.plane.value as "xy" | "xz" | "yz"] as [number, number];
    const plane = (rows: readonly number[][] | null): { x: number[]; y: number[] } => ({ x: (rows ?? []).map((r) => r[axes[0]]!), y: (rows ?? []).map((r) => r[axes[1]]!) });
    this.layer.raw = plane(fit?.raw_uT ?? null);
    this.layer.calibrated = plane(fit?.calibrated_uT ?? null);
    const hard = fit?.hard_iron_uT;
    this.layer.fit = hard && fit.field_uT !== null ? { hard: [hard[axes[0]]!, hard[axes[1]]!], radius: fit.field_uT } : null;
    this.result.replaceChildren(
      ...(fit && hard && fit.soft_iron && fit.field_uT !== null
        ? [
            h("p", {}, "Hard iron b (µT): ", h("output", { "aria-label": "Hard iron" }, hard.map((v) => fmt(v, 2)).join(", "))),
            h("p", {}, "Soft iron W:"),
            h("table", { className: "matrix", "aria-label": "Soft iron" }, h("tbody", {}, ...fit.soft_iron.map((row) => h("tr", {}, ...row.map((v) => h("td", {}, fmt(v, 4))))))),
            h("p", {}, "Field radius: ", h("output", { "aria-label": "Field radius" }, fmt(fit.field_uT, 2, "µT"))),
            h("p", { className: "muted small" }, `${fit.samples} samples; m_cal = W (m − b); ${fit.method}`),
            ...fit.warnings.map((w) => h("p", { className: "error", role: "alert" }, sentence(w))),
          ]
        : []),
    );
    this.fitView();
  }

  private compassSettings(): { hard_iron_uT: number[]; soft_iron: number[][] } | null {
    const f = this.fit;
    if (!f?.hard_iron_uT || !f.soft_iron) return null;
    return { hard_iron_uT: [...f.hard_iron_uT], soft_iron: f.soft_iron.map((row) => [...row]) };
  }

  private fitView(): void {
    if (!this.fit) return this.view.invalidate();
    // the plane shown: its raw and calibrated points, the origin and the fitted circle
    const { raw, calibrated, fit } = this.layer;
    const r = fit?.radius ?? 0;
    const b = boundsOf([...raw.x, ...calibrated.x, -r, r], [...raw.y, ...calibrated.y, -r, r]);
    if (b) {
      const half = Math.max(b.xmax - b.xmin, b.ymax - b.ymin) / 2;
      const cx = (b.xmin + b.xmax) / 2;
      const cy = (b.ymin + b.ymax) / 2;
      this.view.fit({ xmin: cx - half, xmax: cx + half, ymin: cy - half, ymax: cy + half }, true);
    }
    this.view.invalidate();
  }

  private async save(): Promise<void> {
    const compass = this.compassSettings();
    if (!compass) return notify("Nothing fitted yet.", "error");
    const name = this.profileName.value.trim();
    const badName = profileNameProblem(name);
    if (badName) return notify(badName, "error");
    // a profile of that name keeps its other settings and takes the new calibration
    const existing = this.ctx.profileNamed(name);
    if (existing && !window.confirm(`Replace the compass calibration of the saved profile ${name} with this fit? Its other settings stay as they are; give another name to keep it as it is.`)) return;
    try {
      const settings = existing ? { ...existing.settings, compass: { ...(existing.settings.compass as object | undefined), ...compass } } : { preset: "default", compass };
      const row = await this.ctx.client.saveProfile(name, settings, existing?.id);
      await this.ctx.refreshProfiles();
      notify(existing ? `Updated the compass calibration of profile ${row.name}` : `Saved profile ${row.name} with the compass calibration`);
    } catch (e) {
      notify(`The profile was not saved: ${describe(e)}`, "error");
    }
  }
}

/** A message of the server's as a sentence: capital first, full stop last. */
function sentence(text: string): string {
  const capital = text.charAt(0).toUpperCase() + text.slice(1);
  return /[.!?]$/.test(capital) ? capital : `${capital}.`;
}
