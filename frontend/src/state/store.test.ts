import { describe, expect, it } from "vitest";
import { Store } from "./store";

describe("Store", () => {
  it("folds every message of a frame in one commit and notifies once", () => {
    const frames: (() => void)[] = [];
    const seen: number[][] = [];
    const store = new Store<number[], number>([], (s, m) => [...s, ...m], (run) => frames.push(run));
    store.subscribe((s) => seen.push(s));
    store.dispatch(1);
    store.dispatch(2);
    expect(frames.length).toBe(1);
    expect(store.state).toEqual([]);
    frames[0]!();
    expect(store.state).toEqual([1, 2]);
    expect(seen).toEqual([[1, 2]]);
  });
  it("does not notify when the reducer returns the same state", () => {
    let calls = 0;
    const store = new Store<number, number>(0, (s) => s, (run) => run());
    store.subscribe(() => calls++);
    store.dispatch(1);
    expect(calls).toBe(0);
  });
});
