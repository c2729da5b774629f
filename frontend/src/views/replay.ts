// Replay and analysis: pick or upload a recording; the timeline plays it through the
// server's replay socket (or, without one, in the browser), the map shows the track
// coloured by disturbance level with step markers, and three plots share the time cursor:
// vertical acceleration with step candidates, headings, and the disturbance detectors
// against their thresholds. With ground truth, the Table 4.2 row.
import { wsUrl } from "../api/client";
import { LocalReplay, summaryOf } from "../api/local";
import { SocketStream, type Stream } from "../api/stream";
import type { Analysis, Table42Row } from "../api/types";
import { type Context, defaultRecording } from "../context";
import { baseName, composePng, download, type PngPart, trackCsv, trackGeoJson } from "../export/export";
import { LEVEL_COLOURS, type Track, trackFromSteps } from "../map/layers";
import { joinSeries, TimePlot } from "../plots/timeplot";
import { initialReplay, positionAt, reduceReplay, type ReplayState, SPEEDS, speedLabel, stepSpeed } from "../state/replay";
import { Store } from "../state/store";
import { button, describe, fmt, h, labelled, notify, options, typing } from "../ui/dom";
import { counted } from "../ui/text";
import { legend, MapPane, mapPicker, profilePicker, recordingsPanel } from "./common";

const SERVER_REPLAY_TIMEOUT_MS = 4000;
/** The track's colours, as the map's legend names them. */
const LEVEL_LEGEND = (["low", "medium", "high"] as const).map((l, i) => ({ label: `disturbance ${l}`, colour: LEVEL_COLOURS[i]! }));

export class ReplayView {
  readonly element: HTMLElement;
  private pane: MapPane;
  private plots: TimePlot[] = [];
  private store = new Store<ReplayState, Parameters<typeof reduceReplay>[1][number]>(initialReplay, reduceReplay);
  private stream: Stream | null = null;
  private analysis: Analysis | null = null;
  /** The analysis's whole track (faint) and its hindsight track, built once per analysis. */
  private backdrop: Track[] = [];
  private readonly smoothedLegend = h(
    "ul",
    { className: "legend", "aria-label": "Smoothed track legend", style: "display:none" },
    h("li", {}, h("span", { className: "swatch dashed", style: `background:repeating-linear-gradient(90deg, ${SMOOTHED_COLOUR} 0 5px, transparent 5px 8px)` }), "map-matched with hindsight"),
  );
  private loadToken = 0;
  private active = false;
  private dragging = false;
  private statusAt = 0;
  private frame = 0;
  // controls
  private playButton = button("Play", () => this.toggle(), { "aria-label": "Play", className: "primary" });
  private slider = h("input", { type: "range", min: 0, max: 1, step: 0.01, value: 0, "aria-label": "Time", disabled: true, className: "timeline" });
  private timeOut = h("output", { "aria-label": "Replay time" }, "–");
  private speed = h("select", { "aria-label": "Speed" });
  private source = h("span", { className: "muted", "aria-label": "Replay source" });
  /** What the server dropped for this view (plot updates only; steps never are). */
  private dropped = h("span", { className: "muted", "aria-label": "Dropped updates" });
  private summary = h("div", { className: "summary" });
  private table = h("div", {});
  private notes = h("ul", { className: "notes" });
  private title = h("h2", {}, "Replay and analysis");
  private startX = h("input", { type: "text", inputmode: "decimal", size: 6 });
  private startY = h("input", { type: "text", inputmode: "decimal", size: 6 });
  private startHeading = h("input", { type: "text", inputmode: "decimal", size: 6 });
  private pickStart = button("Pick on map", () => this.pickStart.setAttribute("aria-pressed", String(this.pickStart.getAttribute("aria-pressed") !== "true")), { "aria-pressed": "false" });

  constructor(private readonly ctx: Context) {
    this.pane = new MapPane(ctx, "Track map", {
      onClick: (x, y) => this.mapClick(x, y),
      arrowKeysPan: true,
    });
    options(this.speed, SPEEDS.map((s) => ({ value: String(s), label: speedLabel(s) })), "1");
    this.speed.addEventListener("change", () => this.setSpeed(Number(this.speed.value)));
    this.slider.addEventListener("input", () => {
      this.dragging = true;
      const t = Number(this.slider.value);
      this.showTime(t);
      this.seek(t);
    });
    this.slider.addEventListener("change", () => {
      this.dragging = false;
    });
    const plotsBox = h("div", { className: "plots" });
    const accel = new TimePlot(plotsBox, {
      title: "Vertical acceleration: step extremes and candidates (m/s²)",
      label: "Vertical acceleration plot",
      axes: [{ scale: "acc", label: "m/s²" }],
      series: [
        { label: "signal", stroke: "#9ca3af", scale: "acc", width: 1 },
        { label: "Amax", stroke: "#1f6fb2", scale: "acc" },
        { label: "Amin", stroke: "#6b9bd1", scale: "acc" },
        { label: "step (Amax−Amin)", stroke: "#107a57", scale: "acc", points: true },
        { label: "rejected: too weak", stroke: "#d1293d", scale: "acc", points: true },
        { label: "rejected: too soon", stroke: "#e69a00", scale: "acc", points: true },
      ],
    });
    const headings = new TimePlot(plotsBox, {
      title: "Headings (deg, clockwise from the map's +y)",
      label: "Headings plot",
      axes: [{ scale: "deg", label: "deg", steps: [15, 30, 45, 90, 180, 360] }],
      height: 220, // room for a tick every 90° over a whole turn
      series: [
        { label: "compass", stroke: "#e69a00", scale: "deg", width: 1 },
        { label: "integrated gyro", stroke: "#7c3aed", scale: "deg", width: 1 },
        { label: "Kalman", stroke: "#111827", scale: "deg", width: 2 },
      ],
    });
    const dist = new TimePlot(plotsBox, {
      title: "Disturbance detectors against their thresholds",
      label: "Disturbance plot",
      axes: [
        { scale: "dps", label: "deg/s" },
        { scale: "uT", label: "µT" },
      ],
      series: [
        { label: "compass − gyro rate (deg/s)", stroke: "#1f6fb2", scale: "dps", points: false },
        { label: "|m| deviation (µT)", stroke: "#d1293d", scale: "uT" },
      ],
    });
    this.plots = [accel, headings, dist];
    for (const p of this.plots) p.onHover = (t) => this.hover(t);
    const exports = h(
      "div",
      { className: "row" },
      button("Export GeoJSON", () => this.exportGeoJson()),
      button("Export CSV", () => this.exportCsv()),
      button("Export PNG", () => void this.exportPng()),
    );
    const timeline = h(
      "div",
      { className: "timeline-bar", role: "group", "aria-label": "Timeline" },
      this.playButton,
      this.slider,
      this.timeOut,
      labelled("Speed", this.speed),
      this.source,
      this.dropped,
    );
    const startPanel = h(
      "section",
      { className: "panel", "aria-label": "Start" },
      mapPicker(ctx, (id) => ctx.select(ctx.recordingId, id)),
      profilePicker(ctx),
      h("div", { className: "row" }, labelled("Start x (m)", this.startX), labelled("Start y (m)", this.startY), labelled("Heading (deg)", this.startHeading)),
      h("div", { className: "row" }, button("Apply start", () => this.applyStart()), this.pickStart, button("Clear", () => this.clearStart())),
      h("small", { className: "muted" }, "Empty: the recording's own start (its first waypoint, else the origin) and the compass's heading."),
    );
    // a keyboard's way past the recordings list and the start fields (a dozen Tab stops)
    const skip = h("a", { href: "#", className: "skip-link", onclick: ((e: Event) => {
      e.preventDefault();
      this.playButton.focus();
    }) as EventListener }, "Skip to the timeline");
    const side = h(
      "aside",
      { className: "side" },
      skip,
      // the recording shown, picked again, is analysed again if it failed
      recordingsPanel(ctx, (id) => (id === ctx.recordingId ? void this.load() : ctx.select(id))),
      startPanel,
      h("section", { className: "panel", "aria-label": "Analysis summary" }, h("h2", {}, "Summary"), this.summary, this.table, this.notes),
      h("section", { className: "panel" }, h("h2", {}, "Export"), exports),
      h("p", { className: "muted small" }, "Keys: space play/pause · ←/→ seek 1 s (shift 10 s) · +/− speed · Home/End"),
    );
    this.element = h(
      "section",
      { className: "view two-col", "aria-label": "Replay and analysis" },
      side,
      h("div", { className: "main" }, this.title, timeline, this.pane.element, legend(), this.smoothedLegend, plotsBox),
    );
    this.store.subscribe((s, prev) => this.render(s, prev));
    ctx.on("selection", () => {
      if (this.active) void this.load();
    });
    document.addEventListener("keydown", (e) => this.onKey(e));
  }

  show(): void {
    this.active = true;
    const first = defaultRecording(this.ctx.recordings);
    if (!this.ctx.recordingId && first) this.ctx.select(first.id);
    else void this.load();
    this.pane.view.invalidate();
  }

  hide(): void {
    this.active = false;
    this.send({ type: "pause", version: 1 });
  }

  private loaded: string | null = null;

  private async load(): Promise<void> {
    const id = this.ctx.recordingId;
    const key = `${id} ${this.ctx.mapId} ${this.ctx.mapRevision()} ${JSON.stringify(this.ctx.request())} ${this.ctx.profileKey()}`;
    if (key === this.loaded) return;
    this.loaded = key;
    const token = ++this.loadToken;
    const previous = this.stream;
    this.stream = null;
    previous?.close();
    this.store.reset(initialReplay);
    this.smoothedLegend.style.display = "none";
    void this.pane.setMap(this.ctx.mapId);
    if (!id) {
      this.analysis = null;
      this.summary.replaceChildren(h("p", { className: "muted" }, "Pick a recording or upload one."));
      return;
    }
    const row = this.ctx.recording(id);
    this.title.textContent = `Replay and analysis: ${row?.name ?? id}`;
    this.summary.replaceChildren(h("p", { className: "muted", role: "status" }, "Analysing…"));
    try {
      const analysis = await this.ctx.analysis(id, this.ctx.request());
      if (token !== this.loadToken) return;
      this.analysis = analysis;
      this.showAnalysis(analysis);
      this.openStream(id, analysis, row?.name ?? id, token);
    } catch (e) {
      if (token !== this.loadToken) return;
      this.analysis = null;
      // nothing of the previous recording stays under this one's title, and picking it
      // again (the server back) tries again
      this.loaded = null;
      this.table.replaceChildren();
      this.notes.replaceChildren();
      this.backdrop = [];
      this.pane.tracks.tracks = [];
      this.pane.cursor.position = null;
      this.pane.tracksChanged();
      this.source.textContent = "";
      for (const p of this.plots) p.clear();
      this.summary.replaceChildren(h("p", { className: "error", role: "alert" }, `The analysis failed: ${describe(e)}. Pick the recording again to retry.`));
    }
  }

  private openStream(id: string, analysis: Analysis, name: string, token: number): void {
    const request = this.ctx.request();
    const inBrowser = (): LocalReplay => new LocalReplay(analysis, summaryOf(id, name, analysis));
    if (request.start || request.heading_deg != null) {
      // the replay socket takes a map and a profile, not a start or heading
      this.attach(inBrowser(), "replayed in the browser (with the start given here)");
      return;
    }
    const params = new URLSearchParams();
    if (request.map) params.set("map", request.map);
    if (request.profile) params.set("profile", request.profile);
    const query = params.size ? `?${params.toString()}` : "";
    const socket = new SocketStream(wsUrl(`/ws/replay/${encodeURIComponent(id)}${query}`), {
      reconnect: false,
      onOpen: (send) => send({ type: "speed", version: 1, value: Number(this.speed.value) }),
    });
    let opened = false;
    const fallback = (why: string): void => {
      if (opened || token !== this.loadToken || this.stream !== socket) return;
      socket.close();
      this.attach(inBrowser(), `replayed in the browser (${why})`);
    };
    const timer = setTimeout(() => fallback("the server's replay did not answer"), SERVER_REPLAY_TIMEOUT_MS);
    socket.onState((state, detail) => {
      if (state === "open") {
        opened = true;
        clearTimeout(timer);
      } else if (state === "failed") {
        clearTimeout(timer);
        fallback(detail || "no replay socket");
      } else if (state === "closed" && opened && token === this.loadToken && this.stream === socket) {
        this.resumeInBrowser(inBrowser(), detail || "closed");
      }
    });
    this.attach(socket, "replayed by the server");
  }

  /** The server's replay went away after it had started: go on in the browser, from the
   * same time and in the same state, and say so. */
  private resumeInBrowser(local: LocalReplay, why: string): void {
    const t = this.estimatedTime();
    const playing = this.store.state.status.state === "playing";
    this.attach(local, `replayed in the browser (the server's replay closed: ${why})`);
    queueMicrotask(() => {
      // after the replay's own start (its session message, queued first)
      local.send({ type: "seek", version: 1, t });
      if (playing) local.send({ type: "play", version: 1 });
    });
    notify(`The server's replay stopped (${why}); it goes on in the browser.`, "error");
  }

  private attach(stream: Stream, label: string): void {
    this.stream = stream;
    this.source.textContent = label;
    this.store.reset(initialReplay);
    stream.onMessage((m) => {
      if (this.stream === stream) {
        if (m.type === "status") {
          this.statusAt = performance.now();
          const target = this.seekTarget;
          // a status from before the last seek is stale: wait (up to 10 s) for the one that
          // confirms it, so that a slow catch-up never sends the cursor back
          if (target && (Math.abs(m.t - target.t) < 0.25 || this.statusAt - target.at > 10000)) {
            this.seekTarget = null;
            this.element.dataset.seeking = "false";
          }
        }
        this.store.dispatch(m);
      }
    });
    if (stream.kind === "browser") stream.send({ type: "speed", version: 1, value: Number(this.speed.value) });
  }

  private send(m: Parameters<Stream["send"]>[0]): void {
    this.stream?.send(m);
  }

  private toggle(): void {
    const st = this.store.state.status.state;
    this.send({ type: st === "playing" ? "pause" : "play", version: 1 });
  }

  private lastSeek = 0;
  private pendingSeek: ReturnType<typeof setTimeout> | null = null;
  /** Where the last seek asked to go, shown until the replay's status confirms it. */
  private seekTarget: { t: number; at: number } | null = null;

  private seek(t: number): void {
    const now = performance.now();
    this.seekTarget = { t, at: now };
    this.element.dataset.seeking = "true";
    if (this.pendingSeek) clearTimeout(this.pendingSeek);
    const go = (): void => {
      this.lastSeek = performance.now();
      this.send({ type: "seek", version: 1, t });
    };
    if (now - this.lastSeek > 120) go();
    else this.pendingSeek = setTimeout(go, 120);
  }

  /** The Speed select is the operator's choice, kept across recordings and replay
   * sources: every new stream is sent it when it opens, so statuses never set it. */
  private setSpeed(v: number): void {
    this.speed.value = String(v);
    this.send({ type: "speed", version: 1, value: v });
  }

  private startPoint(a: Analysis): [number, number] {
    return this.ctx.start ?? startOf(a);
  }

  private mapClick(x: number, y: number): void {
    if (this.pickStart.getAttribute("aria-pressed") !== "true") return;
    this.pickStart.setAttribute("aria-pressed", "false");
    this.startX.value = x.toFixed(2);
    this.startY.value = y.toFixed(2);
    this.applyStart();
  }

  private applyStart(): void {
    const x = this.startX.value.trim();
    const y = this.startY.value.trim();
    const hd = this.startHeading.value.trim();
    const start: [number, number] | null = x && y ? [Number(x), Number(y)] : null;
    const heading = hd ? Number(hd) : null;
    if ((start && !start.every(Number.isFinite)) || Boolean(x || y) !== Boolean(start) || (heading != null && !(Math.abs(heading) <= 360))) {
      return notify("The start needs both x and y in metres, and the heading degrees between −360 and 360.", "error");
    }
    this.ctx.setStart(start, heading);
  }

  private clearStart(): void {
    this.startX.value = this.startY.value = this.startHeading.value = "";
    this.ctx.setStart(null, null);
  }

  private onKey(e: KeyboardEvent): void {
    if (!this.active || typing(e) || e.altKey || e.ctrlKey || e.metaKey) return;
    const target = e.target as HTMLElement;
    const st = this.store.state.status;
    const t = this.estimatedTime();
    if (e.key === " " && !target.closest("button, a, [role=button]")) {
      e.preventDefault();
      this.toggle();
    } else if ((e.key === "ArrowLeft" || e.key === "ArrowRight") && !target.classList.contains("map-canvas")) {
      // on the timeline too: its own step (a hundredth of a second) moved nothing visible
      e.preventDefault();
      const d = (e.key === "ArrowLeft" ? -1 : 1) * (e.shiftKey ? 10 : 1);
      this.seek(Math.min(st.t_end, Math.max(st.t0, t + d)));
    } else if ((e.key === "+" || e.key === "=") && !target.classList.contains("map-canvas")) {
      e.preventDefault();
      this.setSpeed(stepSpeed(Number(this.speed.value), 1));
    } else if ((e.key === "-" || e.key === "_") && !target.classList.contains("map-canvas")) {
      e.preventDefault();
      this.setSpeed(stepSpeed(Number(this.speed.value), -1));
    } else if (e.key === "Home" && target !== this.slider) {
      e.preventDefault();
      this.seek(st.t0);
    } else if (e.key === "End" && target !== this.slider) {
      e.preventDefault();
      this.seek(st.t_end);
    }
  }

  /** The replay's time now: the last status, advanced by the speed while playing. */
  private estimatedTime(): number {
    const st = this.store.state.status;
    if (this.seekTarget) return this.seekTarget.t;
    if (st.state !== "playing" || st.speed === 0) return st.t;
    return Math.min(st.t_end, st.t + ((performance.now() - this.statusAt) / 1000) * st.speed);
  }

  private render(s: ReplayState, prev: ReplayState): void {
    const st = s.status;
    const problem = s.problems[s.problems.length - 1];
    if (problem && problem !== prev.problems[prev.problems.length - 1]) notify(`The replay says: ${problem.message}`, "error");
    if (s.dropped !== prev.dropped) this.dropped.textContent = s.dropped ? `· ${s.dropped} plot updates dropped (slow connection; the track is complete)` : "";
    if (s.trackVersion !== prev.trackVersion) {
      const a = this.analysis;
      const start = a ? this.startPoint(a) : null;
      const played = trackFromSteps(s.steps, start);
      played.markers = true;
      this.pane.tracks.tracks = a ? [...this.backdrop, played] : [played];
      this.pane.tracksChanged();
    }
    if (st !== prev.status) {
      const playing = st.state === "playing";
      this.playButton.textContent = playing ? "Pause" : "Play";
      this.playButton.setAttribute("aria-label", playing ? "Pause" : "Play");
      this.slider.disabled = !(st.t_end > st.t0);
      this.slider.min = String(st.t0);
      this.slider.max = String(st.t_end);
      this.element.dataset.state = st.state;
      if (playing) this.animate();
    }
    this.tick();
  }

  private animate(): void {
    if (this.frame) return;
    const loop = (): void => {
      this.frame = 0;
      this.tick();
      if (this.store.state.status.state === "playing" && this.active) this.frame = requestAnimationFrame(loop);
    };
    this.frame = requestAnimationFrame(loop);
  }

  /** Move the cursor (slider, time, map marker, plot lines) to the replay's time. */
  private tick(): void {
    const t = this.estimatedTime();
    if (!this.dragging) this.slider.value = String(t);
    this.showTime(t);
  }

  private showTime(t: number): void {
    const st = this.store.state.status;
    this.timeOut.textContent = `${fmt(t - st.t0, 1)} / ${fmt(st.t_end - st.t0, 1)} s`;
    this.slider.setAttribute("aria-valuetext", `${fmt(t - st.t0, 1)} of ${fmt(st.t_end - st.t0, 1)} seconds`);
    this.element.dataset.t = t.toFixed(3);
    const a = this.analysis;
    const steps = this.store.state.steps;
    const start = a ? this.startPoint(a) : null;
    const pos = positionAt(steps, t, start ?? [0, 0]) ?? start;
    const last = steps.length ? steps[steps.length - 1]! : null;
    this.pane.cursor.position = pos;
    this.pane.cursor.heading = last ? last.heading_deg : null;
    this.pane.view.invalidate();
    for (const p of this.plots) p.setCursor(t);
  }

  private hover(t: number | null): void {
    const a = this.analysis;
    this.pane.cursor.hover = t == null || !a ? null : positionAt(a.steps, t, this.startPoint(a));
    this.pane.view.invalidate();
  }

  private showAnalysis(a: Analysis): void {
    const s = a.summary;
    const item = (label: string, value: string): HTMLElement => h("div", { className: "stat" }, h("span", { className: "stat-label" }, label), h("output", { "aria-label": label }, value));
    this.summary.replaceChildren(
      h(
        "div",
        { className: "stats" },
        item("Steps", String(s.steps)),
        item("Distance", fmt(s.distance_m, 1, "m")),
        item("Walking time", fmt(s.walking_time_s, 1, "s")),
        item("Cadence", fmt(s.cadence_steps_per_min, 0, "/min")),
        item("Mean step", fmt(s.mean_step_length_m, 2, "m")),
        item("Disturbed steps", String(s.disturbed_steps)),
        // without a magnetometer every step is "low" for want of a field, not measured so
        item("Levels low/medium/high", a.recording.sensors.includes("magnetometer") ? `${s.levels.low}/${s.levels.medium}/${s.levels.high}` : "no magnetometer"),
        item("Rejected candidates", String(Object.values(s.rejected_candidates).reduce((x, y) => x + y, 0))),
      ),
    );
    this.notes.replaceChildren(...s.notes.map((n) => h("li", {}, n)));
    // waypoints the recording declares, else a simulated walk's ground truth
    const t: Partial<Table42Row> | undefined = a.table_4_2 ?? a.truth?.table_4_2;
    this.table.replaceChildren();
    if (t && t.distance_m !== undefined && t.estimated_distance_m !== undefined &&
        t.distance_error_rate !== undefined && t.max_position_error_m !== undefined &&
        t.max_position_error_rate !== undefined) {
      const cells: [string, string][] = [
        ...(t.waypoints !== undefined ? [["Waypoints", String(t.waypoints)] as [string, string]] : []),
        ["True distance", fmt(t.distance_m, 1, "m")],
        ["Estimated distance", fmt(t.estimated_distance_m, 1, "m")],
        ["Distance error", fmt(100 * t.distance_error_rate, 1, "%")],
        ["Max position error", `${fmt(t.max_position_error_m, 1, "m")} (${fmt(100 * t.max_position_error_rate, 1, "%")})`],
        ...(t.mean !== undefined ? [["Mean position error", fmt(t.mean, 1, "m")] as [string, string]] : []),
      ];
      this.table.append(
        h("table", { className: "t42", "aria-label": "Table 4.2" }, h("caption", {}, "Against ground truth (Table 4.2)"), h("tbody", {}, ...cells.map(([k, v]) => h("tr", {}, h("th", { scope: "row" }, k), h("td", {}, v))))),
      );
    }
    this.fillPlots(a);
    const full = trackFromSteps(a.steps, this.startPoint(a));
    full.alpha = 0.4;
    full.markers = false;
    const smoothed = smoothedTrack(a, this.startPoint(a));
    this.smoothedLegend.style.display = smoothed.length ? "" : "none";
    this.backdrop = [full, ...smoothed];
    this.pane.tracks.tracks = this.backdrop;
    this.pane.tracksChanged(true);
  }

  private fillPlots(a: Analysis): void {
    const [accel, headings, dist] = this.plots as [TimePlot, TimePlot, TimePlot];
    const steps = a.steps;
    const cand = (verdict: string) => a.candidates.filter((c) => c.verdict === verdict);
    const weak = cand("too_weak");
    const soon = cand("too_soon");
    const accepted = a.candidates.filter((c) => c.verdict === "step" || c.verdict === "timeout" || c.verdict === "end");
    const sig = a.signals;
    const set = a.settings as Record<string, Record<string, number | null>>;
    accel.thresholds = [{ scale: "acc", value: Number(set.steps?.min_amplitude ?? 1), colour: "#107a57", label: "min amplitude" }];
    accel.setData(
      joinSeries([
        { t: sig?.t ?? [], values: [sig?.vertical_acc ?? [], [], [], [], [], []] },
        { t: steps.map((s) => s.t), values: [steps.map(() => null), steps.map((s) => s.a_max), steps.map((s) => s.a_min), steps.map(() => null), steps.map(() => null), steps.map(() => null)] },
        { t: accepted.map((c) => c.t), values: [accepted.map(() => null), accepted.map(() => null), accepted.map(() => null), accepted.map((c) => c.value), accepted.map(() => null), accepted.map(() => null)] },
        { t: weak.map((c) => c.t), values: [weak.map(() => null), weak.map(() => null), weak.map(() => null), weak.map(() => null), weak.map((c) => c.value), weak.map(() => null)] },
        { t: soon.map((c) => c.t), values: [soon.map(() => null), soon.map(() => null), soon.map(() => null), soon.map(() => null), soon.map(() => null), soon.map(() => 0)] },
      ].filter((p) => p.t.length)),
    );
    const hd = a.headings;
    headings.setData([hd.t.slice(), (hd.compass_deg ?? hd.t.map(() => null)).slice(), (hd.gyro_deg ?? hd.t.map(() => null)).slice(), hd.heading_deg.slice()]);
    // thresholds before the data: the new data's ranges take them in
    dist.thresholds = [
      { scale: "dps", value: Number(set.disturbance?.rate_threshold_dps ?? 20), colour: "#1f6fb2", label: "rate threshold" },
      { scale: "uT", value: Number(set.disturbance?.m2_medium_uT ?? 5), colour: "#e69a00", label: "m2 medium" },
      { scale: "uT", value: Number(set.disturbance?.m2_high_uT ?? 10), colour: "#d1293d", label: "m2 high" },
    ];
    dist.setData([steps.map((s) => s.t), steps.map((s) => s.rate_difference_dps), steps.map((s) => s.m2_deviation_uT)]);
    for (const p of this.plots) p.redraw();
  }

  private exportName(ext: string): string {
    return `${baseName(this.ctx.recording()?.name ?? "track")}.${ext}`;
  }

  private exportGeoJson(): void {
    if (!this.analysis) return notify("Nothing to export: pick a recording first.", "error");
    download(this.exportName("geojson"), JSON.stringify(trackGeoJson(this.analysis, this.ctx.maps.find((m) => m.id === this.ctx.mapId)?.name ?? null), null, 1), "application/geo+json");
  }

  private exportCsv(): void {
    if (!this.analysis) return notify("Nothing to export: pick a recording first.", "error");
    download(this.exportName("csv"), trackCsv(this.analysis), "text/csv");
  }

  private async exportPng(): Promise<void> {
    this.pane.view.commit();
    const a = this.analysis;
    const map = this.ctx.maps.find((m) => m.id === this.ctx.mapId);
    const title = `${a?.recording.source ?? "recording"} · ${map ? `map ${map.name}` : "no map"} · ${a ? `${counted(a.summary.steps, "step")}, ${fmt(a.summary.distance_m, 1, "m")}` : ""} · ${new Date().toLocaleString()}`;
    const smoothed = a?.smoothed_track?.length ? [{ label: "map-matched with hindsight (dashed)", colour: SMOOTHED_COLOUR }] : [];
    const parts: PngPart[] = [{ canvas: this.pane.view.canvas, caption: "Track", legend: [...LEVEL_LEGEND, ...smoothed] }];
    for (const plot of this.plots) {
      const canvas = plot.figure.querySelector("canvas");
      if (canvas) parts.push({ canvas, caption: plot.legend.title, legend: plot.legend.entries });
    }
    try {
      download(this.exportName("png"), await composePng(title, parts));
    } catch (e) {
      notify(describe(e), "error");
    }
  }
}

/** The map-matched track smoothed with hindsight, dashed, when the analysis has one; it
 * starts where the matcher started (the analysis's own start), else at ``start``. */
export function smoothedTrack(a: Analysis, start: [number, number]): Track[] {
  if (!a.smoothed_track || a.smoothed_track.length === 0) return [];
  const from: [number, number] = a.start ? [a.start[0], a.start[1]] : start;
  const t = trackFromSteps(a.smoothed_track.map(([x, y]) => ({ x, y })), from);
  return [{ ...t, levels: undefined, colour: SMOOTHED_COLOUR, dash: [6, 4], width: 2 }];
}

export const SMOOTHED_COLOUR = "#7c3aed";

/** Where the walk starts: the first step's start position is not in the JSON, so the
 * point one step length behind the first step along its heading. */

export function startOf(a: Analysis): [number, number] {
  const s = a.steps[0];
  if (!s) return (a.summary.end ?? [0, 0]) as [number, number];
  const h = (s.heading_deg * Math.PI) / 180;
  return [s.x - s.length_m * Math.sin(h), s.y - s.length_m * Math.cos(h)];
}
