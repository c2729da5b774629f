import { describe, expect, it } from "vitest";
import { clock, ended, pause, play, seek, setSpeed, timeAt } from "./clock";

describe("clock", () => {
  it("stands still until played, then runs at its speed", () => {
    let c = clock(10, 20, 2);
    expect(timeAt(c, 5000)).toBe(10);
    c = play(c, 1000);
    expect(timeAt(c, 2000)).toBe(12);
  });
  it("pauses where it is and seeks within the span", () => {
    let c = play(clock(0, 10), 0);
    c = pause(c, 3000);
    expect(timeAt(c, 9000)).toBe(3);
    expect(timeAt(seek(c, 99, 9000), 9000)).toBe(10);
    expect(timeAt(seek(c, -5, 9000), 9000)).toBe(0);
  });
  it("a speed change keeps the current time", () => {
    let c = play(clock(0, 100), 0);
    c = setSpeed(c, 10, 2000);
    expect(timeAt(c, 2000)).toBe(2);
    expect(timeAt(c, 3000)).toBe(12);
  });
  it("speed 0 is as fast as possible: the end at once", () => {
    const c = play(clock(0, 100, 0), 0);
    expect(timeAt(c, 1)).toBe(100);
    expect(ended(c, 1)).toBe(true);
  });
  it("playing at the end starts over", () => {
    const c = play(seek(clock(0, 10), 10, 0), 0);
    expect(timeAt(c, 0)).toBe(0);
  });
});
