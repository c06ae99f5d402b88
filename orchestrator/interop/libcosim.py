"""Running a scenario under libcosim (the Open Simulation Platform's C++ master) via ``libcosimpy``.

libcosim is a second, independent co-simulation master. :func:`run_libcosim` runs one of our
systems under it and returns a :class:`~orchestrator.results.result.Result` on the same time grid as
ours, so the two can be compared signal by signal. Two ways in:

* ``via="ssp"`` (default): the system is exported with :func:`orchestrator.interop.ssp.export_ssp` and
  libcosim loads the ``.ssp`` itself (its own SSP parser, parameter bindings, the
  ``osp:FixedStepAlgorithm`` step and ``osp:StepSizeHint`` rates), so this is also a test of the
  SSP export against an importer we did not write.
* ``via="api"``: slaves, initial values and connections are added one by one through the C API
  (single rate only; libcosimc has no per-slave step there).

What libcosim does (libcosim ``fixed_step_algorithm``), and how it relates to our masters:

* Initialization: in initialization mode it sets the initial values, then propagates every
  connection ``N`` times (``N`` = number of slaves), so at ``t0`` every input already equals its
  source output (a consistent operating point). Our Jacobi master reads the ``t0`` outputs with
  the inputs' *start values*. The two agree from the first step on when the start values of
  the connected inputs are consistent; :func:`with_consistent_inputs` makes them so (it sets
  every connected input's start value to its source's ``t0`` value).
* Each step: every slave does ``doStep(t_k, h)`` (in parallel worker threads), then every
  connection copies the output at ``t_k+1`` to its input. So each input during
  ``[t_k, t_k+1)`` is the source output at ``t_k`` computed from the inputs of ``t_k-1``: the
  **Jacobi** scheme, as in our ``algorithm = "jacobi"``.
* Time is integer nanoseconds: the step must be a whole number of nanoseconds, ``t_k`` is the
  correctly rounded ``k h`` and the step passed to ``fmi2DoStep`` is ``t_k+1 - t_k`` in double
  precision, which differs from ``h`` by a rounding error of ``t`` (~1e-16 relative). This is
  the only numerical difference to our Jacobi master (see ``tests/test_interop_libcosim.py``).

pythonfmu FMUs run in this Python process under libcosim (libcosim is a C++ library loaded
in-process by ctypes, which releases the GIL while libcosim runs; pythonfmu takes it in each
FMU call). No ``LD_PRELOAD`` is needed: libpython is already loaded by this interpreter.
"""

from __future__ import annotations

import ctypes
import math
import tempfile
import time as _time
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from ..errors import ScenarioError, SimulationError
from ..results.result import Result
from ..sim.system import ConnectionSpec, System

_LOG_LEVEL_SET = False


def libcosim_missing() -> Optional[str]:
    """None if libcosimpy can be imported, else why not (for skips and error messages)."""
    try:
        import libcosimpy.CosimExecution  # noqa: F401
    except Exception as exc:  # ImportError, or OSError of the bundled libcosimc.so
        return f"libcosimpy is not usable here ({type(exc).__name__}: {exc}); install it with `pip install libcosimpy`"
    return None


def _quiet() -> None:
    global _LOG_LEVEL_SET
    if not _LOG_LEVEL_SET:
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

        log_output_level(CosimLogLevel.WARNING)
        _LOG_LEVEL_SET = True


def clone_system(system: System) -> System:
    """A copy of ``system`` whose components, values and connections can be changed freely."""
    copy = System(start=system.start, stop=system.stop, step=system.step, algorithm=system.algorithm,
                  loop_solver=system.loop_solver, source=system.source, base_dir=system.base_dir,
                  backend=system.backend)
    copy.loop_tolerance, copy.loop_max_iterations = system.loop_tolerance, system.loop_max_iterations
    copy.allow_nonfinite = system.allow_nonfinite
    copy.metrics_stop = system.metrics_stop
    for name, spec in system.components.items():
        copy.add(name, spec.fmu, dict(spec.parameters), dict(spec.start), spec.rate, spec.entry)
    copy.connections = [ConnectionSpec(c.source, c.target, c.entry) for c in system.connections]
    copy.record = list(system.record) if system.record else None
    copy.decimation = system.decimation
    copy.output_folder = system.output_folder
    copy.figures = list(system.figures)
    copy.metrics = dict(system.metrics)
    copy._descriptions = system._descriptions  # read-only, shared
    return copy


def with_consistent_inputs(system: System) -> System:
    """A copy of ``system`` in which every connected input starts at its source's ``t0`` value.

    The ``t0`` values are those of a Gauss-Seidel evaluation of the outputs at ``t0`` (a
    fixed-point iteration if the system has an algebraic loop), i.e. what libcosim's
    initialization computes. Running our Jacobi master on this copy removes the one-step
    start-up difference between our Jacobi master and libcosim's.
    """
    system.validate()
    probe = clone_system(system)
    probe.algorithm, probe.loop_solver = "gauss-seidel", "fixed-point"
    probe.stop = probe.start + probe.step
    for spec in probe.components.values():
        spec.rate = 1
    probe.record, probe.decimation = None, 1
    probe.metrics, probe.figures = {}, []  # one step: the metric windows do not apply
    first = probe.run()
    consistent = clone_system(system)
    for connection in system.connections:
        source = ".".join(connection.source)
        value = first[source][0]
        variable = system.description(connection.target[0]).variables[connection.target[1]]
        if variable.type in ("Integer", "Enumeration"):
            value = int(value)
        elif variable.type == "Boolean":
            value = bool(value)
        else:
            value = float(value)
        consistent.components[connection.target[0]].start[connection.target[1]] = value
    return consistent


def _step_ns(step: float, source: str) -> int:
    ns = int(round(step * 1e9))
    if ns < 1 or abs(ns * 1e-9 - step) > 1e-12 * step:
        raise ScenarioError(f"step = {step!r} s is not a whole number of nanoseconds, which libcosim needs",
                            source, "experiment.step")
    return ns


def _recorded(system: System) -> List[Tuple[str, str, str]]:
    """(component, variable, type) of the signals to record: the scenario's, else every output."""
    if system.record:
        pairs = [tuple(s.split(".", 1)) for s in system.record]
    else:
        pairs = [(n, v) for n in system.components for v in system.description(n).names("output")]
    result = []
    for component, variable in pairs:
        kind = system.description(component).variables[variable].type
        if kind == "String":
            continue
        if kind == "Boolean":  # libcosim's observer has no Boolean time series
            continue
        result.append((component, variable, "Integer" if kind == "Enumeration" else kind))
    return result


def _samples(observer, slave: int, reference: int, count: int, integer: bool):
    """Every sample of a time series: libcosimpy's wrapper drops samples numbered 0, so call C."""
    from libcosimpy._internal import libcosimc

    c_type = ctypes.c_int if integer else ctypes.c_double
    name = "cosim_observer_slave_get_integer_samples" if integer else "cosim_observer_slave_get_real_samples"
    function = libcosimc()[name]  # a fresh function object: libcosimpy's own keeps its argtypes
    function.restype = ctypes.c_int64
    function.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_size_t,
                         ctypes.POINTER(c_type), ctypes.POINTER(ctypes.c_int64), ctypes.POINTER(ctypes.c_int64)]
    values = (c_type * count)()
    steps = (ctypes.c_int64 * count)()
    times = (ctypes.c_int64 * count)()
    got = function(ctypes.cast(observer.ptr(), ctypes.c_void_p), slave, reference, 0, count, values, steps, times)
    if got < 0:
        from libcosimpy._internal import get_last_error_message

        raise SimulationError(f"libcosim returned no samples: {get_last_error_message()}", None, 0.0)
    return np.array(steps[:got], dtype=np.int64), np.array(values[:got], dtype=float)


def run_libcosim(scenario: Union[str, Path, System], via: str = "ssp") -> Result:
    """Run a scenario (TOML path or System) under libcosim; the result is on our time grid.

    Parameters
    ----------
    scenario
        The scenario; its step must be a whole number of nanoseconds.
    via : str
        ``"ssp"`` (export an SSP, libcosim loads it) or ``"api"`` (build the execution call by call).

    Returns
    -------
    Result
        ``result[signal]`` at ``start + k step`` for ``k = 0 .. n`` (every communication point,
        the ``decimation`` of the scenario is ignored), recorded signals as in the scenario
        (Real and Integer outputs; libcosim's observer has no Boolean time series).
    """
    missing = libcosim_missing()
    if missing:
        raise ScenarioError(missing)
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    from ..sim.scenario import load_scenario

    system = scenario if isinstance(scenario, System) else load_scenario(Path(scenario))
    system.validate()
    for name, spec in system.components.items():  # libcosim runs FMI 2.0 co-simulation FMUs
        description = system.description(name)
        if description.interface != "co-simulation" or description.fmi_major != 2:
            raise ScenarioError(f"{name} is an FMI {description.fmi_major}.0 {description.interface} component: "
                                f"libcosim runs FMI 2.0 co-simulation FMUs only (run it with ftc-fmu run, which "
                                f"runs FMI 3.0 and Model Exchange components)", system.source, f"{spec.entry}.fmu")
    _quiet()
    step_ns = _step_ns(system.step, system.source)
    n_steps = int(round((system.stop - system.start) / system.step))
    wall = _time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ftc_fmu_libcosim_") as folder:
        if via == "ssp":
            from .ssp import export_ssp

            ssp = export_ssp(system, Path(folder) / "system.ssp")
            try:
                execution = CosimExecution.from_ssp_file(str(ssp))
            except AssertionError:
                from libcosimpy._internal import get_last_error_message

                raise ScenarioError(f"libcosim could not load the exported SSP: {get_last_error_message()}",
                                    system.source) from None
            index = {name: execution.slave_index_from_instance_name(name) for name in system.components}
        elif via == "api":
            if system.start != 0.0:
                raise ScenarioError("via='api' starts at t = 0: use via='ssp' for another start time", system.source)
            if any(spec.rate != 1 for spec in system.components.values()):
                raise ScenarioError("via='api' runs every component at the base step: use via='ssp' for rates",
                                    system.source)
            execution = CosimExecution.from_step_size(step_ns)
            index, slaves = {}, []
            for name, spec in system.components.items():
                slave = CosimLocalSlave(fmu_path=str(system.fmu_path(spec)), instance_name=name)
                slaves.append(slave)  # keep alive until the execution is gone
                index[name] = execution.add_local_slave(slave)
            for name, spec in system.components.items():
                variables = system.description(name).variables
                for key, value in {**spec.parameters, **spec.start}.items():
                    variable = variables[key]
                    setter = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
                              "Enumeration": execution.integer_initial_value,
                              "Boolean": execution.boolean_initial_value}.get(variable.type,
                                                                              execution.string_initial_value)
                    value = float(value) if variable.type == "Real" else value
                    if not setter(index[name], variable.value_reference, value):
                        raise ScenarioError(f"libcosim refused {name}.{key} = {value!r}", system.source)
            for connection in system.connections:
                src = system.description(connection.source[0]).variables[connection.source[1]]
                dst = system.description(connection.target[0]).variables[connection.target[1]]
                connect = {"Real": execution.connect_real_variables, "Integer": execution.connect_integer_variables,
                           "Enumeration": execution.connect_integer_variables,
                           "Boolean": execution.connect_boolean_variables}[src.type]
                status = connect(index[connection.source[0]], src.value_reference, index[connection.target[0]],
                                 dst.value_reference)
                if status != 0:  # libcosimc status code: 0 success, -1 failure
                    raise ScenarioError(f"libcosim refused the connection {'.'.join(connection.source)} -> "
                                        f"{'.'.join(connection.target)}", system.source)
        else:
            raise ValueError(f"via = {via!r}: expected 'ssp' or 'api'")
        recorded = _recorded(system)
        observer = CosimObserver.create_time_series(buffer_size=n_steps + 2)
        execution.add_observer(observer)
        for component, variable, kind in recorded:
            reference = system.description(component).variables[variable].value_reference
            observer.start_time_series(index[component], reference,
                                       CosimVariableType.REAL if kind == "Real" else CosimVariableType.INTEGER)
        if not execution.step(n_steps):
            from libcosimpy._internal import get_last_error_message

            raise SimulationError(f"libcosim stopped: {get_last_error_message()}", None, system.start)
        signals: Dict[str, np.ndarray] = {}
        units: Dict[str, str] = {}
        for component, variable, kind in recorded:
            reference = system.description(component).variables[variable].value_reference
            steps, values = _samples(observer, index[component], reference, n_steps + 2, kind != "Real")
            grid = np.full(n_steps + 1, np.nan)
            grid[steps[steps <= n_steps]] = values[steps <= n_steps]
            for k in range(1, n_steps + 1):  # a slave with a rate is sampled at its own steps: hold
                if math.isnan(grid[k]) and not math.isnan(grid[k - 1]):
                    grid[k] = grid[k - 1]
            signals[f"{component}.{variable}"] = grid
            units[f"{component}.{variable}"] = system.description(component).variables[variable].unit
        del observer, execution
    time = system.start + np.arange(n_steps + 1) * system.step
    return Result(time, signals, units=units, info={
        "algorithm": "libcosim fixed-step (Jacobi)", "via": via, "step": system.step, "start": system.start,
        "stop": system.stop, "steps": n_steps, "status": "completed", "wall_time": _time.perf_counter() - wall,
        "source": system.source})


def main(argv: Optional[List[str]] = None) -> int:
    """``python -m orchestrator.libcosim SCENARIO.toml|FILE.ssp OUT.csv [--stop S] [--via ssp|api]
    [--consistent]``: run under libcosim and write the result as CSV.

    The process ends with ``os._exit`` right after the CSV is written: libcosim's teardown of
    Python FMUs at interpreter exit is skipped (one run in ~60 here ended with glibc's
    "corrupted double-linked list" at exit), so a caller that only needs the CSV is never
    exposed to it. ``os._exit`` skips the ``atexit`` handlers, so the FMUs and SSPs this
    process extracted are removed explicitly first (success or failure): no temporary folder
    outlives the command.
    """
    import argparse
    import os
    import sys

    parser = argparse.ArgumentParser(prog="python -m orchestrator.libcosim", description=main.__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--stop", type=float, default=None)
    parser.add_argument("--via", choices=("ssp", "api"), default="ssp")
    parser.add_argument("--consistent", action="store_true",
                        help="start connected inputs at their sources' t0 values (see with_consistent_inputs)")
    args = parser.parse_args(argv)
    try:
        if args.scenario.suffix.lower() == ".ssp":
            from .ssp import import_ssp

            system = import_ssp(args.scenario, stop=args.stop)
        else:
            from ..sim.scenario import load_scenario

            system = load_scenario(args.scenario)
            if args.stop is not None:
                system.stop = args.stop
        if args.consistent:
            system = with_consistent_inputs(system)
        result = run_libcosim(system, via=args.via)
        result.to_csv(args.out)
    except Exception as exc:  # report and exit non-zero, never a hang
        print(f"libcosim run failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        _exit(1)
    _exit(0)


def _exit(code: int) -> None:
    """Remove what this process extracted (atexit handlers do not run), flush, ``os._exit``."""
    import os
    import sys

    from ..fmu.archives import remove_extracted
    from .ssp import remove_extracted_ssps

    for cleanup in (remove_extracted, remove_extracted_ssps):
        try:
            cleanup()
        except Exception:  # pragma: no cover - best effort before a hard exit
            pass
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    main()
