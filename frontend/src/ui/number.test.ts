import { describe, expect, it } from "vitest";
import { checkNumber, outOfRange, parseDecimal, rangeText } from "./number";

describe("parseDecimal", () => {
  it("reads plain decimal text only", () => {
    expect(parseDecimal("20")).toBe(20);
    expect(parseDecimal(" -0.5 ")).toBe(-0.5);
    expect(parseDecimal(".5")).toBe(0.5);
    expect(parseDecimal("+3.")).toBe(3);
    for (const text of ["", " ", "abc", "0x10", "0b1", "1e3", "Infinity", "1,5", "1.2.3", "--1"]) expect(parseDecimal(text)).toBeNull();
  });
  it("takes an exponent when asked", () => {
    expect(parseDecimal("1e3", { exponent: true })).toBe(1000);
    expect(parseDecimal("5E-1", { exponent: true })).toBe(0.5);
    expect(parseDecimal("0x10", { exponent: true })).toBeNull();
    expect(parseDecimal("1e999", { exponent: true })).toBeNull();
  });
});

describe("checkNumber", () => {
  const strength = { min: 0, minExclusive: true, max: 500, maxExclusive: false, unit: "µT" };
  it("refuses what is not a number or out of range, saying the bound", () => {
    expect(checkNumber("20", strength)).toEqual({ ok: true, value: 20 });
    expect(checkNumber("500", strength)).toEqual({ ok: true, value: 500 });
    expect(checkNumber("-5", strength)).toEqual({ ok: false, error: "must be greater than 0 µT" });
    expect(checkNumber("0", strength)).toEqual({ ok: false, error: "must be greater than 0 µT" });
    expect(checkNumber("1000", strength)).toEqual({ ok: false, error: "must be at most 500 µT" });
    expect(checkNumber("abc", strength)).toMatchObject({ ok: false, error: expect.stringMatching(/^enter a number/) });
    expect(checkNumber("1e2", strength)).toEqual({ ok: false, error: "write it without an exponent (digits, a '.' and a sign)" });
    // 400 digits are no number a field takes, and have no exponent to blame
    expect(checkNumber("9".repeat(400), strength)).toEqual({ ok: false, error: "enter a number (digits, a '.' and a sign)" });
  });
  it("words inclusive and exclusive bounds", () => {
    const range = { min: -360, minExclusive: false, max: 360, maxExclusive: true, unit: "" };
    expect(outOfRange(-361, range)).toBe("must be at least -360");
    expect(outOfRange(360, range)).toBe("must be less than 360");
    expect(outOfRange(0, range)).toBeNull();
    expect(rangeText(strength)).toBe("> 0 … 500");
    expect(rangeText(range)).toBe("-360 … < 360");
  });
});
