"""Errors of the orchestrator. Each message names the place and says what is allowed.

:func:`did_you_mean` and :func:`check_keys` word the commonest of them (a misspelt name, an unknown
key of a scenario or campaign file's table) alike everywhere.
"""

from __future__ import annotations

import difflib
from typing import Any, Iterable, Optional

from ftc_fmu.core.errors import FtcFmuError


class ScenarioError(FtcFmuError, ValueError):
    """A scenario (file or Python description) is invalid; raised before anything runs.

    Parameters
    ----------
    message : str
        What is wrong and what is allowed.
    source : str, optional
        The scenario file (or "<python>" for the Python API).
    entry : str, optional
        The entry in the scenario, e.g. ``components.plant.parameters.m`` or ``connections[2].to``.
    """

    def __init__(self, message: str, source: Optional[str] = None, entry: Optional[str] = None) -> None:
        self.source = source
        self.entry = entry
        where = ": ".join(part for part in (source, entry) if part)
        super().__init__(f"{where}: {message}" if where else message)


class FmuLoadError(ScenarioError):
    """A file is not an FMU the orchestrator can run on this platform (FMI 2.0 or 3.0, co-simulation
    or Model Exchange), or does not offer the interface asked for."""


class SimulationError(FtcFmuError, RuntimeError):
    """A run stopped before its end; ``result`` holds everything recorded up to the failure.

    Attributes
    ----------
    component : str or None
        The component that failed (None for a timeout).
    time : float
        Communication point at which the run stopped (s).
    result : Result or None
        The partial result (all communication points before the failure).
    """

    def __init__(self, message: str, component: Optional[str], time: float, result: Any = None) -> None:
        self.component = component
        self.time = time
        self.result = result
        super().__init__(message)


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` with the closest of ``candidates`` to ``name`` (difflib), or ``""``."""
    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_keys(table: Any, allowed: Iterable[str], source: Optional[str], entry: str) -> None:
    """Refuse a TOML table (of a scenario or campaign file) that is not a table or has a key not in ``allowed``.

    Raises
    ------
    ScenarioError
        Naming ``entry.key`` (``key`` at the top level, ``entry == ""``), the closest allowed key
        and every allowed one.
    """
    if not isinstance(table, dict):
        raise ScenarioError(f"expected a table, found {type(table).__name__}", source, entry or None)
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"unknown key {key!r}{did_you_mean(key, allowed)}; allowed: "
                                f"{', '.join(sorted(allowed))}", source, f"{entry}.{key}" if entry else key)
