// REST payloads: the analysis JSON (`pdr analyze --json`, README "The command line"),
// the store's rows, the map document (backend/pdr/maps.py) and the error body.

export type Level = "low" | "medium" | "high";

export interface AnalysisStep {
  readonly index: number;
  readonly t: number;
  readonly t_start: number;
  readonly x: number;
  readonly y: number;
  readonly length_m: number;
  readonly heading_deg: number;
  readonly compass_deg: number | null;
  readonly gyro_deg: number | null;
  readonly a_max: number;
  readonly a_min: number;
  readonly closed_by: string;
  readonly rate_difference_dps: number | null;
  readonly m2_uT: number | null;
  readonly m2_deviation_uT: number | null;
  readonly disturbance_level: Level;
  readonly rate_flag: boolean;
  readonly disturbed: boolean;
  readonly kalman_gain: number;
  /** Dead-reckoned position before map matching (m); absent in older servers. */
  readonly dr_x?: number | null;
  readonly dr_y?: number | null;
}

export interface Candidate {
  readonly t: number;
  /** start, step, too_soon, too_weak, timeout, end */
  readonly verdict: string;
  readonly value: number;
}

export interface Table42Row {
  readonly waypoints: number;
  readonly steps: number;
  readonly distance_m: number;
  readonly estimated_distance_m: number;
  readonly distance_error_rate: number;
  readonly max_position_error_m: number;
  readonly max_position_error_rate: number;
  readonly mean: number;
  readonly [key: string]: number;
}

export interface AnalysisSummary {
  readonly steps: number;
  readonly distance_m: number;
  readonly walking_time_s: number;
  readonly cadence_steps_per_min: number;
  readonly mean_step_length_m: number;
  readonly disturbed_steps: number;
  readonly levels: Record<Level, number>;
  readonly rejected_candidates: Record<string, number>;
  readonly end: [number, number];
  readonly notes: string[];
}

export interface Analysis {
  readonly recording: {
    readonly format: string;
    readonly source: string;
    readonly t0: number;
    readonly duration_s: number;
    readonly sample_rate_hz: number;
    readonly sensors: string[];
    readonly samples: number;
  };
  readonly settings: SettingsTree;
  readonly summary: AnalysisSummary;
  readonly steps: AnalysisStep[];
  readonly candidates: Candidate[];
  readonly headings: {
    readonly t: number[];
    readonly heading_deg: number[];
    readonly compass_deg: number[] | null;
    readonly gyro_deg: number[] | null;
  };
  readonly table_4_2?: Table42Row;
  /** A simulated walk's score against its ground truth (its Table 4.2 row has no waypoints). */
  readonly truth?: { readonly table_4_2?: Partial<Table42Row> };
  /** Where the pipeline started the track (m); absent in older servers. */
  readonly start?: [number, number];
  /** Map-matched positions with hindsight, one [x, y] per step (null without map matching). */
  readonly smoothed_track?: [number, number][] | null;
  /** Optional (asked of the server): the smoothed vertical acceleration, decimated. */
  readonly signals?: { readonly t: number[]; readonly vertical_acc: number[] };
}

export type SettingsTree = { readonly [group: string]: unknown };

/** A stored recording (GET /api/recordings, RecordingOut in routes/recordings.py). */
export interface RecordingRow {
  readonly id: string;
  readonly name: string;
  readonly format: string;
  /** upload, bundled or live */
  readonly origin?: string;
  readonly size_bytes?: number;
  /** The file's SHA-256 (hex): the same file uploaded twice has the same. */
  readonly sha256?: string;
  readonly created_at?: number;
  readonly t0?: number;
  readonly duration_s?: number;
  readonly sample_rate_hz?: number;
  readonly sensors?: string[];
  readonly samples?: number;
  readonly notes?: string[];
  readonly declared?: Record<string, unknown>;
  readonly waypoints?: number;
  /** Whether a simulator ground truth is kept with it. */
  readonly truth?: boolean;
  /** The map the recording was made on (its ground truth's site), by name. */
  readonly site_map?: string | null;
  /** The walker and placement its ground truth names (`man-waist`), as the bundled
   * profiles are named. */
  readonly walker?: string | null;
  /** The saved profile a live handset's session ran with last (its id). */
  readonly profile?: string | null;
  /** Where a live handset's track began (m): its analyses start there. */
  readonly start?: [number, number] | null;
}

export type Point = [number, number];

export interface CircleZone {
  readonly shape: "circle";
  readonly id: string;
  readonly source?: string;
  readonly center: Point;
  readonly radius_m: number;
  readonly strength_uT: number;
}

export interface PolygonZone {
  readonly shape: "polygon";
  readonly id: string;
  readonly source?: string;
  readonly points: Point[];
  readonly strength_uT: number;
}

export type Zone = CircleZone | PolygonZone;

export interface MapDoc {
  readonly format: "pdr-map";
  readonly version: 1;
  readonly name: string;
  readonly title?: string;
  readonly floor?: string;
  readonly image: string;
  readonly image_size_px: [number, number];
  readonly metres_per_pixel: number;
  readonly origin_px: Point;
  readonly north_deg: number;
  readonly declination_deg: number;
  readonly earth_field?: { intensity_uT: number; inclination_deg: number } | null;
  readonly buildings?: { name: string; outline: Point[] }[];
  readonly walls?: { points: Point[]; kind?: "outer" | "inner" | "glass" }[];
  readonly disturbance_zones?: Zone[];
  readonly checkpoints?: { name: string; x: number; y: number }[];
  readonly routes?: { name: string; description?: string; waypoints: Point[] }[];
}

/** A map as the list (MapSummary) and GET /api/maps/{id} (MapOut, with ``map``) give it. */
export interface MapEntry {
  readonly id: string;
  readonly name: string;
  readonly title: string;
  readonly revision: number;
  readonly georeferenced: boolean;
  readonly image_size_px: [number, number] | null;
  /** The pdr-map document (only from GET /api/maps/{id}). */
  readonly doc: MapDoc | null;
  readonly image_url: string | null;
}

export interface ProfileRow {
  readonly id: string;
  readonly name: string;
  readonly settings: SettingsTree;
}

/** The body of every 4xx answer (backend/pdr/server/problems.py). */
export interface Problem {
  readonly detail: string;
  readonly field?: string;
  readonly range?: string;
  readonly line?: number;
  readonly column?: number;
  readonly errors?: { field: string; message: string; range?: string | null }[];
}
