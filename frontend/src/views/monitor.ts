// Monitor: every live handset on the floor plan with its trail (last N minutes), status
// (online, stale, offline) and alarms; the list beside the map; click a handset to follow
// it; acknowledge an alarm; fix a handset's position (at a checkpoint, like a beacon of the
// existing system, or by a click on the map). Fed by /ws/live (snapshot first, then handset,
// position, step, fix and alarm messages); the connect form starts a board on a port or an
// emulated one.
import { wsUrl } from "../api/client";
import type { AlarmMessage } from "../api/messages";
import { SocketStream, type StreamState } from "../api/stream";
import type { Context } from "../context";
import { HandsetLayer, STATUS_COLOURS } from "../map/layers";
import { boundsOf } from "../map/scale";
import { alarmKey, checkTrailMinutes, connectionNote, type Handset, initialMonitor, type MonitorAction, type MonitorState, otherProblem, reduceMonitor, TRAIL_MINUTES, unacknowledged } from "../state/monitor";
import { Store } from "../state/store";
import { button, describe, fmt, h, labelled, markField, notify, options } from "../ui/dom";
import { counted } from "../ui/text";
import { MapPane, mapPicker, profileOptions } from "./common";

/** A handset's name, as the server takes it (backend/pdr/server/routes/devices.py). */
// the '-' escaped: the input's pattern attribute is compiled with the v flag, where a bare
// '-' in a class is an error (the browser then ignores the pattern)
const HANDSET_NAME = /^[A-Za-z0-9][A-Za-z0-9_.\-]{0,39}$/;

export class MonitorView {
  readonly element: HTMLElement;
  private pane: MapPane;
  private handsetLayer = new HandsetLayer();
  private store = new Store<MonitorState, MonitorAction>(initialMonitor, reduceMonitor);
  private stream: SocketStream | null = null;
  private list = h("ul", { className: "handsets", "aria-label": "Handsets" });
  private alarms = h("ul", { className: "alarms", "aria-label": "Alarms" });
  private connection = h("span", { className: "badge", "aria-label": "Live connection" }, "not connected");
  private trail = h("input", { type: "number", min: TRAIL_MINUTES.min, max: TRAIL_MINUTES.max, step: 0.5, value: initialMonitor.trailMinutes, "aria-describedby": "trail-error" });
  private trailError = h("small", { className: "error", id: "trail-error" });
  private fixHandset = h("select", {});
  private fixCheckpoint = h("select", {});
  private startCheckpoint = h("select", {});
  private portList = h("datalist", { id: "serial-ports" });
  private fixNote = h("p", { className: "muted", "aria-label": "Position fix status" });
  private settingsHandset = h("select", {});
  private settingsProfile = h("select", {});
  private fixNames: string | null = null;  // the names the picker was built for
  /** The handset whose profile the settings panel shows, and the profile its state named
   * then ("": none). */
  private profileShownFor: string | null = null;
  private profileShownRuns = "";
  /** The handset the view offered (not the operator's pick): it gives way to the followed. */
  private offered = "";
  /** The handset the next click on the map places, if any. */
  private placing: string | null = null;
  private pruneTimer = 0;
  private active = false;
  private fitted = false;
  /** Each trail's coordinate arrays, built once per trail (a handset that did not move
   * keeps its trail array, so a message about one handset rebuilds only its own). */
  private trailArrays = new WeakMap<Handset["trail"], { xs: Float64Array; ys: Float64Array }>();

  constructor(private readonly ctx: Context) {
    this.pane = new MapPane(ctx, "Live map", { onClick: (x, y) => (this.placing ? void this.fixAt(this.placing, { x, y }) : this.pick(x, y)) });
    this.pane.view.layers.splice(2, 0, this.handsetLayer);
    this.trail.addEventListener("change", () => this.setTrail());
    this.store.subscribe((s, prev) => this.render(s, prev));
    const name = h("input", { type: "text", value: "handset-1", pattern: HANDSET_NAME.source.slice(1, -1), maxlength: 40 });
    const port = h("input", { type: "text", placeholder: "/dev/ttyACM0", list: "serial-ports" });
    const emulate = h("select", {});
    const fillRecordings = (): void => options(emulate, [{ value: "", label: "(a serial port instead)" }, ...ctx.recordings.map((r) => ({ value: r.id, label: r.name }))]);
    ctx.on("recordings", fillRecordings);
    fillRecordings();
    // the board's calibration and its walker's k: a saved profile (Calibration, Tuning)
    const profile = h("select", {});
    const fillProfiles = (): void => {
      profileOptions(profile, ctx, "(automatic)");
      profileOptions(this.settingsProfile, ctx, "(default preset)");
    };
    ctx.on("profiles", fillProfiles);
    fillProfiles();
    const connect = async (): Promise<void> => {
      if (!HANDSET_NAME.test(name.value.trim())) {
        name.focus();
        return notify("A handset name is up to 40 letters, digits, '_', '.' or '-', and starts with a letter or a digit.", "error");
      }
      if (!emulate.value && !port.value.trim()) {
        port.focus();
        return notify("Enter a serial port or choose a recording to emulate.", "error");
      }
      try {
        const body: Parameters<typeof ctx.client.connect>[0] = emulate.value ? { name: name.value.trim(), emulate: emulate.value } : { name: name.value.trim(), port: port.value.trim() };
        // the handset's map: the chosen one, else the emulated walk's own, else the one shown
        const map = ctx.mapChosen ? ctx.mapId : ((emulate.value ? ctx.siteMap(emulate.value) : null) ?? ctx.anyMap());
        if (map) body.map = map;
        // the profile chosen, else an emulated simulated walk's walker's, as Replay analyses it
        const settings = profile.value || (emulate.value ? ctx.walkerProfile(emulate.value) : null);
        if (settings) body.profile = settings;
        // at a checkpoint of the map shown: on that map
        const at = this.pane.plan.doc?.checkpoints?.find((c) => c.name === this.startCheckpoint.value);
        const shown = this.ctx.anyMap();
        if (at && shown) Object.assign(body, { start: [at.x, at.y], map: shown });
        await ctx.client.connect(body);
        this.showHandsetProfile(true);
        profile.value = "";  // the next handset is another board: its own profile is chosen anew
        notify(`Connected ${body.name}`);
      } catch (e) {
        notify(`Cannot connect: ${describe(e)}`, "error");
      }
    };
    const form = h(
      "section",
      { className: "panel", "aria-label": "Connect a handset" },
      h("h2", {}, "Connect a handset"),
      labelled("Handset name", name),
      labelled("Emulate recording", emulate, "plays a stored recording on an emulated iNEMO board, over and over: each pass walks on from where the last one ended"),
      labelled("Serial port", port, "the ports the server sees are offered"),
      this.portList,
      labelled("Settings profile", profile, "the board's calibration and the walker's k; automatic: an emulated demo walk's walker's, else the defaults"),
      labelled("Start at", this.startCheckpoint, "a checkpoint of the map shown; else an emulated walk's own start, or the origin"),
      button("Connect", () => void connect(), { className: "primary" }),
    );
    const fixPanel = h(
      "section",
      { className: "panel", "aria-label": "Position fix" },
      h("h2", {}, "Position fix"),
      labelled("Handset to fix", this.fixHandset),
      labelled("At checkpoint", this.fixCheckpoint, "a checkpoint of the map shown, as a beacon would report it"),
      h(
        "div",
        { className: "row" },
        button("Fix at checkpoint", () => void this.fixAtCheckpoint()),
        button("Place on the map…", () => this.startPlacing(), { "aria-label": "Place the handset by a click on the map" }),
      ),
      this.fixNote,
    );
    const settingsPanel = h(
      "section",
      { className: "panel", "aria-label": "Handset settings" },
      h("h2", {}, "Handset settings"),
      labelled("Handset", this.settingsHandset),
      labelled("Profile", this.settingsProfile, "applies from now on; what the handset walked so far keeps the settings it ran with"),
      button("Apply profile", () => void this.applyProfile()),
    );
    this.settingsHandset.addEventListener("change", () => this.showHandsetProfile());
    document.addEventListener("keydown", (e) => {
      if (e.key === "Escape" && this.placing) this.stopPlacing("Placing cancelled.");
    });
    const side = h(
      "aside",
      { className: "side" },
      h("section", { className: "panel" }, h("h2", {}, "Handsets ", this.connection), this.list),
      h("section", { className: "panel" }, h("h2", {}, "Alarms"), this.alarms),
      fixPanel,
      settingsPanel,
      h("section", { className: "panel" }, mapPicker(ctx, (id) => ctx.select(ctx.recordingId, id), () => ctx.anyMap()), labelled("Trail (minutes)", this.trail), this.trailError),
      form,
    );
    this.element = h("section", { className: "view two-col monitor", "aria-label": "Monitor" }, side, h("div", { className: "main" }, h("h2", {}, "Monitor"), this.pane.element));
    ctx.on("selection", () => {
      if (this.active) void this.showMap();
    });
  }

  /** Listen to the live stream (from the start, so the alarm count shows on every view). */
  connect(): void {
    if (this.stream) return;
    this.stream = new SocketStream(wsUrl("/ws/live"), { reconnect: true });
    this.stream.onState((s, detail) => this.connectionState(s, detail));
    this.stream.onMessage((message) => this.store.dispatch({ kind: "message", at: Date.now(), message }));
  }

  show(): void {
    this.active = true;
    void this.showMap();
    void this.listPorts();
    this.connect();
    this.pruneTimer = window.setInterval(() => this.store.dispatch({ kind: "prune", at: Date.now() }), 5000);
    this.pane.view.invalidate();
  }

  hide(): void {
    this.active = false;
    clearInterval(this.pruneTimer);
    if (this.placing) this.stopPlacing("");
  }

  /** The map the handsets are shown on, and its checkpoints to fix at. */
  private async showMap(): Promise<void> {
    await this.pane.setMap(this.ctx.anyMap());
    const checkpoints = this.pane.plan.doc?.checkpoints ?? [];
    const listed = checkpoints.map((c) => ({ value: c.name, label: `${c.name} (${fmt(c.x, 1)}, ${fmt(c.y, 1)}) m` }));
    options(this.fixCheckpoint, listed.length ? listed : [{ value: "", label: "(the map has no checkpoints)" }]);
    options(this.startCheckpoint, [{ value: "", label: "(its own start)" }, ...listed], this.startCheckpoint.value);
  }

  /** The handsets to fix, rebuilt only when they change (a render comes with every
   * position). The operator's own pick stays; otherwise the followed handset is offered. */
  private fillFixHandsets(names: string[], followed: string | null): void {
    const picked = this.fixHandset.value;
    const key = names.join("\n");
    if (key !== this.fixNames) {
      this.fixNames = key;
      const listed = names.length ? names.map((n) => ({ value: n, label: n })) : [{ value: "", label: "(no handset)" }];
      options(this.fixHandset, listed);
      options(this.settingsHandset, listed, this.settingsHandset.value);
    }
    const operatorsPick = picked !== "" && names.includes(picked) && picked !== this.offered;
    if (operatorsPick) return;
    if (followed && names.includes(followed)) this.fixHandset.value = followed;
    this.offered = this.fixHandset.value;
  }

  /** The trail typed, if it is one; else the field says why and the last valid one stays. */
  private setTrail(): void {
    const checked = checkTrailMinutes(this.trail.value);
    markField(this.trail, this.trailError, checked.ok ? null : `${checked.error} The map keeps showing the last ${this.store.state.trailMinutes}.`);
    if (!checked.ok) return;
    this.store.dispatch({ kind: "trail", minutes: checked.minutes });
  }

  private startPlacing(): void {
    const name = this.fixHandset.value;
    if (!name) return notify("No handset to place: connect one first.", "error");
    this.placing = name;
    this.element.dataset.placing = name;
    this.fixNote.textContent = `Click the map where ${name} is (Escape cancels).`;
  }

  private stopPlacing(note: string): void {
    this.placing = null;
    delete this.element.dataset.placing;
    this.fixNote.textContent = note;
  }

  private async fixAtCheckpoint(): Promise<void> {
    const name = this.fixHandset.value;
    const checkpoint = this.fixCheckpoint.value;
    const map = this.pane.shownMapId;
    if (!name) return notify("No handset to fix: connect one first.", "error");
    if (!checkpoint || !map) return notify("The map shown has no checkpoint to fix at.", "error");
    await this.fixAt(name, { checkpoint, map });
  }

  /** How a handset's card names the profile it runs with (one deleted since: so). */
  private profileLabel(id: string): string {
    const saved = this.ctx.profiles.find((p) => p.id === id);
    return saved ? `profile ${saved.name}` : "a deleted profile (its settings still run)";
  }

  /** The settings panel's profile: the one the chosen handset's state says it runs with,
   * else the default preset; the operator's pick stays while the same handset stays chosen
   * and its state names the same profile. */
  private showHandsetProfile(force = false): void {
    const name = this.settingsHandset.value;
    const runs = this.store.state.handsets[name]?.state.profile ?? "";
    if (name === this.profileShownFor && runs === this.profileShownRuns && !force) return;
    this.profileShownFor = name;
    this.profileShownRuns = runs;
    const offered = [...this.settingsProfile.options].some((o) => o.value === runs);
    this.settingsProfile.value = offered ? runs : "";
  }

  /** The chosen handset runs with the chosen profile's settings (or the default preset)
   * from now on. */
  private async applyProfile(): Promise<void> {
    const name = this.settingsHandset.value;
    const id = this.settingsProfile.value;
    if (!name) return notify("No handset to set: connect one first.", "error");
    try {
      if (id) {
        // the server takes the profile as saved now (another operator may have changed it
        // since it was listed), and the handset's state names it from then on
        await this.ctx.client.handsetSettings(name, { profile: id });
        const label = this.ctx.profiles.find((p) => p.id === id)?.name ?? id;
        notify(`${name} runs with profile ${label} from now on`);
      } else {
        await this.ctx.client.handsetSettings(name, { settings: { preset: "default" } });
        notify(`${name} runs with the default preset from now on`);
      }
    } catch (e) {
      notify(`Cannot change ${name}'s settings: ${describe(e)}`, "error");
    }
  }

  private async fixAt(name: string, body: { x: number; y: number } | { checkpoint: string; map: string }): Promise<void> {
    try {
      const state = await this.ctx.client.fix(name, body);
      const where = "checkpoint" in body ? body.checkpoint : `(${fmt(state.x, 1)}, ${fmt(state.y, 1)}) m`;
      this.stopPlacing(`${name} fixed at ${where}.`);
      notify(`Fixed ${name} at ${where}`);
    } catch (e) {
      this.stopPlacing("");
      notify(`Cannot fix the position: ${describe(e)}`, "error");
    }
  }

  private connectionState(s: StreamState, detail: string): void {
    const text = s === "open" ? "live" : s === "connecting" ? "connecting…" : s === "failed" ? "no live stream" : "disconnected";
    this.connection.textContent = text;
    this.connection.dataset.state = s;
    this.connection.title = detail;
  }

  private pick(x: number, y: number): void {
    const vp = this.pane.view.vp;
    let best: string | null = null;
    let bestD = 16 / vp.ppm;
    for (const [name, h] of Object.entries(this.store.state.handsets)) {
      const d = Math.hypot(h.x - x, h.y - y);
      if (d < bestD) {
        best = name;
        bestD = d;
      }
    }
    if (best) this.follow(best);
  }

  private follow(name: string | null): void {
    const next = this.store.state.followed === name ? null : name;
    this.store.dispatch({ kind: "follow", handset: next });
  }

  private render(s: MonitorState, prev: MonitorState): void {
    if (s.version === prev.version) return;
    const names = Object.keys(s.handsets).sort();
    const alarmed = new Set(s.alarms.filter((a) => a.active).map((a) => a.handset));
    this.handsetLayer.handsets = names.map((name) => {
      const hs = s.handsets[name]!;
      return {
        name,
        x: hs.x,
        y: hs.y,
        heading: hs.heading_deg,
        status: hs.state.status,
        alarm: alarmed.has(name) || hs.state.alarms.length > 0,
        followed: s.followed === name,
        trail: this.trailOf(hs.trail),
      };
    });
    const followed = s.followed ? s.handsets[s.followed] : undefined;
    if (followed) this.pane.view.centreOn(followed.x, followed.y);
    else if (!this.fitted && names.length && !this.pane.plan.doc) {
      const b = boundsOf(this.handsetLayer.handsets.map((m) => m.x), this.handsetLayer.handsets.map((m) => m.y));
      if (b) this.pane.view.fit({ xmin: b.xmin - 10, xmax: b.xmax + 10, ymin: b.ymin - 10, ymax: b.ymax + 10 });
      this.fitted = true;
    }
    this.pane.view.invalidate();
    this.list.replaceChildren(
      ...names.map((name) => {
        const hs = s.handsets[name]!;
        const st = hs.state;
        const note = connectionNote(st);
        const other = otherProblem(hs);
        return h(
          "li",
          { className: `handset status-${st.status}`, "data-handset": name },
          h(
            "button",
            { type: "button", className: "pick", "aria-pressed": String(s.followed === name), "aria-label": `Follow ${name}`, onclick: () => this.follow(name) },
            h("span", { className: "dot", style: `background:${STATUS_COLOURS[st.status] ?? "#999"}` }),
            h("span", { className: "pick-name" }, name),
            h("span", { className: "status", "aria-label": `${name} status` }, st.given_up ? `${st.status}, given up` : st.status),
          ),
          h("span", { className: "pick-meta" }, `${counted(st.steps, "step")} · ${fmt(st.distance_m, 1, "m")} · (${fmt(hs.x, 1)}, ${fmt(hs.y, 1)}) m${st.lost_frames ? ` · ${counted(st.lost_frames, "frame")} lost` : ""}`),
          note ? h("span", { className: "pick-meta problem", "aria-label": `${name} connection` }, note) : null,
          other ? h("span", { className: "pick-meta problem", "aria-label": `${name} last problem` }, `${new Date(other.at).toLocaleTimeString()}: ${other.message}`) : null,
          st.profile ? h("span", { className: "pick-meta", "aria-label": `${name} profile` }, this.profileLabel(st.profile)) : null,
          hs.fix ? h("span", { className: "pick-meta", "aria-label": `${name} last fix` }, `${new Date(hs.fix.at).toLocaleTimeString()}: fixed${hs.fix.checkpoint ? ` at ${hs.fix.checkpoint}` : ""}, ${fmt(hs.fix.moved_m, 1)} m from the track`) : null,
          button("Disconnect", () => void this.disconnect(name), { "aria-label": `Disconnect ${name}`, className: "small" }),
        );
      }),
    );
    if (!names.length) this.list.append(h("li", { className: "muted" }, "No handset connected."));
    this.fillFixHandsets(names, s.followed);
    this.showHandsetProfile(); // the chosen handset's state may name another profile now
    const open = s.alarms.filter((a) => a.active);
    this.alarms.replaceChildren(
      ...open.map((a) =>
        h(
          "li",
          { className: `alarm${a.acknowledged ? " acknowledged" : ""}`, "data-alarm": a.key },
          h("strong", {}, `${a.handset}: ${a.kind.replace("_", " ")}`),
          h("span", {}, ` ${a.message} (since ${new Date(a.since * 1000).toLocaleTimeString()})`),
          a.acknowledged ? h("span", { className: "muted" }, " acknowledged") : button("Acknowledge", () => void this.acknowledge(a.handset, a.kind), { "aria-label": `Acknowledge ${a.kind.replace("_", " ")} alarm of ${a.handset}` }),
        ),
      ),
    );
    if (!open.length) this.alarms.append(h("li", { className: "muted" }, "No alarm."));
    const count = unacknowledged(s).length;
    document.querySelector('nav a[data-route="monitor"]')?.setAttribute("data-alarms", count ? String(count) : "");
  }

  private trailOf(trail: Handset["trail"]): { xs: Float64Array; ys: Float64Array } {
    let arrays = this.trailArrays.get(trail);
    if (!arrays) {
      arrays = { xs: Float64Array.from(trail, (p) => p.x), ys: Float64Array.from(trail, (p) => p.y) };
      this.trailArrays.set(trail, arrays);
    }
    return arrays;
  }

  /** The server's serial ports, offered in the Connect form (nothing when it cannot say). */
  private async listPorts(): Promise<void> {
    try {
      const ports = await this.ctx.client.ports();
      this.portList.replaceChildren(...ports.map((p) => h("option", { value: p.device }, p.description || p.device)));
    } catch {
      this.portList.replaceChildren();
    }
  }

  /** Acknowledged on the server, for every operator (and after a reload). */
  private async acknowledge(handset: string, kind: AlarmMessage["kind"]): Promise<void> {
    try {
      await this.ctx.client.acknowledge(handset, kind);
      this.store.dispatch({ kind: "acknowledge", key: alarmKey(handset, kind) });
    } catch (e) {
      notify(`Not acknowledged: ${describe(e)}`, "error");
    }
  }

  private async disconnect(name: string): Promise<void> {
    // one tap under the handset on a phone: asked first, its live tracking stops
    if (!window.confirm(`Disconnect ${name}? Its live tracking stops; its recording is kept.`)) return;
    try {
      await this.ctx.client.disconnect(name);
      notify(`Disconnected ${name}; its recording is kept`);
      void this.ctx.refreshRecordings();
    } catch (e) {
      notify(`Cannot disconnect: ${describe(e)}`, "error");
    }
  }
}
