import { readFileSync, existsSync } from "node:fs";
import { afterEach, describe, expect, it, vi } from "vitest";
// @ts-expect-error: a plain .mjs script without types
import { schemaToTs } from "../../scripts/schema-types.mjs";
import { ApiError, Client, listOf, mapEntry, toProblem, wsUrl } from "./client";
import { eventsBetween } from "./local";
import { backoffMs, closeReason, parseMessage } from "./stream";
import type { Analysis } from "./types";

describe("REST helpers", () => {
  it("list answers may be bare or wrapped", () => {
    expect(listOf([1, 2])).toEqual([1, 2]);
    expect(listOf({ recordings: [3] }, "recordings")).toEqual([3]);
    expect(listOf({ items: [4] })).toEqual([4]);
    expect(listOf(null)).toEqual([]);
  });
  it("a map answer is a row with its document or the document itself", () => {
    const doc = { format: "pdr-map", name: "campus" };
    expect(mapEntry({ id: "ab", name: "campus", revision: 3, georeferenced: true, map: doc, image_url: "/api/maps/ab/image" })).toMatchObject({ id: "ab", revision: 3, doc, image_url: "/api/maps/ab/image" });
    expect(mapEntry({ id: "ab", name: "campus", revision: 3, georeferenced: false, image_size_px: [10, 20] })).toMatchObject({ doc: null, image_size_px: [10, 20] });
    expect(mapEntry({ ...doc, id: "cd" })).toMatchObject({ id: "cd", name: "campus", doc: { format: "pdr-map" } });
  });
  it("errors read as the server's detail with where in the file", () => {
    const e = new ApiError(422, toProblem(422, { detail: "walk.csv: not a recording", line: 3, column: 7 }, "upload"));
    expect(e.readable).toBe("walk.csv: not a recording (line 3, column 7)");
    expect(toProblem(413, "too big", "walk.csv").detail).toMatch(/too large/);
    expect(toProblem(422, { detail: [{ loc: ["body", "file"], msg: "field required" }] }, "x").detail).toBe("body.file: field required");
  });
  it("WebSocket URLs follow the page's scheme", () => {
    expect(wsUrl("/ws/live", { protocol: "https:", host: "h:1" })).toBe("wss://h:1/ws/live");
    expect(wsUrl("/ws/live", { protocol: "http:", host: "h" })).toBe("ws://h/ws/live");
  });
});

describe("stream", () => {
  it("parses typed JSON frames only", () => {
    expect(parseMessage('{"type":"status"}')).toEqual({ type: "status" });
    expect(parseMessage("[1]")).toBeNull();
    expect(parseMessage("nope")).toBeNull();
    expect(parseMessage(new ArrayBuffer(2))).toBeNull();
  });
  it("backs off from 0.5 s to at most 10 s", () => {
    expect([0, 1, 2, 10].map(backoffMs)).toEqual([500, 1000, 2000, 10000]);
  });
  it("says why a socket closed in words, the server's own reason first", () => {
    expect(closeReason(1012)).toBe("the server restarted (code 1012)");
    expect(closeReason(4429)).toMatch(/sent too many messages/);
    expect(closeReason(4999)).toBe("closed (code 4999)");
    expect(closeReason(4404, "no recording 'x'")).toBe("no recording 'x'");
  });
});

describe("the operator token", () => {
  const answering = (status: number) => vi.fn(async () => new Response(status === 204 ? null : JSON.stringify({ detail: "this action needs the operator token (wrong)" }), { status }));
  const client = (token: string) => new Client("", { get: () => token, set: () => undefined });
  afterEach(() => vi.unstubAllGlobals());
  it("is checked with the server, which says right or wrong", async () => {
    vi.stubGlobal("fetch", answering(204));
    expect(await client("t").checkToken()).toBe("right");
    vi.stubGlobal("fetch", answering(401));
    expect(await client("t").checkToken()).toBe("wrong");
    vi.stubGlobal("fetch", vi.fn(async () => Promise.reject(new Error("down"))));
    expect(await client("t").checkToken()).toBe("unknown");
  });
  it("a refusal says where to enter the token, and whether the one given is wrong", async () => {
    vi.stubGlobal("fetch", answering(401));
    await expect(client("").request("POST", "/api/profiles", {}, "save the profile")).rejects.toThrow(/save the profile: it needs the operator token; enter it under Operator token/);
    await expect(client("x").request("POST", "/api/profiles", {}, "save the profile")).rejects.toThrow(/not the server's/);
  });
});

describe("a position fix", () => {
  const client = new Client("", { get: () => "t", set: () => undefined });
  afterEach(() => vi.unstubAllGlobals());
  const state = { name: "guard", x: 1, y: 2 };
  it("is sent again under the same id after a 504, and only then", async () => {
    const bodies: { id: string; checkpoint: string }[] = [];
    const answers = [504, 200];
    vi.stubGlobal("fetch", vi.fn(async (_url: string, init: RequestInit) => {
      bodies.push(JSON.parse(init.body as string));
      const status = answers.shift()!;
      return new Response(JSON.stringify(status === 200 ? state : { detail: "the live worker did not answer; try again" }), { status });
    }));
    expect(await client.fix("guard", { checkpoint: "A-lobby" })).toEqual(state);
    expect(bodies).toHaveLength(2);
    expect(bodies[0]!.id).toMatch(/^[0-9a-f]{16}$/);
    expect(bodies[1]).toEqual(bodies[0]);
    // another fix: another id; a refusal other than 504 is not sent again
    answers.push(422);
    await expect(client.fix("guard", { checkpoint: "nowhere" })).rejects.toThrow();
    expect(bodies).toHaveLength(3);
    expect(bodies[2]!.id).not.toBe(bodies[0]!.id);
  });
});

describe("in-browser replay", () => {
  const a = {
    steps: [1, 2, 3].map((t) => ({ index: t - 1, t, t_start: t - 1, x: t, y: 0 })),
    headings: { t: [0.5, 1.5, 2.5], heading_deg: [1, 2, 3], compass_deg: null, gyro_deg: [4, 5, 6] },
  } as unknown as Analysis;
  it("emits the steps and headings between two times", () => {
    const m = eventsBetween(a, 1, 1, 3, false);
    expect(m.map((x) => x.type)).toEqual(["step", "step", "heading"]);
    const h = m[2]!;
    expect(h.type === "heading" && h.t).toEqual([1.5, 2.5]);
    expect(h.type === "heading" && h.gyro_deg).toEqual([5, 6]);
  });
});

describe("message types", () => {
  const schemaPath = new URL("./messages.schema.json", import.meta.url);
  it.skipIf(!existsSync(schemaPath))("src/api/messages.ts is generated from the current schema (npm run types)", () => {
    const expected = schemaToTs(JSON.parse(readFileSync(schemaPath, "utf-8")));
    expect(readFileSync(new URL("./messages.ts", import.meta.url), "utf-8")).toBe(expected);
  });
});
