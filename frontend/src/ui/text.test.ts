import { describe, expect, it } from "vitest";
import { counted, profileNameProblem, uploadRefusal } from "./text";

describe("counted", () => {
  it("says one thing in the singular and others in the plural", () => {
    expect(counted(1, "checkpoint")).toBe("1 checkpoint");
    expect(counted(0, "zone")).toBe("0 zones");
    expect(counted(17, "checkpoint")).toBe("17 checkpoints");
    expect(counted(2, "unsaved drawing")).toBe("2 unsaved drawings");
  });
});

describe("uploadRefusal", () => {
  it("tells to choose the format in the selector when the server cannot tell it", () => {
    const message = `x.csv: cannot tell the format of this file from its content (its first line: 'foo,bar'); name its format (--format on the command line, format in the API and the upload form): one of pdr-csv, inemo-log, and that format's reader says what it misses. The formats: ${"pdr-csv: the project's CSV; ".repeat(40)}`;
    const { headline, whole } = uploadRefusal(message);
    expect(headline).toBe("Upload refused: x.csv: cannot tell the format of this file from its content (its first line: 'foo,bar'); choose the format in the Format selector and upload it again.");
    expect(whole).toBe(message);
  });
  it("says a folder of two formats is read as the one chosen", () => {
    const { headline } = uploadRefusal("w.zip: this folder holds the files of more than one format (phyphox, sensor-logger); keep one export per folder, or name the one to read (--format on the command line, format in the API and the upload form)");
    expect(headline).toBe("Upload refused: w.zip: this folder holds the files of more than one format (phyphox, sensor-logger); keep one export per folder, or choose the format in the Format selector and upload it again.");
  });
  it("shows a short refusal whole and folds a long one", () => {
    expect(uploadRefusal("x.csv, line 1: unknown column names 'foo'")).toEqual({ headline: "Upload refused: x.csv, line 1: unknown column names 'foo'", whole: null });
    const long = "y".repeat(300);
    expect(uploadRefusal(long)).toEqual({ headline: `Upload refused: ${"y".repeat(200)}…`, whole: long });
  });
});

describe("profileNameProblem", () => {
  it("takes the server's names and says why others are not", () => {
    expect(profileNameProblem("man-waist")).toBeNull();
    expect(profileNameProblem("Anna 2.b_c")).toBeNull();
    expect(profileNameProblem("")).toBe("Give the profile a name first.");
    expect(profileNameProblem("-lead")).toMatch(/^A profile name is letters/);
    expect(profileNameProblem("a/b")).toMatch(/^A profile name is letters/);
    expect(profileNameProblem("x".repeat(81))).toBe("A profile name is at most 80 characters.");
  });
});
