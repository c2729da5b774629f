"""Writing a simulated walk: the recording in a format the project reads, and its truth.

The preferred format is the iNEMO GUI log (what the board's own software saves), written
by ``pdr.formats.inemo_log.write_inemo_log``; the others are the project's ``pdr-csv`` and
the export folders of two phone apps, ``phyphox`` and ``sensor-logger`` (the board's
samples as a phone app would have saved them, for trying those readers). A path ending in
``.zip`` gets the recording zipped (a folder format's folder, named after the archive, or
the file), as an upload of a phone's export is; the readers open it as they open any zip. For
``pdr-csv`` the values are rounded to 1e-6 (m/s², rad/s) and 1e-3 µT, far below the
iNEMO's own steps (1 mg, 1 °/s, 0.1 µT), which keeps the files small. The ground truth
goes beside the recording as ``<stem>.truth.json``.
"""

from __future__ import annotations

import tempfile
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import PdrError
from ..formats import write_pdr_csv
from ..formats.inemo_log import write_inemo_log
from ..formats.phyphox import write_phyphox
from ..formats.sensor_logger import write_sensor_logger
from ..samples import Recording
from .truth import GroundTruth, save_truth, truth_path

INEMO_LOG = "inemo-log"
PDR_CSV = "pdr-csv"
PHYPHOX = "phyphox"
SENSOR_LOGGER = "sensor-logger"
#: File name suffix of each format (none: the folder formats).
SUFFIXES = {INEMO_LOG: ".txt", PDR_CSV: ".csv", PHYPHOX: "", SENSOR_LOGGER: ""}


class WriteError(PdrError):
    """A recording could not be written in the asked format."""


def available_formats() -> tuple[str, ...]:
    """Formats the simulator can write, preferred first."""
    return (INEMO_LOG, PDR_CSV, PHYPHOX, SENSOR_LOGGER)


def default_format() -> str:
    return INEMO_LOG


def _compact(recording: Recording) -> Recording:
    """Values rounded for a compact CSV (see the module docstring)."""
    def rounded(values: np.ndarray | None, digits: int) -> np.ndarray | None:
        return None if values is None else np.round(values, digits)

    return replace(recording, t=np.round(recording.t, 6), acc=np.round(recording.acc, 6),
                   gyro=rounded(recording.gyro, 6), mag=rounded(recording.mag, 3))


def write_recording(recording: Recording, path: str | Path, fmt: str) -> None:
    """Write ``recording`` to ``path`` in ``fmt`` (one of :func:`available_formats`); a
    ``.zip`` path gets it zipped."""
    target = Path(path)
    if target.suffix.lower() == ".zip":
        _write_zipped(recording, target, fmt)
    elif fmt == INEMO_LOG:
        write_inemo_log(recording, target)
    elif fmt == PDR_CSV:
        write_pdr_csv(_compact(recording), target)
    elif fmt == PHYPHOX:
        write_phyphox(recording, target)
    elif fmt == SENSOR_LOGGER:
        write_sensor_logger(recording, target)
    else:
        raise WriteError(f"cannot write format {fmt!r}; choose one of "
                         f"{', '.join(available_formats())}")


def _write_zipped(recording: Recording, target: Path, fmt: str) -> None:
    """The recording written in ``fmt`` as ``<stem><suffix>`` (a folder or a file) in a
    scratch folder, then zipped into ``target`` under that name."""
    with tempfile.TemporaryDirectory(prefix="pdr-zip-") as scratch:
        inner = Path(scratch) / f"{target.stem}{SUFFIXES.get(fmt, '')}"
        write_recording(recording, inner, fmt)
        files = sorted(inner.rglob("*")) if inner.is_dir() else [inner]
        with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            for file in files:
                if file.is_file():
                    archive.write(file, file.relative_to(scratch).as_posix())


def write_walk(recording: Recording, truth: GroundTruth, path: str | Path,
               fmt: str | None = None) -> tuple[Path, Path, GroundTruth]:
    """Write the recording and its ground truth; returns both paths and the truth written."""
    chosen = fmt or default_format()
    target = Path(path)
    written = truth.model_copy(update={"recording": target.name, "recording_format": chosen})
    truth_file = truth_path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        write_recording(recording, target, chosen)
        save_truth(written, truth_file)
    except OSError as error:
        raise PdrError(f"{target}: cannot write the walk ({error.strerror or error})") \
            from None
    return target, truth_file, written
