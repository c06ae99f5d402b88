"""A co-simulation system: components (FMUs), connections, experiment, recording, outputs.

Build one in Python::

    from orchestrator import System
    system = System(stop=10.0, step=1e-3)
    system.add("plant", "mass_spring_damper", parameters={"k": 4.0})
    system.add("ctrl", "pid_controller", parameters={"kp": 20.0})
    system.add("ref", "signal_source", parameters={"shape": "step", "t_start": 1.0})
    system.connect("ref.y", "ctrl.r")
    system.connect("plant.x", "ctrl.y")
    system.connect("ctrl.u", "plant.f")
    result = system.run()

or from a TOML scenario file (:mod:`orchestrator.sim.scenario`). :meth:`System.validate` checks
everything before anything runs and raises :class:`ScenarioError` naming the file and entry.

Unconnected inputs. An input that no connection feeds runs at a fixed value for the whole run.
Giving that value in the system (``start={"r": 1.0}``, in a scenario ``start = { r = 1.0 }``)
says it is meant, like a binding of an unconnected input in Modelica. An unconnected input left
at its FMU's own start value is most often a forgotten connection: :meth:`System.run` reports
all of them in one :class:`UnconnectedInputWarning` before the run, and with ``strict = True``
(``strict = true`` in a scenario's ``[experiment]``) :meth:`System.validate` refuses them.
Either way ``result.info["unconnected_inputs"]`` (``summary.json``) lists every unconnected
input with its value and where the value came from.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

from ..errors import ScenarioError, did_you_mean
from ..figures.schema import FigureSpec
from ..fmu.description import FmuDescription
from ..fmu.model_exchange import check_solver_settings
from .run import run_in_folder, run_system

ALGORITHMS = ("gauss-seidel", "jacobi")
#: Backends of our own FMUs a system may run (see ``ftc-fmu build --backend``).
SYSTEM_BACKENDS = ("python", "native", "auto")
DEFAULT_BACKEND = "auto"
LOOP_SOLVERS = ("error", "fixed-point")
_THROUGH = re.compile(r"^([A-Za-z_][\w]*)(?:\[(\d+)\])?$")


class UnconnectedInputWarning(UserWarning):
    """Inputs that no connection feeds run at their FMU's start value (most often a forgotten connection).

    ``inputs`` holds their ``"component.input"`` names.
    """

    def __init__(self, message: str, inputs: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.inputs = list(inputs)


@dataclass
class ComponentSpec:
    """One component of a system: an FMU with parameter and input start values."""

    name: str
    fmu: str
    parameters: Dict[str, Any] = field(default_factory=dict)
    start: Dict[str, Any] = field(default_factory=dict)
    rate: int = 1
    entry: str = ""
    #: "co-simulation" or "model-exchange" (None: co-simulation if the FMU has it, else Model Exchange)
    interface: Optional[str] = None
    #: Model Exchange only: "rk4" or "cvode" (None: "cvode"), RK4 sub-steps per step, CVode's
    #: relative tolerance (see :mod:`orchestrator.fmu.model_exchange`)
    solver: Optional[str] = None
    substeps: Optional[int] = None
    tolerance: Optional[float] = None
    #: for our FMUs (named, not a path): build and run the FMI 2 (default) or FMI 3 FMU
    fmi: Optional[int] = None


@dataclass
class ConnectionSpec:
    """output -> input, as ``("comp", "var")`` pairs."""

    source: Tuple[str, str]
    target: Tuple[str, str]
    entry: str = ""


class System:
    """Components, connections and the experiment of one co-simulation.

    Parameters
    ----------
    start, stop, step : float
        Experiment start and stop time and base communication step (s).
    algorithm : str
        ``"gauss-seidel"`` (default) or ``"jacobi"``.
    loop_solver : str
        ``"error"`` (default: an algebraic loop is reported) or ``"fixed-point"`` (iterate the
        loop's set/get at each communication point until it converges).
    backend : str
        Which build of our own FMUs (components named by FMU name) to run: ``"auto"`` (default:
        the native FMU where the block has kernels, which every block we ship has, else the Python
        FMU), ``"native"`` or ``"python"``; FMU paths are run as they are.
    source : str
        Where the description came from, used in error messages (a file path or ``"<python>"``).
    base_dir : Path, optional
        Folder against which relative FMU paths are resolved (the scenario file's folder).
    strict : bool
        Refuse unconnected inputs that have no start value in the system (default: warn).
    """

    def __init__(self, start: float = 0.0, stop: float = 1.0, step: float = 1e-3,
                 algorithm: str = "gauss-seidel", loop_solver: str = "error", source: str = "<python>",
                 base_dir: Optional[Path] = None, backend: str = DEFAULT_BACKEND, strict: bool = False) -> None:
        self.start = start
        self.stop = stop
        self.step = step
        self.algorithm = algorithm
        self.loop_solver = loop_solver
        self.backend = backend
        self.loop_tolerance = 1e-10
        self.loop_max_iterations = 50
        self.source = source
        self.base_dir = Path(base_dir) if base_dir else Path.cwd()
        self.components: Dict[str, ComponentSpec] = {}
        self.connections: List[ConnectionSpec] = []
        self.record: Optional[List[str]] = None
        self.decimation = 1
        self.output_folder: Optional[Path] = None
        #: why ``output_folder`` may not be used (an imported SSP's folder outside the working
        #: directory): raised when a run would write there, i.e. no other folder is given
        self.output_folder_error: Optional[ScenarioError] = None
        self.figures: List[FigureSpec] = []
        self.metrics: Dict[str, Dict[str, Any]] = {}
        self.allow_nonfinite = False
        #: stop time (s) the metric windows are checked against: the scenario file's own stop time
        #: (a shorter run, e.g. ``--stop``, leaves a metric past it without a value, null with a
        #: reason); None: the system's stop time
        self.metrics_stop: Optional[float] = None
        self.strict = strict
        #: result files written besides results.csv: "parquet", "mat" (see orchestrator.results.formats)
        self.result_formats: List[str] = ["csv"]
        #: pass the FMUs' log messages to the ``orchestrator.fmu`` logger as they come (orchestrator.logs)
        self.fmu_logging = False
        self._descriptions: Dict[str, FmuDescription] = {}

    # ------------------------------------------------------------------ building
    def add(self, name: str, fmu: Union[str, Path], parameters: Optional[Dict[str, Any]] = None,
            start: Optional[Dict[str, Any]] = None, rate: int = 1, entry: str = "",
            interface: Optional[str] = None, solver: Optional[str] = None, substeps: Optional[int] = None,
            tolerance: Optional[float] = None, fmi: Optional[int] = None) -> ComponentSpec:
        """Add a component from an FMU path or the name of one of our FMUs (``ftc-fmu list``).

        FMI 2.0 and 3.0 FMUs, co-simulation or Model Exchange. ``interface``: which interface of an
        FMU that has both to run (default co-simulation); a Model Exchange component is integrated
        over each communication step by ``solver`` (``"rk4"`` with ``substeps``, default 10, or
        ``"cvode"`` with relative ``tolerance``, default 1e-6; default ``"cvode"``). ``fmi``: for one
        of our FMUs (by name), ``3`` runs its FMI 3.0 build (native; default ``2``).
        """
        entry = entry or f"components.{name}"
        if not isinstance(name, str) or not re.match(r"^[A-Za-z_][\w]*$", name):
            raise ScenarioError(f"component name {name!r} is not allowed: use letters, digits and _",
                                self.source, entry)
        if name in self.components:
            raise ScenarioError(f"component {name!r} is defined twice", self.source, entry)
        spec = ComponentSpec(name, str(fmu), dict(parameters or {}), dict(start or {}), rate, entry,
                             interface, solver, substeps, tolerance, fmi)
        self.components[name] = spec
        return spec

    def connect(self, source: str, target: str, through: Optional[str] = None, entry: str = "") -> None:
        """Connect output ``source`` ("comp.var") to input ``target``.

        ``through="fault"`` (or ``"fault[2]"``) places a fault component on the line:
        ``source -> fault.u_1`` and ``fault.y_1 -> target`` (channel 2: ``u_2``/``y_2``).
        """
        entry = entry or f"connections[{len(self.connections)}]"
        src = self._split(source, f"{entry}.from")
        dst = self._split(target, f"{entry}.to")
        if through is None:
            self.connections.append(ConnectionSpec(src, dst, entry))
            return
        match = _THROUGH.match(str(through))
        if not match:
            raise ScenarioError(f"through = {through!r} is not allowed: expected a component name, "
                                f"optionally with a channel, e.g. 'fault' or 'fault[2]'", self.source,
                                f"{entry}.through")
        fault, channel = match.group(1), int(match.group(2) or 1)
        self.connections.append(ConnectionSpec(src, (fault, f"u_{channel}"), f"{entry}.through"))
        self.connections.append(ConnectionSpec((fault, f"y_{channel}"), dst, f"{entry}.through"))

    def _split(self, signal: str, entry: str) -> Tuple[str, str]:
        if not isinstance(signal, str) or "." not in signal:
            raise ScenarioError(f"{signal!r} is not a signal: expected 'component.variable'", self.source, entry)
        component, variable = signal.split(".", 1)
        return component, variable

    # ------------------------------------------------------------------ validation
    def fmu_path(self, spec: ComponentSpec) -> Path:
        """The FMU file of a component: a path (relative to ``base_dir``) or one of our FMU names."""
        text = spec.fmu
        if text.endswith(".fmu") or "/" in text or "\\" in text:
            if spec.fmi is not None:
                raise ScenarioError(f"fmi = {spec.fmi!r} is only for our FMUs named by name (it chooses which "
                                    f"build to run); {text} is a file, run as it is: remove fmi", self.source,
                                    f"{spec.entry}.fmi")
            path = Path(text)
            return path if path.is_absolute() else (self.base_dir / path)
        if spec.fmi is not None and (isinstance(spec.fmi, bool) or spec.fmi not in (2, 3)):
            raise ScenarioError(f"fmi = {spec.fmi!r} is not allowed: expected 2 or 3 (the FMI version of our FMU "
                                f"to build and run)", self.source, f"{spec.entry}.fmi")
        from ftc_fmu.backends.build import ensure_built
        from ftc_fmu.fmu.registry import available_scripts

        names = available_scripts()
        if text not in names:
            raise ScenarioError(f"fmu = {text!r} is neither a path to an .fmu file nor one of our FMUs"
                                f"{did_you_mean(text, names)}; our FMUs: {', '.join(names)}", self.source,
                                f"{spec.entry}.fmu")
        if self.backend not in SYSTEM_BACKENDS:
            raise ScenarioError(f"backend = {self.backend!r} is not allowed: expected one of "
                                f"{', '.join(SYSTEM_BACKENDS)}", self.source, "experiment.backend")
        if spec.interface == "model-exchange":  # our plants' native Model Exchange FMUs
            from ftc_fmu.fmu.registry import is_plant

            if not is_plant(text):
                plants = [n for n in names if is_plant(n)]
                raise ScenarioError(f"interface = 'model-exchange': {text} has no Model Exchange FMU (only our plants, "
                                    f"whose blocks have continuous states, build as ME: {', '.join(plants)}); remove "
                                    f"interface", self.source, f"{spec.entry}.interface")
            if self.backend == "python":
                raise ScenarioError("interface = 'model-exchange' runs our native Model Exchange FMU, but "
                                    "experiment.backend = 'python': use backend 'native' or 'auto'", self.source,
                                    f"{spec.entry}.interface")
            return ensure_built([text], backend="native", fmi_version=spec.fmi or 2, interface="me")[0]
        if spec.fmi == 3:
            from ftc_fmu.fmu.registry import has_kernels

            if not has_kernels(text):
                raise ScenarioError(f"fmi = 3: {text} has no FMI 3.0 build (FMI 3.0 FMUs are native, built from a "
                                    f"block's kernels, which {text} has not): remove fmi", self.source,
                                    f"{spec.entry}.fmi")
            if self.backend == "python":
                raise ScenarioError("fmi = 3 runs our native FMI 3.0 FMU, but experiment.backend = 'python': use "
                                    "backend 'native' or 'auto', or remove fmi", self.source, f"{spec.entry}.fmi")
            return ensure_built([text], backend="native", fmi_version=3)[0]
        return ensure_built([text], backend=self.backend)[0]

    def description(self, name: str) -> FmuDescription:
        """The (cached) model description of component ``name``."""
        if name not in self._descriptions:
            spec = self.components[name]
            self._descriptions[name] = FmuDescription(self.fmu_path(spec), self.source, f"{spec.entry}.fmu",
                                                      interface=spec.interface)
        return self._descriptions[name]

    def validate(self) -> None:
        """Check the experiment, every component, value and connection; raise :class:`ScenarioError`."""
        src = self.source
        for key in ("start", "stop", "step"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ScenarioError(f"{key} = {value!r} is not allowed: expected a finite number (s)",
                                    src, f"experiment.{key}")
        if not self.stop > self.start:
            raise ScenarioError(f"stop = {self.stop} must be greater than start = {self.start}", src, "experiment.stop")
        if not self.step > 0:
            raise ScenarioError(f"step = {self.step} is not allowed: expected a positive number (s)", src,
                                "experiment.step")
        n_steps = round((self.stop - self.start) / self.step)
        if n_steps < 1 or abs(n_steps * self.step - (self.stop - self.start)) > 1e-9 * max(1.0, abs(self.stop)):
            raise ScenarioError(f"step = {self.step} s does not divide the horizon {self.stop - self.start} s "
                                f"into a whole number of steps", src, "experiment.step")
        if self.algorithm not in ALGORITHMS:
            raise ScenarioError(f"algorithm = {self.algorithm!r} is not allowed: expected one of "
                                f"{', '.join(ALGORITHMS)}", src, "experiment.algorithm")
        if self.loop_solver not in LOOP_SOLVERS:
            raise ScenarioError(f"loop_solver = {self.loop_solver!r} is not allowed: expected one of "
                                f"{', '.join(LOOP_SOLVERS)}", src, "experiment.loop_solver")
        if isinstance(self.decimation, bool) or not isinstance(self.decimation, int) or self.decimation < 1:
            raise ScenarioError(f"decimation = {self.decimation!r} is not allowed: expected an integer >= 1",
                                src, "output.decimation")
        if not self.components:
            raise ScenarioError("the system has no components", src, "components")
        for name, spec in self.components.items():
            if isinstance(spec.rate, bool) or not isinstance(spec.rate, int) or spec.rate < 1:
                raise ScenarioError(f"rate = {spec.rate!r} is not allowed: expected an integer >= 1 "
                                    f"(base steps per step of this component)", src, f"{spec.entry}.rate")
            if n_steps % spec.rate:
                raise ScenarioError(f"rate = {spec.rate} does not divide the {n_steps} base steps of the "
                                    f"horizon", src, f"{spec.entry}.rate")
            description = self.description(name)
            check_solver_settings(spec, description.interface, src)
            for key, value in spec.parameters.items():
                self.check_value(name, key, value, ("parameter",), f"{spec.entry}.parameters.{key}")
            for key, value in spec.start.items():
                self.check_value(name, key, value, ("input",), f"{spec.entry}.start.{key}")
        connected: Dict[Tuple[str, str], str] = {}
        for connection in self.connections:
            src_var = self.check_signal(connection.source, "output", connection.entry + ".from")
            dst_var = self.check_signal(connection.target, "input", connection.entry + ".to")
            if connection.target in connected:
                raise ScenarioError(f"input {'.'.join(connection.target)} is connected twice (also by "
                                    f"{connected[connection.target]}); an input takes one source", src,
                                    connection.entry)
            connected[connection.target] = connection.entry
            if _kind(src_var.type) != _kind(dst_var.type):
                raise ScenarioError(f"type mismatch: {'.'.join(connection.source)} is {src_var.type} but "
                                    f"{'.'.join(connection.target)} is {dst_var.type}", src, connection.entry)
            if src_var.type == "String":
                raise ScenarioError("String connections are not supported", src, connection.entry)
        for name, spec in self.components.items():
            for input_name in self.description(name).names("input"):
                variable = self.description(name).variables[input_name]
                if (name, input_name) not in connected and input_name not in spec.start and variable.start is None:
                    raise ScenarioError(f"input {name}.{input_name} is not connected and has no start value; "
                                        f"connect it or give start = {{ {input_name} = ... }}", src, spec.entry)
        if self.strict:
            implicit = self.implicit_unconnected_inputs()
            if implicit:
                raise ScenarioError(f"strict = true: {len(implicit)} input(s) are not connected and have no start "
                                    f"value in the scenario: {', '.join(implicit)}; connect each, or give it an "
                                    f"explicit value ({_startdid_you_mean(implicit)})", src, "experiment.strict")
        for signal in self.record or []:
            component, _, variable = signal.partition(".")
            self.check_signal((component, variable), None, "output.record")
        from ..results.metrics import check_definition, check_window
        from .output_folder import FIGURE_NAME_RULE, plain_file_name

        for name, definition in self.metrics.items():
            reads = check_definition(name, definition, src)
            check_window(name, definition, float(self.start),
                         float(self.stop if self.metrics_stop is None else self.metrics_stop), src)
            for entry, signal in reads:
                component, _, variable = signal.partition(".")
                self.check_signal((component, variable), "output", entry)
                if self.record is not None and signal not in self.record:
                    raise ScenarioError(f"the metric reads {signal}, which is not in output.record", src, entry)
        from ..figures.plotting import check_figure

        def check_plotted(signal: str, entry: str) -> None:
            component, _, variable = str(signal).partition(".")
            self.check_signal((component, variable), None, entry)
            if self.record is not None and signal not in self.record:
                raise ScenarioError(f"the figure draws {signal}, which is not in output.record", src, entry)

        names_seen: Dict[str, int] = {}
        for index, figure in enumerate(self.figures):
            if not plain_file_name(figure.name):
                raise ScenarioError(f"name = {figure.name!r} is not allowed: {FIGURE_NAME_RULE}", src,
                                    f"figures[{index}].name")
            if figure.name in names_seen:
                raise ScenarioError(f"figure name {figure.name!r} is used twice (also figures[{names_seen[figure.name]}]); "
                                    f"each writes {figure.name}.<format>", src, f"figures[{index}].name")
            names_seen[figure.name] = index
            check_figure(figure, check_plotted, src)

    def unconnected_inputs(self) -> Dict[str, Dict[str, Any]]:
        """Every input no connection feeds: ``{"comp.input": {"value": v, "from": "scenario" | "fmu"}}``.

        ``"scenario"``: the value was given in the system (``start``, ``--set``): intentional;
        ``"fmu"``: the FMU's own start value is used (see :class:`UnconnectedInputWarning`).
        """
        connected = {connection.target for connection in self.connections}
        found: Dict[str, Dict[str, Any]] = {}
        for name, spec in self.components.items():
            description = self.description(name)
            for input_name in description.names("input"):
                if (name, input_name) in connected:
                    continue
                if input_name in spec.start:
                    found[f"{name}.{input_name}"] = {"value": spec.start[input_name], "from": "scenario"}
                else:
                    variable = description.variables[input_name]
                    found[f"{name}.{input_name}"] = {"value": _typed_start(variable.type, variable.start),
                                                     "from": "fmu"}
        return found

    def implicit_unconnected_inputs(self) -> List[str]:
        """Unconnected inputs without a start value in the system (they run at the FMU's start value)."""
        return [name for name, entry in self.unconnected_inputs().items() if entry["from"] == "fmu"]

    def warn_unconnected_inputs(self, ignore: Sequence[str] = (), stacklevel: int = 2) -> List[str]:
        """Issue one :class:`UnconnectedInputWarning` listing the implicit unconnected inputs (not in
        ``ignore``); return their names."""
        implicit = [name for name in self.implicit_unconnected_inputs() if name not in ignore]
        if implicit:
            values = self.unconnected_inputs()
            listed = ", ".join(f"{name} = {values[name]['value']!r}" for name in implicit)
            warnings.warn(UnconnectedInputWarning(
                f"{self.source}: {len(implicit)} input(s) are not connected and run at their FMU start value: "
                f"{listed}; connect them, or give the value in the scenario ({_startdid_you_mean(implicit)}) if it is "
                f"meant (strict = true in [experiment] makes this an error)", implicit), stacklevel=stacklevel + 1)
        return implicit

    def check_signal(self, signal: Tuple[str, str], causality: Optional[str], entry: str):
        """The :class:`~orchestrator.fmu.description.Variable` of ``signal`` (``(component, variable)``),
        of ``causality`` if given; else a :class:`ScenarioError` naming ``entry`` and the candidates."""
        component, variable = signal
        if component not in self.components:
            raise ScenarioError(f"unknown component {component!r}{did_you_mean(component, self.components)}; "
                                f"components: {', '.join(self.components)}", self.source, entry)
        variables = self.description(component).variables
        unsupported = getattr(self.description(component), "unsupported", {})
        if variable not in variables and variable in unsupported:
            raise ScenarioError(f"{component}.{variable}: {unsupported[variable]}", self.source, entry)
        if variable not in variables:
            pool = [v for v, d in variables.items() if causality is None or d.causality == causality]
            raise ScenarioError(f"component {component!r} has no variable {variable!r}{did_you_mean(variable, pool)}; "
                                f"its {causality or 'variable'}s: {', '.join(pool)}", self.source, entry)
        found = variables[variable]
        if causality and found.causality != causality:
            raise ScenarioError(f"{component}.{variable} is an {found.causality}, not an {causality}: connections "
                                f"go from an output to an input", self.source, entry)
        return found

    def check_value(self, component: str, name: str, value: Any, causalities: Sequence[str], entry: str) -> None:
        """Check that ``component.name`` is a variable of one of ``causalities`` and ``value`` suits its
        type and range; else a :class:`ScenarioError` naming ``entry``."""
        variables = self.description(component).variables
        pool = [v for v, d in variables.items() if d.causality in causalities]
        unsupported = getattr(self.description(component), "unsupported", {})
        if name not in variables and name in unsupported:
            raise ScenarioError(f"{component}.{name}: {unsupported[name]}", self.source, entry)
        if name not in variables or variables[name].causality not in causalities:
            raise ScenarioError(f"component {component!r} has no {causalities[0]} {name!r}{did_you_mean(name, pool)}; "
                                f"its {causalities[0]}s: {', '.join(pool) or 'none'}", self.source, entry)
        variable = variables[name]
        kind = variable.type
        unit = f" {variable.unit}" if variable.unit else ""
        if kind == "Real":
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ScenarioError(f"{component}.{name} = {value!r} is not allowed: expected a finite number{unit}",
                                    self.source, entry)
        elif kind in ("Integer", "Enumeration"):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or float(value) != int(value):
                raise ScenarioError(f"{component}.{name} = {value!r} is not allowed: expected an integer",
                                    self.source, entry)
        elif kind == "Boolean":
            if not isinstance(value, bool):
                raise ScenarioError(f"{component}.{name} = {value!r} is not allowed: expected true or false",
                                    self.source, entry)
        elif not isinstance(value, str):
            raise ScenarioError(f"{component}.{name} = {value!r} is not allowed: expected a string",
                                self.source, entry)
        if kind in ("Real", "Integer"):
            low, high = variable.min, variable.max
            if (low is not None and value < low) or (high is not None and value > high):
                raise ScenarioError(f"{component}.{name} = {value!r}{unit} is out of range: allowed "
                                    f"[{'-inf' if low is None else f'{low:g}'}, {'inf' if high is None else f'{high:g}'}]"
                                    f"{unit}", self.source, entry)

    def recorded_signals(self) -> Tuple[List[str], int]:
        """The signals a run records (``output.record``, else every non-String output) and how
        many of them are Integer/Enumeration/Boolean."""
        if self.record is not None:
            signals = list(self.record)
        else:
            signals = [f"{name}.{v.name}" for name in self.components
                       for v in self.description(name).variables.values()
                       if v.causality == "output" and v.type != "String"]
        integers = 0
        for signal in signals:
            component, _, variable = signal.partition(".")
            integers += self.description(component).variables[variable].type != "Real"
        return signals, integers

    # ------------------------------------------------------------------ running
    def run(self, progress: Any = None, timeout: Optional[float] = None, stream_csv: Optional[Path] = None,
            on_start: Any = None, out: Optional[Path] = None, plots: bool = True):
        """Validate, instantiate, simulate and return a :class:`~orchestrator.results.result.Result`.

        The result is the same as :func:`orchestrator.run_scenario`'s: ``result.metrics`` holds
        the system's metrics (also on the partial result of a failed run; a metric without a value
        is None, with its reason in ``result.metric_reasons``), ``result.figures`` the system's
        figure definitions (draw them with ``result.plot_figures(folder)``).

        Parameters
        ----------
        progress : callable, optional
            ``progress(done_steps, total_steps)``, called during the run.
        timeout : float, optional
            Wall-clock limit (s).
        stream_csv : Path, optional
            CSV file the recorder streams every recorded row into during the run.
        on_start : callable, optional
            Called once the run is accepted (storage checked), just before the FMUs are initialized.
        out : Path, optional
            Write the outputs into this folder, as :func:`~orchestrator.run_scenario` does
            (``results.csv`` streamed, figures, ``summary.json``).
        plots : bool
            With ``out``: draw the figures.

        Raises
        ------
        ScenarioError
            Before anything runs, if the system is invalid or its results would not fit on the
            disk (or, without ``stream_csv``, in memory).
        SimulationError
            If an FMU fails or the run times out; ``error.result`` holds what was recorded.
        """
        if out is not None:
            return run_in_folder(self, Path(out), "--out", plots=plots, timeout=timeout, progress=progress)
        return run_system(self, progress=progress, timeout=timeout, stream_csv=stream_csv, on_start=on_start)


def _startdid_you_mean(names: Sequence[str]) -> str:
    """``[components.plant] start = { f = ... }`` for the first component of ``names``."""
    component = names[0].split(".", 1)[0]
    inputs = [n.split(".", 1)[1] for n in names if n.split(".", 1)[0] == component]
    return f"[components.{component}] start = {{ {', '.join(f'{i} = ...' for i in inputs)} }}"


def _typed_start(fmi_type: str, text: Any) -> Any:
    """An FMU start value (FMPy gives strings) as a number, bool or string."""
    if text is None or not isinstance(text, str):
        return text
    try:
        if fmi_type == "Real":
            return float(text)
        if fmi_type in ("Integer", "Enumeration"):
            return int(text)
        if fmi_type == "Boolean":
            return text.strip().lower() in ("true", "1")
    except ValueError:
        pass
    return text


def _kind(fmi_type: str) -> str:
    return {"Integer": "int", "Enumeration": "int", "Boolean": "int"}.get(fmi_type, fmi_type)
