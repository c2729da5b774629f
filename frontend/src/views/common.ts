// Pieces several views share: the recordings panel (list, drag-and-drop upload with
// progress and readable errors), the map picker, and the map pane (floor plan, tracks,
// cursor, scale bar, legend, zoom buttons).
import type { Context } from "../context";
import type { MapDoc, MapEntry, RecordingRow } from "../api/types";
import type { UploadFormat } from "../api/client";
import { CursorLayer, FloorPlanLayer, LEVEL_COLOURS, ScaleBarLayer, TrackLayer } from "../map/layers";
import { type Bounds, boundsOf, grown } from "../map/scale";
import { CanvasView, zoomControls } from "../map/view";
import { bytes, button, clearStatus, describe, h, labelled, notify, options } from "../ui/dom";
import { uploadRefusal } from "../ui/text";

/** Metres kept around a track when a view fits it, so the checkpoints and walls beside it show. */
const TRACK_MARGIN_M = 2;
/** CSS pixels kept around what a map view fits, so the names beside its edge (a
 * checkpoint's, a building's letter on the plan) show whole. */
const LABEL_ROOM_PX = 64;

/** The list of recordings with an upload zone; ``onSelect`` when one is picked. */
export function recordingsPanel(ctx: Context, onSelect: (id: string) => void): HTMLElement {
  const list = h("ul", { className: "pick-list", "aria-label": "Recordings" });
  // the drop zone is the control (Enter or space opens the chooser): the hidden input is kept
  // out of the tab order, where it took the focus out of sight
  const input = h("input", { type: "file", className: "visually-hidden", "aria-label": "Recording file", tabindex: -1 });
  const progress = h("progress", { max: 1, value: 0, "aria-label": "Upload progress", hidden: true });
  const progressText = h("span", { className: "muted" });
  const error = h("p", { className: "error", role: "alert" });
  const format = formatPicker(ctx);
  const drop = h(
    "div",
    { className: "drop-zone", role: "button", tabindex: 0, "aria-label": "Upload a recording: drop a file here or press to choose one" },
    h("strong", {}, "Upload a recording"),
    h("span", { className: "muted" }, "drop a file here (a folder: zip it first), or click to choose"),
  );
  const render = (): void => {
    list.replaceChildren(
      ...ctx.recordings.map((r) =>
        h(
          "li",
          {},
          h(
            "button",
            { type: "button", className: "pick", "aria-pressed": String(r.id === ctx.recordingId), title: `${r.format}, ${r.samples ?? "?"} samples, ${r.origin ?? ""}`, onclick: () => onSelect(r.id) },
            h("span", { className: "pick-name" }, r.name),
            h("span", { className: "pick-meta" }, `${r.format}${r.duration_s != null ? ` · ${r.duration_s.toFixed(0)} s` : ""} · ${origin(r)}`),
          ),
        ),
      ),
    );
    if (!ctx.recordings.length) list.append(h("li", { className: "muted" }, "No recordings yet."));
    // the one shown stays in sight in the scrolled list (a new upload is at its end)
    const shown = list.querySelector<HTMLElement>('[aria-pressed="true"]');
    if (shown && list.scrollHeight > list.clientHeight) list.scrollTop = Math.max(0, shown.offsetTop - list.offsetTop - list.clientHeight / 2);
  };
  const upload = async (file: File): Promise<void> => {
    error.textContent = "";
    progress.hidden = false;
    progress.value = 0;
    progressText.textContent = `Uploading ${file.name} (${bytes(file.size)})…`;
    try {
      const onProgress = (loaded: number, total: number): void => {
        progress.value = total ? loaded / total : 0;
        progressText.textContent = total && loaded >= total ? `Checking ${file.name}…` : `Uploading ${file.name}: ${bytes(loaded)} of ${bytes(total || file.size)}`;
      };
      const row = await ctx.client.uploadRecording(file, onProgress, format.value);
      progressText.textContent = `Uploaded ${row.name}.`;
      await ctx.refreshRecordings();
      const same = ctx.recordings.find((r) => r.id !== row.id && r.sha256 && r.sha256 === row.sha256);
      notify(same ? `Uploaded ${row.name}: the same file as ${same.name}, stored before; both are kept (Delete recording removes the one shown).` : `Uploaded ${row.name}`);
      onSelect(row.id);
    } catch (e) {
      progressText.textContent = "";
      clearStatus();
      const { headline, whole } = uploadRefusal(describe(e));
      error.replaceChildren(headline, ...(whole ? [h("details", {}, h("summary", {}, "the whole message"), whole)] : []));
    } finally {
      progress.hidden = true;
    }
  };
  input.addEventListener("change", () => {
    const file = input.files?.[0];
    if (file) void upload(file);
    input.value = "";
  });
  drop.addEventListener("click", () => input.click());
  drop.addEventListener("keydown", (e) => {
    if (e.key === "Enter" || e.key === " ") {
      e.preventDefault();
      input.click();
    }
  });
  drop.addEventListener("dragover", (e) => {
    e.preventDefault();
    drop.classList.add("over");
  });
  drop.addEventListener("dragleave", () => drop.classList.remove("over"));
  drop.addEventListener("drop", (e) => {
    e.preventDefault();
    drop.classList.remove("over");
    const file = e.dataTransfer?.files[0];
    if (file) void upload(file);
  });
  const remove = async (): Promise<void> => {
    const r = ctx.recording();
    if (!r) return notify("Pick a recording to delete.", "error");
    if (!window.confirm(`Delete the recording ${r.name}? Its file and its analyses go; maps and profiles stay.`)) return;
    try {
      await ctx.client.deleteRecording(r.id);
      await ctx.refreshRecordings();
      notify(`Deleted the recording ${r.name}`);
    } catch (e) {
      notify(`The recording was not deleted: ${describe(e)}`, "error");
    }
  };
  ctx.on("recordings", render);
  ctx.on("selection", render);
  render();
  return h("section", { className: "panel", "aria-label": "Recordings panel" }, h("h2", {}, "Recordings"), list, button("Delete recording", () => void remove(), { "aria-label": "Delete the recording shown" }), labelled("Format", format, "automatic: told from the file's content"), drop, input, progress, progressText, error);
}

/** The format an upload is read as: automatic, or one the server lists. */
function formatPicker(ctx: Context): HTMLSelectElement {
  const select = h("select", {});
  const fill = (formats: UploadFormat[]): void => {
    options(select, [{ value: "auto", label: "automatic" }, ...formats.map((f) => ({ value: f.name, label: f.name }))]);
    for (const f of formats) select.querySelector(`option[value="${CSS.escape(f.name)}"]`)?.setAttribute("title", f.summary);
  };
  fill([]);
  ctx.client.uploadFormats().then(fill, () => undefined);  // without the list: automatic only
  return select;
}

/** A map as the map selects name it. */
export function mapLabel(m: MapEntry): string {
  return `${m.title || m.name}${m.georeferenced ? "" : " (not georeferenced)"}`;
}

/** Where a recording came from, and when (two uploads of one file differ by this). */
function origin(r: RecordingRow): string {
  if (r.origin === "bundled") return "demo";
  const when = r.created_at != null ? ` ${new Date(r.created_at * 1000).toLocaleString(undefined, { dateStyle: "short", timeStyle: "short" })}` : "";
  return `${r.origin === "live" ? "live" : "uploaded"}${when}`;
}

/** A select of the maps (with "no map"); changes call ``onChange``. */
/** The map picker; ``shown`` is the map the view shows (default: the one selected). */
export function mapPicker(ctx: Context, onChange: (id: string | null) => void, shown: () => string | null = () => ctx.mapId): HTMLElement {
  const select = h("select", {});
  const render = (): void =>
    options(select, [{ value: "", label: "(no floor plan)" }, ...ctx.maps.map((m) => ({ value: m.id, label: mapLabel(m) }))], shown() ?? "");
  select.addEventListener("change", () => onChange(select.value || null));
  ctx.on("maps", render);
  ctx.on("selection", render);
  render();
  return labelled("Map", select);
}

/** ``select`` offers ``first`` (the value "") and the saved profiles (by id, labelled with
 * ``prefix`` and the name), keeping its choice unless ``selected`` is given. */
export function profileOptions(select: HTMLSelectElement, ctx: Context, first: string, { selected, prefix = "" }: { selected?: string; prefix?: string } = {}): void {
  options(select, [{ value: "", label: first }, ...ctx.profiles.map((p) => ({ value: p.id, label: `${prefix}${p.name}` }))], selected);
}

/** The settings profile analyses start from: the default preset or a stored profile; it
 * follows the recording (its walker's profile) until the operator picks one. */
export function profilePicker(ctx: Context): HTMLElement {
  const select = h("select", {});
  const render = (): void => profileOptions(select, ctx, "(default preset)", { selected: ctx.profileId ?? "" });
  select.addEventListener("change", () => ctx.selectProfile(select.value || null));
  ctx.on("profiles", render);
  ctx.on("selection", render);
  render();
  return labelled("Settings", select);
}

export function mapExtent(doc: MapDoc): Bounds {
  const [w, hgt] = doc.image_size_px;
  const x0 = -doc.origin_px[0] * doc.metres_per_pixel;
  const y1 = doc.origin_px[1] * doc.metres_per_pixel;
  return { xmin: x0, xmax: x0 + w * doc.metres_per_pixel, ymin: y1 - hgt * doc.metres_per_pixel, ymax: y1 };
}

export function legend(): HTMLElement {
  return h(
    "ul",
    { className: "legend", "aria-label": "Legend" },
    ...(["low", "medium", "high"] as const).map((l, i) => h("li", {}, h("span", { className: "swatch", style: `background:${LEVEL_COLOURS[i]}` }), `disturbance ${l}`)),
  );
}

/** The map pane: a canvas view with floor plan, tracks, cursor and scale bar. */
export class MapPane {
  readonly element: HTMLElement;
  readonly view: CanvasView;
  readonly plan = new FloorPlanLayer();
  readonly tracks = new TrackLayer();
  readonly cursor = new CursorLayer();
  readonly scaleBar = new ScaleBarLayer();
  private mapId: string | null = null;
  /** The revision of the map shown: a newer one (edited in the Maps view) is reloaded. */
  private revision: number | null = null;
  private trackBounds: Bounds | null = null;

  constructor(
    private readonly ctx: Context,
    label: string,
    opts: { onClick?: (x: number, y: number) => void; onHover?: (p: [number, number] | null) => void; arrowKeysPan?: boolean } = {},
  ) {
    const host = h("div", { className: "map-host" });
    this.element = h("div", { className: "map-pane" }, host);
    this.view = new CanvasView(host, { label, ...opts });
    this.view.layers = [this.plan, this.tracks, this.cursor, this.scaleBar];
    this.element.append(zoomControls(this.view, () => this.fit(true)));
    ctx.on("maps", () => {
      const listed = ctx.maps.find((m) => m.id === this.mapId);
      if (listed && this.revision != null && listed.revision !== this.revision) void this.setMap(listed.id, true);
    });
  }

  /** Show the floor plan ``id`` (or none); ``reload`` brings a newer revision of the same. */
  /** The id of the map shown, or null. */
  get shownMapId(): string | null {
    return this.mapId;
  }

  async setMap(id: string | null, reload = false): Promise<void> {
    if (id === this.mapId && !reload) return;
    const same = id === this.mapId;
    this.mapId = id;
    this.revision = null;
    if (!id) {
      this.plan.doc = null;
      this.plan.image = null;
      this.scaleBar.north_deg = 0;
      this.fit();
      return;
    }
    try {
      const { entry, image } = await this.ctx.mapWithImage(id);
      if (this.mapId !== id) return;
      this.revision = entry.revision;
      this.plan.doc = entry.doc;
      this.plan.image = image;
      this.scaleBar.north_deg = entry.doc?.north_deg ?? 0;
      if (same) this.view.invalidate();  // the same plan, redrawn where the operator looks
      else this.fit();
    } catch (e) {
      notify(`The map cannot be shown: ${describe(e)}`, "error");
    }
  }

  /** Tracks changed: remember their bounds for fitting, redraw. */
  tracksChanged(fit = false): void {
    let b: Bounds | null = null;
    for (const t of this.tracks.tracks) b = boundsOf(t.xs, t.ys, b);
    const grew = JSON.stringify(b) !== JSON.stringify(this.trackBounds);
    this.trackBounds = b;
    if (fit || grew) this.fit(fit);
    this.view.invalidate();
  }

  fit(force = false): void {
    const planBounds = this.plan.doc ? mapExtent(this.plan.doc) : null;
    const b = this.trackBounds ? grown(this.trackBounds, TRACK_MARGIN_M) : planBounds;
    this.view.fit(b ?? { xmin: -10, ymin: -10, xmax: 10, ymax: 10 }, force, LABEL_ROOM_PX);
  }
}

