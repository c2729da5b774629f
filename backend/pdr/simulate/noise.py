"""Random processes of the simulator, and one independent random stream per concept.

Every concept (path, steps, posture, sensors...) draws from its own stream, derived from
the walk's seed and the concept's name, so a change to how one concept uses randomness
leaves the others' draws, and the rest of the walk, unchanged.
"""

from __future__ import annotations

import zlib

import numpy as np
from scipy.signal import lfilter

from ..samples import FloatArray


def stream(seed: int, name: str) -> np.random.Generator:
    """The random generator of concept ``name`` for the walk seeded ``seed``."""
    return np.random.default_rng(np.random.SeedSequence([seed & 0xFFFFFFFF,
                                                         zlib.crc32(name.encode())]))


def ou_process(rng: np.random.Generator, n: int, tau_samples: float,
               sigma: float) -> FloatArray:
    """A stationary first-order Gauss-Markov (Ornstein-Uhlenbeck) sequence of ``n`` samples.

    ``x[i] = a x[i−1] + √(1 − a²) σ w[i]`` with ``a = exp(−1/τ)``: standard deviation
    ``sigma``, correlation time ``tau_samples`` samples, started in its stationary state.
    """
    if n <= 0:
        return np.zeros(0)
    a = float(np.exp(-1.0 / max(tau_samples, 1e-9)))
    drive = rng.standard_normal(n) * sigma * np.sqrt(1.0 - a * a)
    drive[0] = rng.standard_normal() * sigma
    out: FloatArray = lfilter([1.0], [1.0, -a], drive)
    return out


def smooth_process(rng: np.random.Generator, n: int, tau_samples: float,
                   sigma: float) -> FloatArray:
    """A smooth random sequence: white noise through three cascaded first-order low-passes
    of ``tau_samples / 3`` each, scaled to standard deviation ``sigma``.

    Unlike :func:`ou_process` its derivatives are small at high frequencies, so it can
    move a body or a sensor without adding white noise to their rates or accelerations.
    """
    if n <= 0:
        return np.zeros(0)
    a = float(np.exp(-3.0 / max(tau_samples, 1e-9)))
    warm = int(5 * tau_samples) + 1
    x = rng.standard_normal(n + warm)
    for _ in range(3):
        x = lfilter([1.0 - a], [1.0, -a], x)
    x = x[warm:]
    spread = float(np.std(x)) or 1.0
    scaled: FloatArray = x * (sigma / spread)
    return scaled
