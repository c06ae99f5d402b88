"""TOML scenario files, the human-writable form of a :class:`~orchestrator.sim.system.System`, and
running one end to end (:func:`run_scenario`).

```toml
[experiment]
start = 0.0                  # s
stop = 10.0                  # s
step = 0.001                 # s, base communication step
algorithm = "gauss-seidel"   # or "jacobi"
loop_solver = "error"        # or "fixed-point"
strict = false               # true: an unconnected input without a start value here is an error

[output]
folder = "results/demo"      # relative to the current directory
record = ["plant.x"]         # optional (default: every output)
decimation = 1

[components.plant]
fmu = "mass_spring_damper"   # one of our FMUs, or a path to an .fmu relative to this file
parameters = { k = 4.0 }
start = { f = 0.0 }          # values of inputs left unconnected (else: a warning before the run)
rate = 1                     # steps every `rate` base steps
fmi = 3                      # optional, our FMUs only: run the FMI 3.0 build (default 2)
# FMI 2.0 and 3.0 FMUs, co-simulation or Model Exchange; for Model Exchange FMUs (integrated by
# the orchestrator over each communication step, see orchestrator/fmu/model_exchange.py):
# interface = "model-exchange"   # only for an FMU with both interfaces (default: co-simulation)
# solver = "rk4"                 # with substeps = 10, or "cvode" (default) with tolerance = 1e-6

[[connections]]
from = "ctrl.u"
to = "plant.f"
through = "act"              # optional fault component on the line (channel 1; "act[2]" for 2)

[[figures]]
name = "tracking"
title = "Position"
format = ["png", "pdf"]      # optional (default png; [output] figure_format sets it for every figure)
[[figures.panels]]
signals = ["plant.x", "ref.y"]
labels = ["position $x$", "reference"]
bounds = [1.05, "ctrl.x_low"]  # dashed grey (numbers or signals); see orchestrator.figures.plotting

[metrics]
rms_e = { kind = "rms", signal = "ctrl.e", after = 1.0 }
```
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Sequence, Union

from ..errors import ScenarioError, check_keys
from ..figures.schema import FIGURE_KEYS, PANEL_KEYS, FigureSpec
from ..results.formats import check_formats
from ..results.result import Result
from .output_folder import FIGURE_NAME_RULE, plain_file_name
from .run import apply_overrides, run_in_folder
from .system import System

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

_TOP = {"experiment", "output", "components", "connections", "figures", "metrics"}
_EXPERIMENT = {"start", "stop", "step", "algorithm", "loop_solver", "backend", "loop_tolerance", "loop_max_iterations",
               "allow_nonfinite", "strict"}
_OUTPUT = {"folder", "record", "decimation", "format", "figure_format", "figure_dpi", "figure_colors"}
_COMPONENT = {"fmu", "parameters", "start", "rate", "interface", "solver", "substeps", "tolerance", "fmi"}
_CONNECTION = {"from", "to", "through"}
_FIGURE = FIGURE_KEYS
_PANEL = PANEL_KEYS


def parse_scenario(text: str, source: str = "<string>", base_dir: Optional[Path] = None) -> System:
    """Build a :class:`System` from scenario TOML ``text`` (not yet validated against the FMUs)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"malformed TOML: {exc}", source) from None
    check_keys(data, _TOP, source, "")
    experiment = data.get("experiment", {})
    check_keys(experiment, _EXPERIMENT, source, "experiment")
    for key in ("stop", "step"):
        if key not in experiment:
            raise ScenarioError(f"missing {key} (s)", source, f"experiment.{key}")
    system = System(start=experiment.get("start", 0.0), stop=experiment["stop"], step=experiment["step"],
                    algorithm=experiment.get("algorithm", "gauss-seidel"),
                    loop_solver=experiment.get("loop_solver", "error"), source=source, base_dir=base_dir)
    system.backend = experiment.get("backend", system.backend)
    system.metrics_stop = experiment["stop"] if isinstance(experiment["stop"], (int, float)) else None
    system.loop_tolerance = experiment.get("loop_tolerance", system.loop_tolerance)
    system.loop_max_iterations = experiment.get("loop_max_iterations", system.loop_max_iterations)
    system.allow_nonfinite = bool(experiment.get("allow_nonfinite", False))
    strict = experiment.get("strict", False)
    if not isinstance(strict, bool):
        raise ScenarioError(f"strict = {strict!r} is not allowed: expected true or false", source, "experiment.strict")
    system.strict = strict

    output = data.get("output", {})
    check_keys(output, _OUTPUT, source, "output")
    if "folder" in output:
        system.output_folder = Path(output["folder"])
    if "record" in output:
        record = output["record"]
        if not isinstance(record, list) or not all(isinstance(s, str) for s in record):
            raise ScenarioError("record must be a list of 'component.variable' strings", source, "output.record")
        system.record = record
    system.decimation = output.get("decimation", 1)
    if "format" in output:
        system.result_formats = check_formats(output["format"], source, "output.format")
    figure_format = output.get("figure_format", ["png"])
    figure_dpi = output.get("figure_dpi")
    figure_colors = output.get("figure_colors")
    if figure_colors is not None and not isinstance(figure_colors, dict):
        raise ScenarioError("figure_colors must be a table { component = 'colour' }", source, "output.figure_colors")

    components = data.get("components", {})
    if not isinstance(components, dict) or not components:
        raise ScenarioError("a scenario needs at least one [components.NAME] table", source, "components")
    for name, table in components.items():
        entry = f"components.{name}"
        check_keys(table, _COMPONENT, source, entry)
        if "fmu" not in table:
            raise ScenarioError("missing fmu = 'name or path.fmu'", source, f"{entry}.fmu")
        for key in ("parameters", "start"):
            if not isinstance(table.get(key, {}), dict):
                raise ScenarioError(f"{key} must be a table of name = value", source, f"{entry}.{key}")
        system.add(name, table["fmu"], table.get("parameters"), table.get("start"), table.get("rate", 1), entry,
                   interface=table.get("interface"), solver=table.get("solver"), substeps=table.get("substeps"),
                   tolerance=table.get("tolerance"), fmi=table.get("fmi"))

    connections = data.get("connections", [])
    if not isinstance(connections, list):
        raise ScenarioError("connections must be an array of tables ([[connections]])", source, "connections")
    for index, table in enumerate(connections):
        entry = f"connections[{index}]"
        check_keys(table, _CONNECTION, source, entry)
        for key in ("from", "to"):
            if key not in table:
                raise ScenarioError(f"missing {key} = 'component.variable'", source, f"{entry}.{key}")
        system.connect(table["from"], table["to"], table.get("through"), entry)

    for index, table in enumerate(data.get("figures", [])):
        entry = f"figures[{index}]"
        check_keys(table, _FIGURE, source, entry)
        if "name" not in table:
            raise ScenarioError("missing name (the PNG file name)", source, f"{entry}.name")
        for panel_index, panel in enumerate(table.get("panels", [])):
            check_keys(panel, _PANEL, source, f"{entry}.panels[{panel_index}]")
        if table.get("colors") is not None and not isinstance(table["colors"], dict):
            raise ScenarioError("colors must be a table { component = 'colour' }", source, f"{entry}.colors")
        if not plain_file_name(table["name"]):
            raise ScenarioError(f"name = {table['name']!r} is not allowed: {FIGURE_NAME_RULE}", source, f"{entry}.name")
        system.figures.append(FigureSpec(table["name"], table.get("title", ""), list(table.get("panels", [])),
                                         table.get("fault_markers", True), table.get("format", figure_format),
                                         table.get("dpi", figure_dpi), table.get("size"),
                                         {**(figure_colors or {}), **(table.get("colors") or {})} or None))

    metrics = data.get("metrics", {})
    if not isinstance(metrics, dict):
        raise ScenarioError("metrics must be a table of name = { kind = ..., ... }", source, "metrics")
    system.metrics = metrics
    return system


def load_scenario(path: Path) -> System:
    """Read and parse a scenario file; FMU paths resolve against the file's folder."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file {path} does not exist")
    return parse_scenario(path.read_text(encoding="utf-8"), str(path), path.resolve().parent)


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
        ``output.format``); see :mod:`orchestrator.results.formats`.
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
        system.result_formats = check_formats(list(formats))
    if not write:
        return system.run(progress=progress, timeout=timeout)
    if not out and system.output_folder_error is not None:
        raise system.output_folder_error
    folder = Path(out) if out else (system.output_folder or Path("results") / Path(system.source).stem)
    return run_in_folder(system, folder, "--out" if out else "--out (or output.folder)", plots=plots, timeout=timeout,
                         progress=progress)
