import { describe, expect, it } from "vitest";
import { counted } from "./text";

describe("counted", () => {
  it("says one thing in the singular and others in the plural", () => {
    expect(counted(1, "checkpoint")).toBe("1 checkpoint");
    expect(counted(0, "zone")).toBe("0 zones");
    expect(counted(17, "checkpoint")).toBe("17 checkpoints");
    expect(counted(2, "unsaved drawing")).toBe("2 unsaved drawings");
  });
});
