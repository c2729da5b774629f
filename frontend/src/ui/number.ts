// Numbers as typed in a field: decimal text only (Number() also takes "0x10", "0b1",
// "Infinity" and the empty text), and the range a field allows, in the words the fields
// show beside a refused value.

const PLAIN = /^[+-]?(\d+\.?\d*|\.\d+)$/;
const WITH_EXPONENT = /^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i;

/** The number ``text`` spells in decimal ("12", "-0.5", ".5"; with ``exponent`` also
 * "5e-1"), else null. */
export function parseDecimal(text: string, { exponent = false } = {}): number | null {
  const trimmed = text.trim();
  if (!(exponent ? WITH_EXPONENT : PLAIN).test(trimmed)) return null;
  const value = Number(trimmed);
  return Number.isFinite(value) ? value : null;
}

/** What a field allows: bounds (null: none), whether they are excluded, and its unit. */
export interface NumberRange {
  readonly min: number | null;
  readonly max: number | null;
  readonly minExclusive: boolean;
  readonly maxExclusive: boolean;
  readonly unit: string;
}

export type Checked = { readonly ok: true; readonly value: unknown } | { readonly ok: false; readonly error: string };

/** Why ``value`` is outside ``range`` ("must be at most 500 µT"), else null. */
export function outOfRange(value: number, range: NumberRange): string | null {
  const unit = range.unit ? ` ${range.unit}` : "";
  if (range.min !== null && (range.minExclusive ? value <= range.min : value < range.min)) return `must be ${range.minExclusive ? "greater than" : "at least"} ${range.min}${unit}`;
  if (range.max !== null && (range.maxExclusive ? value >= range.max : value > range.max)) return `must be ${range.maxExclusive ? "less than" : "at most"} ${range.max}${unit}`;
  return null;
}

/** Why a number typed with an exponent ("1e9") is not taken where plain decimals are,
 * or (with ``exponent``) why it is none at all ("1e400"), else null. */
export function exponentProblem(text: string, exponent: boolean): string | null {
  const trimmed = text.trim();
  if (!/e/i.test(trimmed) || !WITH_EXPONENT.test(trimmed)) return null;
  return exponent ? "is too large a number for any setting" : "write it without an exponent (digits, a '.' and a sign)";
}

/** A typed plain decimal number within ``range``, or why not. */
export function checkNumber(text: string, range: NumberRange): { ok: true; value: number } | { ok: false; error: string } {
  const value = parseDecimal(text);
  if (value === null) return { ok: false, error: exponentProblem(text, false) ?? "enter a number (digits, a '.' and a sign)" };
  const error = outOfRange(value, range);
  return error ? { ok: false, error } : { ok: true, value };
}

/** The range as text, e.g. "0.05 … 2" or "> 0 … 30". */
export function rangeText(range: NumberRange): string {
  if (range.min === null && range.max === null) return "";
  const lo = range.min === null ? "" : `${range.minExclusive ? "> " : ""}${range.min}`;
  const hi = range.max === null ? "" : `${range.maxExclusive ? "< " : ""}${range.max}`;
  return `${lo} … ${hi}`.trim();
}
