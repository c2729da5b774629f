import { describe, expect, it } from "vitest";
import { formatAddress, parseAddress } from "./address";

describe("the page's address", () => {
  it("round-trips the view, the recording and the map", () => {
    const hash = formatAddress("replay", "0123456789abcdef", "fedcba9876543210");
    expect(hash).toBe("#/replay?recording=0123456789abcdef&map=fedcba9876543210");
    expect(parseAddress(hash)).toEqual({ view: "replay", recording: "0123456789abcdef", map: "fedcba9876543210" });
  });
  it("tells no floor plan from a map not given", () => {
    expect(parseAddress(formatAddress("tuning", null, null))).toEqual({ view: "tuning", recording: null, map: null });
    expect(parseAddress("#/monitor")).toEqual({ view: "monitor", recording: null, map: undefined });
    // a map the operator did not choose stays out of the address: it follows the recording
    expect(formatAddress("replay", "0123456789abcdef", undefined)).toBe("#/replay?recording=0123456789abcdef");
    expect(formatAddress("maps", null, undefined)).toBe("#/maps"); // no bare "?"
    expect(parseAddress("#/maps")).toEqual({ view: "maps", recording: null, map: undefined });
  });
  it("ignores what is not a view address", () => {
    expect(parseAddress("")).toEqual({ view: null, recording: null, map: undefined });
    expect(parseAddress("#token=abc")).toEqual({ view: null, recording: null, map: undefined });
  });
});
