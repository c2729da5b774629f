// The replay clock: recording time from wall time, with play, pause, seek and speed.
// Pure: every operation takes the wall time (ms) and returns a new clock.

export interface Clock {
  readonly t0: number;
  readonly tEnd: number;
  readonly playing: boolean;
  /** Factor of real time; 0 = as fast as possible. */
  readonly speed: number;
  /** Recording time at the anchor, and the wall time (ms) of the anchor. */
  readonly anchorT: number;
  readonly anchorWall: number;
}

export function clock(t0: number, tEnd: number, speed = 1): Clock {
  return { t0, tEnd, playing: false, speed, anchorT: t0, anchorWall: 0 };
}

/** Recording time at wall time ``wall`` (ms), clipped to [t0, tEnd]. */
export function timeAt(c: Clock, wall: number): number {
  if (!c.playing) return c.anchorT;
  if (c.speed === 0) return c.tEnd;
  const t = c.anchorT + ((wall - c.anchorWall) / 1000) * c.speed;
  return Math.min(c.tEnd, Math.max(c.t0, t));
}

export function ended(c: Clock, wall: number): boolean {
  return timeAt(c, wall) >= c.tEnd;
}

export function play(c: Clock, wall: number): Clock {
  const t = timeAt(c, wall);
  return { ...c, playing: true, anchorT: t >= c.tEnd ? c.t0 : t, anchorWall: wall };
}

export function pause(c: Clock, wall: number): Clock {
  return { ...c, playing: false, anchorT: timeAt(c, wall), anchorWall: wall };
}

export function seek(c: Clock, t: number, wall: number): Clock {
  return { ...c, anchorT: Math.min(c.tEnd, Math.max(c.t0, t)), anchorWall: wall };
}

export function setSpeed(c: Clock, speed: number, wall: number): Clock {
  return { ...c, speed, anchorT: timeAt(c, wall), anchorWall: wall };
}
