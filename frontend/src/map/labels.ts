// Where point labels go so they do not cover one another: each label tries the corners
// around its point in turn (above right first) and is left out where all four are taken.
// Given the drawing's area, a label stays inside it: a point near an edge gets its label
// on the inner side (or pushed inside), and a point outside the area gets none.

export interface LabelBox {
  x: number;
  y: number;
  w: number;
  h: number;
}

export interface LabelOptions {
  /** The drawing's size: labels are kept inside it. */
  area?: { w: number; h: number };
  /** Half the side of the square kept clear around each point: no other point's label
   * comes closer (so a name does not read as its neighbour's). */
  clearance?: number;
}

/** Top-left corners of labels ``w`` × ``h`` beside points (x, y), ``gap`` away; null where none fits. */
export function placeLabels(items: readonly { x: number; y: number; w: number; h: number }[], gap: number, { area, clearance = 0 }: LabelOptions = {}): ({ x: number; y: number } | null)[] {
  const clear: LabelBox[] = items.map(({ x, y }) => ({ x: x - clearance, y: y - clearance, w: 2 * clearance, h: 2 * clearance }));
  const taken: LabelBox[] = [];
  return items.map(({ x, y, w, h }, i) => {
    if (area && !(x >= 0 && x <= area.w && y >= 0 && y <= area.h)) return null;
    const corners = [
      { x: x + gap, y: y - gap - h },
      { x: x + gap, y: y + gap },
      { x: x - gap - w, y: y - gap - h },
      { x: x - gap - w, y: y + gap },
    ].map((c) => ({ ...c, w, h }));
    const candidates = area ? [...corners.filter((c) => inside(c, area)), ...corners.filter((c) => !inside(c, area)).map((c) => pushedInside(c, area))] : corners;
    const free = candidates.find((c) => !taken.some((t) => overlaps(c, t)) && !clear.some((m, j) => j !== i && m.w > 0 && overlaps(c, m)));
    if (free) taken.push(free);
    return free ? { x: free.x, y: free.y } : null;
  });
}

function overlaps(a: LabelBox, b: LabelBox): boolean {
  return a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
}

function inside(b: LabelBox, area: { w: number; h: number }): boolean {
  return b.x >= 0 && b.y >= 0 && b.x + b.w <= area.w && b.y + b.h <= area.h;
}

/** ``b`` moved the least that puts it inside ``area`` (its top left, if it is larger). */
function pushedInside(b: LabelBox, area: { w: number; h: number }): LabelBox {
  return { ...b, x: Math.max(0, Math.min(b.x, area.w - b.w)), y: Math.max(0, Math.min(b.y, area.h - b.h)) };
}
