// The page's address holds the view and the selection: #/<view>?recording=<id>&map=<id>,
// so a reload, or a link an operator shares, opens the same recording on the same map.
// "map=" (empty) is "no floor plan"; no map parameter leaves the choice to the dashboard.

export interface Address {
  readonly view: string | null;
  readonly recording: string | null;
  /** undefined: not in the address; null: no floor plan. */
  readonly map: string | null | undefined;
}

export function parseAddress(hash: string): Address {
  const m = /^#\/(\w+)(?:\?(.*))?$/.exec(hash);
  if (!m) return { view: null, recording: null, map: undefined };
  const query = new URLSearchParams(m[2] ?? "");
  const map = query.get("map");
  return { view: m[1]!, recording: query.get("recording") || null, map: map === null ? undefined : map || null };
}

/** ``map`` undefined: the operator chose none, so the address leaves it out. */
export function formatAddress(view: string, recording: string | null, map: string | null | undefined): string {
  const query = new URLSearchParams();
  if (recording) query.set("recording", recording);
  if (map !== undefined) query.set("map", map ?? "");
  const text = query.toString();
  return text ? `#/${view}?${text}` : `#/${view}`;
}
