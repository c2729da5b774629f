"""Small recordings the browser tests make for themselves (pdr-csv, from pdr.synthetic)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from pdr.formats.pdr_csv import write_pdr_csv
from pdr.synthetic import walk


def turning_walk(path: Path, *, duration_s: float = 40.0, seed: int = 3,
                 waypoints: bool = True) -> Path:
    """A walk turning right at 9°/s: a circle-ish track that is easy to see. With
    ``waypoints`` it declares rough ground truth (a circle at 1.05 m/s from the origin,
    heading north), so the analysis has a Table 4.2 row."""
    rec = walk(duration_s=duration_s, turn_rate_dps=9.0, noise=0.1, seed=seed).recording
    if waypoints:
        speed, rate = 1.05, np.radians(9.0)
        times = np.arange(0.0, duration_s, 5.0)
        truth = [[float(t), float(speed / rate * (1 - np.cos(rate * t))),
                  float(speed / rate * np.sin(rate * t))] for t in times]
        rec = dataclasses.replace(rec, meta={**rec.meta, "waypoints": truth})
    write_pdr_csv(rec, path)
    return path


def walk_then_stop(path: Path, *, walking_s: float = 4.0, duration_s: float = 40.0) -> Path:
    """Walks for ``walking_s``, then stands still: the handset that stops."""
    rec = walk(duration_s=duration_s, noise=0.05, seed=11).recording
    still = rec.t >= walking_s
    acc, gyro, mag = rec.acc.copy(), rec.gyro.copy(), rec.mag.copy()
    rng = np.random.default_rng(5)
    acc[still] = np.array([0.0, 0.0, 9.80665]) + rng.normal(0.0, 0.02, (int(still.sum()), 3))
    assert gyro is not None and mag is not None
    gyro[still] = 0.0
    mag[still] = mag[np.argmax(still)]
    write_pdr_csv(dataclasses.replace(rec, acc=acc, gyro=gyro, mag=mag), path)
    return path
