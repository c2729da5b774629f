"""Dead reckoning on the map: each step moves the walker by its length along its heading.

Map frame: x to the right, y up, metres; headings clockwise from the map's +y axis.
The compass measures from magnetic north; true north is magnetic plus the declination, and
the map's own north lies ``north_deg`` clockwise from its +y axis (section 1.2: the start
position and heading are known, or the heading comes from the compass).
"""

from __future__ import annotations

import math


def compass_to_map(magnetic_heading: float, declination_deg: float, north_deg: float) -> float:
    """Map heading (rad) of a magnetic heading (rad)."""
    return magnetic_heading + math.radians(declination_deg + north_deg)


def advance(x: float, y: float, length: float, heading: float) -> tuple[float, float]:
    """Position after a step of ``length`` metres at map ``heading`` (rad)."""
    return x + length * math.sin(heading), y + length * math.cos(heading)
