import { describe, expect, it } from "vitest";
import type { HandsetState, ServerMessage } from "../api/messages";
import { checkTrailMinutes, connectionNote, initialMonitor, otherProblem, reduceMonitor, unacknowledged, type MonitorAction } from "./monitor";

function hs(name: string, x: number, status: HandsetState["status"] = "online", alarms: HandsetState["alarms"] = []): HandsetState {
  return { name, port: "/dev/pts/3", status, run: 1, x, y: 0, heading_deg: 0, steps: 0, distance_m: 0, t: 0, last_sample_at: 0, last_step_at: null, connected_at: 0, samples: 0, lost_frames: 0, alarms, recording: null, problem: null, given_up: false, profile: null };
}
const msg = (at: number, message: ServerMessage): MonitorAction => ({ kind: "message", at, message });
const pos = (name: string, x: number): ServerMessage => ({ type: "position", version: 1, handset: name, run: 1, t: x, x, y: 0, heading_deg: 45 });

describe("reduceMonitor", () => {
  it("a snapshot lists every handset", () => {
    const s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [hs("a", 0), hs("b", 1, "stale")] })]);
    expect(Object.keys(s.handsets)).toEqual(["a", "b"]);
    expect(s.handsets.b!.state.status).toBe("stale");
  });
  it("a snapshot brings the alarms raised before the client connected", () => {
    const stopped = { ...hs("b", 1, "online", ["no_movement"]), last_step_at: 40 };
    const s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [hs("a", 0), stopped] })]);
    expect(unacknowledged(s).map((a) => [a.key, a.since, a.message])).toEqual([["b/no_movement", 40, "b has not moved"]]);
    // the alarm message that follows (or a second snapshot) does not list it twice
    const again = reduceMonitor(s, [msg(1, { type: "snapshot", version: 1, handsets: [hs("a", 0), stopped] })]);
    expect(again.alarms.length).toBe(1);
    const cleared = reduceMonitor(again, [msg(2, { type: "alarm", version: 1, handset: "b", kind: "no_movement", active: false, since: 40, acknowledged: false, message: "b: no_movement cleared" })]);
    expect(unacknowledged(cleared)).toEqual([]);
  });
  it("a disconnected handset leaves the list, and is no longer followed", () => {
    let s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [hs("a", 0), hs("b", 1)] }), { kind: "follow", handset: "b" }]);
    s = reduceMonitor(s, [msg(1, { type: "alarm", version: 1, handset: "b", kind: "silent", active: true, since: 1, acknowledged: false, message: "b sends nothing" })]);
    expect(unacknowledged(s).length).toBe(1);
    s = reduceMonitor(s, [msg(2, { type: "handset", version: 1, state: hs("b", 1, "closed") })]);
    expect(Object.keys(s.handsets)).toEqual(["a"]);
    expect(s.followed).toBeNull();
    expect(unacknowledged(s)).toEqual([]); // its alarms went with it
  });
  it("keeps each handset's latest problem, and ignores problems of no handset known", () => {
    let s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [hs("a", 0)] })]);
    const problem = (handset: string | null, kind: string, message: string): ServerMessage => ({ type: "problem", version: 1, kind, message, t: 1, handset, field: null });
    s = reduceMonitor(s, [msg(5000, problem("a", "lost_frames", "4 data frames lost")), msg(6000, problem("a", "device_error", "another board answered"))]);
    expect(s.handsets.a!.problem).toEqual({ kind: "device_error", message: "another board answered", at: 6000 });
    s = reduceMonitor(s, [msg(7000, { type: "handset", version: 1, state: hs("a", 1) })]);
    expect(s.handsets.a!.problem?.kind).toBe("device_error"); // kept across state updates
    expect(reduceMonitor(s, [msg(8000, problem("ghost", "lost_frames", "x"))])).toBe(s);
  });
  it("positions grow the trail, repeated positions do not", () => {
    let s = reduceMonitor(initialMonitor, [msg(0, { type: "handset", version: 1, state: hs("a", 0) })]);
    s = reduceMonitor(s, [msg(1000, pos("a", 1)), msg(2000, pos("a", 1)), msg(3000, pos("a", 2))]);
    expect(s.handsets.a!.trail.map((p) => p.x)).toEqual([0, 1, 2]);
    expect(s.handsets.a!.heading_deg).toBe(45);
  });
  it("a fix moves the handset and starts a fresh trail there", () => {
    let s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [hs("a", 0)] }), msg(1000, pos("a", 1)), msg(2000, pos("a", 2))]);
    expect(s.handsets.a!.trail.length).toBe(3);
    const fix: ServerMessage = { type: "fix", version: 1, handset: "a", run: 1, t: 2, x: 30, y: 8, moved_m: 28.1, checkpoint: "A-lobby" };
    s = reduceMonitor(s, [msg(3000, fix), msg(3500, { type: "fix", version: 1, handset: "ghost", run: 1, t: 2, x: 1, y: 1, moved_m: 0, checkpoint: null })]);
    const a = s.handsets.a!;
    expect([a.x, a.y, a.trail]).toEqual([30, 8, [{ at: 3000, x: 30, y: 8 }]]);
    expect(a.fix).toEqual({ checkpoint: "A-lobby", moved_m: 28.1, at: 3000 });
    expect(Object.keys(s.handsets)).toEqual(["a"]);
    s = reduceMonitor(s, [msg(4000, pos("a", 31))]);  // and the track goes on from there
    expect(s.handsets.a!.trail.map((p) => p.x)).toEqual([30, 31]);
  });
  it("a position for an unknown handset is ignored", () => {
    expect(reduceMonitor(initialMonitor, [msg(0, pos("ghost", 1))])).toBe(initialMonitor);
  });
  it("trails keep only the last N minutes", () => {
    let s = reduceMonitor(initialMonitor, [{ kind: "trail", minutes: 1 }, msg(0, { type: "handset", version: 1, state: hs("a", 0) })]);
    s = reduceMonitor(s, [msg(30_000, pos("a", 1)), msg(70_000, pos("a", 2))]);
    expect(s.handsets.a!.trail.map((p) => p.x)).toEqual([1, 2]);
    s = reduceMonitor(s, [{ kind: "prune", at: 100_000 }]);
    expect(s.handsets.a!.trail.map((p) => p.x)).toEqual([2]);
  });
  it("an alarm is raised, acknowledged, and a new one needs acknowledging again", () => {
    const alarm = (active: boolean, since: number): ServerMessage => ({ type: "alarm", version: 1, handset: "a", kind: "no_movement", active, since, acknowledged: false, message: "no step for 30 s" });
    let s = reduceMonitor(initialMonitor, [msg(0, alarm(true, 5))]);
    expect(unacknowledged(s).length).toBe(1);
    s = reduceMonitor(s, [{ kind: "acknowledge", key: "a/no_movement" }]);
    expect(unacknowledged(s).length).toBe(0);
    expect(s.alarms[0]!.acknowledged).toBe(true);
    s = reduceMonitor(s, [msg(1, alarm(false, 5))]);
    expect(s.alarms[0]!.active).toBe(false);
    s = reduceMonitor(s, [msg(2, alarm(true, 50))]);
    expect(unacknowledged(s).length).toBe(1);
  });
  it("an acknowledgement by another operator reaches this one, by message or by state", () => {
    const raised: ServerMessage = { type: "alarm", version: 1, handset: "a", kind: "no_movement", active: true, since: 5, acknowledged: false, message: "a has not moved" };
    const seen: ServerMessage = { ...raised, acknowledged: true, message: "a: no_movement acknowledged" };
    let s = reduceMonitor(initialMonitor, [msg(0, raised), msg(1, seen)]);
    expect(unacknowledged(s)).toEqual([]);
    expect(s.alarms[0]!.message).toBe("a has not moved"); // the alarm's own words stay
    // a page opened later: the snapshot's state says which raised alarms were acknowledged
    const stopped = { ...hs("b", 1, "online", ["no_movement", "silent"]), acknowledged: ["no_movement" as const] };
    s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [stopped] })]);
    expect(unacknowledged(s).map((a) => a.key)).toEqual(["b/silent"]);
    // an alarm this page knows, acknowledged elsewhere and told by the handset's state
    s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [hs("c", 0)] }), msg(1, { ...raised, handset: "c" })]);
    expect(unacknowledged(s).length).toBe(1);
    s = reduceMonitor(s, [msg(2, { type: "handset", version: 1, state: { ...hs("c", 0, "online", ["no_movement"]), acknowledged: ["no_movement"] } })]);
    expect(unacknowledged(s)).toEqual([]);
  });
  it("a snapshot after a reconnect says whether a raised alarm is acknowledged", () => {
    // acknowledged here; while this page was cut off, the handset walked and stood again:
    // the server's new alarm is not acknowledged, and the snapshot says so
    const raised: ServerMessage = { type: "alarm", version: 1, handset: "a", kind: "no_movement", active: true, since: 5, acknowledged: false, message: "a has not moved" };
    let s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [hs("a", 0)] }), msg(1, raised), { kind: "acknowledge", key: "a/no_movement" }]);
    expect(unacknowledged(s)).toEqual([]);
    const again = { ...hs("a", 0, "online", ["no_movement"]), last_step_at: 60, acknowledged: [] };
    s = reduceMonitor(s, [msg(2, { type: "snapshot", version: 1, handsets: [again] })]);
    expect(unacknowledged(s).map((a) => a.key)).toEqual(["a/no_movement"]);
  });
  it("follows a handset", () => {
    expect(reduceMonitor(initialMonitor, [{ kind: "follow", handset: "a" }]).followed).toBe("a");
  });
  it("says why a handset is silent from its state, and what to do once the server gave up", () => {
    expect(connectionNote(hs("a", 0))).toBeNull();
    const lost = { ...hs("a", 0, "offline"), problem: "/dev/ttyACM0: the port vanished (EIO)" };
    expect(connectionNote(lost)).toBe("/dev/ttyACM0: the port vanished (EIO); waiting for it to come back");
    const gone = { ...lost, problem: "/dev/ttyACM0: the port did not come back within 60 s", given_up: true };
    expect(connectionNote(gone)).toBe("/dev/ttyACM0: the port did not come back within 60 s. The server has stopped trying: disconnect it and connect it again.");
    expect(connectionNote({ ...gone, problem: null })).toBe("The server has stopped trying: disconnect it and connect it again.");
  });
  it("shows the latest live problem only when the connection note does not say it already", () => {
    let s = reduceMonitor(initialMonitor, [msg(0, { type: "snapshot", version: 1, handsets: [{ ...hs("a", 0, "offline"), problem: "the port vanished" }] })]);
    s = reduceMonitor(s, [msg(1000, { type: "problem", version: 1, kind: "disconnected", message: "the port vanished", t: 1, handset: "a", field: null })]);
    expect(otherProblem(s.handsets.a!)).toBeNull();
    s = reduceMonitor(s, [msg(2000, { type: "problem", version: 1, kind: "lost_frames", message: "4 data frames lost", t: 2, handset: "a", field: null })]);
    expect(otherProblem(s.handsets.a!)?.message).toBe("4 data frames lost");
  });
});

describe("checkTrailMinutes", () => {
  it("takes 0.5 to 240 minutes", () => {
    expect(checkTrailMinutes("0.5")).toEqual({ ok: true, minutes: 0.5 });
    expect(checkTrailMinutes("240")).toEqual({ ok: true, minutes: 240 });
  });
  it("refuses none, zero, a negative or too long a trail, saying the range", () => {
    for (const typed of ["", " ", "0", "-5", "0.4", "241", "abc"]) expect(checkTrailMinutes(typed)).toEqual({ ok: false, error: "A trail is 0.5 to 240 minutes." });
  });
});
