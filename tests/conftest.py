"""Shared fixtures: the FMUs are built once (per machine, guarded by a file lock for xdist)."""

from __future__ import annotations

from pathlib import Path
from typing import Dict

import pytest

from ftc_fmu.fmi.build import available_scripts, ensure_built


@pytest.fixture(scope="session")
def built_fmus() -> Dict[str, Path]:
    """Every FMU in ``fmus/``, built (or reused if up to date), by name."""
    names = list(available_scripts())
    return dict(zip(names, ensure_built(names)))


@pytest.fixture(scope="session")
def fmu(built_fmus):
    """Look up one built FMU's path by name."""
    return built_fmus.__getitem__
