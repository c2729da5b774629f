"""When each step happens and how long it is: the walker's steps laid along the path.

Step ``k`` runs from heel strike ``t[k]`` to heel strike ``t[k+1]`` and covers the path
from ``u[k]`` to ``u[k+1]``. Its pace ``s`` scales both its length and its cadence
(:mod:`.person`): a slow drift, a start-up (the first two steps are shorter), slowing in
turns (by the heading change over the step ahead), a left/right asymmetry and
step-to-step jitter. The last steps shorten so the walk ends on the route's end.

Between heel strikes the walker's distance along the path is a monotone cubic through
the step ends (PCHIP), still before the first step and after the last.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..samples import FloatArray
from .noise import ou_process
from .person import Person
from .route import WalkPath

#: Pace of the first two steps of a walk (gait initiation).
START_PACES = (0.75, 0.9)
#: Slowest pace in a turn.
MIN_TURN_PACE = 0.55
#: Correlation time of the pace drift (steps).
DRIFT_STEPS = 20.0


@dataclass(frozen=True)
class StepPlan:
    """Heel-strike times and path distances of every step of one walk."""

    t: FloatArray  # (K+1,) s: step k runs from t[k] to t[k+1]
    u: FloatArray  # (K+1,) m along the path at those times
    pace: FloatArray  # (K,) pace of each step (1 = the person's nominal)
    left: np.ndarray  # (K,) bool: the step ends with a left heel strike
    t_begin: float  # the walker stands still from here ...
    t_end: float  # ... and after the last step until here

    @property
    def count(self) -> int:
        return len(self.pace)

    @property
    def lengths(self) -> FloatArray:
        """Path distance covered by each step (m)."""
        return np.diff(self.u)

    def distance(self, t: FloatArray) -> FloatArray:
        """Distance along the path at times ``t`` (m)."""
        knots_t = np.concatenate(([self.t_begin], self.t, [self.t_end]))
        knots_u = np.concatenate(([0.0], self.u, [self.u[-1]]))
        result: FloatArray = PchipInterpolator(knots_t, knots_u, extrapolate=True)(
            np.clip(t, self.t_begin, self.t_end))
        return result

    def phase(self, t: FloatArray) -> FloatArray:
        """Step phase: ``k + fraction`` during step k, 0 before the walk, K after."""
        index = np.arange(len(self.t), dtype=float)
        result: FloatArray = np.interp(t, self.t, index)
        return result


def plan_steps(path: WalkPath, person: Person, rng: np.random.Generator, *,
               rest_before_s: float = 3.0, rest_after_s: float = 2.5) -> StepPlan:
    """The steps ``person`` takes along ``path`` (see the module docstring)."""
    nominal = person.step_length_m
    n_max = int(path.length_m / (MIN_TURN_PACE * 0.8 * nominal)) + 10
    drift = 1.0 + ou_process(rng, n_max, DRIFT_STEPS, person.pace_drift)
    jitter_l = rng.standard_normal(n_max) * person.step_length_cv
    jitter_t = rng.standard_normal(n_max) * person.step_time_cv
    first_left = bool(rng.integers(2))
    lengths: list[float] = []
    paces: list[float] = []
    u = 0.0
    while True:
        k = len(lengths)
        pace = drift[k] * _turn_pace(path, u, person)
        if k < len(START_PACES):
            pace *= START_PACES[k]
        side = 1.0 if (k % 2 == 0) == first_left else -1.0
        length = nominal * pace * (1.0 + jitter_l[k] + 0.5 * side * person.asymmetry)
        remaining = path.length_m - u
        if remaining <= 2.2 * nominal * pace:
            lengths.extend(_final_steps(remaining, nominal * pace))
            paces.extend(length / nominal for length in lengths[len(paces):])
            break
        lengths.append(length)
        paces.append(pace)
        u += length
    steps = np.array(lengths)
    pace_arr = np.array(paces)
    durations = (1.0 + jitter_t[:len(steps)]) / (person.cadence_hz * pace_arr)
    t = rest_before_s + np.concatenate(([0.0], np.cumsum(durations)))
    u_knots = np.concatenate(([0.0], np.cumsum(steps)))
    u_knots[-1] = path.length_m
    left = np.array([(k % 2 == 0) == first_left for k in range(len(steps))])
    return StepPlan(t=t, u=u_knots, pace=pace_arr, left=left, t_begin=0.0,
                    t_end=float(t[-1]) + rest_after_s)


def _turn_pace(path: WalkPath, u: float, person: Person) -> float:
    """Pace factor for a step starting at ``u``: slower the more the path turns ahead."""
    turn = abs(float(path.turn_over(np.array([u]), person.step_length_m)[0]))
    factor = 1.0 - person.turn_slowdown * min(2.5, turn / (math.pi / 4.0))
    return max(MIN_TURN_PACE, factor)


def _final_steps(remaining: float, length: float) -> list[float]:
    """Steps that cover the last ``remaining`` metres, shortening towards the stop."""
    weights = np.array([1.0, 0.85, 0.65])
    count = max(1, min(3, math.ceil(remaining / (0.8 * length))))
    w = weights[:count]
    return [float(v) for v in remaining * w / w.sum()]
