"""``pdr bench``: batch and streaming throughput on one hour of generated 100 Hz 9-axis data.

Batch: one analysis of the whole hour, after a short one that loads the compiled code
(numba's cache; reported as ``warmup_seconds``). Streaming: many trackers, one per simulated device,
fed round-robin in chunks of ``chunk_s`` seconds (as a live server batches serial frames),
counting samples per second in aggregate. ``--chunk-s 0.01`` feeds one sample at a
time, what a live handset's worker does at every pump: its figure is ``stream_ms_per_chunk``.
Peak memory is the process's maximum resident set size after the batch run.
"""

from __future__ import annotations

import resource
import time
from typing import Any

import numpy as np

from . import settings as settings_mod
from .pipeline.analyze import analyze, make_tracker
from .synthetic import walk


def run_bench(hours: float = 1.0, devices: int = 200, stream_s: float = 60.0,
              chunk_s: float = 0.25) -> dict[str, Any]:
    """Measure; returns the figures (samples per second, seconds, megabytes)."""
    settings = settings_mod.preset("default")
    hour = walk(duration_s=3600.0 * hours, rate_hz=100.0, turn_rate_dps=2.0, noise=0.2).recording
    started = time.perf_counter()
    analyze(hour.slice(0, 1000), settings)  # loads the compiled code once per process
    warmup_s = time.perf_counter() - started
    started = time.perf_counter()
    result = analyze(hour, settings)
    batch_s = time.perf_counter() - started
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    piece = hour.slice(0, int(stream_s * 100))
    trackers = [make_tracker(piece, settings) for _ in range(devices)]
    step = max(1, round(chunk_s * 100))
    fed = 0
    started = time.perf_counter()
    for begin in range(0, len(piece), step):
        stop = min(begin + step, len(piece))
        t, acc = piece.t[begin:stop], piece.acc[begin:stop]
        gyro, mag = piece.gyro[begin:stop], piece.mag[begin:stop]  # type: ignore[index]
        for tracker in trackers:
            tracker.feed(t, acc, gyro, mag)
            fed += stop - begin
    stream_s_taken = time.perf_counter() - started
    return {
        "samples": len(hour),
        "steps": len(result.steps),
        "warmup_seconds": warmup_s,
        "batch_seconds": batch_s,
        "batch_samples_per_s": len(hour) / batch_s,
        "devices": devices,
        "chunk_samples": step,
        "stream_samples_per_s": fed / stream_s_taken,
        "stream_ms_per_chunk": 1e3 * stream_s_taken / (fed / step),
        "peak_rss_mb": float(np.round(peak_mb, 1)),
    }
