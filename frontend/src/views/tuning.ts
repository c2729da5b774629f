// Tuning: every setting of the pipeline (generated from the settings JSON Schema) with its
// unit, default and range. A change re-runs the analysis; the new track is drawn over the
// baseline's with the metric deltas (steps, distance, errors against ground truth). The
// operator's edits are kept as a partial tree over the baseline, so that another recording
// or map re-runs with them. They can be saved as a named profile, and a profile (or a
// preset) loaded back.
import bundledSchema from "../api/settings.schema.json";
import { type AnalysisRequest, ApiError } from "../api/client";
import type { Analysis, SettingsTree } from "../api/types";
import { type Context, defaultRecording } from "../context";
import { trackFromSteps } from "../map/layers";
import { checkValue, fieldProblems, leaves, metricDeltas, type Overridden, overlay, overridden, rangeText, type SettingField, settingsFields, valueAt, withoutValue, withValue } from "../state/settings";
import { button, describe, fmt, h, labelled, markField, notify, options } from "../ui/dom";
import { profileNameProblem } from "../ui/text";
import { legend, MapPane, mapPicker } from "./common";
import { startOf } from "./replay";

const RERUN_DELAY_MS = 350;
/** What a georeferenced map imposes over the settings (backend/pdr/maps.py site_settings). */
const SET_BY_MAP = new Set(["tracking.north_deg", "compass.declination_deg"]);
/** ... and what a simulated walk's ground truth sets besides: how the board was worn. */
const SET_BY_TRUTH = new Set([...SET_BY_MAP, "mounting.preset", "mounting.matrix"]);

export class TuningView {
  readonly element: HTMLElement;
  private pane: MapPane;
  private fields: SettingField[] = settingsFields(bundledSchema);
  private baseline: Analysis | null = null;
  private tuned: Analysis | null = null;
  /** The edits the last re-run said the site overrode (a saved profile still holds them). */
  private ignored: readonly Imposed[] = [];
  /** The settings the baseline's site holds whatever is typed (its map's, its truth's). */
  private imposed: readonly Imposed[] = [];
  /** The operator's edits: a partial tree over whatever baseline is loaded. */
  private edits: SettingsTree = {};
  private inputs = new Map<string, HTMLInputElement | HTMLSelectElement>();
  private errors = new Map<string, HTMLElement>();
  /** Per field: why the last run did not use the operator's value. */
  private notes = new Map<string, HTMLElement>();
  /** Fields whose text was refused (by the checks or the server), and why. */
  private invalid = new Map<string, string>();
  /** ... of which the server refused: the next run checks them again. */
  private serverMarked = new Set<string>();
  private form = h("div", { className: "settings-form" });
  private deltas = h("div", {});
  private status = h("p", { className: "muted", role: "status", "aria-label": "Run status" });
  /** What the last run (or baseline) did, as the status says it. */
  private runStatus = "";
  private recording = h("select", {});
  private profile = h("select", {});
  private profileName = h("input", { type: "text", maxlength: 80, placeholder: "e.g. pocket walks" });
  private timer = 0;
  private runToken = 0;
  private active = false;
  private loadedKey = "";
  /** A baseline is on its way: a re-run waits for it (and it re-runs the edits). */
  private loading = false;
  /** Whether the operator picked the starting point here (else it follows the context). */
  private startChosen = false;

  constructor(private readonly ctx: Context) {
    // edits not saved as a profile are lost with the page: the browser asks first
    window.addEventListener("beforeunload", (event) => {
      if (Object.keys(this.edits).length) event.preventDefault();
    });
    this.pane = new MapPane(ctx, "Tuning map");
    const fillRecordings = (): void => options(this.recording, ctx.recordings.map((r) => ({ value: r.id, label: r.name })), ctx.recordingId ?? undefined);
    const fillProfiles = (): void =>
      options(
        this.profile,
        [
          { value: "preset:default", label: "preset: default" },
          { value: "preset:thesis", label: "preset: thesis" },
          ...ctx.profiles.map((p) => ({ value: `profile:${p.id}`, label: `profile: ${p.name}` })),
        ],
      );
    // until the operator picks a starting point here, it is the one Replay analyses with
    // (the recording's walker's profile, or the one chosen there)
    const followContext = (): void => {
      if (this.startChosen) return;
      const value = ctx.profileId ? `profile:${ctx.profileId}` : "preset:default";
      if (this.profile.value === value) return;
      this.profile.value = value;
      const p = this.selectedProfile();
      if (p) this.profileName.value = p.name;
    };
    ctx.on("recordings", fillRecordings);
    ctx.on("selection", fillRecordings);
    ctx.on("profiles", fillProfiles);
    ctx.on("profiles", followContext);
    ctx.on("selection", followContext);
    fillRecordings();
    fillProfiles();
    followContext();
    this.recording.addEventListener("change", () => ctx.select(this.recording.value || null));
    this.profile.addEventListener("change", () => {
      this.startChosen = true;
      const p = this.selectedProfile();
      if (p) this.profileName.value = p.name;
      // another starting point: the edits were made over the last one
      this.discardEdits();
      void this.loadBaseline(true);
    });
    ctx.on("selection", () => {
      if (this.active) void this.loadBaseline();
    });
    const side = h(
      "aside",
      { className: "side" },
      h(
        "section",
        { className: "panel", "aria-label": "Tuning inputs" },
        h("h2", {}, "Tune"),
        labelled("Recording", this.recording),
        mapPicker(ctx, (id) => ctx.select(ctx.recordingId, id)),
        labelled("Start from", this.profile, "a preset or a saved profile"),
        button("Reset to baseline", () => this.reset()),
      ),
      h("section", { className: "panel", "aria-label": "Metric deltas" }, h("h2", {}, "Baseline → tuned"), this.status, this.deltas),
      h(
        "section",
        { className: "panel", "aria-label": "Save profile" },
        h("h2", {}, "Profile"),
        labelled("Profile name", this.profileName),
        h("div", { className: "row" }, button("Save profile", () => void this.save(), { className: "primary" }), button("Delete profile", () => void this.remove())),
      ),
    );
    this.element = h(
      "section",
      { className: "view two-col tuning", "aria-label": "Tuning" },
      side,
      h(
        "div",
        { className: "main" },
        h("h2", {}, "Tuning"),
        this.pane.element,
        h("ul", { className: "legend" }, h("li", {}, h("span", { className: "swatch dashed" }), "baseline"), h("li", {}, "tuned, by disturbance level:")),
        legend(),
        h("h3", {}, "Settings"),
        this.form,
      ),
    );
    this.renderForm();
  }

  show(): void {
    this.active = true;
    const first = defaultRecording(this.ctx.recordings);
    if (!this.ctx.recordingId && first) this.ctx.select(first.id);
    void this.ctx.client
      .settingsSchema()
      .then((schema) => {
        const fields = settingsFields(schema);
        if (fields.length && JSON.stringify(fields) !== JSON.stringify(this.fields)) {
          this.fields = fields;
          this.renderForm();
          this.fillForm();
        }
      })
      .catch(() => undefined);
    void this.loadBaseline();
    this.pane.view.invalidate();
  }

  hide(): void {
    this.active = false;
  }

  private selectedProfile() {
    const v = this.profile.value;
    return v.startsWith("profile:") ? (this.ctx.profiles.find((p) => p.id === v.slice(8)) ?? null) : null;
  }

  private baseRequest(): AnalysisRequest {
    const v = this.profile.value;
    if (v.startsWith("profile:")) return this.ctx.request({ profile: v.slice(8) });
    return this.ctx.request({ profile: undefined, settings: { preset: v.slice(7) || "default" } });
  }

  private async loadBaseline(force = false): Promise<void> {
    const id = this.ctx.recordingId;
    const key = `${id} ${this.ctx.mapId} ${this.ctx.mapRevision()} ${this.profile.value} ${this.ctx.profileKey(this.selectedProfile()?.id)}`;
    if (!force && key === this.loadedKey) return;
    this.loadedKey = key;
    void this.pane.setMap(this.ctx.mapId);
    if (!id) {
      this.setStatus("Pick a recording.");
      return;
    }
    const token = ++this.runToken;
    clearTimeout(this.timer);
    this.loading = true;
    this.setStatus("Analysing the baseline…");
    try {
      const a = await this.ctx.analysis(id, this.baseRequest());
      if (token !== this.runToken) return;
      this.loading = false;
      this.baseline = a;
      this.tuned = a;
      this.imposed = imposedOn(this.baseRequest(), a);
      this.fillForm();
      this.draw(true);
      this.showDeltas();
      // trying one tuning on several recordings: the edits follow to the new baseline
      if (Object.keys(this.edits).length) void this.rerun();
      else this.setStatus("Change a setting to re-run the analysis.");
    } catch (e) {
      if (token !== this.runToken) return;
      this.loading = false;
      this.setStatus(`The analysis failed: ${describe(e)}`);
    }
  }

  /** The baseline's request with the edits over its preset or profile. */
  private tunedRequest(): AnalysisRequest {
    const v = this.profile.value;
    if (v.startsWith("profile:")) return this.ctx.request({ profile: v.slice(8), settings: this.edits });
    return this.ctx.request({ profile: undefined, settings: { ...this.edits, preset: v.slice(7) || "default" } });
  }

  private renderForm(): void {
    this.inputs.clear();
    this.errors.clear();
    this.notes.clear();
    this.invalid.clear();
    this.serverMarked.clear();
    const groups = new Map<string, SettingField[]>();
    for (const f of this.fields) groups.set(f.group, [...(groups.get(f.group) ?? []), f]);
    const table = h(
      "table",
      { className: "settings", "aria-label": "Settings" },
      h("thead", {}, h("tr", {}, h("th", {}, "setting"), h("th", {}, "value"), h("th", {}, "unit"), h("th", {}, "default"), h("th", {}, "range"), h("th", {}, "meaning"))),
    );
    for (const [group, fields] of groups) {
      const body = h("tbody", {}, h("tr", { className: "group" }, h("th", { colspan: 6, scope: "rowgroup" }, `${group} — ${fields[0]!.groupTitle}`)));
      for (const f of fields) body.append(this.row(f));
      table.append(body);
    }
    this.form.replaceChildren(table);
  }

  private row(f: SettingField): HTMLElement {
    const id = `setting-${f.path.replace(/\./g, "-")}`;
    let control: HTMLInputElement | HTMLSelectElement;
    if (f.kind === "choice") {
      control = h("select", { id });
      options(control, f.choices.map((c) => ({ value: c, label: c })));
    } else if (f.kind === "flag") control = h("input", { id, type: "checkbox" });
    else if (f.kind === "fixed") control = h("input", { id, type: "text", readonly: true, className: "fixed" });
    else control = h("input", { id, type: "text", inputmode: f.integer ? "numeric" : "decimal", size: 9, placeholder: f.kind === "optional-number" ? "auto" : "" });
    const error = h("small", { className: "error", id: `${id}-error` });
    const note = h("small", { className: "muted imposed", id: `${id}-note` });
    control.setAttribute("aria-describedby", `${id}-error ${id}-note`);
    control.addEventListener("change", () => this.changed(f));
    if (control instanceof HTMLInputElement && control.type === "text") control.addEventListener("input", () => this.changed(f, true));
    this.inputs.set(f.path, control);
    this.errors.set(f.path, error);
    this.notes.set(f.path, note);
    // null: a number the pipeline finds itself ("auto"), or nothing (mounting.matrix: none)
    const def = f.default === null ? (f.kind === "optional-number" ? "auto" : "none") : typeof f.default === "object" ? "(matrix)" : String(f.default);
    return h(
      "tr",
      {},
      h("th", { scope: "row" }, h("label", { for: id }, f.path)),
      h("td", {}, control, error, note),
      h("td", { className: "unit" }, f.unit),
      h("td", { className: "default" }, def),
      h("td", { className: "range" }, rangeText(f)),
      h("td", { className: "meaning" }, f.description),
    );
  }

  private fillForm(): void {
    if (!this.baseline) return;
    this.showOverridden([]);
    const tree = overlay(this.baseline.settings, this.edits);
    for (const f of this.fields) {
      const control = this.inputs.get(f.path);
      if (!control) continue;
      // a refused text stays, with its error, until the operator corrects it
      if (this.invalid.has(f.path) && !this.serverMarked.has(f.path)) continue;
      const v = valueAt(tree, f.path);
      if (control instanceof HTMLInputElement && control.type === "checkbox") control.checked = Boolean(v);
      else control.value = v == null ? "" : typeof v === "object" ? JSON.stringify(v) : String(v);
      this.unmark(f.path);
      control.closest("tr")?.classList.toggle("changed", valueAt(this.edits, f.path) !== undefined);
    }
  }

  private discardEdits(): void {
    this.edits = {};
    this.ignored = [];
    for (const path of [...this.invalid.keys()]) this.unmark(path);
  }

  private changed(f: SettingField, typingNow = false): void {
    if (!this.baseline) return;
    const control = this.inputs.get(f.path)!;
    const raw = control instanceof HTMLInputElement && control.type === "checkbox" ? control.checked : control.value;
    const checked = checkValue(f, raw);
    if (!checked.ok) return this.mark(f.path, checked.error);
    this.unmark(f.path);
    // what the server refused is checked again by the run this change starts
    this.unmarkServer();
    this.notes.get(f.path)!.textContent = "";
    // back at the baseline's value is no edit: the next baseline's value holds there
    const same = JSON.stringify(valueAt(this.baseline.settings, f.path)) === JSON.stringify(checked.value);
    this.edits = same ? withoutValue(this.edits, f.path) : withValue(this.edits, f.path, checked.value);
    control.closest("tr")?.classList.toggle("changed", !same);
    clearTimeout(this.timer);
    this.timer = window.setTimeout(() => void this.rerun(), typingNow ? RERUN_DELAY_MS * 2 : RERUN_DELAY_MS);
  }

  private mark(path: string, message: string, byServer = false): void {
    const control = this.inputs.get(path);
    if (!control) return;
    markField(control, this.errors.get(path), message);
    this.invalid.set(path, message);
    if (byServer) this.serverMarked.add(path);
    this.showStatus();
  }

  private unmark(path: string): void {
    markField(this.inputs.get(path), this.errors.get(path), null);
    const was = this.invalid.delete(path);
    this.serverMarked.delete(path);
    if (was) this.showStatus();
  }

  private setStatus(text: string): void {
    this.runStatus = text;
    this.showStatus();
  }

  /** The last run's status, then the values refused here, which no run uses (the server's
   * refusals the status says already). */
  private showStatus(): void {
    const refused = [...this.invalid].filter(([path]) => !this.serverMarked.has(path)).map(([path, why]) => ({ path, text: this.inputs.get(path)?.value.trim() ?? "", why }));
    const shown = this.tuned && this.tuned !== this.baseline ? "the last run" : "the baseline";
    this.status.textContent = refused.length ? `${this.runStatus} ${notAppliedText(refused, shown)}`.trim() : this.runStatus;
  }

  private unmarkServer(): void {
    for (const path of [...this.serverMarked]) this.unmark(path);
  }

  /** Mark the rows a refusal names (the status or notice says the rest). */
  private markRefusal(e: unknown): void {
    if (!(e instanceof ApiError)) return;
    for (const [path, message] of fieldProblems(e.problem, this.fields)) this.mark(path, message, true);
  }

  private async rerun(): Promise<void> {
    const id = this.ctx.recordingId;
    if (!id || !this.baseline || this.loading) return;
    const token = ++this.runToken;
    const changes = this.edits;
    const request = this.tunedRequest();
    this.setStatus(Object.keys(changes).length ? "Re-running the analysis…" : "Back at the baseline.");
    try {
      const a = Object.keys(changes).length ? await this.ctx.analysis(id, request) : this.baseline;
      if (token !== this.runToken) return;
      this.tuned = a;
      this.draw(false);
      this.showDeltas();
      // say only what took effect: the site's values hold over some edits
      const ignored = overridden(changes, a.settings).map((o) => ({ ...o, by: imposedBy(o.path, request, a) }));
      this.showOverridden(ignored);
      this.setStatus(Object.keys(changes).length ? runText(changes, ignored) : "Back at the baseline.");
    } catch (e) {
      if (token !== this.runToken) return;
      this.showOverridden([]);
      this.setStatus(`Refused: ${describe(e)}`);
      this.markRefusal(e);
    }
  }

  /** Mark the edits the site overrode (and keep them, for the save note), and before any
   * edit the values the site sets on this recording. */
  private showOverridden(ignored: readonly Imposed[]): void {
    this.ignored = ignored;
    for (const note of this.notes.values()) note.textContent = "";
    for (const o of this.imposed) {
      const note = this.notes.get(o.path);
      if (note) note.textContent = `${imposedText(o)} (an edit here is kept for a profile, not used on this recording)`;
    }
    for (const o of ignored) {
      const note = this.notes.get(o.path);
      if (note) note.textContent = imposedText(o);
    }
  }

  private draw(fit: boolean): void {
    const tracks = [];
    if (this.baseline) {
      const base = trackFromSteps(this.baseline.steps, startOf(this.baseline));
      base.colour = "#6b7280";
      base.dash = [6, 4];
      base.width = 2;
      tracks.push(base);
    }
    if (this.tuned && this.tuned !== this.baseline) {
      const t = trackFromSteps(this.tuned.steps, startOf(this.tuned));
      t.markers = true;
      tracks.push(t);
    }
    this.pane.tracks.tracks = tracks;
    this.pane.tracksChanged(fit);
  }

  private showDeltas(): void {
    if (!this.baseline || !this.tuned) return;
    const rows = metricDeltas(this.baseline, this.tuned);
    const digits = (label: string): number => (label === "steps" || label.includes("candidates") || label.includes("disturbed") ? 0 : 2);
    this.deltas.replaceChildren(
      h(
        "table",
        { className: "deltas", "aria-label": "Metric deltas" },
        h("thead", {}, h("tr", {}, h("th", {}, "metric"), h("th", {}, "baseline"), h("th", {}, "tuned"), h("th", {}, "Δ"))),
        h(
          "tbody",
          {},
          ...rows.map((r) =>
            h(
              "tr",
              {},
              h("th", { scope: "row" }, `${r.label}${r.unit ? ` (${r.unit})` : ""}`),
              h("td", {}, fmt(r.before, digits(r.label))),
              h("td", {}, r.label === "steps" ? h("output", { "aria-label": "Tuned steps" }, fmt(r.after, 0)) : fmt(r.after, digits(r.label))),
              h("td", { className: r.verdict ?? "", title: r.verdict ?? "" }, r.delta == null ? "–" : `${r.delta > 0 ? "+" : ""}${fmt(r.delta, digits(r.label))}${r.verdict ? ` (${r.verdict})` : ""}`),
            ),
          ),
        ),
      ),
    );
  }

  private reset(): void {
    if (!this.baseline) return;
    this.discardEdits();
    this.showOverridden([]);
    clearTimeout(this.timer);
    // a re-run on its way is for the edits just dropped (a baseline on its way is kept)
    if (!this.loading) this.runToken++;
    this.tuned = this.baseline;
    this.fillForm();
    this.draw(false);
    this.showDeltas();
    this.setStatus("Back at the baseline.");
  }

  private async save(): Promise<void> {
    const name = this.profileName.value.trim();
    const badName = profileNameProblem(name);
    if (badName) return notify(badName, "error");
    if (!this.baseline) return notify("Nothing to save yet: pick a recording.", "error");
    // the tree holds the last valid value of a refused field: saving it would save what
    // the operator no longer sees
    const bad = this.fields.find((f) => this.invalid.has(f.path));
    if (bad) {
      this.inputs.get(bad.path)?.focus();
      return notify(`Not saved: ${bad.path} ${this.invalid.get(bad.path)!}. Correct it or reset to the baseline.`, "error");
    }
    const settings = this.profileSettings();
    if (!settings) return notify("Not saved: the profile this started from is gone; pick a preset or a profile.", "error");
    const existing = this.ctx.profileNamed(name);
    if (existing && !window.confirm(`Replace the saved profile ${name} with these settings? What it holds now (a walker's calibration, a site's settings) is lost; give another name to keep it.`)) {
      return notify(`Not saved: the profile ${name} is kept as it was.`, "info");
    }
    const unused = this.ignored.filter((o) => valueAt(this.edits, o.path) !== undefined);
    try {
      const row = await this.ctx.client.saveProfile(name, settings, existing?.id);
      this.startChosen = true;
      await this.ctx.refreshProfiles();
      this.profile.value = `profile:${row.id}`;
      this.discardEdits(); // the profile holds them now
      notify(`Saved profile ${row.name}${savedUnusedText(unused)}`);
      void this.loadBaseline(true);
    } catch (e) {
      this.markRefusal(e);
      notify(`The profile was not saved: ${describe(e)}`, "error");
    }
  }

  /** What a profile saved now holds: the edits over the chosen preset or profile. Not the
   * baseline's resolved settings: they carry what the site imposed (the map's or the
   * truth's north and declination, the truth's mounting), which would corrupt another
   * recording the profile is applied to. Null: the chosen profile is no longer listed. */
  private profileSettings(): SettingsTree | null {
    const v = this.profile.value;
    if (!v.startsWith("profile:")) return { ...this.edits, preset: v.slice(7) || "default" };
    const p = this.selectedProfile();
    return p ? overlay(p.settings, this.edits) : null;
  }

  private async remove(): Promise<void> {
    const p = this.selectedProfile();
    if (!p) return notify("Pick a saved profile to delete.", "error");
    if (!window.confirm(`Delete the saved profile ${p.name}? Handsets running with it keep its settings until they are given others; recordings are not affected.`)) return;
    try {
      await this.ctx.client.deleteProfile(p.id);
      this.startChosen = true;
      await this.ctx.refreshProfiles();
      this.profile.value = "preset:default";
      this.discardEdits();
      notify(`Deleted profile ${p.name}`);
      void this.loadBaseline(true);
    } catch (e) {
      notify(`The profile was not deleted: ${describe(e)}`, "error");
    }
  }
}

interface Imposed extends Overridden {
  /** Who set the value used: "the map", "the ground truth". */
  readonly by: string;
}

/** Who imposed a value over the operator's: the map its north and declination (laid last),
 * else the recording's ground truth (its site and the device's mounting). */
function imposedBy(path: string, request: AnalysisRequest, a: Analysis): string {
  if (request.map && SET_BY_MAP.has(path)) return "the map";
  return a.truth ? "the ground truth" : "the server";
}

/** The values the site of the baseline ``a`` sets, whatever the request's settings: the
 * map's north and declination, a ground truth's site and mounting. */
function imposedOn(request: AnalysisRequest, a: Analysis): Imposed[] {
  const paths = a.truth ? SET_BY_TRUTH : request.map ? SET_BY_MAP : new Set<string>();
  return [...paths].flatMap((path) => {
    const effective = valueAt(a.settings, path);
    return effective === undefined || effective === null ? [] : [{ path, requested: effective, effective, by: imposedBy(path, request, a) }];
  });
}

function imposedText(o: Imposed): string {
  return `set by ${o.by}: ${typeof o.effective === "string" ? o.effective : JSON.stringify(o.effective)}`;
}

/** The status after a re-run: the edits that took effect, and those the site overrode. */
function runText(changes: SettingsTree, ignored: readonly Imposed[]): string {
  const used = ignored.reduce((tree, o) => withoutValue(tree, o.path), changes);
  const head = Object.keys(used).length ? `Re-run with ${describeChanges(used)}.` : "Re-run, but none of the changes took effect.";
  return ignored.length ? `${head} Not used: ${ignored.map((o) => `${o.path} (${imposedText(o)})`).join(", ")}.` : head;
}

/** What a saved profile holds that this recording's site overrode: the profile applies it
 * wherever nothing sets it (another map may not). */
function savedUnusedText(unused: readonly Imposed[]): string {
  if (!unused.length) return "";
  const parts = unused.map((o) => `${o.path} = ${JSON.stringify(o.requested)} (${o.by} sets ${JSON.stringify(o.effective)} here)`);
  return `. It holds ${parts.join(", ")} as typed: where no map or ground truth sets ${unused.length > 1 ? "them" : "it"}, ${unused.length > 1 ? "they apply" : "it applies"}.`;
}

/** The values refused here, and what the map and the deltas show instead. */
function notAppliedText(refused: readonly { path: string; text: string; why: string }[], shown: string): string {
  const parts = refused.map((r) => `${r.path} = ${r.text} (${r.why})`);
  return `Not applied: ${parts.join(", ")}; the map and the deltas still show ${shown}.`;
}

function describeChanges(changes: SettingsTree): string {
  const parts = leaves(changes).map(([path, v]) => `${path} = ${JSON.stringify(v)}`);
  return parts.slice(0, 4).join(", ") + (parts.length > 4 ? ` and ${parts.length - 4} more` : "");
}
