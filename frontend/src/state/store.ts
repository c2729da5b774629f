// A tiny store: messages are queued and folded by a pure batch reducer once per frame
// (one animation-frame commit), then subscribers see the new state. The scheduler is
// injectable so the unit tests run without a browser.

export type Scheduler = (run: () => void) => void;

export const frameScheduler: Scheduler = (run) => {
  if (typeof requestAnimationFrame === "function") requestAnimationFrame(() => run());
  else setTimeout(run, 16);
};

export class Store<S, M> {
  private queue: M[] = [];
  private scheduled = false;
  private listeners = new Set<(state: S, previous: S) => void>();

  constructor(
    private current: S,
    private readonly reduce: (state: S, messages: readonly M[]) => S,
    private readonly schedule: Scheduler = frameScheduler,
  ) {}

  get state(): S {
    return this.current;
  }

  /** Queue a message; the reducer runs at the next commit. */
  dispatch(message: M): void {
    this.queue.push(message);
    if (!this.scheduled) {
      this.scheduled = true;
      this.schedule(() => this.commit());
    }
  }

  /** Fold everything queued now (also what the scheduler calls). */
  commit(): void {
    this.scheduled = false;
    if (!this.queue.length) return;
    const batch = this.queue;
    this.queue = [];
    const previous = this.current;
    this.current = this.reduce(previous, batch);
    if (this.current !== previous) for (const fn of this.listeners) fn(this.current, previous);
  }

  /** Replace the state outright (e.g. a new session). */
  reset(state: S): void {
    this.queue = [];
    const previous = this.current;
    this.current = state;
    for (const fn of this.listeners) fn(state, previous);
  }

  subscribe(fn: (state: S, previous: S) => void): () => void {
    this.listeners.add(fn);
    return () => this.listeners.delete(fn);
  }
}
