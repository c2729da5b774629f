// What the views share: the REST client, the lists of recordings, maps and profiles, the
// selected recording and map, and an analysis cache. Views subscribe to changes.
import { Client } from "./api/client";
import type { Analysis, MapEntry, ProfileRow, RecordingRow } from "./api/types";
import type { AnalysisRequest } from "./api/client";
import { loadImage } from "./ui/dom";

/** The recording a view opens on when none is selected: the first walk with a ground truth,
 * a simulated walk's (which names its walker; a calibration turn's names none) or waypoints
 * (the bundled demo's experiment 1), else the first. */
export function defaultRecording(recordings: readonly RecordingRow[]): RecordingRow | null {
  return recordings.find((r) => r.walker || (r.waypoints ?? 0) > 0) ?? recordings[0] ?? null;
}

export type Topic = "recordings" | "maps" | "profiles" | "selection";

export class Context {
  recordings: RecordingRow[] = [];
  maps: MapEntry[] = [];
  profiles: ProfileRow[] = [];
  recordingId: string | null = null;
  mapId: string | null = null;
  /** Start position (m) and initial heading (deg) the operator gave, or null: the
   * recording's own (its first waypoint, else the origin; the compass). */
  start: [number, number] | null = null;
  heading: number | null = null;
  /** Whether the operator chose the map; until then it follows the recording (the map it
   * was made on, else none): a map's north and walls must not apply to a recording made
   * elsewhere. */
  mapChosen = false;
  /** The settings profile analyses and replays start from (null: the default preset); it
   * follows the recording (the profile named after its walker and placement) until the
   * operator chooses one. */
  profileId: string | null = null;
  profileChosen = false;
  private listeners = new Map<Topic, Set<() => void>>();
  private analyses = new Map<string, Promise<Analysis>>();
  private mapDocs = new Map<string, Promise<{ entry: MapEntry; image: HTMLImageElement | null }>>();

  constructor(readonly client: Client) {}

  on(topic: Topic, fn: () => void): () => void {
    const set = this.listeners.get(topic) ?? new Set();
    set.add(fn);
    this.listeners.set(topic, set);
    return () => set.delete(fn);
  }

  emit(topic: Topic): void {
    for (const fn of this.listeners.get(topic) ?? []) fn();
  }

  async refreshRecordings(): Promise<void> {
    this.recordings = await this.client.recordings();
    if (this.recordingId && !this.recordings.some((r) => r.id === this.recordingId)) this.recordingId = null;
    this.emit("recordings");
  }

  async refreshMaps(): Promise<void> {
    this.maps = await this.client.maps();
    this.mapDocs.clear();
    const before = this.mapId;
    if (this.mapId && !this.maps.some((m) => m.id === this.mapId)) this.mapId = null;
    if (!this.mapChosen) this.mapId = this.siteMap(this.recordingId);
    this.emit("maps");
    // a deleted map is no longer shown or analysed on
    if (this.mapId !== before) this.emit("selection");
  }

  async refreshProfiles(): Promise<void> {
    this.profiles = await this.client.profiles();
    const before = this.profileId;
    if (this.profileId && !this.profiles.some((p) => p.id === this.profileId)) this.profileId = null;
    if (!this.profileChosen) this.profileId = this.walkerProfile(this.recordingId);
    this.emit("profiles");
    if (this.profileId !== before) this.emit("selection");
  }

  /** Select a recording and, when given, the map the operator chose (null: none); without
   * one, the map follows the recording until the operator chooses. */
  select(recordingId: string | null, mapId?: string | null): void {
    if (mapId !== undefined) this.mapChosen = true;
    if (mapId === undefined) mapId = this.mapChosen ? this.mapId : this.siteMap(recordingId);
    const profileId = this.profileChosen ? this.profileId : this.walkerProfile(recordingId);
    if (recordingId === this.recordingId && mapId === this.mapId && profileId === this.profileId) return;
    this.recordingId = recordingId;
    this.mapId = mapId;
    this.profileId = profileId;
    this.emit("selection");
  }

  /** Analyse and replay with a settings profile (null: the default preset) from now on. */
  selectProfile(profileId: string | null): void {
    this.profileChosen = true;
    if (profileId === this.profileId) return;
    this.profileId = profileId;
    this.emit("selection");
  }

  /** The profile a recording fits: the one a live handset's session ran with (while it is
   * still saved), else the one named after a simulated recording's walker and placement
   * (`man-waist`), as the bundled profiles are, if there is one. */
  walkerProfile(recordingId: string | null): string | null {
    const r = this.recording(recordingId);
    if (r?.profile && this.profiles.some((p) => p.id === r.profile)) return r.profile;
    const walker = r?.walker;
    return walker ? (this.profiles.find((p) => p.name === walker)?.id ?? null) : null;
  }

  /** The saved profile a name given for a new one would replace: the server takes names
   * that differ only in case for one. */
  profileNamed(name: string): ProfileRow | undefined {
    const wanted = name.toLowerCase();
    return this.profiles.find((p) => p.name.toLowerCase() === wanted);
  }

  recording(id: string | null = this.recordingId): RecordingRow | null {
    return this.recordings.find((r) => r.id === id) ?? null;
  }

  /** The georeferenced map a recording was made on, if its ground truth names one here. */
  siteMap(recordingId: string | null): string | null {
    const name = this.recording(recordingId)?.site_map;
    return name ? (this.maps.find((m) => m.name === name && m.georeferenced)?.id ?? null) : null;
  }

  /** The map to show live handsets on: the chosen one (none, if so chosen), else the one
   * selected, else the first georeferenced. */
  anyMap(): string | null {
    if (this.mapChosen) return this.mapId;
    return this.mapId ?? this.maps.find((m) => m.georeferenced)?.id ?? null;
  }

  /** The analysis of a recording (cached per request, and per what its map and profile
   * hold: a profile saved again under its name is another analysis). */
  analysis(id: string, request: AnalysisRequest = {}): Promise<Analysis> {
    const key = `${id} ${JSON.stringify(request)} ${this.mapRevision(request.map)} ${this.profileKey(request.profile)}`;
    let p = this.analyses.get(key);
    if (!p) {
      p = this.client.analysis(id, request);
      p.catch(() => this.analyses.delete(key));
      this.analyses.set(key, p);
      if (this.analyses.size > 40) this.analyses.delete(this.analyses.keys().next().value!);
    }
    return p;
  }

  /** A map's document and image (cached until the maps are refreshed). */
  mapWithImage(id: string): Promise<{ entry: MapEntry; image: HTMLImageElement | null }> {
    let p = this.mapDocs.get(id);
    if (!p) {
      p = (async () => {
        const entry = await this.client.map(id);
        const url = entry.image_url ? `${this.client.base}${entry.image_url}?rev=${entry.revision}` : this.client.mapImageUrl(id, entry.revision);
        return { entry, image: await loadImage(url) };
      })();
      p.catch(() => this.mapDocs.delete(id));
      this.mapDocs.set(id, p);
    }
    return p;
  }

  /** The revision of map ``id`` as last listed (null: none, or not listed). */
  mapRevision(id: string | null | undefined = this.mapId): number | null {
    return this.maps.find((m) => m.id === id)?.revision ?? null;
  }

  /** What profile ``id`` holds as last listed (null: none, or not listed), for the keys
   * of analyses made with it. */
  profileKey(id: string | null | undefined = this.profileId): string | null {
    const p = id ? this.profiles.find((x) => x.id === id) : undefined;
    return p ? JSON.stringify(p.settings) : null;
  }

  forgetMap(id: string): void {
    this.mapDocs.delete(id);
  }

  /** The analysis request for the current map (north and declination apply). */
  request(extra: AnalysisRequest = {}): AnalysisRequest {
    const base: AnalysisRequest = this.mapId && this.maps.find((m) => m.id === this.mapId)?.georeferenced ? { map: this.mapId } : {};
    if (this.profileId) base.profile = this.profileId;
    if (this.start) base.start = this.start;
    if (this.heading != null) base.heading_deg = this.heading;
    return { ...base, ...extra };
  }

  /** Set the start and heading (null: the recording's own); views re-run. */
  setStart(start: [number, number] | null, heading: number | null): void {
    this.start = start;
    this.heading = heading;
    this.emit("selection");
  }
}
