// Maps: upload a floor plan image, georeference it by clicking two points and typing
// their distance, set the origin and north, and draw checkpoints, disturbance zones and
// walls (which map matching keeps the track out of), or erase what is drawn.
// The canvas works in image pixels (x right, y = −row) so a plan can be drawn on before it
// has a scale; what is drawn is stored in map metres (backend/pdr/maps.py).
import { ApiError, type Georeference } from "../api/client";
import type { MapDoc, MapEntry, Point, Zone } from "../api/types";
import type { Context } from "../context";
import { FloorPlanLayer, PickLayer, ScaleBarLayer } from "../map/layers";
import { CanvasView, zoomControls } from "../map/view";
import { drawingChanges, reapplied, reappliedText } from "../state/redraw";
import { bearingDeg, fromPixel, MAP_LIMITS, toPixel, nearestDrawn, safeName, scaleFromTwoPoints, uniqueName, withoutDrawn } from "../state/geo";
import { button, describe, fmt, h, labelled, markField, loadImage, newId, notify, options } from "../ui/dom";
import { checkNumber, type NumberRange, rangeText } from "../ui/number";
import { counted } from "../ui/text";
import { mapLabel } from "./common";

type Checkpoint = NonNullable<MapDoc["checkpoints"]>[number];
type Tool = "pan" | "scale" | "origin" | "north" | "checkpoint" | "move" | "circle" | "polygon" | "wall" | "erase";

const TOOLS: [Tool, string][] = [
  ["pan", "Pan and zoom"],
  ["scale", "Scale: two points"],
  ["origin", "Origin"],
  ["north", "North: two points"],
  ["checkpoint", "Checkpoint"],
  ["move", "Move / rename"],
  ["circle", "Circle zone"],
  ["polygon", "Polygon zone"],
  ["wall", "Wall"],
  ["erase", "Erase"],
];
/** The tools that place things (the Draw panel's); the others georeference. */
const DRAWING: readonly Tool[] = ["checkpoint", "move", "circle", "polygon", "wall", "erase"];
/** How near (screen pixels) a click must be to what it erases or chooses. */
const ERASE_REACH_PX = 12;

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
  /** What the corners in ``polygon`` are of. */
  private shapeKind: "wall" | "polygon" = "polygon";
  private circleCentre: Point | null = null;
  /** The checkpoint (its place in the list) chosen to move or rename, or null. */
  private chosen: number | null = null;
  private chosenName = h("input", { type: "text", maxlength: 80, disabled: true });
  private renameButton = button("Rename checkpoint", () => this.renameChosen(), { disabled: true });
  private select = h("select", {});
  private distance = h("input", { type: "text", inputmode: "decimal", size: 8 });
  private north = h("input", { type: "text", inputmode: "decimal", size: 8, value: "0" });
  private checkpointName = h("input", { type: "text", value: "checkpoint", maxlength: 80 });
  private strength = h("input", { type: "text", inputmode: "decimal", size: 6, value: "20" });
  private wallKind = h("select", {});
  private picked = h("output", { "aria-label": "Picked points" }, "–");
  private info = h("p", { className: "muted", "aria-label": "Map scale" });
  private dirty = false;
  /** The drawing before each edit since the map was opened: what "Undo last" goes back to. */
  private drawn: MapDoc[] = [];
  private saveButton = button("Save drawing", () => void this.saveContents(), { disabled: true });
  private deleteButton = button("Delete map", () => void this.deleteMap(), { disabled: true });
  private title = h("input", { type: "text", maxlength: 200, disabled: true });
  /** A title typed and not yet saved: it stays while the same map opens again. */
  private titleEdited = false;
  private titleButton = button("Save title", () => void this.saveTitle(), { disabled: true });
  /** The message beside each number field the editor checks. */
  private fieldErrors = new Map<HTMLInputElement, HTMLElement>();
  private active = false;

  constructor(private readonly ctx: Context) {
    const host = h("div", { className: "map-host" });
    this.view = new CanvasView(host, { label: "Floor plan editor", onClick: (x, y) => this.click([x, -y]) });
    this.plan.pixelFrame = true;
    this.plan.wallsOverImage = true;
    this.view.layers = [this.plan, this.picks, this.scaleBar];
    const fill = (): void => options(this.select, [{ value: "", label: "(choose a map)" }, ...ctx.maps.map((m) => ({ value: m.id, label: mapLabel(m) }))], this.entry?.id);
    ctx.on("maps", fill);
    fill();
    this.select.addEventListener("change", () => {
      if (!this.mayDiscard()) return void (this.select.value = this.entry?.id ?? "");
      void this.open(this.select.value || null);
    });
    this.title.addEventListener("input", () => (this.titleEdited = true));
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
    options(this.wallKind, [
      { value: "inner", label: "inner" },
      { value: "outer", label: "outer" },
      { value: "glass", label: "glass" },
    ]);
    // one set of radios, shown in two groups: georeferencing, and drawing
    const radio = ([id, label]: [Tool, string]): HTMLElement => {
      const input = h("input", { type: "radio", name: "map-tool", value: id, id: `tool-${id}`, checked: id === "pan" });
      input.addEventListener("change", () => this.setTool(id));
      return h("label", { for: `tool-${id}`, className: "tool" }, input, label);
    };
    const tools = h("div", { role: "radiogroup", "aria-label": "Tool", className: "tools" }, ...TOOLS.filter(([id]) => !DRAWING.includes(id)).map(radio));
    const drawTools = h("div", { role: "radiogroup", "aria-label": "Drawing tool", className: "tools" }, ...TOOLS.filter(([id]) => DRAWING.includes(id)).map(radio));
    const side = h(
      "aside",
      { className: "side" },
      h("section", { className: "panel" }, h("h2", {}, "Maps"), labelled("Map to edit", this.select), this.info, labelled("Title", this.title, "shown in every map list; empty: the map's name"), h("div", { className: "row" }, this.titleButton, this.deleteButton)),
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
        this.numberField("Distance between the points (m)", this.distance, MAP_LIMITS.distance),
        this.numberField("North (deg, clockwise from image up)", this.north, MAP_LIMITS.north),
        button("Save georeference", () => void this.saveGeoreference(), { className: "primary" }),
      ),
      h(
        "section",
        { className: "panel", "aria-label": "Draw" },
        h("h2", {}, "Draw"),
        drawTools,
        labelled("Checkpoint name", this.checkpointName),
        h("div", { className: "row" }, labelled("Chosen checkpoint", this.chosenName), this.renameButton),
        this.numberField("Zone strength (µT)", this.strength, MAP_LIMITS.strength),
        labelled("Wall kind", this.wallKind),
        h("small", { className: "muted" }, "Polygon zone and wall: click their corners, then Finish shape. Move / rename: click a checkpoint, then its new place, or rename it. Erase: click what to remove."),
        h("div", { className: "row" }, button("Finish shape", () => this.finishShape()), button("Undo last", () => this.undo()), this.saveButton),
      ),
    );
    const pane = h("div", { className: "map-pane" }, host, zoomControls(this.view, () => this.fit()));
    this.element = h("section", { className: "view two-col maps", "aria-label": "Maps" }, side, h("div", { className: "main" }, h("h2", {}, "Maps"), pane));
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
    return window.confirm(`Discard the ${counted(n, "unsaved drawing")} on ${this.entry.name}?`);
  }

  private async open(id: string | null): Promise<void> {
    // the same map opened again (after a save): a title typed and not yet saved stays
    if (id === null || this.entry?.id !== id) this.titleEdited = false;
    this.a = this.b = this.origin = this.northA = this.circleCentre = null;
    this.polygon = [];
    this.drawn = [];
    this.dirty = false;
    this.saveButton.disabled = true;
    this.choose(null);
    this.select.value = id ?? "";
    this.deleteButton.disabled = this.title.disabled = this.titleButton.disabled = !id;
    if (!this.titleEdited) this.title.value = "";
    if (!id) {
      this.entry = this.doc = null;
      this.plan.doc = null;
      this.plan.image = null;
      this.updatePicks();
      return;
    }
    this.element.setAttribute("aria-busy", "true"); // until the map is drawn
    try {
      this.ctx.forgetMap(id);
      const { entry, image } = await this.ctx.mapWithImage(id);
      this.entry = entry;
      this.doc = entry.doc;
      this.plan.doc = entry.doc;
      this.plan.image = image ?? (await loadImage(this.ctx.client.mapImageUrl(id, entry.revision)));
      this.north.value = String(entry.doc?.north_deg ?? 0);
      // a title typed before or while the map loaded stays
      if (!this.titleEdited) this.title.value = entry.doc?.title ?? "";
      this.numberIn(this.north, MAP_LIMITS.north);
      this.fit();
      this.updatePicks();
    } catch (e) {
      notify(`The map cannot be opened: ${describe(e)}`, "error");
    } finally {
      this.element.removeAttribute("aria-busy");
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
    if (tool !== "move") this.choose(null);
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
        if (name !== this.checkpointName.value.trim()) notify(`Named it ${name}: a checkpoint's name is letters, digits, '-' and '_', and one of its own on the map.`);
        break;
      }
      case "move":
        if (this.chosen === null) this.chooseAt(doc, px);
        else this.moveChosen(doc, px);
        break;
      case "circle":
        if (!this.circleCentre) {
          if (this.zoneStrength() === null) return this.refuseZone();
          this.circleCentre = px;
        } else this.finishCircle(px);
        break;
      case "polygon":
      case "wall":
        if (this.polygon.length && this.shapeKind !== this.tool) this.polygon = []; // another shape
        this.shapeKind = this.tool;
        this.polygon.push(px);
        break;
      case "erase": {
        const item = nearestDrawn(doc, fromPixel(doc, px[0], px[1]), (ERASE_REACH_PX / this.view.vp.ppm) * doc.metres_per_pixel);
        if (!item) return notify("Nothing drawn there to erase: click on a checkpoint, a zone or a wall.");
        this.edit(withoutDrawn(doc, item));
        notify(`Erased ${item.label} (Undo last brings it back; Save drawing keeps the change)`);
        break;
      }
      default:
        return;
    }
    this.updatePicks();
  }

  /** Choose the checkpoint (its place in the list) to move or rename, or (null) none. */
  private choose(index: number | null): void {
    this.chosen = index;
    const name = index === null ? null : (this.doc?.checkpoints?.[index]?.name ?? null);
    this.chosenName.value = name ?? "";
    this.chosenName.disabled = this.renameButton.disabled = name === null;
  }

  /** Choose the checkpoint near image pixel ``px``, if there is one. */
  private chooseAt(doc: MapDoc, px: Point): void {
    const reach = (ERASE_REACH_PX / this.view.vp.ppm) * doc.metres_per_pixel;
    const item = nearestDrawn({ checkpoints: doc.checkpoints ?? [] }, fromPixel(doc, px[0], px[1]), reach);
    if (!item) return notify("No checkpoint there: click on the checkpoint to move or rename.");
    this.choose(item.index);
    notify(`Chose ${item.label}: click its new place, or rename it`);
  }

  /** The chosen checkpoint moved to image pixel ``px`` (then none is chosen). */
  private moveChosen(doc: MapDoc, px: Point): void {
    const [x, y] = fromPixel(doc, px[0], px[1]);
    const name = this.changeChosen((c) => ({ ...c, x, y }));
    this.choose(null);
    notify(`Moved checkpoint ${name} (Undo last puts it back; Save drawing keeps the change)`);
  }

  /** The chosen checkpoint given the name typed (made one the map format takes, and of its own). */
  private renameChosen(): void {
    const doc = this.doc;
    if (!doc || this.chosen === null) return;
    const taken = (doc.checkpoints ?? []).filter((_, i) => i !== this.chosen).map((c) => c.name);
    const name = uniqueName(safeName(this.chosenName.value, "checkpoint"), taken);
    const typed = this.chosenName.value.trim();
    const before = (doc.checkpoints ?? [])[this.chosen]!.name;
    if (name === before) {
      // no change to the drawing: nothing to undo or save
      this.chosenName.value = name;
      return notify(name === typed ? `The checkpoint is already named ${name}` : `Kept the name ${name}: a checkpoint's name is letters, digits, '-' and '_', and one of its own on the map.`);
    }
    this.changeChosen((c) => ({ ...c, name }));
    this.choose(this.chosen);
    this.updatePicks();
    notify(name === typed ? `Renamed it ${name} (Save drawing keeps the change)` : `Named it ${name}: a checkpoint's name is letters, digits, '-' and '_', and one of its own on the map.`);
  }

  /** Apply ``change`` to the chosen checkpoint as an edit of the drawing; its name before. */
  private changeChosen(change: (c: Checkpoint) => Checkpoint): string {
    const list = this.doc!.checkpoints ?? [];
    const at = this.chosen!;
    this.edit({ checkpoints: list.map((c, i) => (i === at ? change(c) : c)) });
    return list[at]!.name;
  }

  /** The strength typed for a new zone, or null (the field says why). */
  private zoneStrength(): number | null {
    return this.numberIn(this.strength, MAP_LIMITS.strength);
  }

  private refuseZone(): void {
    this.strength.focus();
    notify(`Not drawn: the zone strength is not valid (${this.fieldErrors.get(this.strength)!.textContent}); correct it first.`, "error");
  }

  /** The circle zone whose centre was clicked, out to the edge clicked at ``edge``. A radius
   * the map format does not take is refused (the centre stays for another edge click). */
  private finishCircle(edge: Point): void {
    const doc = this.doc!;
    const centre = this.circleCentre!;
    const r = Math.hypot(edge[0] - centre[0], edge[1] - centre[1]) * doc.metres_per_pixel;
    if (!(r > 0)) return;
    if (r > MAP_LIMITS.radius.max) return notify(`Not drawn: a zone's radius is at most ${MAP_LIMITS.radius.max} m and this one is ${fmt(r, 1)} m; click its edge nearer the centre.`, "error");
    const strength = this.zoneStrength();
    if (strength === null) return this.refuseZone();
    this.circleCentre = null;
    this.addZone({ shape: "circle", id: "zone", center: fromPixel(doc, centre[0], centre[1]), radius_m: r, strength_uT: strength });
  }

  /** A label, a number field and the range it allows, with the message beside it when
   * what is typed is not a number in that range. */
  private numberField(label: string, input: HTMLInputElement, range: NumberRange): HTMLElement {
    const wrap = labelled(label, input, `allowed: ${rangeText(range)}`);
    const error = h("small", { className: "error", id: newId("error") });
    input.setAttribute("aria-describedby", `${input.getAttribute("aria-describedby") ?? ""} ${error.id}`.trim());
    wrap.append(error);
    this.fieldErrors.set(input, error);
    input.addEventListener("input", () => void this.numberIn(input, range));
    return wrap;
  }

  /** The number typed in ``input`` if ``range`` allows it, else null, the field marked. */
  private numberIn(input: HTMLInputElement, range: NumberRange): number | null {
    const checked = checkNumber(input.value, range);
    this.markField(input, checked.ok ? null : checked.error);
    return checked.ok ? checked.value : null;
  }

  /** Mark ``input`` invalid with ``message`` beside it, or (null) valid. */
  private markField(input: HTMLInputElement, message: string | null): void {
    markField(input, this.fieldErrors.get(input), message);
  }

  /** The georeference's fields a refusal names, marked with its message. */
  private markRefusal(e: unknown): void {
    if (!(e instanceof ApiError) || !e.problem.field) return;
    const fields: Record<string, HTMLInputElement> = { distance_m: this.distance, north_deg: this.north };
    const input = fields[e.problem.field];
    if (input) this.markField(input, e.problem.detail);
  }

  private addZone(zone: Zone): void {
    const doc = this.doc!;
    const taken = (doc.disturbance_zones ?? []).map((z) => z.id);
    this.edit({ disturbance_zones: [...(doc.disturbance_zones ?? []), { ...zone, id: uniqueName("zone", taken) }] });
  }

  /** The polygon zone or the wall whose corners were clicked. */
  private finishShape(): void {
    const doc = this.doc;
    if (!doc) return;
    const points = this.polygon.map((p) => fromPixel(doc, p[0], p[1]));
    if (!points.length) return notify("Click the shape's corners on the map first: two or more for a wall, three or more for a polygon zone.", "error");
    // the shape whose corners were clicked, whichever tool is chosen now
    if (this.shapeKind === "wall") {
      if (points.length < 2) return notify("A wall needs at least two clicked points.", "error");
      const kind = this.wallKind.value as "inner" | "outer" | "glass";
      this.edit({ walls: [...(doc.walls ?? []), { points, kind }] });
    } else {
      if (points.length < 3) return notify("A polygon zone needs at least three clicked points (choose Polygon zone or Wall).", "error");
      const strength = this.zoneStrength();
      if (strength === null) return this.refuseZone(); // its corners stay, for Finish again
      this.addZone({ shape: "polygon", id: "zone", points, strength_uT: strength });
    }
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
      if (!before) return notify("Nothing to undo: nothing was drawn since the map was opened or last saved.");
      this.choose(null);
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
    const chosen = this.chosen === null || !this.doc ? null : this.doc.checkpoints?.[this.chosen];
    if (chosen) pts.push({ p: d(toPixel(this.doc!, chosen.x, chosen.y)), label: `moving ${chosen.name}`, colour: "#d1293d" });
    // a shape in progress: its corners and its edges so far
    const colour = this.shapeKind === "wall" ? "#374151" : "#e69a00";
    this.polygon.forEach((p, i) => {
      pts.push({ p: d(p), label: String(i + 1), colour });
      if (i > 0) lines.push({ a: d(this.polygon[i - 1]!), b: d(p), colour });
    });
    this.picks.points = pts;
    this.picks.lines = lines;
    const text = (p: Point | null): string => (p ? `(${fmt(p[0], 1)}, ${fmt(p[1], 1)}) px` : "–");
    const pxDist = this.a && this.b ? Math.hypot(this.b[0] - this.a[0], this.b[1] - this.a[1]) : null;
    this.picked.textContent = `A ${text(this.a)} · B ${text(this.b)}${pxDist != null ? ` · ${fmt(pxDist, 1)} px apart` : ""} · origin ${text(this.origin)}`;
    const doc = this.doc;
    this.scaleBar.unitsPerMetre = doc ? 1 / doc.metres_per_pixel : 1;
    this.scaleBar.north_deg = doc?.north_deg ?? 0;
    this.info.textContent = doc
      ? `${doc.image_size_px[0]}×${doc.image_size_px[1]} px · ${fmt(doc.metres_per_pixel, 4)} m/px${this.entry?.georeferenced ? "" : " (provisional: not georeferenced)"} · north ${fmt(doc.north_deg, 1)}° · ${counted(doc.checkpoints?.length ?? 0, "checkpoint")} · ${counted(doc.disturbance_zones?.length ?? 0, "zone")} · ${counted(doc.walls?.length ?? 0, "wall")}`
      : "No map open: choose one, or upload a floor plan.";
    this.element.dataset.mpp = doc ? String(doc.metres_per_pixel) : "";
    this.view.invalidate();
  }

  private async saveGeoreference(): Promise<void> {
    const entry = this.entry;
    const doc = this.doc;
    if (!entry || !doc) return notify("Choose or upload a map first.", "error");
    if (!this.a || !this.b) return notify("Pick tool “Scale: two points” and click two points on the plan.", "error");
    const distance = this.numberIn(this.distance, MAP_LIMITS.distance);
    const north = this.numberIn(this.north, MAP_LIMITS.north);
    if (distance === null || north === null) {
      (distance === null ? this.distance : this.north).focus();
      return notify(`Not georeferenced: correct the ${distance === null ? "distance" : "north"} first; the field says why.`, "error");
    }
    let mpp: number;
    try {
      mpp = scaleFromTwoPoints(this.a, this.b, distance);
    } catch (e) {
      return notify(describe(e), "error");
    }
    const body: Georeference = { points_px: [this.a, this.b], distance_m: distance, north_deg: north, revision: entry.revision };
    if (this.origin) body.origin_px = this.origin;
    try {
      // a drawing not yet saved is saved first: the server then moves everything drawn with
      // the new scale and origin, so it stays on its pixels
      const drawing = this.dirty;
      if (drawing) {
        const stored = await this.ctx.client.editMap(entry.id, drawingOf(doc), entry.revision);
        // the drawing is saved whatever becomes of the georeference: the editor knows it
        this.entry = stored;
        this.doc = this.plan.doc = stored.doc;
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
      // the picked points and the typed numbers stay for Save georeference again
      if (isRevisionConflict(e)) return this.reapplyOnLatest(" The georeference is not saved yet: Save georeference again.");
      this.markRefusal(e);
      notify(`The georeference was refused: ${describe(e)}`, "error");
    }
  }

  private async saveContents(): Promise<void> {
    const entry = this.entry;
    const doc = this.doc;
    if (!entry || !doc || !this.dirty) return;
    try {
      await this.ctx.client.editMap(entry.id, drawingOf(doc), entry.revision);
      notify(`Saved the drawing of ${entry.name}`);
      await this.ctx.refreshMaps();
      await this.open(entry.id);
    } catch (e) {
      if (isRevisionConflict(e)) return this.reapplyOnLatest();
      notify(`The drawing was not saved: ${describe(e)}`, "error");
    }
  }

  /** Save the title typed (the drawing not yet saved stays as it is, unsaved). */
  private async saveTitle(): Promise<void> {
    const entry = this.entry;
    if (!entry) return;
    const title = this.title.value.trim();
    try {
      const stored = await this.ctx.client.editMap(entry.id, { title }, entry.revision);
      // only the title changed: the drawing since the map was opened still applies to it
      this.entry = stored;
      this.title.value = stored.doc?.title ?? title;
      this.titleEdited = false;
      notify(`Saved the title of ${entry.name}: ${mapLabel(stored)}`);
      await this.ctx.refreshMaps();
    } catch (e) {
      if (isRevisionConflict(e)) return this.reapplyOnLatest(" The title is not saved yet: Save title again.");
      notify(`The title was not saved: ${describe(e)}`, "error");
    }
  }

  /** Delete the open map once the operator confirms; the editor then opens another (or
   * none), and every view's map list loses it. */
  private async deleteMap(): Promise<void> {
    const entry = this.entry;
    if (!entry || !window.confirm(deleteQuestion(entry, this.drawn.length))) return;
    try {
      await this.ctx.client.deleteMap(entry.id);
    } catch (e) {
      return notify(`The map ${entry.name} was not deleted: ${describe(e)}`, "error");
    }
    this.dirty = false;
    notify(`Deleted the map ${mapLabel(entry)}`);
    try {
      await this.ctx.refreshMaps();
    } catch (e) {
      notify(`The map ${entry.name} is deleted, but the list of maps cannot be fetched: ${describe(e)}`, "error");
    }
    await this.open(this.ctx.maps.find((m) => m.id !== entry.id)?.id ?? null);
  }

  /** Someone else saved the map since it was opened: show their version with this drawing
   * re-applied on it, unsaved (each change a step for Undo last), and say what happened. */
  private async reapplyOnLatest(more = ""): Promise<void> {
    const entry = this.entry!;
    const opened = entry.doc!;
    try {
      this.ctx.forgetMap(entry.id);
      const latest = await this.ctx.client.map(entry.id);
      const result = reapplied(latest.doc!, opened, drawingChanges(opened, this.doc!));
      this.entry = latest;
      this.choose(null);
      this.drawn = result.docs.length ? [latest.doc!, ...result.docs.slice(0, -1)] : [];
      this.doc = this.plan.doc = result.docs.at(-1) ?? latest.doc;
      this.dirty = result.docs.length > 0;
      this.saveButton.disabled = !this.dirty;
      this.updatePicks();
      notify(reappliedText(result) + more, "error");
      await this.ctx.refreshMaps();
    } catch (e) {
      notify(`Someone else saved this map meanwhile, and their version cannot be fetched: ${describe(e)}`, "error");
    }
  }
}

/** What the operator is asked before ``entry`` is deleted (with ``unsaved`` drawing edits). */
function deleteQuestion(entry: MapEntry, unsaved: number): string {
  const drawing = unsaved ? `, with the ${counted(unsaved, "unsaved drawing")},` : "";
  return `Delete the map ${mapLabel(entry)}${drawing} for every operator? Recordings are not affected (they are analysed without it from now on). A bundled map does not come back, except with a new data folder.`;
}

/** The server's refusal of a save made on an older revision of the map. */
function isRevisionConflict(e: unknown): boolean {
  return e instanceof ApiError && e.status === 409 && e.problem.field === "revision";
}

/** What the editor draws, as the map's PATCH takes it. */
function drawingOf(doc: MapDoc): Pick<MapDoc, "checkpoints" | "disturbance_zones" | "walls"> {
  return { checkpoints: doc.checkpoints ?? [], disturbance_zones: doc.disturbance_zones ?? [], walls: doc.walls ?? [] };
}
