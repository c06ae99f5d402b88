"""Shared fixtures: FMUs are built on first use (per machine, guarded by a file lock for xdist)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Dict

import pytest

from ftc_fmu.backends.build import ensure_built
from ftc_fmu.fmu.registry import available_scripts

#: The folder with the specs' reference traces (CI has ../shared beside the checkout;
#: ``FTC_FMU_SHARED`` names another place, e.g. for a git worktree one folder deeper).
REFERENCE_DIR = Path(os.environ.get("FTC_FMU_SHARED") or Path(__file__).resolve().parents[2] / "shared") / "reference"


@pytest.fixture(scope="session")
def fmu() -> Callable[[str], Path]:
    """``fmu("name")`` builds FMU ``name`` if it is missing or out of date and returns its path."""
    cache: Dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in cache:
            cache[name] = ensure_built([name])[0]
        return cache[name]
    return get


@pytest.fixture(scope="session")
def built_fmus(fmu) -> Dict[str, Path]:
    """Every FMU in ``fmus/``, built, by name."""
    return {name: fmu(name) for name in available_scripts()}


@pytest.fixture(scope="session")
def native_fmu() -> Callable[[str], Path]:
    """``native_fmu("name")`` builds the native FMU ``name`` if needed and returns its path."""
    cache: Dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in cache:
            cache[name] = ensure_built([name], backend="native")[0]
        return cache[name]
    return get
