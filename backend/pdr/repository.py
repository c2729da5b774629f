"""Where the repository holding this package is: its bundled maps, demo recordings and the
built dashboard are folders of it (the package is installed from a checkout, editable)."""

from __future__ import annotations

from pathlib import Path

#: The repository's root folder (``backend/pdr/repository.py`` is two levels below it).
ROOT = Path(__file__).resolve().parents[2]
