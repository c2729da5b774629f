"""Draw a map as an SVG floor plan: buildings, their names, walls.

The drawing uses the map's own pixel frame (``Map.to_pixel``), so the image and the JSON
agree by construction. Only the plan is drawn, as on a floor plan a user brings: the
disturbance zones, checkpoints and routes are the map's editable data, which the dashboard
draws on top from the JSON (an image of them would keep a deleted or moved one), and so
are its north arrow and scale bar (a second pair on the plan would disagree with them as
soon as the map's north or scale is edited).
"""

from __future__ import annotations

from xml.sax.saxutils import escape

from ..maps import Map

_WALL_STYLE = {"outer": 'stroke="#333" stroke-width="4"',
               "inner": 'stroke="#666" stroke-width="1.5"',
               "glass": 'stroke="#5b9bd5" stroke-width="2.5"'}


def _points(map_: Map, points: tuple[tuple[float, float], ...]) -> str:
    return " ".join(f"{px:.1f},{py:.1f}" for px, py in (map_.to_pixel(x, y) for x, y in points))


def render_svg(map_: Map) -> str:
    """The map drawn as an SVG document."""
    width, height = map_.image_size_px
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'viewBox="0 0 {width} {height}" font-family="sans-serif">',
             f"<title>{escape(map_.title or map_.name)}</title>",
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
    parts.append("</svg>")
    return "\n".join(parts) + "\n"
