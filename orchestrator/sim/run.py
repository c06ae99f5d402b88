"""Running a validated :class:`~orchestrator.sim.system.System`: in memory, or into an output folder.

:func:`run_system` (what :meth:`System.run` does): validate, check that the results fit, warn of
unconnected inputs, instantiate the FMUs (:class:`~orchestrator.sim.master.Master`), simulate, and
evaluate the system's metrics on the result. :func:`run_in_folder` (what ``run_scenario`` and
``System.run(out=...)`` do): the same with the folder locked and ``results.csv`` streamed into it,
then the metrics, figures, ``summary.json`` and result files written (:func:`write_outputs`), also
for a run that stopped early. Reading scenario files and applying the command line's overrides is
:func:`orchestrator.sim.scenario.run_scenario`'s; this module knows no file format.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Callable, Dict, Optional

from ..errors import ScenarioError, SimulationError
from ..logs import LOGGER, echo_fmu_logs
from ..results.metrics import evaluate_all
from ..results.result import SUMMARY_RESERVE, Result, write_json
from .master import Master, check_storage
from .output_folder import OutputLock, check_folder


def apply_overrides(system, overrides: Dict[str, Any]) -> None:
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


def write_outputs(system, result: Result, folder: Path, plots: bool = True) -> Optional[str]:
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
        from ..results.formats import convert_results
        from ..results.units import units_path, write_units

        write_units(result.units, result.signals, units_path(csv))
        convert_results(folder, getattr(system, "result_formats", ["csv"]))
    except OSError as exc:
        result.info["result_files_error"] = f"writing the result files into {folder} failed: {exc.strerror or exc}"
        try:
            result.write_summary(folder / "summary.json")
        except OSError:
            pass  # the first summary.json stands; the error is in result.info
    return None


def _reserve_summary(folder: Path, system) -> None:
    """summary.json of a run that has started: status "running" (what a killed run leaves), padded
    so that the final summary can be written into the same disk blocks even on a full disk."""
    write_json(folder / "summary.json", {"status": "running", "pid": os.getpid(), "source": system.source,
                                         "started": time.strftime("%Y-%m-%dT%H:%M:%S")}, reserve=SUMMARY_RESERVE)


def evaluate_metrics(system, result: Result) -> None:
    """The system's metrics on ``result`` (a metric without a value: None and its reason)."""
    values, reasons = evaluate_all(system.metrics, result, system.source)
    result.metrics.update(values)
    result.metric_reasons.update(reasons)
    result.metrics_evaluated = True  # write_outputs does not evaluate them again


def run_system(system, progress: Any = None, timeout: Optional[float] = None, stream_csv: Optional[Path] = None,
               on_start: Any = None) -> Result:
    """Validate, instantiate, simulate ``system`` and return its :class:`~orchestrator.results.result.Result`
    (:meth:`System.run <orchestrator.sim.system.System.run>` without ``out``; see there)."""
    LOGGER.debug("validating %s: %d components, %d connections", system.source, len(system.components),
                 len(system.connections))
    system.validate()
    names, integers = system.recorded_signals()
    # before any FMU is instantiated: a refused run loads no FMU library
    check_storage(system, names, integers,
                  int(round((system.stop - system.start) / system.step)) // system.decimation + 1, stream_csv)
    system.warn_unconnected_inputs(stacklevel=3)  # the warning names System.run's caller
    unconnected = system.unconnected_inputs()
    master = Master(system)
    LOGGER.debug("instantiated %s", ", ".join(f"{n} ({s.fmu})" for n, s in system.components.items()))
    if system.fmu_logging:
        echo_fmu_logs(master.components.values())
    try:
        result = master.run(progress=progress, timeout=timeout, stream_csv=stream_csv, on_start=on_start)
    except SimulationError as error:
        if error.result is not None:
            error.result.info["unconnected_inputs"] = unconnected
            error.result.figures = list(system.figures)
            evaluate_metrics(system, error.result)
        raise
    finally:
        master.close()
    result.info["unconnected_inputs"] = unconnected
    result.figures = list(system.figures)
    evaluate_metrics(system, result)
    return result


def run_in_folder(system, folder: Path, option: str = "--out", plots: bool = True, timeout: Optional[float] = None,
                  progress: Optional[Callable[[int, int], None]] = None) -> Result:
    """Run ``system`` into ``folder``: locked for the run (a second run into it fails at once),
    ``results.csv`` streamed, then metrics, figures, ``summary.json`` and result files written, also
    for a run that stopped early (see :func:`orchestrator.sim.scenario.run_scenario`).

    ``option`` names the folder's origin in the messages (``"--out"``, ``"--out (or output.folder)"``).
    """
    system.validate()
    check_folder(folder, option)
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
