// The event stream: one interface for the server's WebSockets (/ws/replay/{id}, /ws/live)
// and for the in-browser replay of an analysis. Views subscribe to typed messages and
// send typed controls; they never know which one they hold.
import type { ClientMessage, ServerMessage } from "./messages";

export type StreamState = "connecting" | "open" | "closed" | "failed";

export interface Stream {
  onMessage(fn: (message: ServerMessage) => void): () => void;
  onState(fn: (state: StreamState, detail: string) => void): () => void;
  send(message: ClientMessage): void;
  close(): void;
  readonly kind: "server" | "browser";
}

/** Listener sets shared by the implementations. */
export class Emitter {
  private messages = new Set<(m: ServerMessage) => void>();
  private states = new Set<(s: StreamState, detail: string) => void>();
  state: StreamState = "connecting";

  onMessage(fn: (m: ServerMessage) => void): () => void {
    this.messages.add(fn);
    return () => this.messages.delete(fn);
  }

  onState(fn: (s: StreamState, detail: string) => void): () => void {
    this.states.add(fn);
    fn(this.state, "");
    return () => this.states.delete(fn);
  }

  emit(m: ServerMessage): void {
    for (const fn of this.messages) fn(m);
  }

  setState(s: StreamState, detail = ""): void {
    this.state = s;
    for (const fn of this.states) fn(s, detail);
  }
}

/** Parse one frame: a JSON object with a string ``type``; anything else is null. */
export function parseMessage(data: unknown): ServerMessage | null {
  if (typeof data !== "string") return null;
  try {
    const value: unknown = JSON.parse(data);
    if (value && typeof value === "object" && typeof (value as { type?: unknown }).type === "string") return value as ServerMessage;
  } catch {
    /* not JSON */
  }
  return null;
}

/** Delay before reconnection attempt ``n`` (0-based): 0.5 s doubling up to 10 s. */
export function backoffMs(n: number): number {
  return Math.min(10_000, 500 * 2 ** Math.min(n, 5));
}

export interface SocketOptions {
  /** Reconnect after a drop (the live stream); a replay does not. */
  reconnect: boolean;
  /** Called after each (re)connection, e.g. to resend the replay's controls. */
  onOpen?: (send: (m: ClientMessage) => void) => void;
}

export class SocketStream extends Emitter implements Stream {
  readonly kind = "server" as const;
  private socket: WebSocket | null = null;
  private attempts = 0;
  private closed = false;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private everOpened = false;

  constructor(
    private readonly url: string,
    private readonly options: SocketOptions,
  ) {
    super();
    this.connect();
  }

  private connect(): void {
    this.setState("connecting", this.attempts ? `reconnecting (attempt ${this.attempts + 1})` : "");
    let socket: WebSocket;
    try {
      socket = new WebSocket(this.url);
    } catch (error) {
      this.setState("failed", String(error));
      return;
    }
    this.socket = socket;
    socket.onopen = () => {
      this.attempts = 0;
      this.everOpened = true;
      this.setState("open");
      this.options.onOpen?.((m) => this.send(m));
    };
    socket.onmessage = (event) => {
      const message = parseMessage(event.data);
      if (message) this.emit(message);
    };
    socket.onclose = (event) => {
      this.socket = null;
      if (this.closed) return;
      if (this.options.reconnect) {
        this.setState("connecting", `${closeReason(event.code, event.reason)}; reconnecting`);
        this.timer = setTimeout(() => this.connect(), backoffMs(this.attempts++));
      } else {
        this.setState(this.everOpened ? "closed" : "failed", closeReason(event.code, event.reason));
      }
    };
  }

  send(message: ClientMessage): void {
    if (this.socket?.readyState === WebSocket.OPEN) this.socket.send(JSON.stringify(message));
  }

  close(): void {
    this.closed = true;
    if (this.timer) clearTimeout(this.timer);
    this.socket?.close();
    this.setState("closed");
  }
}

/** What a WebSocket's close code means, in words (the server's own reason when it gave one). */
export function closeReason(code: number, reason = ""): string {
  if (reason) return reason;
  const words: Record<number, string> = {
    1000: "closed",
    1001: "the server is going away",
    1006: "the connection was lost",
    1011: "the server failed",
    1012: "the server restarted",
    1013: "the server is overloaded; try again later",
    4403: "refused",
    4404: "not found",
    4408: "cut off: this page took no message for too long",
    4409: "cut off: too many messages waited for this page",
    4422: "the request was not valid",
    4429: "cut off: this page sent too many messages",
  };
  return `${words[code] ?? "closed"} (code ${code})`;
}
