// Results: the thesis's Table 4.2 for every stored walk with ground truth (a simulated
// walk's truth, or declared waypoints), each analysed by the server with the settings
// chosen: by default each walk with its walker's profile, as the thesis fitted k per
// walker; or one profile, or the default preset, for all. With it, both magnetic
// detectors' found / false-alarm rates on the simulated walks. Exported as CSV.
import type { Context } from "../context";
import { download } from "../export/export";
import { detectorText, meanRow, type ResultRow, resultRow, resultsCsv, scoredRecordings } from "../state/results";
import { button, describe, fmt, h, labelled, notify } from "../ui/dom";
import { profileOptions } from "./common";

/** The settings choice that runs every walk with its walker's profile. */
const EACH_WALKER = "@walker";

interface Line {
  readonly id: string;
  readonly walk: string;
  readonly settings: string;
  row: ResultRow | null;
  /** Why the walk has no row (an error, or no Table 4.2). */
  problem: string | null;
  done: boolean;
}

export class ResultsView {
  readonly element: HTMLElement;
  private choice = h("select", {});
  private onMap = h("input", { type: "checkbox" });
  private body = h("tbody", {});
  private foot = h("tfoot", {});
  private state = h("p", { className: "muted small", "aria-live": "polite", "aria-label": "Results state" });
  private lines: Line[] = [];
  /** Counts runs: the answers of an older one are dropped. */
  private run = 0;
  private shown = "";
  /** The settings chosen (a profile id, "" for the default preset, or EACH_WALKER). */
  private chosen = EACH_WALKER;

  constructor(private readonly ctx: Context) {
    const fill = (): void => {
      profileOptions(this.choice, ctx, "(default preset)", { prefix: "profile: " });
      this.choice.prepend(h("option", { value: EACH_WALKER }, "each walk's walker profile"));
      // the choice stays, unless its profile is gone
      if (![...this.choice.options].some((o) => o.value === this.chosen)) this.chosen = EACH_WALKER;
      this.choice.value = this.chosen;
    };
    ctx.on("profiles", () => {
      fill();
      if (!this.element.hidden) void this.refresh();
    });
    ctx.on("recordings", () => {
      if (!this.element.hidden) void this.refresh();
    });
    fill();
    this.choice.addEventListener("change", () => {
      this.chosen = this.choice.value;
      void this.refresh();
    });
    this.onMap.addEventListener("change", () => void this.refresh());
    ctx.on("maps", () => {
      if (!this.element.hidden && this.onMap.checked) void this.refresh();
    });
    const head = h(
      "thead",
      {},
      h(
        "tr",
        {},
        ...["Walk", "Settings", "Walked", "Estimated", "Distance error", "Max position error", "Max error / walked", "Mean waypoint error", "Rate detector: found / false alarms", "m2 detector: found / false alarms"].map((c) => h("th", { scope: "col" }, c)),
      ),
    );
    const side = h(
      "aside",
      { className: "side" },
      h(
        "section",
        { className: "panel" },
        h("h2", {}, "Settings"),
        h("p", { className: "muted small" }, "Each walk is analysed by the server, as `pdr analyze` would: with its walker's profile (the thesis fitted k per walker), or with one profile or the default preset for all."),
        labelled("Analyse with", this.choice),
        h("label", { className: "check" }, this.onMap, "On the walk's own map: matched to its walls (map matching), with its north"),
        this.state,
        button("Export CSV", () => this.exportCsv()),
      ),
    );
    this.element = h(
      "section",
      { className: "view two-col", "aria-label": "Results" },
      side,
      h(
        "div",
        { className: "main" },
        h("h2", {}, "Results against ground truth (Table 4.2)"),
        h("table", { className: "results", "aria-label": "Table 4.2 of every walk with ground truth" }, head, this.body, this.foot),
        h("p", { className: "muted small" }, "Distance error: estimated against walked. Max position error: the largest distance from the true position at a step's end (simulated walks) or at a declared waypoint, also as a share of the distance walked, as in the thesis. Detectors (simulated walks): disturbed steps flagged / clean steps flagged."),
      ),
    );
  }

  show(): void {
    void this.refresh();
  }

  hide(): void {}

  /** The map a walk runs on: its own (its truth's site), when map matching is asked for. */
  private mapFor(id: string): string | null {
    return this.onMap.checked ? this.ctx.siteMap(id) : null;
  }

  /** The profile a walk runs with: the one it fits (its walker's, or a live session's:
   * ``ctx.walkerProfile``), the one chosen, or none (the preset). */
  private profileFor(recordingId: string): { id: string | null; label: string } {
    const v = this.choice.value;
    const id = v === EACH_WALKER ? this.ctx.walkerProfile(recordingId) : v;
    const p = this.ctx.profiles.find((q) => q.id === id);
    return p ? { id: p.id, label: `profile: ${p.name}` } : { id: null, label: "(default preset)" };
  }

  /** Analyse every scored walk with the settings chosen (unless that is what is shown). */
  private async refresh(): Promise<void> {
    // each walk with the profile and the map it runs with, decided once for the run
    const plans = scoredRecordings(this.ctx.recordings).map((r) => ({ r, profile: this.profileFor(r.id), map: this.mapFor(r.id) }));
    // a profile saved again (a new k) or a map edited is another table
    const key = `${this.choice.value}|${plans.map(({ r, profile, map }) => `${r.id}:${this.ctx.profileKey(profile.id)}:${map ?? ""}:${this.ctx.mapRevision(map)}`).join(",")}`;
    if (key === this.shown) return;
    this.shown = key;
    const run = ++this.run;
    this.lines = plans.map(({ r, profile, map }) => {
      const label = map ? `${profile.label}, on ${this.ctx.maps.find((m) => m.id === map)?.name ?? "its map"}` : profile.label;
      return { id: r.id, walk: r.name, settings: label, row: null, problem: null, done: false };
    });
    this.render();
    if (!plans.length) {
      this.state.textContent = "No stored walk has ground truth: upload a simulated walk with its truth, or a recording that declares waypoints.";
      return;
    }
    for (const [i, { r, profile, map }] of plans.entries()) {
      this.state.textContent = `Analysing ${i + 1} of ${plans.length}…`;
      const line = this.lines[i]!;
      try {
        // through the page's cache, which knows a profile's contents and a map's revision
        const analysis = await this.ctx.analysis(r.id, { ...(profile.id ? { profile: profile.id } : {}), ...(map ? { map } : {}) });
        if (run !== this.run) return;
        line.row = resultRow(analysis);
        if (!line.row) line.problem = "no Table 4.2 (no truth to score against)";
      } catch (e) {
        if (run !== this.run) return;
        line.problem = `not analysed: ${describe(e)}`;
        this.shown = ""; // asked again when the view is shown or the choice changes
      }
      line.done = true;
      this.render();
    }
    const scored = this.lines.filter((l) => l.row).length;
    this.state.textContent = `${scored} of ${plans.length} walks scored.`;
  }

  private render(): void {
    const pct = (v: number): string => `${(100 * v).toFixed(1)} %`;
    this.body.replaceChildren(
      ...this.lines.map((l) => {
        const r = l.row;
        const cells: (string | HTMLElement)[] = r
          ? [fmt(r.walked_m, 1, "m"), fmt(r.estimated_m, 1, "m"), pct(Math.abs(r.distance_error_rate)), fmt(r.max_position_error_m, 1, "m"), pct(r.max_position_error_rate), r.mean_error_m === null ? "" : fmt(r.mean_error_m, 2, "m"), detectorText(r.rate), detectorText(r.m2)]
          : [h("span", { className: l.problem ? "error" : "muted" }, l.problem ?? (l.done ? "" : "analysing…"))];
        return h("tr", { "data-recording": l.id }, h("th", { scope: "row" }, l.walk), h("td", {}, l.settings), ...cells.map((c, i) => h("td", r ? {} : { colSpan: i === 0 ? 8 : 1 }, c)));
      }),
    );
    const rows = this.lines.flatMap((l) => (l.row ? [l.row] : []));
    const mean = meanRow(rows);
    this.foot.replaceChildren(
      ...(mean
        ? [h("tr", {}, h("th", { scope: "row" }, `mean of ${rows.length}`), h("td", {}), h("td", {}), h("td", {}), h("td", { "aria-label": "Mean distance error" }, pct(mean.distance_error_rate)), h("td", {}), h("td", { "aria-label": "Mean max error / walked" }, pct(mean.max_position_error_rate)), h("td", {}), h("td", {}), h("td", {}))]
        : []),
    );
  }

  private exportCsv(): void {
    const rows = this.lines.flatMap((l) => (l.row ? [{ walk: l.walk, settings: l.settings, row: l.row }] : []));
    if (!rows.length) return notify("No walk has been scored yet.", "error");
    download("table-4-2.csv", resultsCsv(rows), "text/csv");
  }
}
