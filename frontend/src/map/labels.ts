// Where point labels go so they do not cover one another: each label tries the corners
// around its point in turn (above right first) and is left out where all four are taken.

export interface LabelBox {
  x: number;
  y: number;
  w: number;
  h: number;
}

/** Top-left corners of labels ``w`` × ``h`` beside points (x, y), ``gap`` away; null where none fits. */
export function placeLabels(items: readonly { x: number; y: number; w: number; h: number }[], gap: number): ({ x: number; y: number } | null)[] {
  const taken: LabelBox[] = [];
  return items.map(({ x, y, w, h }) => {
    const corners = [
      { x: x + gap, y: y - gap - h },
      { x: x + gap, y: y + gap },
      { x: x - gap - w, y: y - gap - h },
      { x: x - gap - w, y: y + gap },
    ];
    const free = corners.find((c) => !taken.some((t) => overlaps({ ...c, w, h }, t)));
    if (free) taken.push({ ...free, w, h });
    return free ?? null;
  });
}

function overlaps(a: LabelBox, b: LabelBox): boolean {
  return a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
}
