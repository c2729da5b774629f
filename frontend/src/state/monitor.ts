// Monitor state: every live handset, its trail over the last N minutes, its alarms and
// which handset the map follows. Pure: reduce(state, actions) → state. Server messages
// arrive wrapped with the wall time they were received, so trails are cut by age without
// reading a clock inside the reducer.
import type { AlarmMessage, HandsetState, ServerMessage } from "../api/messages";
import { parseDecimal } from "../ui/number";

export interface TrailPoint {
  /** Wall clock (ms) when the position was received. */
  readonly at: number;
  readonly x: number;
  readonly y: number;
}

export interface Handset {
  readonly state: HandsetState;
  readonly trail: readonly TrailPoint[];
  readonly x: number;
  readonly y: number;
  readonly heading_deg: number | null;
  /** The latest problem the server reported for it (lost frames, another board, …). */
  readonly problem: HandsetProblem | null;
  /** The latest position fix: where, and how far the track was from it. */
  readonly fix: HandsetFix | null;
}

export interface HandsetFix {
  readonly checkpoint: string | null;
  readonly moved_m: number;
  /** Wall clock (ms) when it was received. */
  readonly at: number;
}

export interface HandsetProblem {
  readonly kind: string;
  readonly message: string;
  /** Wall clock (ms) when it was received. */
  readonly at: number;
}

export interface Alarm {
  readonly key: string;
  readonly handset: string;
  readonly kind: AlarmMessage["kind"];
  readonly message: string;
  /** Unix s. */
  readonly since: number;
  readonly active: boolean;
  readonly acknowledged: boolean;
}

export interface MonitorState {
  readonly handsets: Readonly<Record<string, Handset>>;
  readonly alarms: readonly Alarm[];
  readonly followed: string | null;
  readonly trailMinutes: number;
  readonly version: number;
}

export type MonitorAction =
  | { readonly kind: "message"; readonly at: number; readonly message: ServerMessage }
  | { readonly kind: "acknowledge"; readonly key: string }
  | { readonly kind: "follow"; readonly handset: string | null }
  | { readonly kind: "trail"; readonly minutes: number }
  | { readonly kind: "prune"; readonly at: number };

/** The trail lengths the monitor keeps (minutes). */
export const TRAIL_MINUTES = { min: 0.5, max: 240 } as const;

/** The trail length an operator typed, or what is wrong with it. */
export function checkTrailMinutes(typed: string): { ok: true; minutes: number } | { ok: false; error: string } {
  const minutes = parseDecimal(typed);
  const { min, max } = TRAIL_MINUTES;
  if (minutes === null || minutes < min || minutes > max) return { ok: false, error: `A trail is ${min} to ${max} minutes.` };
  return { ok: true, minutes };
}

export const initialMonitor: MonitorState = { handsets: {}, alarms: [], followed: null, trailMinutes: 5, version: 0 };

export const alarmKey = (handset: string, kind: string): string => `${handset}/${kind}`;

const MAX_ALARMS = 200;

function withPoint(h: Handset, at: number, x: number, y: number, minutes: number): Handset {
  const last = h.trail[h.trail.length - 1];
  if (last && last.x === x && last.y === y) return { ...h, x, y };
  const cut = at - minutes * 60_000;
  const kept = h.trail.length && h.trail[0]!.at < cut ? h.trail.filter((p) => p.at >= cut) : h.trail;
  return { ...h, x, y, trail: [...kept, { at, x, y }] };
}

function fromState(state: HandsetState, previous?: Handset): Handset {
  return { state, trail: previous?.trail ?? [], x: state.x, y: state.y, heading_deg: state.heading_deg, problem: previous?.problem ?? null, fix: previous?.fix ?? null };
}

/** An active alarm as a handset's state reports it: the server's wording, and the time the
 * condition began by the server's rule (the last step, else the connection, for
 * ``no_movement``; the last sample, else the connection, for ``silent``). */
function alarmOfState(st: HandsetState, kind: Alarm["kind"]): Alarm {
  const since = kind === "no_movement" ? (st.last_step_at ?? st.connected_at) : (st.last_sample_at ?? st.connected_at);
  const what = kind === "no_movement" ? "has not moved" : "sends nothing";
  return { key: alarmKey(st.name, kind), handset: st.name, kind, message: `${st.name} ${what}`, since, active: true, acknowledged: st.acknowledged?.includes(kind) ?? false };
}

/** The active alarms a handset's state says an operator acknowledged (another viewer, or
 * before this one connected), marked so. */
function acknowledgedBy(alarms: readonly Alarm[], handsets: Readonly<Record<string, Handset>>): Alarm[] {
  return alarms.map((a) => (a.active && !a.acknowledged && handsets[a.handset]?.state.acknowledged?.includes(a.kind) ? { ...a, acknowledged: true } : a));
}

function onMessage(s: MonitorState, at: number, m: ServerMessage): MonitorState {
  switch (m.type) {
    case "snapshot": {
      const handsets: Record<string, Handset> = {};
      for (const st of m.handsets) {
        const h = fromState(st, s.handsets[st.name]);
        handsets[st.name] = withPoint(h, at, st.x, st.y, s.trailMinutes);
      }
      // the raised alarms kept, acknowledged as the server says (on a reconnect: one raised
      // again while this page was cut off is news, whatever was acknowledged here before)
      const alarms = s.alarms
        .filter((a) => !a.active || handsets[a.handset]?.state.alarms.includes(a.kind))
        .map((a) => {
          const told = a.active ? handsets[a.handset]?.state.acknowledged : undefined;
          return told && told.includes(a.kind) !== a.acknowledged ? { ...a, acknowledged: told.includes(a.kind) } : a;
        });
      // alarms raised before this client connected are known only from the handsets' states
      const known = new Set(alarms.filter((a) => a.active).map((a) => a.key));
      const raised = m.handsets.flatMap((st) => st.alarms.filter((kind) => !known.has(alarmKey(st.name, kind))).map((kind) => alarmOfState(st, kind)));
      return { ...s, handsets, alarms: [...raised, ...alarms].slice(0, MAX_ALARMS), version: s.version + 1 };
    }
    case "handset": {
      const st = m.state;
      if (st.status === "closed") {
        // disconnected: it leaves the list (as it leaves the server's snapshot)
        const { [st.name]: _gone, ...handsets } = s.handsets;
        const alarms = s.alarms.filter((a) => a.handset !== st.name); // nobody to attend to
        return { ...s, handsets, alarms, followed: s.followed === st.name ? null : s.followed, version: s.version + 1 };
      }
      const h = fromState(st, s.handsets[st.name]);
      const handsets = { ...s.handsets, [st.name]: withPoint(h, at, st.x, st.y, s.trailMinutes) };
      return { ...s, handsets, alarms: st.acknowledged?.length ? acknowledgedBy(s.alarms, handsets) : s.alarms, version: s.version + 1 };
    }
    case "position":
    case "step": {
      const name = m.handset;
      const h = name != null ? s.handsets[name] : undefined;
      if (!h || name == null) return s;
      const moved = withPoint(h, at, m.x, m.y, s.trailMinutes);
      return { ...s, handsets: { ...s.handsets, [name]: { ...moved, heading_deg: m.heading_deg ?? h.heading_deg } }, version: s.version + 1 };
    }
    case "fix": {
      // the track jumps to the fix: a fresh trail starts there (the one before was off)
      const h = s.handsets[m.handset];
      if (!h) return s;
      const fixed: Handset = { ...h, x: m.x, y: m.y, trail: [{ at, x: m.x, y: m.y }], fix: { checkpoint: m.checkpoint ?? null, moved_m: m.moved_m, at } };
      return { ...s, handsets: { ...s.handsets, [m.handset]: fixed }, version: s.version + 1 };
    }
    case "problem": {
      const h = m.handset != null ? s.handsets[m.handset] : undefined;
      if (!h || m.handset == null) return s;
      return { ...s, handsets: { ...s.handsets, [m.handset]: { ...h, problem: { kind: m.kind, message: m.message, at } } }, version: s.version + 1 };
    }
    case "alarm": {
      const key = alarmKey(m.handset, m.kind);
      const rest = s.alarms.filter((a) => a.key !== key);
      const previous = s.alarms.find((a) => a.key === key);
      const alarm: Alarm = {
        key,
        handset: m.handset,
        kind: m.kind,
        // an acknowledgement keeps the words of the alarm it acknowledges
        message: m.acknowledged && previous ? previous.message : m.message,
        since: m.since,
        active: m.active,
        acknowledged: m.acknowledged || (m.active ? (previous?.active && previous.since === m.since ? previous.acknowledged : false) : (previous?.acknowledged ?? false)),
      };
      return { ...s, alarms: [alarm, ...rest].slice(0, MAX_ALARMS), version: s.version + 1 };
    }
    default:
      return s;
  }
}

export function reduceMonitor(state: MonitorState, actions: readonly MonitorAction[]): MonitorState {
  let s = state;
  for (const a of actions) {
    switch (a.kind) {
      case "message":
        s = onMessage(s, a.at, a.message);
        break;
      case "acknowledge":
        s = { ...s, alarms: s.alarms.map((x) => (x.key === a.key ? { ...x, acknowledged: true } : x)), version: s.version + 1 };
        break;
      case "follow":
        s = { ...s, followed: a.handset, version: s.version + 1 };
        break;
      case "trail":
        s = { ...s, trailMinutes: a.minutes, version: s.version + 1 };
        break;
      case "prune": {
        const cut = a.at - s.trailMinutes * 60_000;
        let changed = false;
        const handsets: Record<string, Handset> = {};
        for (const [name, h] of Object.entries(s.handsets)) {
          if (h.trail.length && h.trail[0]!.at < cut) {
            changed = true;
            handsets[name] = { ...h, trail: h.trail.filter((p) => p.at >= cut) };
          } else handsets[name] = h;
        }
        if (changed) s = { ...s, handsets, version: s.version + 1 };
        break;
      }
    }
  }
  return s;
}

/** Why a handset is not sending, as the server keeps it (so a reload or a second operator
 * sees it too), and what the operator must do when the server has given up; null while it
 * sends. */
export function connectionNote(state: HandsetState): string | null {
  if (state.given_up) {
    const why = state.problem ? `${state.problem}. ` : "";
    return `${why}The server has stopped trying: disconnect it and connect it again.`;
  }
  return state.problem ? `${state.problem}; waiting for it to come back` : null;
}

/** The latest problem to show beside the connection note: none when it says the same. */
export function otherProblem(h: Handset): HandsetProblem | null {
  return h.problem && h.problem.message !== h.state.problem ? h.problem : null;
}

/** Alarms that are active and not yet acknowledged. */
export function unacknowledged(s: MonitorState): Alarm[] {
  return s.alarms.filter((a) => a.active && !a.acknowledged);
}
