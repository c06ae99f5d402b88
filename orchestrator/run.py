"""Running a scenario end to end: validate, simulate, write CSV, figures and summary.json."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Dict, Optional, Sequence, Union

from .errors import ScenarioError, SimulationError
from .logs import LOGGER
from .metrics import evaluate_all
from .result import Result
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


def write_outputs(system: System, result: Result, folder: Path, plots: bool = True) -> None:
    """CSV, figures and summary of ``result`` into ``folder`` (also for a partial result)."""
    LOGGER.info("writing the outputs of %s into %s", system.source, folder)
    folder.mkdir(parents=True, exist_ok=True)
    csv = folder / "results.csv"
    if not csv.exists() or not result.info.get("streamed"):
        result.to_csv(csv)
    if system.metrics and not result.metrics:  # System.run() has computed them already
        result.metrics = evaluate_all(system.metrics, result, system.source)
    result.figures = list(system.figures)
    if plots and len(result.time) > 1:
        result.plot_figures(folder)
    result.write_summary(folder / "summary.json")
    from .export import convert_results, units_path, write_units

    write_units(result.units, result.signals, units_path(csv))
    convert_results(folder, getattr(system, "result_formats", ["csv"]))


def run_scenario(scenario: Union[str, Path, System], out: Optional[Path] = None, stop: Optional[float] = None,
                 step: Optional[float] = None, overrides: Optional[Dict[str, Any]] = None,
                 write: bool = True, plots: bool = True, timeout: Optional[float] = None,
                 progress: Optional[Callable[[int, int], None]] = None,
                 formats: Optional[Sequence[str]] = None, fmu_logging: bool = False) -> Result:
    """Run a scenario file (or a :class:`System`); by default write its outputs.

    Parameters
    ----------
    scenario
        Path of a TOML scenario or a System.
    out : Path, optional
        Output folder (default: the scenario's ``output.folder``, else ``results/<scenario name>``).
    stop, step : float, optional
        Override the experiment's stop time and base step (s).
    overrides : dict, optional
        ``{"component.parameter": value}``.
    write, plots : bool
        Write CSV / summary.json (and PNG figures).
    timeout : float, optional
        Wall-clock limit (s); the run stops cleanly between steps.
    formats : sequence of str, optional
        Result files besides ``results.csv``: ``"parquet"``, ``"mat"`` (default: the scenario's
        ``output.format``); see :mod:`orchestrator.export`.
    fmu_logging : bool
        Pass the FMUs' own log messages to the ``orchestrator.fmu`` logger as they come
        (:mod:`orchestrator.logs`).

    Raises
    ------
    ScenarioError
        The scenario is invalid (nothing ran).
    SimulationError
        The run stopped early; its outputs up to the failure are written before raising.
    """
    system = scenario if isinstance(scenario, System) else load_scenario(Path(scenario))
    if stop is not None:
        system.stop = stop
    if step is not None:
        system.step = step
    if overrides:
        apply_overrides(system, overrides)
    if fmu_logging:
        system.fmu_logging = True
    if formats is not None:
        from .export import check_formats

        system.result_formats = check_formats(list(formats))
    folder = None
    if write:
        folder = Path(out) if out else (system.output_folder or Path("results") / Path(system.source).stem)
    LOGGER.info("running %s (%s to %s s, step %s s, %s) -> %s", system.source, system.start, system.stop, system.step,
                system.algorithm, folder or "no files")
    stream = folder / "results.csv" if folder else None
    try:
        result = system.run(progress=progress, timeout=timeout, stream_csv=stream)
    except SimulationError as error:
        if folder is not None and error.result is not None:
            error.result.info["streamed"] = True
            write_outputs(system, error.result, folder, plots)
        raise
    if folder is not None:
        result.info["streamed"] = True
        result.info["output_folder"] = str(folder)
        write_outputs(system, result, folder, plots)
    return result
