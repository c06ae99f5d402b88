"""Running a scenario end to end: validate, simulate, write CSV, figures and summary.json."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Sequence, Union

from ..errors import ScenarioError, SimulationError
from ..logs import LOGGER
from ..results.metrics import evaluate_all
from .output_folder import OutputLock, check_folder
from ..results.result import SUMMARY_RESERVE, Result, write_json
from .scenario import load_scenario
from .system import System


def apply_overrides(system: System, overrides: Dict[str, Any]) -> None:
    """Set ``{"comp.param": value}`` parameter (or input start) overrides on ``system``."""
    for key, value in overrides.items():
        component, _, name = key.partition(".")
        if component not in system.components or not name:
            raise ScenarioError(f"override {key!r}: expected 'component.parameter' with one of the components "
                                f"{', '.join(system.components)}", system.source, "--set")
        spec = system.components[component]
        description = system.description(component)
        variable = description.variables.get(name)
        if variable is not None and variable.causality == "input":
            spec.start[name] = value
        else:
            spec.parameters[name] = value


def write_outputs(system: System, result: Result, folder: Path, plots: bool = True) -> Optional[str]:
    """CSV (unless streamed), metrics, figures and summary.json of ``result`` into ``folder``
    (also for a partial result).

    Returns
    -------
    str or None
        None, or why ``summary.json`` could not be written (e.g. the disk is full).
    """
    LOGGER.info("writing the outputs of %s into %s", system.source, folder)
    folder.mkdir(parents=True, exist_ok=True)
    csv = folder / "results.csv"
    if not result.info.get("streamed"):
        result.to_csv(csv)
    if not getattr(result, "metrics_evaluated", False):  # System.run() has computed them already
        values, reasons = evaluate_all(system.metrics, result, system.source)
        result.metrics.update(values)
        result.metric_reasons.update(reasons)
    result.figures = list(system.figures)
    if plots and len(result.time) > 1 and result.info.get("status") != "failed":
        try:
            result.plot_figures(folder)
        except OSError as exc:
            result.info["figure_error"] = f"writing the figures into {folder} failed: {exc.strerror or exc}"
    try:
        result.write_summary(folder / "summary.json")
    except OSError as exc:
        return f"{folder / 'summary.json'} could not be written: {exc.strerror or exc}"
    try:  # after summary.json: the parquet and mat files carry it
        from ..results.formats import convert_results, units_path, write_units

        write_units(result.units, result.signals, units_path(csv))
        convert_results(folder, getattr(system, "result_formats", ["csv"]))
    except OSError as exc:
        result.info["result_files_error"] = f"writing the result files into {folder} failed: {exc.strerror or exc}"
        try:
            result.write_summary(folder / "summary.json")
        except OSError:
            pass  # the first summary.json stands; the error is in result.info
    return None


def _reserve_summary(folder: Path, system: System) -> None:
    """summary.json of a run that has started: status "running" (what a killed run leaves), padded
    so that the final summary can be written into the same disk blocks even on a full disk."""
    write_json(folder / "summary.json", {"status": "running", "pid": os.getpid(), "source": system.source,
                                         "started": time.strftime("%Y-%m-%dT%H:%M:%S")}, reserve=SUMMARY_RESERVE)


def run_scenario(scenario: Union[str, Path, System], out: Optional[Path] = None, stop: Optional[float] = None,
                 step: Optional[float] = None, overrides: Optional[Dict[str, Any]] = None,
                 write: bool = True, plots: bool = True, timeout: Optional[float] = None,
                 progress: Optional[Callable[[int, int], None]] = None, backend: Optional[str] = None,
                 formats: Optional[Sequence[str]] = None, fmu_logging: bool = False) -> Result:
    """Run a scenario file (or a :class:`System`); by default write its outputs.

    Parameters
    ----------
    scenario
        Path of a TOML scenario or a System.
    out : Path, optional
        Output folder (default: the scenario's ``output.folder``, else ``results/<scenario name>``).
        It is locked for the run: a second run into the same folder fails at once.
    stop, step : float, optional
        Override the experiment's stop time and base step (s).
    overrides : dict, optional
        ``{"component.parameter": value}``.
    write, plots : bool
        Write CSV / summary.json (and PNG figures).
    timeout : float, optional
        Wall-clock limit (s); the run stops cleanly between steps.
    backend : str, optional
        Override the scenario's ``experiment.backend`` (``python``, ``native`` or ``auto``).
    formats : sequence of str, optional
        Result files besides ``results.csv``: ``"parquet"``, ``"mat"`` (default: the scenario's
        ``output.format``); see :mod:`orchestrator.export`.
    fmu_logging : bool
        Pass the FMUs' own log messages to the ``orchestrator.fmu`` logger as they come
        (:mod:`orchestrator.logs`).

    Returns
    -------
    Result
        ``info["status"]`` is ``"completed"``, or ``"terminated"`` when an FMU ended the
        simulation early (fmi2Discard with fmi2Terminated; ``info["terminated_at"]``, s).
        ``info["summary_error"]`` says why summary.json could not be written, if so.

    Raises
    ------
    ScenarioError
        The scenario is invalid (nothing ran).
    OutputError
        The output folder cannot be written or is in use by another process (nothing ran).
    SimulationError
        The run stopped early; its outputs up to the failure are written before raising
        (``error.result.info["summary_error"]``: why summary.json could not be, if so).
    """
    system = scenario if isinstance(scenario, System) else load_scenario(Path(scenario))
    if stop is not None:
        system.stop = stop
    if step is not None:
        system.step = step
    if backend is not None:
        system.backend = backend
    if overrides:
        apply_overrides(system, overrides)
    if fmu_logging:
        system.fmu_logging = True
    if formats is not None:
        from ..results.formats import check_formats

        system.result_formats = check_formats(list(formats))
    if not write:
        return system.run(progress=progress, timeout=timeout)
    if not out and system.output_folder_error is not None:
        raise system.output_folder_error
    folder = Path(out) if out else (system.output_folder or Path("results") / Path(system.source).stem)
    system.validate()
    check_folder(folder, "--out" if out else "--out (or output.folder)")
    LOGGER.info("running %s (%s to %s s, step %s s, %s) -> %s", system.source, system.start, system.stop, system.step,
                system.algorithm, folder)
    with OutputLock(folder, option="--out"):
        try:
            result = system.run(progress=progress, timeout=timeout, stream_csv=folder / "results.csv",
                                on_start=lambda: _reserve_summary(folder, system))
        except SimulationError as error:
            if error.result is not None:
                error.result.info["streamed"] = True
                error.result.info["output_folder"] = str(folder)
                problem = write_outputs(system, error.result, folder, plots)
                if problem:
                    error.result.info["summary_error"] = problem
            raise
        result.info["streamed"] = True
        result.info["output_folder"] = str(folder)
        problem = write_outputs(system, result, folder, plots)
        if problem:
            result.info["summary_error"] = problem
    return result
