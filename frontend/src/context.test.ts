import { describe, expect, it } from "vitest";
import type { Client } from "./api/client";
import type { Analysis, MapEntry, ProfileRow, RecordingRow } from "./api/types";
import { Context, defaultRecording } from "./context";

describe("the analysis cache", () => {
  it("analyses again once the profile it ran with was changed (saved again in Tuning)", async () => {
    let profiles: ProfileRow[] = [{ id: "p1", name: "man-waist", settings: { step_length: { k: 0.5 } } }];
    const asked: unknown[] = [];
    const client = {
      profiles: () => Promise.resolve(profiles),
      analysis: (_id: string, request: unknown) => {
        asked.push(request);
        return Promise.resolve({ run: asked.length } as unknown as Analysis);
      },
    } as unknown as Client;
    const ctx = new Context(client);
    await ctx.refreshProfiles();
    await ctx.analysis("r1", { profile: "p1" });
    await ctx.analysis("r1", { profile: "p1" });
    expect(asked).toHaveLength(1);
    const key = ctx.profileKey("p1");
    profiles = [{ ...profiles[0]!, settings: { step_length: { k: 0.6 } } }];
    await ctx.refreshProfiles();
    expect(ctx.profileKey("p1")).not.toBe(key);
    expect(await ctx.analysis("r1", { profile: "p1" })).toEqual({ run: 2 });
    expect(asked).toHaveLength(2);
  });
});

describe("defaultRecording", () => {
  const rec = (name: string, extra: Partial<RecordingRow> = {}): RecordingRow => ({ id: name, name, format: "inemo-log", ...extra });
  it("opens on the first walk with a ground truth, not on a calibration turn before it", () => {
    // a calibration turn's truth names no walker; a walk's does
    const listed = [rec("compass-calibration.txt", { truth: true, walker: null }), rec("demo-synthetic-walk.csv"), rec("turns.txt", { truth: true }), rec("exp1-building-b.txt", { truth: true, walker: "man-waist" }), rec("exp2.txt", { truth: true, walker: "woman-front-pocket" })];
    expect(defaultRecording(listed)?.name).toBe("exp1-building-b.txt");
    expect(defaultRecording([rec("a.csv"), rec("walk.csv", { waypoints: 4 })])?.name).toBe("walk.csv");
  });
  it("takes the first without a walk of ground truth, none without recordings", () => {
    expect(defaultRecording([rec("a.csv"), rec("b.csv")])?.name).toBe("a.csv");
    expect(defaultRecording([])).toBeNull();
  });
});

describe("the maps list", () => {
  it("drops a deleted map from the selection, and says so to the views", async () => {
    let maps: MapEntry[] = [{ id: "m1", name: "floor-1", title: "", revision: 1, georeferenced: true, image_size_px: [10, 10], doc: null, image_url: null }];
    const ctx = new Context({ maps: () => Promise.resolve(maps) } as unknown as Client);
    await ctx.refreshMaps();
    ctx.select(null, "m1");
    const selections: (string | null)[] = [];
    ctx.on("selection", () => selections.push(ctx.mapId));
    maps = [];
    await ctx.refreshMaps();
    expect(ctx.mapId).toBeNull();
    expect(selections).toEqual([null]);
  });
});

describe("the profile a recording fits", () => {
  it("is the one a live session ran with while it is saved, else its walker's", async () => {
    let profiles: ProfileRow[] = [{ id: "p1", name: "man-waist", settings: {} }, { id: "p2", name: "tuned", settings: {} }];
    const client = { profiles: () => Promise.resolve(profiles) } as unknown as Client;
    const ctx = new Context(client);
    await ctx.refreshProfiles();
    ctx.recordings = [
      { id: "live", name: "guard-iNemo.tsv", format: "inemo-log", profile: "p2", walker: null },
      { id: "sim", name: "exp1.txt", format: "inemo-log", walker: "man-waist" },
      { id: "plain", name: "x.csv", format: "pdr-csv" },
    ] as RecordingRow[];
    expect(ctx.walkerProfile("live")).toBe("p2");
    expect(ctx.walkerProfile("sim")).toBe("p1");
    expect(ctx.walkerProfile("plain")).toBeNull();
    profiles = [profiles[0]!]; // "tuned" deleted since
    await ctx.refreshProfiles();
    expect(ctx.walkerProfile("live")).toBeNull();
  });
});

describe("profileNamed", () => {
  it("finds the saved profile a name would replace, whatever its case", async () => {
    const client = { profiles: () => Promise.resolve([{ id: "p1", name: "Anna", settings: {} }]) } as unknown as Client;
    const ctx = new Context(client);
    await ctx.refreshProfiles();
    expect(ctx.profileNamed("anna")?.id).toBe("p1");
    expect(ctx.profileNamed("ANNA")?.id).toBe("p1");
    expect(ctx.profileNamed("Anna B")).toBeUndefined();
  });
});
