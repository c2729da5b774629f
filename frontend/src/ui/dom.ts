// Small DOM helpers: an element builder, labelled controls, and the page's live regions.

type Attrs = Record<string, string | number | boolean | null | undefined | EventListener>;
type Child = Node | string | null | undefined | false;

/** ``h("button", {type: "button", onclick: f}, "Play")`` */
export function h<K extends keyof HTMLElementTagNameMap>(tag: K, attrs: Attrs = {}, ...children: Child[]): HTMLElementTagNameMap[K] {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value == null || value === false) continue;
    if (key.startsWith("on") && typeof value === "function") el.addEventListener(key.slice(2), value as EventListener);
    else if (key === "className") el.className = String(value);
    else if (key === "text") el.textContent = String(value);
    else if (value === true) el.setAttribute(key, "");
    else el.setAttribute(key, String(value));
  }
  for (const c of children) if (c != null && c !== false) el.append(c);
  return el;
}

let uid = 0;
export const newId = (prefix: string): string => `${prefix}-${++uid}`;

/** A label and its control, joined by id. */
export function labelled(text: string, control: HTMLElement, hint?: string): HTMLElement {
  const id = control.id || newId("c");
  control.id = id;
  const wrap = h("div", { className: "field" }, h("label", { for: id }, text), control);
  if (hint) {
    const hid = newId("hint");
    control.setAttribute("aria-describedby", hid);
    wrap.append(h("small", { id: hid, className: "hint" }, hint));
  }
  return wrap;
}

export function button(text: string, onClick: (e: MouseEvent) => void, attrs: Attrs = {}): HTMLButtonElement {
  return h("button", { type: "button", ...attrs, onclick: onClick as EventListener }, text);
}

export function options(select: HTMLSelectElement, items: { value: string; label: string }[], selected?: string): void {
  const keep = selected ?? select.value;
  select.replaceChildren(...items.map((o) => h("option", { value: o.value }, o.label)));
  if (items.some((o) => o.value === keep)) select.value = keep;
}

/** How long a notice stays (ms): errors longer, to be read. */
const NOTICE_MS = { info: 6000, error: 12000 } as const;

/** Mark ``control`` invalid with ``message`` in ``note`` (its text beside it), or, with
 * null, valid and the note empty. */
export function markField(control: Element | undefined, note: Element | undefined, message: string | null): void {
  if (message === null) control?.removeAttribute("aria-invalid");
  else control?.setAttribute("aria-invalid", "true");
  if (note) note.textContent = message ?? "";
}

/** Announce a message in the page's status line (polite) or as an alert. */
export function notify(text: string, kind: "info" | "error" = "info"): void {
  const region = document.getElementById(kind === "error" ? "alert-region" : "status-region") as (HTMLElement & { _t?: number }) | null;
  if (!region) return;
  region.textContent = text;
  region.classList.toggle("visible", Boolean(text));
  clearTimeout(region._t);
  region._t = window.setTimeout(() => region.classList.remove("visible"), NOTICE_MS[kind]);
  // a success says the trouble before it is over: the old error goes
  const alert = document.getElementById("alert-region");
  if (kind === "info" && text && alert) alert.classList.remove("visible");
}

/** Take the page's status line down: a later failure makes its success old news. */
export function clearStatus(): void {
  notify("");
}

/** An error as one readable line. */
export function describe(error: unknown): string {
  if (error && typeof error === "object" && "readable" in error) return String((error as { readable: string }).readable);
  if (error instanceof Error) return error.message;
  return String(error);
}

export function fmt(v: number | null | undefined, digits = 2, unit = ""): string {
  if (v == null || !Number.isFinite(v)) return "–";
  return `${v.toFixed(digits)}${unit ? ` ${unit}` : ""}`;
}

export function bytes(n: number): string {
  if (n < 1024) return `${n} B`;
  if (n < 1024 ** 2) return `${(n / 1024).toFixed(1)} KiB`;
  return `${(n / 1024 ** 2).toFixed(1)} MiB`;
}

/** Is the key event meant for a text field (so global shortcuts keep out)? */
export function typing(e: KeyboardEvent): boolean {
  const t = e.target as HTMLElement | null;
  if (!t) return false;
  if (t.isContentEditable) return true;
  const tag = t.tagName;
  if (tag === "TEXTAREA" || tag === "SELECT") return true;
  if (tag === "INPUT") {
    const type = (t as HTMLInputElement).type;
    return !["range", "checkbox", "radio", "button"].includes(type);
  }
  return false;
}

/** Load an image; resolves null on failure. */
export function loadImage(url: string): Promise<HTMLImageElement | null> {
  return new Promise((resolve) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => resolve(null);
    img.src = url;
  });
}
