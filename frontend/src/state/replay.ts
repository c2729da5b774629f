// Replay state: what the replay stream (server WebSocket or the in-browser replay) has
// said so far. Pure: reduce(state, messages) → state; a batch of messages (one animation
// frame's worth) is folded at once so catch-up bursts cost one copy, not one per step.
// Heading and signal messages are not kept: the views plot the analysis's own series, and
// the played track is drawn from the steps.
import type { DisturbanceMessage, ProblemMessage, RecordingSummary, ServerMessage, StatusMessage, StepMessage } from "../api/messages";

export interface ReplayStatus {
  readonly state: StatusMessage["state"] | "connecting";
  readonly t: number;
  readonly t0: number;
  readonly t_end: number;
  readonly speed: number;
}

export interface ReplayState {
  readonly recording: RecordingSummary | null;
  readonly run: number;
  /** The run before the last settings change (its track is kept for comparison). */
  readonly previousRun: number | null;
  readonly previousSteps: readonly StepMessage[];
  readonly steps: readonly StepMessage[];
  readonly disturbances: readonly DisturbanceMessage[];
  readonly status: ReplayStatus;
  readonly problems: readonly ProblemMessage[];
  readonly dropped: number;
  /** Bumped whenever the track changes (layers redraw on a new value). */
  readonly trackVersion: number;
}

export const initialReplay: ReplayState = {
  recording: null,
  run: 0,
  previousRun: null,
  previousSteps: [],
  steps: [],
  disturbances: [],
  status: { state: "connecting", t: 0, t0: 0, t_end: 0, speed: 1 },
  problems: [],
  dropped: 0,
  trackVersion: 0,
};

const MAX_PROBLEMS = 50;

/** Fold a batch of messages into the state. Messages of another run are ignored. */
export function reduceReplay(state: ReplayState, messages: readonly ServerMessage[]): ReplayState {
  let s = state;
  let steps: StepMessage[] = [];
  let disturbances: DisturbanceMessage[] = [];
  const flush = (): void => {
    if (!steps.length && !disturbances.length) return;
    s = {
      ...s,
      steps: steps.length ? [...s.steps, ...steps] : s.steps,
      disturbances: disturbances.length ? [...s.disturbances, ...disturbances] : s.disturbances,
      trackVersion: steps.length ? s.trackVersion + 1 : s.trackVersion,
    };
    steps = [];
    disturbances = [];
  };
  for (const m of messages) {
    switch (m.type) {
      case "step":
        if (m.run === s.run && m.handset == null) steps.push(m);
        break;
      case "heading":
      case "signal":
        break;
      case "disturbance":
        if (m.run === s.run && m.handset == null) disturbances.push(m);
        break;
      default:
        flush();
        s = reduceOne(s, m);
    }
  }
  flush();
  return s;
}

function reduceOne(s: ReplayState, m: ServerMessage): ReplayState {
  switch (m.type) {
    case "session":
      return {
        ...initialReplay,
        recording: m.recording,
        run: m.run,
        status: { state: "paused", t: m.recording.t0, t0: m.recording.t0, t_end: m.recording.t0 + m.recording.duration_s, speed: s.status.speed },
        trackVersion: s.trackVersion + 1,
      };
    case "run":
      return {
        ...s,
        previousRun: m.previous,
        previousSteps: m.previous === s.run ? s.steps : s.previousSteps,
        run: m.run,
        steps: [],
              disturbances: [],
        trackVersion: s.trackVersion + 1,
      };
    case "rewind":
      if (m.run !== s.run) return s;
      return { ...s, steps: [], disturbances: [], trackVersion: s.trackVersion + 1 };
    case "status":
      return { ...s, status: { state: m.state, t: m.t, t0: m.t0, t_end: m.t_end, speed: m.speed }, dropped: m.dropped };
    case "problem":
      return { ...s, problems: [...s.problems, m].slice(-MAX_PROBLEMS) };
    case "stream":
      return { ...s, dropped: m.dropped };
    default:
      return s;
  }
}

/** Position at time ``t`` along a list of steps (linear between step ends), or null. */
export function positionAt(steps: readonly { t: number; t_start: number; x: number; y: number }[], t: number, start: [number, number] = [0, 0]): [number, number] | null {
  if (!steps.length) return null;
  let lo = 0;
  let hi = steps.length - 1;
  if (t >= steps[hi]!.t) return [steps[hi]!.x, steps[hi]!.y];
  // first step whose end is after t
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (steps[mid]!.t > t) hi = mid;
    else lo = mid + 1;
  }
  const step = steps[lo]!;
  const prev = lo > 0 ? steps[lo - 1]! : { x: start[0], y: start[1], t: step.t_start };
  const t0 = Math.max(prev.t, step.t_start);
  if (t <= t0) return [prev.x, prev.y];
  const k = (t - t0) / Math.max(step.t - t0, 1e-9);
  return [prev.x + k * (step.x - prev.x), prev.y + k * (step.y - prev.y)];
}

/** The speeds the timeline offers; 0 means as fast as possible. */
export const SPEEDS: readonly number[] = [0.25, 0.5, 1, 2, 5, 10, 20, 50, 100, 0];

/** The next (``dir`` = 1) or previous (−1) speed of SPEEDS after ``speed``. */
export function stepSpeed(speed: number, dir: 1 | -1): number {
  const i = SPEEDS.indexOf(speed);
  const at = i >= 0 ? i : SPEEDS.findIndex((v) => v !== 0 && v >= speed);
  const j = Math.min(SPEEDS.length - 1, Math.max(0, (at < 0 ? SPEEDS.length - 2 : at) + dir));
  return SPEEDS[j]!;
}

export function speedLabel(speed: number): string {
  return speed === 0 ? "as fast as possible" : `${speed}×`;
}
