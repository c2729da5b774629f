// The in-browser replay: the replay protocol of /ws/replay played from an analysis
// fetched over REST, paced by a local clock. Used when the server's replay socket is not
// available; the view cannot tell the difference.
import type { Analysis } from "./types";
import type { ClientMessage, HeadingMessage, RecordingSummary, ServerMessage, StepMessage } from "./messages";
import { Emitter, type Stream } from "./stream";
import * as clk from "../state/clock";

export function summaryOf(id: string, name: string, a: Analysis): RecordingSummary {
  const r = a.recording;
  return { id, name, format: r.format, t0: r.t0, duration_s: r.duration_s, sample_rate_hz: r.sample_rate_hz, sensors: r.sensors, samples: r.samples };
}

export function stepMessage(s: Analysis["steps"][number], run: number, catchUp: boolean): StepMessage {
  return { ...s, dr_x: s.dr_x ?? null, dr_y: s.dr_y ?? null, type: "step", version: 1, run, handset: null, catch_up: catchUp, received_at: null };
}

/** The messages that bring a replay from time ``from`` (exclusive) to ``to`` (inclusive). */
export function eventsBetween(a: Analysis, run: number, from: number, to: number, catchUp: boolean): ServerMessage[] {
  const out: ServerMessage[] = [];
  for (const s of a.steps) {
    if (s.t > from && s.t <= to) out.push(stepMessage(s, run, catchUp));
  }
  const h = a.headings;
  let i0 = -1;
  let i1 = -1;
  for (let i = 0; i < h.t.length; i++) {
    const t = h.t[i]!;
    if (t > from && t <= to) {
      if (i0 < 0) i0 = i;
      i1 = i;
    }
  }
  if (i0 >= 0) {
    const heading: HeadingMessage = {
      type: "heading",
      version: 1,
      run,
      handset: null,
      catch_up: catchUp,
      t: h.t.slice(i0, i1 + 1),
      heading_deg: h.heading_deg.slice(i0, i1 + 1),
      compass_deg: h.compass_deg ? h.compass_deg.slice(i0, i1 + 1) : null,
      gyro_deg: h.gyro_deg ? h.gyro_deg.slice(i0, i1 + 1) : null,
    };
    out.push(heading);
  }
  return out;
}

export class LocalReplay extends Emitter implements Stream {
  readonly kind = "browser" as const;
  private clock: clk.Clock;
  private sent: number;
  private timer: ReturnType<typeof setInterval> | null = null;
  private run = 1;

  constructor(
    private readonly analysis: Analysis,
    private readonly summary: RecordingSummary,
    private readonly now: () => number = () => performance.now(),
    tickMs = 50,
  ) {
    super();
    const t0 = summary.t0;
    this.clock = clk.clock(t0, t0 + summary.duration_s);
    this.sent = -Infinity;
    queueMicrotask(() => {
      this.setState("open");
      this.emit({ type: "session", version: 1, recording: summary, run: this.run, settings: analysis.settings as Record<string, unknown>, start: [0, 0], heading_deg: null });
      this.advance(true);
    });
    if (tickMs > 0) this.timer = setInterval(() => this.tick(), tickMs);
  }

  /** Emit what the clock has passed since the last tick, and a status. */
  tick(): void {
    if (this.clock.playing) this.advance(false);
  }

  private advance(forceStatus: boolean): void {
    const wall = this.now();
    const t = clk.timeAt(this.clock, wall);
    const from = this.sent;
    if (t > from) {
      for (const m of eventsBetween(this.analysis, this.run, from, t, this.clock.speed === 0)) this.emit(m);
      this.sent = t;
    }
    if (this.clock.playing && clk.ended(this.clock, wall)) this.clock = clk.pause(this.clock, wall);
    if (forceStatus || this.clock.playing || t !== from) this.status(t);
  }

  private status(t: number): void {
    const state = t >= this.clock.tEnd ? "ended" : this.clock.playing ? "playing" : "paused";
    this.emit({ type: "status", version: 1, state, t, t0: this.clock.t0, t_end: this.clock.tEnd, speed: this.clock.speed, run: this.run, dropped: 0 });
  }

  send(m: ClientMessage): void {
    const wall = this.now();
    switch (m.type) {
      case "play":
        if (clk.ended(this.clock, wall)) this.seekTo(this.clock.t0, wall);
        this.clock = clk.play(this.clock, wall);
        break;
      case "pause":
        this.clock = clk.pause(this.clock, wall);
        break;
      case "speed":
        this.clock = clk.setSpeed(this.clock, m.value, wall);
        break;
      case "seek":
        this.seekTo(m.t, wall);
        break;
      case "settings":
        this.emit({ type: "problem", version: 1, kind: "bad_message", message: "the in-browser replay cannot re-run the pipeline; use the tuning panel", t: null, handset: null, field: null });
        return;
    }
    this.advance(true);
  }

  private seekTo(t: number, wall: number): void {
    const target = Math.min(this.clock.tEnd, Math.max(this.clock.t0, t));
    if (target < this.sent) {
      this.emit({ type: "rewind", version: 1, run: this.run, t: target });
      this.sent = -Infinity;
      for (const m of eventsBetween(this.analysis, this.run, -Infinity, target, true)) this.emit(m);
      this.sent = target;
    }
    this.clock = clk.seek(this.clock, target, wall);
  }

  close(): void {
    if (this.timer) clearInterval(this.timer);
    this.setState("closed");
  }
}
