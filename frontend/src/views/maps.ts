// Maps: upload a floor plan image, georeference it by clicking two points and typing
// their distance, set the origin and north, and draw checkpoints and disturbance zones.
// The canvas works in image pixels (x right, y = −row) so a plan can be drawn on before it
// has a scale; what is drawn is stored in map metres (backend/pdr/maps.py).
import type { Georeference } from "../api/client";
import type { MapDoc, MapEntry, Point, Zone } from "../api/types";
import type { Context } from "../context";
import { FloorPlanLayer, PickLayer, ScaleBarLayer } from "../map/layers";
import { CanvasView, zoomControls } from "../map/view";
import { bearingDeg, fromPixel, safeName, scaleFromTwoPoints, uniqueName } from "../state/geo";
import { button, describe, fmt, h, labelled, loadImage, notify, options } from "../ui/dom";
import { mapLabel } from "./common";

type Tool = "pan" | "scale" | "origin" | "north" | "checkpoint" | "circle" | "polygon";

const TOOLS: [Tool, string][] = [
  ["pan", "Pan and zoom"],
  ["scale", "Scale: two points"],
  ["origin", "Origin"],
  ["north", "North: two points"],
  ["checkpoint", "Checkpoint"],
  ["circle", "Circle zone"],
  ["polygon", "Polygon zone"],
];

export class MapsView {
  readonly element: HTMLElement;
  private view: CanvasView;
  private plan = new FloorPlanLayer();
  private picks = new PickLayer();
  private scaleBar = new ScaleBarLayer();
  private entry: MapEntry | null = null;
  private doc: MapDoc | null = null;
  private tool: Tool = "pan";
  private a: Point | null = null;
  private b: Point | null = null;
  private origin: Point | null = null;
  private northA: Point | null = null;
  private polygon: Point[] = [];
  private circleCentre: Point | null = null;
  private select = h("select", {});
  private distance = h("input", { type: "text", inputmode: "decimal", size: 8 });
  private north = h("input", { type: "text", inputmode: "decimal", size: 8, value: "0" });
  private checkpointName = h("input", { type: "text", value: "checkpoint", maxlength: 80 });
  private strength = h("input", { type: "text", inputmode: "decimal", size: 6, value: "20" });
  private picked = h("output", { "aria-label": "Picked points" }, "–");
  private info = h("p", { className: "muted", "aria-label": "Map scale" });
  private dirty = false;
  /** The drawing before each edit since the map was opened: what "Undo last" goes back to. */
  private drawn: MapDoc[] = [];
  private saveButton = button("Save drawing", () => void this.saveContents(), { disabled: true });
  private active = false;

  constructor(private readonly ctx: Context) {
    const host = h("div", { className: "map-host" });
    this.view = new CanvasView(host, { label: "Floor plan editor", onClick: (x, y) => this.click([x, -y]) });
    this.plan.pixelFrame = true;
    this.view.layers = [this.plan, this.picks, this.scaleBar];
    const fill = (): void => options(this.select, [{ value: "", label: "(choose a map)" }, ...ctx.maps.map((m) => ({ value: m.id, label: mapLabel(m) }))], this.entry?.id);
    ctx.on("maps", fill);
    fill();
    this.select.addEventListener("change", () => {
      if (!this.mayDiscard()) return void (this.select.value = this.entry?.id ?? "");
      void this.open(this.select.value || null);
    });
    // a reload or a closed tab would lose the drawing too: the browser asks first
    window.addEventListener("beforeunload", (event) => {
      if (this.dirty) event.preventDefault();
    });
    const image = h("input", { type: "file", accept: "image/svg+xml,image/png,image/jpeg" });
    const name = h("input", { type: "text", maxlength: 80, placeholder: "e.g. building-a-floor-2" });
    const uploadError = h("p", { className: "error", role: "alert" });
    const progress = h("progress", { max: 1, value: 0, hidden: true, "aria-label": "Image upload progress" });
    const upload = async (): Promise<void> => {
      uploadError.textContent = "";
      const file = image.files?.[0];
      if (!file) return void (uploadError.textContent = "Choose an image file first.");
      if (!this.mayDiscard()) return;  // the new map opens in the editor
      const mapName = safeName(name.value || file.name.replace(/\.[^.]+$/, ""), "plan");
      progress.hidden = false;
      try {
        const entry = await ctx.client.uploadMap(file, mapName, name.value.trim(), (l, t) => (progress.value = t ? l / t : 0));
        await ctx.refreshMaps();
        notify(`Uploaded map ${entry.name}: now georeference it`);
        await this.open(entry.id);
        this.setTool("scale");
      } catch (e) {
        uploadError.textContent = `Upload refused: ${describe(e)}`;
      } finally {
        progress.hidden = true;
      }
    };
    const tools = h(
      "div",
      { role: "radiogroup", "aria-label": "Tool", className: "tools" },
      ...TOOLS.map(([id, label]) => {
        const radio = h("input", { type: "radio", name: "map-tool", value: id, id: `tool-${id}`, checked: id === "pan" });
        radio.addEventListener("change", () => this.setTool(id));
        return h("label", { for: `tool-${id}`, className: "tool" }, radio, label);
      }),
    );
    const side = h(
      "aside",
      { className: "side" },
      h("section", { className: "panel" }, h("h2", {}, "Maps"), labelled("Map to edit", this.select), this.info),
      h(
        "section",
        { className: "panel", "aria-label": "Upload a floor plan" },
        h("h2", {}, "Upload a floor plan"),
        labelled("Floor plan image", image, "SVG, PNG or JPEG"),
        labelled("Map name", name),
        button("Upload map", () => void upload()),
        progress,
        uploadError,
      ),
      h(
        "section",
        { className: "panel", "aria-label": "Georeference" },
        h("h2", {}, "Georeference"),
        tools,
        this.picked,
        labelled("Distance between the points (m)", this.distance),
        labelled("North (deg, clockwise from image up)", this.north),
        button("Save georeference", () => void this.saveGeoreference(), { className: "primary" }),
      ),
      h(
        "section",
        { className: "panel", "aria-label": "Draw" },
        h("h2", {}, "Draw"),
        labelled("Checkpoint name", this.checkpointName),
        labelled("Zone strength (µT)", this.strength),
        h("div", { className: "row" }, button("Finish polygon", () => this.finishPolygon()), button("Undo last", () => this.undo()), this.saveButton),
      ),
    );
    const pane = h("div", { className: "map-pane" }, host, zoomControls(this.view, () => this.fit()));
    this.element = h("section", { className: "view two-col", "aria-label": "Maps" }, side, h("div", { className: "main" }, h("h2", {}, "Maps"), pane));
  }

  show(): void {
    this.active = true;
    if (!this.entry && this.ctx.maps.length) void this.open(this.ctx.mapId ?? this.ctx.maps[0]!.id);
    this.view.invalidate();
  }

  hide(): void {
    this.active = false;
  }

  /** Whether the drawing not yet saved may go (the operator is asked when there is one). */
  private mayDiscard(): boolean {
    if (!this.dirty || !this.entry) return true;
    const n = this.drawn.length;
    return window.confirm(`Discard the ${n} unsaved drawing${n === 1 ? "" : "s"} on ${this.entry.name}?`);
  }

  private async open(id: string | null): Promise<void> {
    this.a = this.b = this.origin = this.northA = this.circleCentre = null;
    this.polygon = [];
    this.drawn = [];
    this.dirty = false;
    this.saveButton.disabled = true;
    this.select.value = id ?? "";
    if (!id) {
      this.entry = this.doc = null;
      this.plan.doc = null;
      this.updatePicks();
      return;
    }
    try {
      this.ctx.forgetMap(id);
      const { entry, image } = await this.ctx.mapWithImage(id);
      this.entry = entry;
      this.doc = entry.doc;
      this.plan.doc = entry.doc;
      this.plan.image = image ?? (await loadImage(this.ctx.client.mapImageUrl(id, entry.revision)));
      this.north.value = String(entry.doc?.north_deg ?? 0);
      this.fit();
      this.updatePicks();
    } catch (e) {
      notify(`The map cannot be opened: ${describe(e)}`, "error");
    }
  }

  private fit(): void {
    const size = this.doc?.image_size_px;
    if (size) this.view.fit({ xmin: 0, xmax: size[0], ymin: -size[1], ymax: 0 }, true);
  }

  private setTool(tool: Tool): void {
    this.tool = tool;
    const radio = this.element?.querySelector<HTMLInputElement>(`#tool-${tool}`);
    if (radio) radio.checked = true;
    if (tool === "scale") {
      this.a = this.b = null;
    }
    if (tool === "north") this.northA = null;
    this.updatePicks();
  }

  /** A click on the plan at image pixel ``p``. */
  private click(p: Point): void {
    const doc = this.doc;
    if (!doc) return;
    const px: Point = [Math.round(p[0] * 10) / 10, Math.round(p[1] * 10) / 10];
    switch (this.tool) {
      case "scale":
        if (!this.a || this.b) {
          this.a = px;
          this.b = null;
        } else this.b = px;
        break;
      case "origin":
        this.origin = px;
        break;
      case "north":
        if (!this.northA) this.northA = px;
        else {
          this.north.value = fmt(bearingDeg(this.northA, px), 1);
          this.northA = null;
        }
        break;
      case "checkpoint": {
        const [x, y] = fromPixel(doc, px[0], px[1]);
        const taken = (doc.checkpoints ?? []).map((c) => c.name);
        const name = uniqueName(safeName(this.checkpointName.value, "checkpoint"), taken);
        this.edit({ checkpoints: [...(doc.checkpoints ?? []), { name, x, y }] });
        break;
      }
      case "circle":
        if (!this.circleCentre) this.circleCentre = px;
        else {
          const c = fromPixel(doc, this.circleCentre[0], this.circleCentre[1]);
          const r = Math.hypot(px[0] - this.circleCentre[0], px[1] - this.circleCentre[1]) * doc.metres_per_pixel;
          this.circleCentre = null;
          if (r > 0) this.addZone({ shape: "circle", id: "zone", center: c, radius_m: Math.min(100, r), strength_uT: this.zoneStrength() });
        }
        break;
      case "polygon":
        this.polygon.push(px);
        break;
      default:
        return;
    }
    this.updatePicks();
  }

  private zoneStrength(): number {
    const v = Number(this.strength.value);
    return v > 0 && v <= 500 ? v : 20;
  }

  private addZone(zone: Zone): void {
    const doc = this.doc!;
    const taken = (doc.disturbance_zones ?? []).map((z) => z.id);
    this.edit({ disturbance_zones: [...(doc.disturbance_zones ?? []), { ...zone, id: uniqueName("zone", taken) }] });
  }

  private finishPolygon(): void {
    const doc = this.doc;
    if (!doc || this.polygon.length < 3) return notify("A polygon zone needs at least three clicked points.", "error");
    this.addZone({ shape: "polygon", id: "zone", points: this.polygon.map((p) => fromPixel(doc, p[0], p[1])), strength_uT: this.zoneStrength() });
    this.polygon = [];
    this.updatePicks();
  }

  private undo(): void {
    const doc = this.doc;
    if (!doc) return;
    if (this.polygon.length) this.polygon.pop();
    else if (this.circleCentre) this.circleCentre = null;
    else {
      const before = this.drawn.pop();
      if (!before) return notify("Nothing drawn since the map was opened.");
      this.doc = this.plan.doc = before;
      this.dirty = this.drawn.length > 0;
      this.saveButton.disabled = !this.dirty;
    }
    this.updatePicks();
  }

  private edit(change: Partial<MapDoc>): void {
    this.drawn.push(this.doc!);
    this.doc = { ...this.doc!, ...change };
    this.plan.doc = this.doc;
    this.dirty = true;
    this.saveButton.disabled = false;
    this.view.invalidate();
  }

  private updatePicks(): void {
    const pts: PickLayer["points"] = [];
    const lines: PickLayer["lines"] = [];
    const d = (p: Point): Point => [p[0], -p[1]];
    if (this.a) pts.push({ p: d(this.a), label: "A", colour: "#d1293d" });
    if (this.b) pts.push({ p: d(this.b), label: "B", colour: "#d1293d" });
    if (this.a && this.b) lines.push({ a: d(this.a), b: d(this.b), colour: "#d1293d" });
    if (this.origin) pts.push({ p: d(this.origin), label: "origin", colour: "#1f6fb2" });
    if (this.northA) pts.push({ p: d(this.northA), label: "north from", colour: "#7c3aed" });
    if (this.circleCentre) pts.push({ p: d(this.circleCentre), label: "centre", colour: "#e69a00" });
    this.polygon.forEach((p, i) => pts.push({ p: d(p), label: String(i + 1), colour: "#e69a00" }));
    this.picks.points = pts;
    this.picks.lines = lines;
    const text = (p: Point | null): string => (p ? `(${fmt(p[0], 1)}, ${fmt(p[1], 1)}) px` : "–");
    const pxDist = this.a && this.b ? Math.hypot(this.b[0] - this.a[0], this.b[1] - this.a[1]) : null;
    this.picked.textContent = `A ${text(this.a)} · B ${text(this.b)}${pxDist != null ? ` · ${fmt(pxDist, 1)} px apart` : ""} · origin ${text(this.origin)}`;
    const doc = this.doc;
    this.scaleBar.unitsPerMetre = doc ? 1 / doc.metres_per_pixel : 1;
    this.scaleBar.north_deg = doc?.north_deg ?? 0;
    this.info.textContent = doc
      ? `${doc.image_size_px[0]}×${doc.image_size_px[1]} px · ${fmt(doc.metres_per_pixel, 4)} m/px${this.entry?.georeferenced ? "" : " (provisional: not georeferenced)"} · north ${fmt(doc.north_deg, 1)}° · ${doc.checkpoints?.length ?? 0} checkpoints · ${doc.disturbance_zones?.length ?? 0} zones`
      : "";
    this.element.dataset.mpp = doc ? String(doc.metres_per_pixel) : "";
    this.view.invalidate();
  }

  private async saveGeoreference(): Promise<void> {
    const entry = this.entry;
    const doc = this.doc;
    if (!entry || !doc) return notify("Choose or upload a map first.", "error");
    if (!this.a || !this.b) return notify("Pick tool “Scale: two points” and click two points on the plan.", "error");
    const distance = Number(this.distance.value);
    const north = Number(this.north.value || "0");
    let mpp: number;
    try {
      mpp = scaleFromTwoPoints(this.a, this.b, distance);
    } catch (e) {
      return notify(describe(e), "error");
    }
    if (!Number.isFinite(north) || Math.abs(north) > 360) return notify("North must be a number of degrees between −360 and 360.", "error");
    const body: Georeference = { points_px: [this.a, this.b], distance_m: distance, north_deg: north, revision: entry.revision };
    if (this.origin) body.origin_px = this.origin;
    try {
      // a drawing not yet saved is saved first: the server then moves everything drawn with
      // the new scale and origin, so it stays on its pixels
      const drawing = this.dirty;
      if (drawing) {
        const stored = await this.ctx.client.editMap(entry.id, { checkpoints: doc.checkpoints ?? [], disturbance_zones: doc.disturbance_zones ?? [] }, entry.revision);
        // the drawing is saved whatever becomes of the georeference: the editor knows it
        this.entry = stored;
        this.drawn = [];
        this.dirty = false;
        this.saveButton.disabled = true;
        body.revision = stored.revision;
      }
      const saved = await this.ctx.client.georeference(entry.id, body);
      notify(`Georeferenced ${saved.name}${drawing ? ", with the drawing" : ""}: ${fmt(saved.doc?.metres_per_pixel ?? mpp, 4)} m per pixel`);
      await this.ctx.refreshMaps();
      await this.open(entry.id);
    } catch (e) {
      notify(`The georeference was refused: ${describe(e)}`, "error");
    }
  }

  private async saveContents(): Promise<void> {
    const entry = this.entry;
    const doc = this.doc;
    if (!entry || !doc || !this.dirty) return;
    try {
      await this.ctx.client.editMap(entry.id, { checkpoints: doc.checkpoints ?? [], disturbance_zones: doc.disturbance_zones ?? [] }, entry.revision);
      notify(`Saved the drawing of ${entry.name}`);
      await this.ctx.refreshMaps();
      await this.open(entry.id);
    } catch (e) {
      notify(`The drawing was not saved: ${describe(e)}`, "error");
    }
  }
}
