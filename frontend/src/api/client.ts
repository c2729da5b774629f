// The typed REST client (all under /api). Changes carry the operator token as
// `Authorization: Bearer`; every error becomes an ApiError holding the server's Problem
// body, so a view can show `detail` (and the field, range, line and column) as they are.
import type { HandsetState } from "./messages";
import type { Analysis, MapDoc, MapEntry, Point, Problem, ProfileRow, RecordingRow, SettingsTree } from "./types";

export interface Georeference {
  points_px: [Point, Point];
  distance_m: number;
  origin_px?: Point;
  north_deg?: number;
  declination_deg?: number;
  revision?: number;
}

export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly problem: Problem,
  ) {
    super(problem.detail);
    this.name = "ApiError";
  }

  /** One readable line: the detail, with where in the file when the server said so. */
  get readable(): string {
    const p = this.problem;
    const where = [p.line != null ? `line ${p.line}` : "", p.column != null ? `column ${p.column}` : ""].filter(Boolean).join(", ");
    const range = p.range && !p.detail.includes(p.range) ? ` (allowed: ${p.range})` : "";
    return `${p.detail}${range}${where && !p.detail.includes(where) ? ` (${where})` : ""}`;
  }
}

export interface TokenStore {
  get(): string;
  set(token: string): void;
}

/** The operator token, kept for this browser tab only (sessionStorage). */
export function sessionToken(key = "pdr.operator_token"): TokenStore {
  let memory = "";
  return {
    get: () => {
      try {
        return sessionStorage.getItem(key) ?? memory;
      } catch {
        return memory;
      }
    },
    set: (token: string) => {
      memory = token;
      try {
        if (token) sessionStorage.setItem(key, token);
        else sessionStorage.removeItem(key);
      } catch {
        /* storage may be disabled: the in-memory copy serves */
      }
    },
  };
}

export interface AnalysisRequest {
  settings?: SettingsTree;
  profile?: string;
  start?: [number, number];
  heading_deg?: number;
  map?: string;
}

export interface UploadProgress {
  (loaded: number, total: number): void;
}

/** Turn any answer body into a Problem. */
export function toProblem(status: number, body: unknown, fallback: string): Problem {
  if (body && typeof body === "object" && "detail" in body) {
    const detail = (body as { detail: unknown }).detail;
    if (typeof detail === "string") return body as Problem;
    if (Array.isArray(detail) && detail.length) {
      const first = detail[0] as { loc?: unknown[]; msg?: string };
      return { detail: `${(first.loc ?? []).join(".")}: ${first.msg ?? "invalid"}` };
    }
  }
  if (status === 404) return { detail: `${fallback}: not found (404)` };
  if (status === 413) return { detail: `${fallback}: too large for the server (413)` };
  return { detail: `${fallback}: the server answered ${status}` };
}

/** A list answer: a bare array or an object holding one under a known key. */
export function listOf<T>(body: unknown, ...keys: string[]): T[] {
  if (Array.isArray(body)) return body as T[];
  if (body && typeof body === "object") {
    for (const key of [...keys, "items", "results"]) {
      const value = (body as Record<string, unknown>)[key];
      if (Array.isArray(value)) return value as T[];
    }
  }
  return [];
}

/** Weinberg's k that makes a walk's steps add up to its distance (section 3.1.2). */
export interface StepLengthFit {
  readonly k: number;
  readonly previous_k: number;
  readonly steps: number;
  /** The distance the steps gave with ``previous_k`` (m). */
  readonly estimated_m: number;
  readonly distance_m: number;
  readonly report: string;
}

export type CompassFitMethod = "ellipsoid" | "ellipse" | "caruso";
type Vector = [number, number, number];

/** ``POST /api/recordings/{id}/compass-fit``: the recording's magnetometer samples and the
 * hard and soft iron fitted on them (m_cal = soft_iron (m − hard_iron_uT)), or why not. */
export interface CompassFit {
  readonly method: CompassFitMethod;
  /** Magnetometer samples the fit used. */
  readonly samples: number;
  /** Up to 4000 of them, evenly spaced, in the device's axes (µT). */
  readonly raw_uT: Vector[];
  /** The same samples calibrated (null when refused). */
  readonly calibrated_uT: Vector[] | null;
  readonly hard_iron_uT: Vector | null;
  readonly soft_iron: [Vector, Vector, Vector] | null;
  /** The calibrated field's radius (a level turn's: its horizontal part). */
  readonly field_uT: number | null;
  /** Why a fit that was made may still be wrong. */
  readonly warnings: string[];
  /** Why no fit was made. */
  readonly refused: string | null;
}

/** A format an upload may be read as (``GET /api/recordings/formats``). */
export interface UploadFormat {
  readonly name: string;
  readonly summary: string;
}

/** A map answer: MapSummary (list) or MapOut (one map, its document under ``map``). */
export function mapEntry(body: unknown): MapEntry {
  const o = (body ?? {}) as Record<string, unknown>;
  const inner = [o.map, o.doc].find((v) => v && typeof v === "object" && (v as Record<string, unknown>).format === "pdr-map");
  const doc = (inner ?? (o.format === "pdr-map" ? o : null)) as MapDoc | null;
  const size = (o.image_size_px ?? doc?.image_size_px ?? null) as [number, number] | null;
  return {
    id: String(o.id ?? doc?.name ?? ""),
    name: String(o.name ?? doc?.name ?? ""),
    title: String(o.title ?? doc?.title ?? "") || String(o.name ?? doc?.name ?? ""),
    revision: typeof o.revision === "number" ? o.revision : 1,
    georeferenced: typeof o.georeferenced === "boolean" ? o.georeferenced : Boolean(doc),
    image_size_px: size,
    doc,
    image_url: typeof o.image_url === "string" ? o.image_url : null,
  };
}

export class Client {
  constructor(
    readonly base = "",
    readonly token: TokenStore = sessionToken(),
  ) {}

  private headers(json: boolean): Record<string, string> {
    const h: Record<string, string> = { Accept: "application/json" };
    if (json) h["Content-Type"] = "application/json";
    const token = this.token.get();
    if (token) h.Authorization = `Bearer ${token}`;
    return h;
  }

  async request<T>(method: string, path: string, body?: unknown, what = path): Promise<T> {
    let response: Response;
    try {
      response = await fetch(this.base + path, {
        method,
        headers: this.headers(body !== undefined && !(body instanceof FormData)),
        body: body === undefined ? undefined : body instanceof FormData ? body : JSON.stringify(body),
      });
    } catch (error) {
      throw new ApiError(0, { detail: `${what}: the server cannot be reached (${String(error)})` });
    }
    const text = await response.text();
    let data: unknown = null;
    try {
      data = text ? JSON.parse(text) : null;
    } catch {
      data = text;
    }
    if (!response.ok) throw this.failure(response.status, data, what);
    return data as T;
  }

  /** The error of an answer that is not a success; a refusal for want of the operator
   * token says so in the dashboard's words. */
  private failure(status: number, data: unknown, what: string): ApiError {
    const problem = toProblem(status, data, what);
    return new ApiError(status, status === 401 ? { ...problem, detail: this.tokenProblem(what) } : problem);
  }

  /** A refusal for want of the operator token, in the dashboard's words. */
  private tokenProblem(what: string): string {
    const why = this.token.get() ? "the operator token given is not the server's" : "it needs the operator token";
    return `${what}: ${why}; enter it under Operator token at the top (\`pdr serve\` prints it when it starts)`;
  }

  /** Whether the server takes the token held now: right, wrong, or unknown (no answer). */
  async checkToken(): Promise<"right" | "wrong" | "unknown"> {
    try {
      const response = await fetch(`${this.base}/api/operator`, { headers: this.headers(false) });
      if (response.status === 204) return "right";
      return response.status === 401 ? "wrong" : "unknown";
    } catch {
      return "unknown";
    }
  }

  // --- recordings --------------------------------------------------------------------------

  async recordings(): Promise<RecordingRow[]> {
    return listOf<RecordingRow>(await this.request("GET", "/api/recordings", undefined, "recordings"), "recordings");
  }

  recording(id: string): Promise<RecordingRow> {
    return this.request("GET", `/api/recordings/${encodeURIComponent(id)}`);
  }

  downloadUrl(id: string): string {
    return `${this.base}/api/recordings/${encodeURIComponent(id)}/file`;
  }

  deleteRecording(id: string): Promise<unknown> {
    return this.request("DELETE", `/api/recordings/${encodeURIComponent(id)}`);
  }

  /** Weinberg's k fitted on a walk of ``distance_m`` (``pdr calibrate --distance``). */
  stepLengthFit(id: string, body: { distance_m: number; profile?: string; settings?: SettingsTree }): Promise<StepLengthFit> {
    return this.request("POST", `/api/recordings/${encodeURIComponent(id)}/step-length-fit`, body, "the step-length fit");
  }

  /** Hard and soft iron fitted on a turn of the device (``pdr calibrate --compass``). */
  compassFit(id: string, method: CompassFitMethod): Promise<CompassFit> {
    return this.request("POST", `/api/recordings/${encodeURIComponent(id)}/compass-fit`, { method }, "the compass fit");
  }

  analysis(id: string, body: AnalysisRequest = {}): Promise<Analysis> {
    return this.request("POST", `/api/recordings/${encodeURIComponent(id)}/analysis`, body, "analysis");
  }

  /** The formats an upload may name besides "auto", with what each reader expects. */
  async uploadFormats(): Promise<UploadFormat[]> {
    return listOf(await this.request("GET", "/api/recordings/formats", undefined, "the formats")) as UploadFormat[];
  }

  /** Upload a recording (multipart field ``file``, read as ``format``) with progress;
   * resolves to its row. */
  uploadRecording(file: File, onProgress?: UploadProgress, format = "auto"): Promise<RecordingRow> {
    const form = new FormData();
    form.append("file", file, file.name);
    if (format !== "auto") form.append("format", format);
    // a file picked with its folder (a folder drop, a directory picker) names it: the
    // Oxford and Tyrex readers take the placement from the folder's name
    const folder = file.webkitRelativePath.split("/").slice(-2, -1)[0];
    if (folder) form.append("folder", folder);
    return this.upload("/api/recordings", form, file.name, onProgress);
  }

  upload<T>(path: string, form: FormData, what: string, onProgress?: UploadProgress): Promise<T> {
    return new Promise((resolve, reject) => {
      const xhr = new XMLHttpRequest();
      xhr.open("POST", this.base + path);
      for (const [k, v] of Object.entries(this.headers(false))) xhr.setRequestHeader(k, v);
      xhr.upload.onprogress = (e) => onProgress?.(e.loaded, e.lengthComputable ? e.total : 0);
      xhr.onerror = () => reject(new ApiError(0, { detail: `${what}: the upload failed (network error)` }));
      xhr.onload = () => {
        let data: unknown = null;
        try {
          data = xhr.responseText ? JSON.parse(xhr.responseText) : null;
        } catch {
          data = xhr.responseText;
        }
        if (xhr.status >= 200 && xhr.status < 300) resolve(data as T);
        else reject(this.failure(xhr.status, data, what));
      };
      xhr.send(form);
    });
  }

  // --- maps --------------------------------------------------------------------------------

  async maps(): Promise<MapEntry[]> {
    return listOf<unknown>(await this.request("GET", "/api/maps", undefined, "maps"), "maps").map(mapEntry);
  }

  async map(id: string): Promise<MapEntry> {
    return mapEntry(await this.request("GET", `/api/maps/${encodeURIComponent(id)}`, undefined, "map"));
  }

  mapImageUrl(id: string, revision = 1): string {
    return `${this.base}/api/maps/${encodeURIComponent(id)}/image?rev=${revision}`;
  }

  /** Upload a floor plan image (multipart ``image`` and ``name``); resolves to its entry. */
  async uploadMap(image: File, name: string, title = "", onProgress?: UploadProgress): Promise<MapEntry> {
    const form = new FormData();
    form.append("image", image, image.name);
    form.append("name", name);
    form.append("title", title);
    return mapEntry(await this.upload("/api/maps", form, image.name, onProgress));
  }

  /** Scale from two image points a known distance apart, with origin and north. */
  async georeference(id: string, body: Georeference): Promise<MapEntry> {
    return mapEntry(await this.request("POST", `/api/maps/${encodeURIComponent(id)}/georeference`, body, "georeference"));
  }

  /** Replace some of a map's contents (checkpoints, zones, …) at the revision it was read. */
  async editMap(id: string, changes: Partial<Pick<MapDoc, "checkpoints" | "disturbance_zones" | "walls" | "routes" | "title">>, revision: number): Promise<MapEntry> {
    return mapEntry(await this.request("PATCH", `/api/maps/${encodeURIComponent(id)}`, { ...changes, revision }, "map"));
  }

  deleteMap(id: string): Promise<unknown> {
    return this.request("DELETE", `/api/maps/${encodeURIComponent(id)}`);
  }

  // --- settings ----------------------------------------------------------------------------

  /** One profile as the server has it now. */
  profile(id: string): Promise<ProfileRow> {
    return this.request("GET", `/api/profiles/${encodeURIComponent(id)}`, undefined, "profile");
  }

  async profiles(): Promise<ProfileRow[]> {
    return listOf<ProfileRow>(await this.request("GET", "/api/profiles", undefined, "profiles"), "profiles");
  }

  saveProfile(name: string, settings: SettingsTree, id?: string): Promise<ProfileRow> {
    return id
      ? this.request("PUT", `/api/profiles/${encodeURIComponent(id)}`, { name, settings }, "profile")
      : this.request("POST", "/api/profiles", { name, settings }, "profile");
  }

  deleteProfile(id: string): Promise<unknown> {
    return this.request("DELETE", `/api/profiles/${encodeURIComponent(id)}`);
  }

  /** The settings JSON Schema (Settings.model_json_schema()). */
  settingsSchema(): Promise<unknown> {
    return this.request("GET", "/api/settings/schema", undefined, "settings schema");
  }

  /** The presets as full settings trees, by name. */
  presets(): Promise<Record<string, SettingsTree>> {
    return this.request("GET", "/api/settings/presets", undefined, "presets");
  }

  // --- devices (live handsets) --------------------------------------------------------

  devices(): Promise<HandsetState[]> {
    return this.request("GET", "/api/devices", undefined, "handsets");
  }

  /** Connect a handset: a board on ``port``, or an emulated board playing a recording. */
  connect(body: { name: string; port?: string; emulate?: string; map?: string; profile?: string; start?: [number, number]; heading_deg?: number }): Promise<HandsetState> {
    return this.request("POST", "/api/devices", body, "connect");
  }

  /** The handset is here now (a point in map metres, or a checkpoint of its map). A 504
   * (the server's live worker did not answer in time, and may take the fix later) is tried
   * once more under the same fix id, which the server takes once. */
  async fix(name: string, body: { x: number; y: number } | { checkpoint: string; map?: string }): Promise<HandsetState> {
    const once = { ...body, id: fixId() };
    const send = (): Promise<HandsetState> => this.request("POST", `/api/devices/${encodeURIComponent(name)}/fix`, once, "fix the position");
    try {
      return await send();
    } catch (e) {
      if (e instanceof ApiError && e.status === 504) return send();
      throw e;
    }
  }

  /** New settings for a handset from now on: a partial tree over its own, or a profile's whole tree. */
  /** New settings for a live handset: a saved profile's (``profile``), a partial tree, or a
   * tree over the profile. */
  handsetSettings(name: string, body: { profile?: string; settings?: Record<string, unknown> }): Promise<HandsetState> {
    return this.request("PUT", `/api/devices/${encodeURIComponent(name)}/settings`, body, "change the settings");
  }

  /** The serial ports the server sees (device path, description). */
  async ports(): Promise<{ device: string; description: string }[]> {
    return listOf<{ device: string; description: string }>(await this.request("GET", "/api/devices/ports", undefined, "serial ports"));
  }

  /** An operator has seen the handset's raised alarm: acknowledged for every viewer. */
  acknowledge(name: string, kind: string): Promise<HandsetState> {
    return this.request("POST", `/api/devices/${encodeURIComponent(name)}/alarms/${encodeURIComponent(kind)}/acknowledge`, undefined, "acknowledge the alarm");
  }

  disconnect(name: string): Promise<unknown> {
    return this.request("DELETE", `/api/devices/${encodeURIComponent(name)}`, undefined, "disconnect");
  }
}

/** ws:// or wss:// URL of a WebSocket path on the page's own host. */
export function wsUrl(path: string, location: { protocol: string; host: string } = window.location): string {
  return `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}${path}`;
}

/** A fresh fix id: 16 random hex digits (``crypto.getRandomValues`` works on plain http too,
 * where ``randomUUID`` does not). */
function fixId(): string {
  const bytes = crypto.getRandomValues(new Uint8Array(8));
  return Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join("");
}
