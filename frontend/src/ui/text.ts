// Wording helpers shared by the views.

/** ``n`` and the noun, singular for exactly one ("1 zone", "2 zones", "0 zones"). */
export function counted(n: number, noun: string, plural = `${noun}s`): string {
  return `${n} ${n === 1 ? noun : plural}`;
}

/** An upload's refusal as the panel shows it: a first line to act on, and the whole
 * message when that line leaves some out. The server's advice to name the format ("name its
 * format (--format …)", which the dashboard does through its Format selector) reads as the
 * selector. */
export function uploadRefusal(message: string): { headline: string; whole: string | null } {
  const advice = message.search(/name (its format|the one to read) \(/);
  if (advice >= 0) return { headline: `Upload refused: ${message.slice(0, advice)}choose the format in the Format selector and upload it again.`, whole: message };
  if (message.length > 240) return { headline: `Upload refused: ${message.slice(0, 200)}…`, whole: message };
  return { headline: `Upload refused: ${message}`, whole: null };
}

/** The server's rule for a profile name (ProfileName in routes/profiles.py). */
const PROFILE_NAME = /^[A-Za-z0-9]([A-Za-z0-9 _.-]*[A-Za-z0-9_.-])?$/;

/** Why ``name`` (trimmed) cannot be a profile's name, in words, else null. */
export function profileNameProblem(name: string): string | null {
  if (!name) return "Give the profile a name first.";
  if (name.length > 80) return "A profile name is at most 80 characters.";
  if (!PROFILE_NAME.test(name)) return "A profile name is letters, digits, spaces, '_', '.' and '-', and starts with a letter or a digit.";
  return null;
}
