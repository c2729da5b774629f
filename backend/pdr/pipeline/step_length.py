"""Step length by Weinberg's rule (eq. 2.1) and the least-squares fit of its constant (3.1.2)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import PipelineError


def weinberg(k: float, a_max: float, a_min: float) -> float:
    """L_step = k · (A_max − A_min)^(1/4) (eq. 2.1); accelerations in m/s², length in m."""
    swing: float = max(a_max - a_min, 0.0)
    return k * math.sqrt(math.sqrt(swing))  # fourth root


def fit_k(amplitudes_per_walk: Sequence[Sequence[float]], distances_m: Sequence[float]) -> float:
    """Least-squares k over walks of known length (section 3.1.2).

    Each walk j predicts ``k · S_j`` with ``S_j = Σ (A_max − A_min)^(1/4)`` over its steps;
    minimising ``Σ (D_j − k S_j)²`` gives ``k = Σ D_j S_j / Σ S_j²``.
    """
    if len(amplitudes_per_walk) != len(distances_m) or not distances_m:
        raise PipelineError("calibration needs one known distance per walk")
    sums = np.array([np.sum(np.maximum(np.asarray(a, dtype=float), 0.0) ** 0.25)
                     for a in amplitudes_per_walk])
    distances = np.asarray(distances_m, dtype=float)
    if np.any(distances <= 0):
        raise PipelineError("a calibration distance must be positive")
    if not np.any(sums > 0):
        raise PipelineError("no steps were detected in the calibration walk")
    return float(distances @ sums / (sums @ sums))
