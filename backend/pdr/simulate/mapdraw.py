"""Draw a map as an SVG floor plan: buildings, their names, walls, a north arrow.

The drawing uses the map's own pixel frame (``Map.to_pixel``), so the image and the JSON
agree by construction. Only the plan is drawn, as on a floor plan a user brings: the
disturbance zones, checkpoints and routes are the map's editable data, which the dashboard
draws on top from the JSON (an image of them would keep a deleted or moved one).
"""

from __future__ import annotations

import math
from xml.sax.saxutils import escape

from ..maps import Map

_WALL_STYLE = {"outer": 'stroke="#333" stroke-width="4"',
               "inner": 'stroke="#666" stroke-width="1.5"',
               "glass": 'stroke="#5b9bd5" stroke-width="2.5"'}


def _points(map_: Map, points: tuple[tuple[float, float], ...]) -> str:
    return " ".join(f"{px:.1f},{py:.1f}" for px, py in (map_.to_pixel(x, y) for x, y in points))


def _north_arrow(map_: Map) -> str:
    """An arrow towards true north and a 10 m scale bar, in the top-left corner."""
    cx, cy, length = 60.0, 60.0, 35.0
    angle = math.radians(map_.north_deg)
    tip = (cx + length * math.sin(angle), cy - length * math.cos(angle))
    tail = (cx - length * math.sin(angle), cy + length * math.cos(angle))
    bar = 10.0 / map_.metres_per_pixel
    return (f'<line x1="{tail[0]:.1f}" y1="{tail[1]:.1f}" x2="{tip[0]:.1f}" y2="{tip[1]:.1f}" '
            'stroke="#000" stroke-width="2" marker-end="url(#arrow)"/>'
            f'<text x="{tip[0] + 6:.1f}" y="{tip[1]:.1f}" font-size="14">N</text>'
            f'<line x1="110" y1="95" x2="{110 + bar:.1f}" y2="95" stroke="#000" '
            'stroke-width="3"/>'
            f'<text x="110" y="88" font-size="12">10 m</text>')


def render_svg(map_: Map) -> str:
    """The map drawn as an SVG document."""
    width, height = map_.image_size_px
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'viewBox="0 0 {width} {height}" font-family="sans-serif">',
             f"<title>{escape(map_.title or map_.name)}</title>",
             '<defs><marker id="arrow" markerWidth="8" markerHeight="8" refX="4" refY="4" '
             'orient="auto"><path d="M0,0 L8,4 L0,8 z" fill="#000"/></marker></defs>',
             f'<rect width="{width}" height="{height}" fill="#fff"/>']
    for building in map_.buildings:
        parts.append(f'<polygon points="{_points(map_, building.outline)}" fill="#f1efe8"/>')
    for wall in map_.walls:
        parts.append(f'<polyline points="{_points(map_, wall.points)}" fill="none" '
                     f'stroke-linecap="square" {_WALL_STYLE[wall.kind]}/>')
    for building in map_.buildings:
        xs, ys = zip(*building.outline, strict=True)
        px, py = map_.to_pixel(min(xs) + 3.0, max(ys) + 0.8)
        parts.append(f'<text x="{px:.1f}" y="{py:.1f}" font-size="28" fill="#999" '
                     f'text-anchor="middle">{escape(building.name)}</text>')
    parts.append(_north_arrow(map_))
    parts.append("</svg>")
    return "\n".join(parts) + "\n"
