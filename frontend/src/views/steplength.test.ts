import { describe, expect, it } from "vitest";
import { checkDistance } from "./steplength";

describe("checkDistance", () => {
  it("takes a positive decimal number of metres", () => {
    expect(checkDistance("40")).toEqual({ ok: true, metres: 40 });
    expect(checkDistance(" 91.5 ")).toEqual({ ok: true, metres: 91.5 });
  });
  it("refuses none, zero, a negative, hex or too far, saying why", () => {
    expect(checkDistance("0")).toEqual({ ok: false, error: "The distance must be greater than 0 m." });
    expect(checkDistance("-3")).toEqual({ ok: false, error: "The distance must be greater than 0 m." });
    expect(checkDistance("0x10")).toEqual({ ok: false, error: "Enter the distance walked in metres." });
    expect(checkDistance("")).toEqual({ ok: false, error: "Enter the distance walked in metres." });
    expect(checkDistance("200000")).toEqual({ ok: false, error: "The distance must be at most 100000 m." });
  });
});
