"""Step length by Weinberg's rule (eq. 2.1) and the least-squares fit of its constant (3.1.2).

Beyond the thesis, an optional turn factor (``step_length.turn_scale_deg``, off in both
presets) shortens a step by how far the gyro heading turned since the step before: on the
Mobilise-D daily-life bouts (lower back, INDIP reference) the bouts whose steps turned by a
median 30-42° walked 0.17-0.31 m a step, the straight ones 0.50-0.63 m at turns of 2-5°,
while Weinberg's fourth root of their vertical swing (median 1.3-2.4 against 2.5-2.9
m/s²) differs by a fifth. It is what keeps the distance when a lower
``steps.min_amplitude`` lets those slow turning steps be counted (README, accuracy).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import PipelineError


def weinberg(k: float, a_max: float, a_min: float) -> float:
    """L_step = k · (A_max − A_min)^(1/4) (eq. 2.1); accelerations in m/s², length in m."""
    swing: float = max(a_max - a_min, 0.0)
    return k * math.sqrt(math.sqrt(swing))  # fourth root


def turn_factor(turn_rad: float, scale_deg: float) -> float:
    """Share of the Weinberg length left to a step whose heading turned by ``turn_rad``.

    ``1 / (1 + |θ| / scale)``: a step that turned by ``scale_deg`` keeps half its length;
    1 when ``scale_deg`` is 0 (off). The form is an empirical choice (see the module's
    docstring), not the thesis's.
    """
    if scale_deg <= 0.0:
        return 1.0
    return 1.0 / (1.0 + abs(math.degrees(turn_rad)) / scale_deg)


def fit_k(amplitudes_per_walk: Sequence[Sequence[float]], distances_m: Sequence[float]) -> float:
    """Least-squares k over walks of known length (section 3.1.2).

    Each walk j predicts ``k · S_j`` with ``S_j = Σ (A_max − A_min)^(1/4)`` over its steps;
    minimising ``Σ (D_j − k S_j)²`` gives ``k = Σ D_j S_j / Σ S_j²``.
    """
    if len(amplitudes_per_walk) != len(distances_m) or not distances_m:
        raise PipelineError("calibration needs one known distance per walk")
    return fit_k_to_sums([float(np.sum(np.maximum(np.asarray(a, dtype=float), 0.0) ** 0.25))
                          for a in amplitudes_per_walk], distances_m)


def fit_k_to_sums(sums_per_walk: Sequence[float], distances_m: Sequence[float]) -> float:
    """Least-squares k given each walk's ``S_j``, its distance per unit k: ``Σ (A_max −
    A_min)^(1/4)``, times each step's turn factor when that is on (the estimated distance
    divided by the k that estimated it)."""
    if len(sums_per_walk) != len(distances_m) or not distances_m:
        raise PipelineError("calibration needs one known distance per walk")
    sums = np.asarray(sums_per_walk, dtype=float)
    distances = np.asarray(distances_m, dtype=float)
    if np.any(distances <= 0):
        raise PipelineError("a calibration distance must be positive")
    if not np.any(sums > 0):
        raise PipelineError("no steps were detected in the calibration walk")
    return float(distances @ sums / (sums @ sums))
