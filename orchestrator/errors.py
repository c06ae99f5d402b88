"""Errors of the orchestrator. Each message names the place and says what is allowed."""

from __future__ import annotations

from typing import Any, Optional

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
