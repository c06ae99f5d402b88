"""Campaign files: a base scenario, a design of runs, the metrics of each run.

```toml
base = "../scenarios/demo.toml"     # the base scenario, relative to this file
name = "demo_noise"                 # optional (default: the file's stem)

[experiment]                        # optional: overrides of the base scenario's experiment
stop = 2.0                          # s
step = 0.001                        # s
timeout = 60.0                      # s, optional wall-clock limit per run

[output]
folder = "results/campaigns/demo_noise"  # relative to the current directory; --out overrides
timeseries = ["plant.x"]            # optional: per-run time series (true: every output)
decimation = 10                     # optional: keep every n-th point of the time series

[design.fixed]                      # set in every run, on top of the base scenario
reference.shape = "noise"

[design.scenarios.healthy]          # named override sets (fault scenarios), one run set each
[design.scenarios.weak]
controller.u_max = 5.0

[design.grid]                       # full factorial grid
controller.kp = [10.0, 20.0, 30.0]

[design.lhs]                        # Latin hypercube samples of Real parameters
samples = 20
seed = 1
ranges = { "plant.c" = [0.2, 0.8] }

[design.seeds]                      # N seeds, applied to seed parameters
count = 50                          # seeds first .. first + count - 1 (or values = [...])
first = 0
parameters = ["reference.seed"]     # or { "reference.seed" = 0, "fault.seed" = 1000 }: seed + offset

[metrics]                           # optional, the scenario format (default: the base's [metrics])
rms_e = { kind = "rms", signal = "controller.e", after = 0.5 }
```

The runs are the product scenarios x grid points x LHS samples x seeds (a missing dimension
counts once), numbered ``run_id = 0, 1, ...`` in that order, seeds varying fastest. Run ids,
seeds and sampled values derive from the file only, never from scheduling. Parameter names are
``component.parameter`` (or ``component.input`` for an input's start value), written quoted
(``"plant.k" = ...``) or as TOML dotted keys (``plant.k = ...``). Precedence: base scenario <
``fixed`` < the run's scenario < grid / LHS / seeds; one parameter may be in only one of
scenarios, grid, LHS and seeds.

Every run sets each parameter that any run of the design changes, to its own value or the base
value, so a run never depends on what an instance did before (``fmi2Reset`` of some FMUs keeps
parameter values).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from ..errors import ScenarioError, check_keys, did_you_mean
from ..results.metrics import check_definition
from ..sim.run import apply_overrides
from ..sim.scenario import parse_scenario
from ..sim.system import System

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

_TOP = {"base", "name", "experiment", "output", "design", "metrics"}
_EXPERIMENT = {"start", "stop", "step", "algorithm", "loop_solver", "timeout"}
_OUTPUT = {"folder", "timeseries", "decimation"}
_DESIGN = {"fixed", "scenarios", "grid", "lhs", "seeds"}
_SEEDS = {"count", "first", "values", "parameters"}
_LHS = {"samples", "seed", "ranges"}
#: Columns of a ``violations`` metric ``NAME``: ``NAME.count``, ``NAME.first_time``, ``NAME.worst_excess``.
VIOLATION_FIELDS = ("count", "first_time", "worst_excess")
#: The scenario name of runs when the design has no ``[design.scenarios]``.
BASE_SCENARIO = "base"


def _is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def _is_int(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int)


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign.

    Attributes
    ----------
    run_id : int
        Position in the design (scenarios x grid x LHS x seeds, seeds fastest).
    scenario : str
        Name of the run's scenario (override set), ``"base"`` without ``[design.scenarios]``.
    seed : int or None
        The run's seed (None without ``[design.seeds]``).
    design : dict
        ``{"component.parameter": value}`` of the design's varied parameters (the table's design columns).
    overrides : dict
        Everything the run sets on top of the base scenario and ``fixed``.
    key : str
        Hash of everything that defines the run's result; a resumed campaign reuses a recorded
        run only if its key matches.
    """

    run_id: int
    scenario: str
    seed: Optional[int]
    design: Dict[str, Any]
    overrides: Dict[str, Any]
    key: str


@dataclass
class Campaign:
    """A parsed and validated campaign file (see the module docstring for the format)."""

    source: str
    name: str
    base_path: Path
    base_text: str
    system: System
    experiment: Dict[str, Any]
    timeout: Optional[float]
    fixed: Dict[str, Any]
    scenarios: Dict[str, Dict[str, Any]]
    grid: Dict[str, List[Any]]
    lhs_samples: int = 0
    lhs_seed: int = 0
    lhs_ranges: Dict[str, Tuple[float, float]] = field(default_factory=dict)
    seeds: List[int] = field(default_factory=list)
    seed_parameters: Dict[str, int] = field(default_factory=dict)
    metrics: Dict[str, Dict[str, Any]] = field(default_factory=dict)
    output_folder: Optional[Path] = None
    timeseries: Any = False  # False, True (every output) or a list of signals
    decimation: int = 1
    _runs: Optional[List[RunSpec]] = None

    # ------------------------------------------------------------------ columns
    @property
    def has_seeds(self) -> bool:
        return bool(self.seed_parameters)

    def design_columns(self) -> List[str]:
        """The table's design columns: parameters of scenarios, grid and LHS, in declaration order."""
        columns: List[str] = []
        for overrides in self.scenarios.values():
            columns += [n for n in overrides if n not in columns]
        columns += [n for n in self.grid if n not in columns]
        columns += [n for n in self.lhs_ranges if n not in columns]
        return columns

    def metric_columns(self) -> List[str]:
        """The table's metric columns (a ``violations`` metric gives three)."""
        columns: List[str] = []
        for name, definition in self.metrics.items():
            if definition["kind"] == "violations":
                columns += [f"{name}.{f}" for f in VIOLATION_FIELDS]
            else:
                columns.append(name)
        return columns

    def factor_columns(self) -> List[str]:
        """The design factors: the parameters of the grid and of the Latin hypercube, in order."""
        return list(self.grid) + [n for n in self.lhs_ranges if n not in self.grid]

    def units(self) -> Dict[str, str]:
        """Units of the design and metric columns (from the FMUs' modelDescription; ``""``: none)."""
        from ..results.metrics import metric_units

        def unit(name: str) -> str:
            component, variable = name.split(".", 1)
            try:
                return self.system.description(component).variables[variable].unit or ""
            except KeyError:
                return ""

        units = {name: unit(name) for name in self.design_columns()}
        for metric, definition in self.metrics.items():
            units.update(metric_units(metric, definition, unit))
        return units

    def columns(self) -> List[str]:
        """Every column of the result table, in order."""
        return (["run_id", "scenario"] + self.design_columns() + (["seed"] if self.has_seeds else [])
                + self.metric_columns() + ["status", "error", "wall_time"])

    # ------------------------------------------------------------------ runs
    def fingerprint(self) -> Dict[str, Any]:
        """What every run of this campaign shares (hashed into each run's key)."""
        return {"base": hashlib.sha256(self.base_text.encode()).hexdigest(), "experiment": self.experiment,
                "timeout": self.timeout, "fixed": self.fixed, "metrics": self.metrics,
                "timeseries": self.timeseries, "decimation": self.decimation}

    def lhs_points(self) -> List[Dict[str, float]]:
        """The LHS samples as ``{name: value}`` (empty list without ``[design.lhs]``)."""
        if not self.lhs_ranges:
            return []
        unit = latin_hypercube(self.lhs_samples, len(self.lhs_ranges), self.lhs_seed)
        points = []
        for row in unit:
            point = {}
            for (name, (low, high)), u in zip(self.lhs_ranges.items(), row):
                point[name] = min(high, max(low, float(low + u * (high - low))))
            points.append(point)
        return points

    def runs(self) -> List[RunSpec]:
        """Every run of the design, by run id."""
        if self._runs is not None:
            return self._runs
        varied = self.design_columns() + list(self.seed_parameters)
        base_values = {name: base_value(self.system, name) for name in varied}
        grid_points = [dict(zip(self.grid, values)) for values in itertools.product(*self.grid.values())] or [{}]
        lhs_points = self.lhs_points() or [{}]
        seeds: List[Optional[int]] = list(self.seeds) if self.seed_parameters else [None]
        shared = json.dumps(self.fingerprint(), sort_keys=True, default=str)
        runs = []
        for scenario, scenario_overrides in self.scenarios.items():
            for grid_point in grid_points:
                for lhs_point in lhs_points:
                    for seed in seeds:
                        overrides = {n: v for n, v in base_values.items() if v is not None}
                        overrides.update(scenario_overrides)
                        overrides.update(grid_point)
                        overrides.update(lhs_point)
                        if seed is not None:
                            overrides.update({n: seed + offset for n, offset in self.seed_parameters.items()})
                        design = {n: overrides.get(n) for n in self.design_columns()}
                        run_id = len(runs)
                        key = hashlib.sha256(json.dumps(
                            [shared, run_id, scenario, seed, sorted(overrides.items())], sort_keys=True,
                            default=str).encode()).hexdigest()[:16]
                        runs.append(RunSpec(run_id, scenario, seed, design, overrides, key))
        self._runs = runs
        return runs


def latin_hypercube(samples: int, dimensions: int, seed: int) -> np.ndarray:
    """A Latin hypercube sample in ``[0, 1)^dimensions`` (``samples`` rows).

    Dimension ``j`` (in order) draws ``rng.permutation(samples)`` (the stratum of each sample) then
    ``rng.random(samples)`` (the position inside it) from ``numpy.random.default_rng(seed)``, so
    each of the ``samples`` equal strata of every dimension holds exactly one sample.
    """
    rng = np.random.default_rng(seed)
    unit = np.empty((samples, dimensions))
    for j in range(dimensions):
        strata = rng.permutation(samples)
        unit[:, j] = (strata + rng.random(samples)) / samples
    return unit


def _typed(kind: str, text: Any) -> Any:
    if text is None:
        return None
    if kind == "Real":
        return float(text)
    if kind in ("Integer", "Enumeration"):
        return int(text)
    if kind == "Boolean":
        return text if isinstance(text, bool) else str(text).strip().lower() in ("true", "1")
    return str(text)


def base_value(system: System, name: str) -> Any:
    """The value ``component.variable`` has in ``system``: set there, else the FMU's start value."""
    component, variable = name.split(".", 1)
    spec = system.components[component]
    if variable in spec.parameters:
        return spec.parameters[variable]
    if variable in spec.start:
        return spec.start[variable]
    described = system.description(component).variables[variable]
    return _typed(described.type, described.start)


def _flatten(table: Any, source: str, entry: str) -> Dict[str, Any]:
    """``{"comp.param": v}`` from a table written with quoted or dotted keys."""
    if not isinstance(table, dict):
        raise ScenarioError(f"expected a table of component.parameter = value, found {type(table).__name__}",
                            source, entry)
    flat: Dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict):
            if "." in key:
                raise ScenarioError(f"{key!r} = {{...}} is not allowed: expected component.parameter = value",
                                    source, f"{entry}.{key}")
            for sub, inner in value.items():
                if isinstance(inner, dict):
                    raise ScenarioError(f"{key}.{sub} = {{...}} is not allowed: expected component.parameter = "
                                        f"value (one dot)", source, f"{entry}.{key}.{sub}")
                flat[f"{key}.{sub}"] = inner
        else:
            if "." not in key:
                raise ScenarioError(f"{key!r} is not a parameter name: expected 'component.parameter'", source,
                                    f"{entry}.{key}")
            flat[key] = value
    return flat


class _Checker:
    """Checks names and values against the base system, reporting the campaign file and entry."""

    def __init__(self, system: System, source: str) -> None:
        self.system = system
        self.source = source

    def variable(self, name: str, entry: str):
        component, _, variable = name.partition(".")
        components = self.system.components
        if component not in components:
            raise ScenarioError(f"{name!r}: the base scenario has no component {component!r}"
                                f"{did_you_mean(component, components)}; components: {', '.join(components)}",
                                self.source, entry)
        variables = self.system.description(component).variables
        settable = [v for v, d in variables.items() if d.causality in ("parameter", "input")]
        if variable not in settable:
            raise ScenarioError(f"component {component!r} has no parameter or input {variable!r}"
                                f"{did_you_mean(variable, settable)}; its parameters and inputs: {', '.join(settable)}",
                                self.source, entry)
        return variables[variable]

    def value(self, name: str, value: Any, entry: str) -> None:
        self.variable(name, entry)
        component, variable = name.split(".", 1)
        original = self.system.source
        self.system.source = self.source
        try:
            self.system.check_value(component, variable, value, ("parameter", "input"), entry)
        finally:
            self.system.source = original

    def output(self, signal: Any, entry: str) -> str:
        if not isinstance(signal, str) or "." not in signal:
            raise ScenarioError(f"{signal!r} is not a signal: expected 'component.output'", self.source, entry)
        component, variable = signal.split(".", 1)
        original = self.system.source
        self.system.source = self.source
        try:
            found = self.system.check_signal((component, variable), "output", entry)
        finally:
            self.system.source = original
        if found.type == "String":
            raise ScenarioError(f"{signal} is a String output; metrics and time series take numbers",
                                self.source, entry)
        return signal


def _check_metrics(metrics: Any, checker: _Checker, source: str) -> Tuple[Dict[str, Dict[str, Any]], List[str]]:
    """Validate ``[metrics]``; return the definitions and the signals they read."""
    if not isinstance(metrics, dict):
        raise ScenarioError("metrics must be a table of name = { kind = ..., ... }", source, "metrics")
    signals: List[str] = []
    for name, definition in metrics.items():
        for entry, signal in check_definition(name, definition, source):
            signals.append(checker.output(signal, entry))
    if not metrics:
        raise ScenarioError("a campaign needs metrics: give [metrics] in the campaign or the base scenario",
                            source, "metrics")
    return dict(metrics), signals


def parse_campaign(text: str, source: str = "<string>", base_dir: Optional[Path] = None) -> Campaign:
    """Parse and validate campaign TOML ``text``; the base scenario path resolves against ``base_dir``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"malformed TOML: {exc}", source) from None
    check_keys(data, _TOP, source, "")
    base_dir = Path(base_dir) if base_dir else Path.cwd()
    base_path = _base_path(data, source, base_dir)
    name = data.get("name", Path(source).stem if source != "<string>" else "campaign")
    if not isinstance(name, str) or not name or any(c in name for c in "/\\"):
        raise ScenarioError(f"name = {name!r} is not allowed: expected a non-empty name without slashes", source,
                            "name")

    base_text = base_path.read_text(encoding="utf-8")
    system = parse_scenario(base_text, str(base_path), base_path.parent)
    system.validate()  # the base scenario must be valid as it is; errors name the base file

    experiment = data.get("experiment", {})
    check_keys(experiment, _EXPERIMENT, source, "experiment")
    experiment = dict(experiment)
    timeout = experiment.pop("timeout", None)
    if timeout is not None and not (_is_number(timeout) and timeout > 0):
        raise ScenarioError(f"timeout = {timeout!r} is not allowed: expected a number of seconds > 0", source,
                            "experiment.timeout")
    for key, value in experiment.items():
        setattr(system, key, value)

    design = data.get("design", {})
    check_keys(design, _DESIGN, source, "design")
    checker = _Checker(system, source)
    fixed = _flatten(design.get("fixed", {}), source, "design.fixed")
    for key, value in fixed.items():
        checker.value(key, value, f"design.fixed.{key}")
    apply_overrides(system, fixed)
    original, base_metrics = system.source, system.metrics
    system.source = source  # what is wrong now comes from the campaign's experiment or fixed values
    if isinstance(data.get("metrics"), dict):
        system.metrics = {}  # the campaign's own metrics replace the base scenario's (checked below)
    try:
        system.validate()
    finally:
        system.source, system.metrics = original, base_metrics

    owner: Dict[str, str] = {}

    def claim(parameter: str, where: str, entry: str) -> None:
        if parameter in owner and owner[parameter] != where:
            raise ScenarioError(f"{parameter} is varied by both {owner[parameter]} and {where}; a parameter may be "
                                f"in only one of design.scenarios, design.grid, design.lhs and design.seeds",
                                source, entry)
        owner[parameter] = where

    scenarios = _scenarios(design, checker, claim, source)
    grid = _grid(design, checker, claim, source)
    campaign = Campaign(source=source, name=name, base_path=base_path, base_text=base_text, system=system,
                        experiment=experiment, timeout=timeout, fixed=fixed, scenarios=scenarios, grid=grid)

    if "lhs" in design:
        campaign.lhs_samples, campaign.lhs_seed, campaign.lhs_ranges = _lhs(design["lhs"], checker, claim, source)
    if "seeds" in design:
        campaign.seeds, campaign.seed_parameters = _seeds(design["seeds"], checker, claim, source)

    metrics_source = source if "metrics" in data else str(base_path)
    metrics, signals = _check_metrics(data.get("metrics", system.metrics), _Checker(system, metrics_source),
                                      metrics_source)
    for metric_name, definition in metrics.items():
        after = definition.get("after")
        if after is not None and not after < system.stop:
            raise ScenarioError(f"after = {after:g} s leaves no point to compute the metric on: the experiment stops "
                                f"at {system.stop:g} s", metrics_source, f"metrics.{metric_name}.after")
    campaign.metrics = metrics

    campaign.output_folder, campaign.timeseries, campaign.decimation = _output(data.get("output", {}), checker, source)
    timeseries = campaign.timeseries

    # One warning for inputs left at their FMU start value (the ones the design sets are not left).
    system.warn_unconnected_inputs(ignore=campaign.design_columns() + list(campaign.seed_parameters), stacklevel=2)

    # Record only what the metrics and time series read (every output for timeseries = true).
    if timeseries is True:
        system.record = None
    else:
        record: List[str] = []
        for signal in signals + list(timeseries or []):
            if signal not in record:
                record.append(signal)
        system.record = record
    system.figures = []  # a campaign draws no figures per run (they may read signals it does not record)
    return campaign


def _base_path(data: Dict[str, Any], source: str, base_dir: Path) -> Path:
    """The base scenario file named by ``base`` (relative to the campaign file's folder ``base_dir``)."""
    if "base" not in data:
        raise ScenarioError("missing base = 'path/to/scenario.toml' (relative to the campaign file)", source, "base")
    if not isinstance(data["base"], str):
        raise ScenarioError("base must be a string: the path of the base scenario", source, "base")
    base_path = Path(data["base"])
    base_path = (base_path if base_path.is_absolute() else base_dir / base_path).resolve()
    if not base_path.is_file():
        raise ScenarioError(f"base = {data['base']!r}: the scenario file {base_path} does not exist", source, "base")
    return base_path


def _scenarios(design: Dict[str, Any], checker: "_Checker", claim: Callable[[str, str, str], None],
               source: str) -> Dict[str, Dict[str, Any]]:
    """``[design.scenarios]``: the named override sets, flattened (one set ``"base"`` without any)."""
    scenarios: Dict[str, Dict[str, Any]] = {}
    if "scenarios" in design:
        table = design["scenarios"]
        if not isinstance(table, dict) or not table:
            raise ScenarioError("design.scenarios must hold at least one [design.scenarios.NAME] table", source,
                                "design.scenarios")
        for scenario_name, overrides in table.items():
            entry = f"design.scenarios.{scenario_name}"
            flat = _flatten(overrides, source, entry)
            for key, value in flat.items():
                checker.value(key, value, f"{entry}.{key}")
                claim(key, "design.scenarios", f"{entry}.{key}")
            scenarios[scenario_name] = flat
    else:
        scenarios[BASE_SCENARIO] = {}
    return scenarios


def _grid(design: Dict[str, Any], checker: "_Checker", claim: Callable[[str, str, str], None],
          source: str) -> Dict[str, List[Any]]:
    """``[design.grid]``: the values of each parameter of the full factorial grid."""
    grid: Dict[str, List[Any]] = {}
    for key, values in _flatten(design.get("grid", {}), source, "design.grid").items():
        entry = f"design.grid.{key}"
        checker.variable(key, entry)
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"expected a non-empty list of values, e.g. {key} = [1.0, 2.0]", source, entry)
        for index, value in enumerate(values):
            checker.value(key, value, f"{entry}[{index}]")
        claim(key, "design.grid", entry)
        grid[key] = list(values)
    return grid


def _lhs(lhs: Any, checker: "_Checker", claim: Callable[[str, str, str], None],
         source: str) -> Tuple[int, int, Dict[str, Tuple[float, float]]]:
    """``[design.lhs]``: ``(samples, seed, {parameter: (low, high)})`` of the Latin hypercube."""
    check_keys(lhs, _LHS, source, "design.lhs")
    samples = lhs.get("samples")
    if not (_is_int(samples) and samples >= 1):
        raise ScenarioError(f"samples = {samples!r} is not allowed: expected an integer >= 1", source,
                            "design.lhs.samples")
    seed = lhs.get("seed", 0)
    if not (_is_int(seed) and seed >= 0):
        raise ScenarioError(f"seed = {seed!r} is not allowed: expected an integer >= 0", source, "design.lhs.seed")
    ranges = _flatten(lhs.get("ranges", {}), source, "design.lhs.ranges")
    if not ranges:
        raise ScenarioError('design.lhs needs ranges = { "component.parameter" = [low, high], ... }', source,
                            "design.lhs.ranges")
    found: Dict[str, Tuple[float, float]] = {}
    for key, bounds in ranges.items():
        entry = f"design.lhs.ranges.{key}"
        variable = checker.variable(key, entry)
        if variable.type != "Real":
            raise ScenarioError(f"{key} is {variable.type}; Latin hypercube sampling takes Real parameters "
                                f"(use design.grid for the others)", source, entry)
        if not (isinstance(bounds, list) and len(bounds) == 2 and all(_is_number(b) for b in bounds)
                and bounds[0] < bounds[1]):
            raise ScenarioError(f"{key} = {bounds!r} is not allowed: expected [low, high] with low < high", source,
                                entry)
        checker.value(key, float(bounds[0]), entry)
        checker.value(key, float(bounds[1]), entry)
        claim(key, "design.lhs", entry)
        found[key] = (float(bounds[0]), float(bounds[1]))
    return samples, seed, found


def _seeds(seeds: Any, checker: "_Checker", claim: Callable[[str, str, str], None],
           source: str) -> Tuple[List[int], Dict[str, int]]:
    """``[design.seeds]``: ``(seeds, {seed parameter: offset})``."""
    check_keys(seeds, _SEEDS, source, "design.seeds")
    if "values" in seeds:
        if "count" in seeds or "first" in seeds:
            raise ScenarioError("give either values = [...] or count (and first), not both", source,
                                "design.seeds")
        values = seeds["values"]
        if not (isinstance(values, list) and values and all(_is_int(v) and v >= 0 for v in values)):
            raise ScenarioError(f"values = {values!r} is not allowed: expected a non-empty list of integers >= 0",
                                source, "design.seeds.values")
        if len(set(values)) != len(values):
            raise ScenarioError("values has repeated seeds; each seed must appear once", source,
                                "design.seeds.values")
    else:
        count, first = seeds.get("count"), seeds.get("first", 0)
        if not (_is_int(count) and count >= 1):
            raise ScenarioError(f"count = {count!r} is not allowed: expected an integer >= 1 (or give values)",
                                source, "design.seeds.count")
        if not (_is_int(first) and first >= 0):
            raise ScenarioError(f"first = {first!r} is not allowed: expected an integer >= 0", source,
                                "design.seeds.first")
        values = list(range(first, first + count))
    parameters = seeds.get("parameters")
    if isinstance(parameters, list):
        parameters = {p: 0 for p in parameters} if all(isinstance(p, str) for p in parameters) else None
    elif isinstance(parameters, dict):
        parameters = _flatten(parameters, source, "design.seeds.parameters")
    if not parameters:
        raise ScenarioError('design.seeds needs parameters = ["component.seed", ...] (or a table of '
                            'name = offset)', source, "design.seeds.parameters")
    for key, offset in parameters.items():
        entry = f"design.seeds.parameters.{key}"
        if not _is_int(offset):
            raise ScenarioError(f"offset {offset!r} is not allowed: expected an integer", source, entry)
        variable = checker.variable(key, entry)
        if variable.type not in ("Integer", "Enumeration"):
            raise ScenarioError(f"{key} is {variable.type}; a seed parameter must be an Integer", source, entry)
        for seed in (min(values), max(values)):
            checker.value(key, seed + offset, entry)
        claim(key, "design.seeds", entry)
    return values, dict(parameters)


def _output(output: Any, checker: "_Checker", source: str) -> Tuple[Optional[Path], Any, int]:
    """``[output]``: ``(folder, timeseries, decimation)``; timeseries is True, False or the list of
    checked ``component.output`` names kept per run."""
    check_keys(output, _OUTPUT, source, "output")
    folder = None
    if "folder" in output:
        if not isinstance(output["folder"], str):
            raise ScenarioError("folder must be a string (a path)", source, "output.folder")
        folder = Path(output["folder"])
    timeseries = output.get("timeseries", False)
    if isinstance(timeseries, list):
        timeseries = [checker.output(s, f"output.timeseries[{i}]") for i, s in enumerate(timeseries)]
    elif not isinstance(timeseries, bool):
        raise ScenarioError(f"timeseries = {timeseries!r} is not allowed: expected true, false or a list of "
                            f"'component.output'", source, "output.timeseries")
    decimation = output.get("decimation", 1)
    if not (_is_int(decimation) and decimation >= 1):
        raise ScenarioError(f"decimation = {decimation!r} is not allowed: expected an integer >= 1", source,
                            "output.decimation")
    return folder, timeseries, decimation


def load_campaign(path: Path) -> Campaign:
    """Read, parse and validate a campaign file."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"campaign file {path} does not exist")
    return parse_campaign(path.read_text(encoding="utf-8"), str(path), path.resolve().parent)
