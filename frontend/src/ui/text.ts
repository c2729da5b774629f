// Wording helpers shared by the views.

/** ``n`` and the noun, singular for exactly one ("1 zone", "2 zones", "0 zones"). */
export function counted(n: number, noun: string, plural = `${noun}s`): string {
  return `${n} ${n === 1 ? noun : plural}`;
}
