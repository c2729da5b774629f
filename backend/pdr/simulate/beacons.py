"""Beacon crossings of a simulated walk: the position fixes the existing system would give.

The thesis's setting (section 1.1) is a positioning system of short-range beacons that tell
when a handset passes a place; the map's checkpoints stand for them. A walk crosses a
beacon when its true track comes within ``radius_m`` of the checkpoint; each pass gives one
fix, at the moment of closest approach, at the checkpoint's position (what a beacon knows),
not the walker's.
"""

from __future__ import annotations

import numpy as np

from ..errors import PdrError
from ..maps import Map
from .truth import GroundTruth


def beacon_fixes(truth: GroundTruth, floor: Map, radius_m: float) -> list[tuple[float, float,
                                                                                   float]]:
    """Fixes ``(t, x, y)`` of every pass within ``radius_m`` of a checkpoint, in time order."""
    if not floor.checkpoints:
        raise PdrError(f"map {floor.name!r} has no checkpoints to stand for beacons")
    t = np.asarray(truth.track.t)
    x, y = np.asarray(truth.track.x), np.asarray(truth.track.y)
    fixes = []
    for checkpoint in floor.checkpoints:
        distance = np.hypot(x - checkpoint.x, y - checkpoint.y)
        near = np.concatenate(([False], distance <= radius_m, [False]))
        edges = np.flatnonzero(np.diff(near.astype(np.int8)))
        for begin, end in zip(edges[::2], edges[1::2], strict=True):
            closest = begin + int(np.argmin(distance[begin:end]))
            fixes.append((float(t[closest]), checkpoint.x, checkpoint.y))
    return sorted(fixes)
