"""The pipeline's per-sample loops compiled by numba, and their warm-up.

Three recurrences cannot be vectorised: the gyro-aided gravity (:mod:`.gravity`), the
forward axis's heading (:mod:`.forward_heading`) and the gyro's bias at rest
(:mod:`.rest_bias`). Each is written once, as plain Python over floats and arrays, and
compiled here; the same source runs uncompiled in the tests and wherever numba is not
installed (about 4.5 µs a sample instead of 55 ns).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar, cast

import numpy as np

F = TypeVar("F", bound=Callable[..., object])


def compile_loop(function: F) -> F:
    """``function`` compiled, cached on disk where numba finds a writable place; the
    Python function itself where numba is not installed."""
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is a dependency; this keeps pdr usable
        return function
    try:
        compiled = numba.njit(cache=True, nogil=True)(function)
    except RuntimeError:  # no writable cache directory: compile in each process
        compiled = numba.njit(nogil=True)(function)
    return cast(F, compiled)


def run_loop(loop: Callable[..., None], *args: object) -> None:
    """Call a compiled loop; when numba compiled it but could not save its cache (an
    ``OSError`` from the first call), the call is made again, and runs."""
    try:
        loop(*args)
    except OSError:
        loop(*args)


def as_floats(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The arrays as contiguous float64, as the compiled loops take them."""
    return tuple(np.ascontiguousarray(a, dtype=float) for a in arrays)


def warm_up() -> None:
    """Compile (or load from the cache) every loop now, so that the first live chunk does
    not wait for them."""
    from ..settings import Gyro
    from .forward_heading import ForwardHeading
    from .gravity import GyroAidedGravity
    from .rest_bias import RestBias

    dt, vectors = np.full(3, 0.01), np.tile([0.0, 0.0, 1.0], (3, 1))
    GyroAidedGravity(1.0, 1.0, 100.0)(dt, vectors * 9.8, np.zeros((3, 3)))
    ForwardHeading(0.25)(dt, np.zeros((3, 3)), vectors)
    RestBias(Gyro(), 100.0, 0.25)(dt, vectors * 9.8, np.zeros((3, 3)))
