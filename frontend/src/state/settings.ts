// The tuning panel's model, generated from the settings JSON Schema
// (pdr.settings.Settings.model_json_schema()): every setting with its group, unit,
// default, range and kind, value checks against the same bounds the server enforces,
// the partial tree of what changed, and the metric deltas between two analyses.
import type { Analysis, Problem, SettingsTree, Table42Row } from "../api/types";
import { type Checked, exponentProblem, outOfRange, parseDecimal, rangeText } from "../ui/number";

export { type Checked, rangeText };

export type FieldKind = "number" | "optional-number" | "choice" | "flag" | "fixed";

export interface SettingField {
  readonly group: string;
  readonly name: string;
  /** Dotted path, e.g. "steps.min_amplitude". */
  readonly path: string;
  readonly kind: FieldKind;
  /** A whole number (JSON Schema "integer"): the server refuses a fraction. */
  readonly integer: boolean;
  readonly unit: string;
  readonly description: string;
  readonly default: unknown;
  readonly min: number | null;
  readonly max: number | null;
  readonly minExclusive: boolean;
  readonly maxExclusive: boolean;
  readonly choices: readonly string[];
  readonly groupTitle: string;
}

interface JsonNode {
  type?: string;
  $ref?: string;
  anyOf?: JsonNode[];
  enum?: unknown[];
  const?: unknown;
  default?: unknown;
  description?: string;
  title?: string;
  minimum?: number;
  maximum?: number;
  exclusiveMinimum?: number;
  exclusiveMaximum?: number;
  properties?: Record<string, JsonNode>;
  $defs?: Record<string, JsonNode>;
}

const KNOWN_UNITS = new Set(["s", "m", "m/s²", "deg", "deg/s", "µT", "rad", "rad²", "deg²", "deg²/s", "dimensionless", "m per (m/s²)^(1/4)", "Hz", "px", "m/px"]);

const SUFFIX_UNITS: [RegExp, string][] = [
  [/_deg2_per_s$/, "deg²/s"],
  [/_deg2$/, "deg²"],
  [/_rad2$/, "rad²"],
  [/_dps$/, "deg/s"],
  [/_uT$/, "µT"],
  [/_deg$/, "deg"],
  [/_rad$/, "rad"],
  [/_s$/, "s"],
  [/_m$/, "m"],
];

/** The unit a setting's description names in parentheses, else its name's suffix. */
export function unitOf(name: string, description = ""): string {
  const groups = [...description.matchAll(/\(((?:[^()]|\([^()]*\))*)\)/g)].map((m) => m[1]!.trim());
  const known = groups.find((g) => KNOWN_UNITS.has(g));
  if (known) return known === "dimensionless" ? "" : known;
  for (const [re, unit] of SUFFIX_UNITS) if (re.test(name)) return unit;
  return "";
}

function deref(root: JsonNode, node: JsonNode): JsonNode {
  if (!node.$ref) return node;
  const name = node.$ref.split("/").pop()!;
  return { ...(root.$defs?.[name] ?? {}), ...node, $ref: undefined };
}

function fieldOf(group: string, groupTitle: string, name: string, node: JsonNode): SettingField {
  let kind: FieldKind = "fixed";
  let bounds: JsonNode = node;
  let choices: string[] = [];
  let integer = node.type === "integer";
  const nonNull = node.anyOf?.filter((n) => n.type !== "null") ?? [];
  if (node.type === "number" || node.type === "integer") kind = "number";
  else if (nonNull.length === 1 && (nonNull[0]!.type === "number" || nonNull[0]!.type === "integer") && node.anyOf!.length === 2) {
    kind = "optional-number";
    bounds = nonNull[0]!;
    integer = bounds.type === "integer";
  } else if (node.enum) {
    kind = "choice";
    choices = node.enum.map(String);
  } else if (node.type === "boolean") kind = "flag";
  const hasMin = bounds.minimum !== undefined || bounds.exclusiveMinimum !== undefined;
  const hasMax = bounds.maximum !== undefined || bounds.exclusiveMaximum !== undefined;
  return {
    group,
    name,
    path: `${group}.${name}`,
    kind,
    integer,
    unit: unitOf(name, node.description),
    description: node.description ?? "",
    default: node.default ?? null,
    min: hasMin ? (bounds.minimum ?? bounds.exclusiveMinimum)! : null,
    max: hasMax ? (bounds.maximum ?? bounds.exclusiveMaximum)! : null,
    minExclusive: bounds.exclusiveMinimum !== undefined,
    maxExclusive: bounds.exclusiveMaximum !== undefined,
    choices,
    groupTitle,
  };
}

/** Every setting in the schema's order (groups, then fields), the top-level ``preset`` excluded. */
export function settingsFields(schema: unknown): SettingField[] {
  const root = schema as JsonNode;
  const out: SettingField[] = [];
  for (const [group, ref] of Object.entries(root.properties ?? {})) {
    const node = deref(root, ref);
    if (!node.properties) continue;
    const title = node.description ?? group;
    for (const [name, field] of Object.entries(node.properties)) out.push(fieldOf(group, title, name, field));
  }
  return out;
}

/** Check a typed value for a field (the text of an input, a choice, a flag). */
export function checkValue(f: SettingField, raw: string | boolean): Checked {
  if (f.kind === "flag") return { ok: true, value: Boolean(raw) };
  if (f.kind === "choice") return f.choices.includes(String(raw)) ? { ok: true, value: String(raw) } : { ok: false, error: `choose one of ${f.choices.join(", ")}` };
  if (f.kind === "fixed") return { ok: false, error: "not editable here" };
  const text = String(raw).trim();
  if (f.kind === "optional-number" && text === "") return { ok: true, value: null };
  // decimal text only (an exponent too: some settings are as small as 1e-6)
  const value = parseDecimal(text, { exponent: true });
  if (value === null) return { ok: false, error: exponentProblem(text, true) ?? (f.integer ? "enter a whole number" : "enter a number") };
  if (f.integer && !Number.isInteger(value)) return { ok: false, error: "enter a whole number" };
  const error = outOfRange(value, f);
  if (error) return { ok: false, error };
  return { ok: true, value };
}

/** The rows a server's refusal points at (``settings.<group>.<name>``), with its message.
 * A check across fields names its group only: the fields its message names are marked. */
export function fieldProblems(problem: Problem, fields: readonly SettingField[]): Map<string, string> {
  const out = new Map<string, string>();
  const items = problem.errors?.length ? problem.errors : problem.field ? [{ field: problem.field, message: problem.detail.replace(`${problem.field}: `, ""), range: problem.range }] : [];
  for (const item of items) {
    if (!item.field.startsWith("settings.")) continue;
    const path = item.field.slice("settings.".length);
    const message = item.range && !item.message.includes(item.range) ? `${item.message} (allowed: ${item.range})` : item.message;
    if (fields.some((f) => f.path === path)) out.set(path, message);
    else for (const f of fields) if (f.group === path && new RegExp(`\\b${f.name}\\b`).test(message)) out.set(f.path, message);
  }
  return out;
}

export function valueAt(tree: SettingsTree, path: string): unknown {
  let node: unknown = tree;
  for (const part of path.split(".")) node = node && typeof node === "object" ? (node as Record<string, unknown>)[part] : undefined;
  return node;
}

/** A copy of ``tree`` with ``path`` set to ``value``. */
export function withValue(tree: SettingsTree, path: string, value: unknown): SettingsTree {
  const [head, ...rest] = path.split(".");
  if (head === undefined) return tree;
  if (!rest.length) return { ...tree, [head]: value };
  const inner = (tree[head] && typeof tree[head] === "object" ? tree[head] : {}) as SettingsTree;
  return { ...tree, [head]: withValue(inner, rest.join("."), value) };
}

/** A copy of ``tree`` without ``path`` (and without the groups that leaves empty). */
export function withoutValue(tree: SettingsTree, path: string): SettingsTree {
  const [head, ...rest] = path.split(".");
  if (head === undefined || !(head in tree)) return tree;
  const { [head]: inner, ...others } = tree;
  if (!rest.length || !isGroup(inner)) return others;
  const kept = withoutValue(inner, rest.join("."));
  return Object.keys(kept).length ? { ...others, [head]: kept } : others;
}

/** ``changes`` (a partial tree) laid over ``base``, group by group, as the server merges. */
export function overlay(base: SettingsTree, changes: SettingsTree): SettingsTree {
  const out: Record<string, unknown> = { ...base };
  for (const [key, value] of Object.entries(changes)) {
    const was = base[key];
    out[key] = isGroup(value) && isGroup(was) ? overlay(was, value) : value;
  }
  return out;
}

/** Every value of a (partial) tree with its dotted path. */
export function leaves(tree: SettingsTree, prefix = ""): [string, unknown][] {
  return Object.entries(tree).flatMap(([key, value]): [string, unknown][] => (isGroup(value) ? leaves(value, `${prefix}${key}.`) : [[`${prefix}${key}`, value]]));
}

function isGroup(v: unknown): v is SettingsTree {
  return Boolean(v) && typeof v === "object" && !Array.isArray(v);
}

export interface Overridden {
  readonly path: string;
  readonly requested: unknown;
  readonly effective: unknown;
}

/** The edits a run did not use: where the settings it ran with (the analysis's
 * ``settings``) hold another value, as when a map or a ground truth imposes its own. */
export function overridden(edits: SettingsTree, effective: SettingsTree): Overridden[] {
  return leaves(edits)
    .map(([path, requested]) => ({ path, requested, effective: valueAt(effective, path) }))
    .filter((o) => JSON.stringify(o.effective) !== JSON.stringify(o.requested));
}

/** The partial tree of values in ``edited`` that differ from ``base``. */
export function changesOf(base: SettingsTree, edited: SettingsTree): SettingsTree {
  const out: Record<string, unknown> = {};
  for (const [key, value] of Object.entries(edited)) {
    const was = base[key];
    if (value && typeof value === "object" && !Array.isArray(value) && was && typeof was === "object" && !Array.isArray(was)) {
      const inner = changesOf(was as SettingsTree, value as SettingsTree);
      if (Object.keys(inner).length) out[key] = inner;
    } else if (JSON.stringify(value) !== JSON.stringify(was)) out[key] = value;
  }
  return out;
}

export interface Delta {
  readonly label: string;
  readonly unit: string;
  readonly before: number | null;
  readonly after: number | null;
  readonly delta: number | null;
  /** Whether the change made it better, worse (errors: lower is better), or neither (the
   * counts and lengths, which are not better one way or the other; no change). */
  readonly verdict: "better" | "worse" | null;
}

/** The score against ground truth: the declared waypoints' Table 4.2 row, else a simulated
 * walk's score against its truth (which has no mean position error). */
function scoreOf(a: Analysis): Partial<Table42Row> | undefined {
  return a.table_4_2 ?? a.truth?.table_4_2;
}

/** Steps, distance and (with ground truth) the Table 4.2 errors, before and after. */
export function metricDeltas(before: Analysis, after: Analysis): Delta[] {
  const row = (label: string, unit: string, a: number | null | undefined, b: number | null | undefined, lowerIsBetter = false): Delta => {
    const delta = a != null && b != null ? b - a : null;
    const verdict = !lowerIsBetter || !delta ? null : delta < 0 ? "better" : "worse";
    return { label, unit, before: a ?? null, after: b ?? null, delta, verdict };
  };
  const out = [
    row("steps", "", before.summary.steps, after.summary.steps),
    row("distance", "m", before.summary.distance_m, after.summary.distance_m),
    row("mean step length", "m", before.summary.mean_step_length_m, after.summary.mean_step_length_m),
    row("disturbed steps", "", before.summary.disturbed_steps, after.summary.disturbed_steps),
    row("rejected candidates", "", sum(before.summary.rejected_candidates), sum(after.summary.rejected_candidates)),
  ];
  const ta = scoreOf(before);
  const tb = scoreOf(after);
  if (ta || tb) {
    out.push(row("distance error", "%", pct(ta?.distance_error_rate), pct(tb?.distance_error_rate), true));
    out.push(row("max position error", "m", ta?.max_position_error_m, tb?.max_position_error_m, true));
    if (ta?.mean != null || tb?.mean != null) out.push(row("mean position error", "m", ta?.mean, tb?.mean, true));
  }
  return out;
}

function sum(counts: Record<string, number> | undefined): number {
  return Object.values(counts ?? {}).reduce((a, b) => a + b, 0);
}

function pct(v: number | undefined): number | null {
  return v == null ? null : 100 * v;
}
