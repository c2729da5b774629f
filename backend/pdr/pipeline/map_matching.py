"""Map matching: a particle filter that keeps the track out of walls (beyond the thesis).

The thesis's conclusion suggests "considering the map information". Each particle is a
walker hypothesis with its own heading offset and step-length scale; every step moves each
particle by the step's length and the filtered heading, each with its own noise, and a
particle whose move crosses a wall dies and the survivors are resampled to replace it. The
reported position is the mean of the particles. If every particle would die, their heading
offsets are drawn afresh, wider, and the step is tried once more; if that fails too (a map
error, or a door the map lacks), the step is taken without walls, so the track never stops.

The random draws are seeded and happen in the same order in a streaming run and a batch
run, which therefore give the same positions.

Offline, with ``history``, the matcher also keeps every step's particles and who
descended from whom, and :meth:`MapMatcher.smoothed` traces the final particles back
through their ancestry: each step's smoothed position is the mean, over the final
particles, of where their ancestors stood then. Those are whole paths that never crossed a
wall and that explain the walk up to its end, so a turn that was only resolved later (the
corridor turned out to be the other one) corrects the positions before it, which the
filtered mean, knowing only the past, cannot do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..samples import FloatArray
from ..settings import MapMatching

BoolArray = NDArray[np.bool_]

#: The most memory the smoothing history may take (bytes): 300 particles for some 20 hours.
HISTORY_BYTES = 256 * 1024 * 1024


@dataclass
class _Particles:
    x: FloatArray
    y: FloatArray
    heading_offset: FloatArray  # rad
    scale: FloatArray  # step-length factor


class MapMatcher:
    """Particle filter over wall segments ``(N, 4)`` rows ``x0, y0, x1, y1`` (metres)."""

    def __init__(self, settings: MapMatching, walls: FloatArray,
                 start: tuple[float, float], *, history: bool = False) -> None:
        self._s = settings
        self._history: list[tuple[FloatArray, FloatArray, np.ndarray | None]] | None = \
            [] if history else None
        self._parent_type = np.int16 if settings.particles <= np.iinfo(np.int16).max \
            else np.int32
        self._history_steps = HISTORY_BYTES // (
            settings.particles * (8 + np.dtype(self._parent_type).itemsize))
        self._walls = np.asarray(walls, dtype=float).reshape(-1, 4)
        self._rng = np.random.default_rng(settings.seed)
        n = settings.particles
        x, y = self._scatter(start)
        self._p = _Particles(
            x=x, y=y,
            heading_offset=self._rng.normal(0.0, math.radians(settings.heading_offset_deg), n),
            scale=1.0 + self._rng.normal(0.0, settings.length_scale_sigma, n))

    def _scatter(self, at: tuple[float, float]) -> tuple[FloatArray, FloatArray]:
        """Particle positions spread around ``at`` (``start_spread_m``); one scattered
        through a wall from it is put back on it."""
        n, spread = self._s.particles, self._s.start_spread_m
        x = at[0] + self._rng.normal(0.0, spread, n)
        y = at[1] + self._rng.normal(0.0, spread, n)
        x0, y0 = np.full(n, at[0]), np.full(n, at[1])
        behind = crosses(x0, y0, x, y, self._near(x0, y0, x, y))
        x[behind], y[behind] = at
        return x, y

    def relocate(self, x: float, y: float) -> None:
        """A known position: every particle is gathered around it; their heading offsets
        and step-length factors, what the walk taught them, are kept."""
        self._p.x, self._p.y = self._scatter((x, y))

    def step(self, length: float, heading: float) -> tuple[float, float]:
        """Move every particle by one step; returns the matched position."""
        p, s, n = self._p, self._s, self._s.particles
        p.heading_offset += self._rng.normal(0.0, math.radians(s.heading_walk_deg), n)
        new_x, new_y, alive = self._move(length, heading)
        if not alive.any():
            # every hypothesis hit a wall: widen the heading offsets and try once more
            p.heading_offset = self._rng.normal(0.0, 2 * math.radians(s.heading_offset_deg), n)
            new_x, new_y, alive = self._move(length, heading)
        p.x, p.y = new_x, new_y
        parents = self._resample(alive) if alive.any() and not alive.all() else None
        if self._history is not None:
            self._remember(new_x, new_y, parents)
        return float(self._p.x.mean()), float(self._p.y.mean())

    def _remember(self, x: FloatArray, y: FloatArray, parents: np.ndarray | None) -> None:
        """Keep a step's particles, compactly (about 3 kB a step for 300 particles); past
        ``HISTORY_BYTES`` the history is dropped and there is no smoothed track."""
        assert self._history is not None
        self._history.append((x.astype(np.float32), y.astype(np.float32),
                              None if parents is None else parents.astype(self._parent_type)))
        if len(self._history) > self._history_steps:
            self._history = None

    @property
    def keeps_history(self) -> bool:
        return self._history is not None

    def smoothed(self) -> FloatArray:
        """Rows ``x, y``, one per step so far: the final particles' ancestors' mean
        (needs ``history``)."""
        if self._history is None:
            raise ValueError("the matcher keeps no history (made without, or over its budget)")
        out = np.empty((len(self._history), 2))
        ancestors = np.arange(self._s.particles)
        for k in range(len(self._history) - 1, -1, -1):
            x, y, parents = self._history[k]
            if parents is not None:
                ancestors = parents[ancestors]
            out[k] = x[ancestors].mean(dtype=float), y[ancestors].mean(dtype=float)
        return out

    def _move(self, length: float, heading: float) -> tuple[FloatArray, FloatArray, BoolArray]:
        """Each particle's next position and whether it got there without crossing a wall."""
        p, s, n = self._p, self._s, self._s.particles
        angle = heading + p.heading_offset + self._rng.normal(
            0.0, math.radians(s.heading_noise_deg), n)
        travel = length * p.scale * (1.0 + self._rng.normal(0.0, s.length_noise, n))
        new_x = p.x + travel * np.sin(angle)
        new_y = p.y + travel * np.cos(angle)
        blocked = crosses(p.x, p.y, new_x, new_y, self._near(p.x, p.y, new_x, new_y))
        return new_x, new_y, ~blocked

    def _near(self, x0: FloatArray, y0: FloatArray, x1: FloatArray,
              y1: FloatArray) -> FloatArray:
        """Walls whose bounding box meets the particles' moves' bounding box."""
        lo_x, hi_x = min(x0.min(), x1.min()), max(x0.max(), x1.max())
        lo_y, hi_y = min(y0.min(), y1.min()), max(y0.max(), y1.max())
        w = self._walls
        keep = (np.maximum(w[:, 0], w[:, 2]) >= lo_x) & (np.minimum(w[:, 0], w[:, 2]) <= hi_x) \
            & (np.maximum(w[:, 1], w[:, 3]) >= lo_y) & (np.minimum(w[:, 1], w[:, 3]) <= hi_y)
        near: FloatArray = w[keep]
        return near

    def _resample(self, alive: BoolArray) -> np.ndarray:
        """Systematic resampling among the survivors (a wall gives a 0/1 likelihood);
        returns each new particle's parent."""
        p, n = self._p, self._s.particles
        weight = alive.astype(float) / float(alive.sum())
        pointers = (self._rng.random() + np.arange(n)) / n
        index = np.minimum(np.searchsorted(np.cumsum(weight), pointers), n - 1)
        self._p = _Particles(p.x[index], p.y[index], p.heading_offset[index], p.scale[index])
        return index


def crosses(x0: FloatArray, y0: FloatArray, x1: FloatArray, y1: FloatArray,
            walls: FloatArray) -> BoolArray:
    """For each move ``(x0, y0) → (x1, y1)``, does it properly cross any wall segment?"""
    if len(walls) == 0:
        return np.zeros(len(x0), dtype=bool)
    ax, ay = x0[:, None], y0[:, None]
    bx, by = x1[:, None], y1[:, None]
    cx, cy, dx, dy = (walls[None, :, i] for i in range(4))

    def side(px: FloatArray, py: FloatArray, qx: FloatArray, qy: FloatArray,
             rx: FloatArray, ry: FloatArray) -> FloatArray:
        side_value: FloatArray = (qx - px) * (ry - py) - (qy - py) * (rx - px)
        return side_value

    d1 = side(cx, cy, dx, dy, ax, ay)
    d2 = side(cx, cy, dx, dy, bx, by)
    d3 = side(ax, ay, bx, by, cx, cy)
    d4 = side(ax, ay, bx, by, dx, dy)
    hit = (d1 * d2 < 0) & (d3 * d4 < 0)
    result: BoolArray = np.any(hit, axis=1)
    return result
