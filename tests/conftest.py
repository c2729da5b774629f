"""Shared fixtures: where the shared datasets live (skipped when absent)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATASETS = ROOT.parent / "shared" / "datasets"


@pytest.fixture(scope="session")
def datasets() -> Path:
    """The shared real recordings, or a skip saying why they are missing."""
    if not DATASETS.is_dir():
        pytest.skip(f"the shared datasets are not at {DATASETS} (a fresh clone without "
                    "../shared): real-data tests skipped")
    return DATASETS
