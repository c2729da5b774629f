"""The path a walker actually takes along a route: turns that take room and time.

A route is a polyline of waypoints. A person does not walk it with sharp corners: they
steer towards a point a little ahead on the route (pure pursuit) and cannot turn tighter
than their own radius, so corners are rounded, a 180° turn at a corridor's end swings out
sideways and comes back, and the walker weaves slightly about the route (``wander_m``).

The path is traced in distance, not time (its shape does not depend on the speed): every
``STEP_M`` the heading changes by the pursuit curvature ``κ = 2α/look_ahead`` (α the angle
to the look-ahead point), clipped to ``±1/r_min``. Headings are the pipeline's: radians
clockwise from the map's +y axis, so the direction of travel is ``(sin ψ, cos ψ)``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from itertools import accumulate, pairwise

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import PdrError
from ..samples import FloatArray
from .noise import ou_process
from .person import Person

#: Distance between traced path points (m).
STEP_M = 0.01
#: Correlation length of the sideways wander (m of walking).
WANDER_LENGTH_M = 6.0


class RouteError(PdrError):
    """A route the walker cannot follow."""


@dataclass(frozen=True)
class WalkPath:
    """The traced path: arc length ``u`` (m), position and heading at each point."""

    u: FloatArray
    x: FloatArray
    y: FloatArray
    heading: FloatArray  # rad, clockwise from +y, unwrapped

    @property
    def length_m(self) -> float:
        return float(self.u[-1])

    @cached_property
    def _spline(self) -> CubicSpline:
        return CubicSpline(self.u, np.column_stack((self.x, self.y)))

    def position(self, u: FloatArray) -> FloatArray:
        """(N, 2) positions at arc lengths ``u``, smooth (cubic spline), so differentiable."""
        result: FloatArray = self._spline(np.clip(u, 0.0, self.length_m))
        return result

    def heading_at(self, u: FloatArray) -> FloatArray:
        """Heading (rad) at arc lengths ``u``."""
        result: FloatArray = np.interp(u, self.u, self.heading)
        return result

    def turn_over(self, u: FloatArray, length_m: float) -> FloatArray:
        """Heading change (rad) over the ``length_m`` of path after each ``u``."""
        ahead = np.interp(np.asarray(u) + length_m, self.u, self.heading)
        return np.asarray(ahead - np.interp(u, self.u, self.heading))


def _wrap(angle: float) -> float:
    """Angle wrapped to (−π, π]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


class _Polyline:
    """The route as segments, with projection and look-ahead along it (plain floats: fast)."""

    def __init__(self, waypoints: Sequence[tuple[float, float]]) -> None:
        self.points = [(float(x), float(y)) for x, y in waypoints]
        self.lengths = [math.dist(a, b) for a, b in pairwise(self.points)]
        self.cumulative = [0.0, *accumulate(self.lengths)]
        self.total = self.cumulative[-1]

    def _segment(self, s: float) -> int:
        return min(max(bisect_right(self.cumulative, s) - 1, 0), len(self.lengths) - 1)

    def point_at(self, s: float) -> tuple[float, float]:
        """The route point ``s`` metres from its start (clamped to the ends)."""
        s = min(max(s, 0.0), self.total)
        i = self._segment(s)
        frac = (s - self.cumulative[i]) / self.lengths[i]
        (ax, ay), (bx, by) = self.points[i], self.points[i + 1]
        return ax + frac * (bx - ax), ay + frac * (by - ay)

    def direction_at(self, s: float) -> tuple[float, float]:
        """Unit direction of the segment at route distance ``s``."""
        i = self._segment(min(max(s, 0.0), self.total))
        (ax, ay), (bx, by) = self.points[i], self.points[i + 1]
        return (bx - ax) / self.lengths[i], (by - ay) / self.lengths[i]

    def project(self, px: float, py: float, s_from: float, window_m: float) -> float:
        """Route distance of the point nearest (px, py) within ``[s_from, s_from + window_m]``."""
        best_s, best_d = s_from, math.inf
        for i in range(self._segment(s_from), len(self.lengths)):
            if self.cumulative[i] > s_from + window_m:
                break
            (ax, ay), (bx, by) = self.points[i], self.points[i + 1]
            length = self.lengths[i]
            t = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / (length * length)
            s = self.cumulative[i] + min(max(t, 0.0), 1.0) * length
            s = min(max(s, s_from), s_from + window_m)
            qx, qy = self.point_at(s)
            d = math.hypot(qx - px, qy - py)
            if d < best_d:
                best_s, best_d = s, d
        return best_s


def trace_path(waypoints: Sequence[tuple[float, float]], person: Person,
               rng: np.random.Generator) -> WalkPath:
    """The path ``person`` walks along the waypoints (see the module docstring)."""
    route = _Polyline(waypoints)
    if route.total < 1.0:
        raise RouteError(f"the route is {route.total:.2f} m long; a walk needs at least 1 m")
    look_ahead = 1.5 * person.turn_radius_m
    max_curvature = 1.0 / (0.6 * person.turn_radius_m)
    n_max = int(3.0 * route.total / STEP_M) + 1000
    wander = ou_process(rng, n_max, WANDER_LENGTH_M / STEP_M, person.wander_m).tolist()
    px, py = route.points[0]
    dx, dy = route.direction_at(0.0)
    psi = math.atan2(dx, dy)
    s = 0.0
    xs, ys, psis = [px], [py], [psi]
    for i in range(n_max):
        s = route.project(px, py, s, 2.0 * look_ahead)
        if s >= route.total - 0.5 * STEP_M:
            break
        tx, ty = _pursuit_target(route, s, look_ahead, wander[i])
        alpha = _wrap(math.atan2(tx - px, ty - py) - psi)
        curvature = max(-max_curvature, min(max_curvature, 2.0 * alpha / look_ahead))
        psi += curvature * STEP_M
        px += STEP_M * math.sin(psi)
        py += STEP_M * math.cos(psi)
        xs.append(px)
        ys.append(py)
        psis.append(psi)
    else:
        raise RouteError("the walker could not reach the route's end (a turn too tight?)")
    x, y = np.array(xs), np.array(ys)
    u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))))
    return WalkPath(u=u, x=x, y=y, heading=np.array(psis))


def _pursuit_target(route: _Polyline, s: float, look_ahead: float,
                    offset: float) -> tuple[float, float]:
    """The look-ahead point, moved sideways by the walker's wander ``offset``.

    Near the end the point runs on along the last segment's direction, so the walker
    arrives walking along it. The wander fades in over the first metres and out before the
    end, so the walk starts and ends on the route's waypoints.
    """
    ahead = s + look_ahead
    dx, dy = route.direction_at(ahead)
    ax, ay = route.point_at(ahead)
    beyond = max(ahead - route.total, 0.0)
    ax, ay = ax + beyond * dx, ay + beyond * dy
    taper = min(1.0, s / (2.0 * look_ahead), (route.total - s - 2.0 * look_ahead) / look_ahead)
    shift = offset * max(taper, 0.0)
    return ax + shift * dy, ay - shift * dx
