"""Fixed-step co-simulation masters: Gauss-Seidel and Jacobi, with multi-rate components.

At each communication point ``t_k = start + k h`` (``shared/specs/CONVENTIONS.md``):

* **Gauss-Seidel** (default): outputs are read in topological order of the direct-feedthrough
  graph, each component's inputs being set just before the outputs that depend on them are
  read (variable granularity, from the FMUs' ``ModelStructure``; an output without a
  ``dependencies`` attribute depends on every input). Then every component does
  ``doStep(t_k, h)``. The only delay in a plant-controller loop is the zero-order hold of the
  command over ``[t_k, t_k+1)``.
* **Jacobi**: every output is read, then every input set, then every component stepped. Each
  direct-feedthrough link adds one step of delay (a controller sees the plant output of ``t_k``,
  but the plant receives the command computed from the inputs of ``t_k-1``).
* **Multi-rate**: a component with ``rate = r`` communicates (inputs set, outputs read) and does
  ``doStep(t_k, r h)`` only when ``k`` is a multiple of ``r``; in between, its outputs are held.
* **Algebraic loops**: with ``loop_solver = "error"`` a cycle of direct-feedthrough dependencies
  is reported by name. With ``"fixed-point"``, at each communication point every component's inputs
  are set and outputs read repeatedly until no recorded Real changes by more than
  ``loop_tolerance`` (relative + absolute), at most ``loop_max_iterations`` sweeps. This uses only
  set/get at one communication point (legal in FMI 2.0 co-simulation), so it needs no state
  rollback; the result records the iterations used.

The hot loop makes one batched ``fmi2SetReal``/``fmi2GetReal`` call per component and action,
with value references resolved once, into one preallocated buffer (outputs are written in place,
inputs gathered with one ``numpy.take``).
"""

from __future__ import annotations

import ctypes
import time as _time
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from ftc_fmu.core.schedule import Action, AlgebraicLoopError, Ports, gauss_seidel_schedule

from .component import DISCARD, STATUS_NAMES, Component
from .errors import ScenarioError, SimulationError
from .recorder import Recorder

_fmi2True = 1


def _type_groups(variables, names: List[str]) -> List[List[str]]:
    """``names`` split into Real, Integer/Enumeration and Boolean groups (non-empty, in that order)."""
    groups = [[n for n in names if variables[n].type == "Real"],
              [n for n in names if variables[n].type in ("Integer", "Enumeration")],
              [n for n in names if variables[n].type == "Boolean"]]
    return [g for g in groups if g]


class _StepFailure(Exception):
    def __init__(self, component: Component, what: str, status: int) -> None:
        self.component = component
        self.what = what
        self.status = status


def _vr_array(vrs: List[int]):
    return (ctypes.c_uint * max(1, len(vrs)))(*vrs)


class Master:
    """Instantiates the components of a validated :class:`~orchestrator.system.System` and runs it."""

    def __init__(self, system) -> None:
        self.system = system
        self.components: Dict[str, Component] = {}
        self.loop_iterations: List[int] = []
        self._runs = 0
        try:
            for name in system.components:
                self.components[name] = Component(name, system.description(name))
        except Exception:
            self.close()
            raise
        self._build_buffers()

    # ------------------------------------------------------------------ setup
    def _build_buffers(self) -> None:
        system = self.system
        self.links: Dict[Tuple[str, str], Tuple[str, str]] = {c.target: c.source for c in system.connections}
        # Read only what is needed: outputs that feed an input, and the recorded ones.
        needed = set(self.links.values())
        if system.record is not None:
            needed.update(tuple(signal.split(".", 1)) for signal in system.record)
        ports = {}
        for name, component in self.components.items():
            variables = component.variables
            outputs = {v.name: tuple(v.dependencies or ()) for v in variables.values()
                       if v.causality == "output" and v.type != "String"
                       and (system.record is None or (name, v.name) in needed)}
            ports[name] = Ports(tuple(v.name for v in variables.values() if v.causality == "input"), outputs)
        self.ports = ports
        self.loop_mode = False
        if system.algorithm == "jacobi":
            actions = [Action("get", n, list(p.outputs)) for n, p in ports.items() if p.outputs]
            actions += [Action("set", n, [i for i in p.inputs if (n, i) in self.links]) for n, p in ports.items()]
            actions = [a for a in actions if a.variables]
        else:
            try:
                actions = gauss_seidel_schedule(ports, self.links)
            except AlgebraicLoopError as exc:
                if system.loop_solver != "fixed-point":
                    raise ScenarioError(f"{exc}; break it with a state output, use algorithm = 'jacobi', or "
                                        f"loop_solver = 'fixed-point'", system.source, "connections") from None
                self.loop_mode = True
                self.loop_description = str(exc)
                actions = [Action("get", n, list(p.outputs)) for n, p in ports.items() if p.outputs]
                actions += [Action("set", n, [i for i in p.inputs if (n, i) in self.links])
                            for n, p in ports.items()]
                actions = [a for a in actions if a.variables]
        self.actions = actions

        # Slots: every output read by a get action; Reals in one buffer, Integers/Booleans in another.
        # Within one action each type group gets contiguous slots, so one call writes them in place.
        real_slots: Dict[Tuple[str, str], int] = {}
        int_slots: Dict[Tuple[str, str], int] = {}
        for action in actions:
            if action.kind != "get":
                continue
            variables = self.components[action.component].variables
            for group in _type_groups(variables, action.variables):
                table = real_slots if variables[group[0]].type == "Real" else int_slots
                for output in group:
                    table[(action.component, output)] = len(table)
        self.real_slots, self.int_slots = real_slots, int_slots
        self.real_buffer = (ctypes.c_double * max(1, len(real_slots)))()
        self.int_buffer = (ctypes.c_int * max(1, len(int_slots)))()
        self.real_values = np.ctypeslib.as_array(self.real_buffer)[:len(real_slots)]
        self.int_values = np.ctypeslib.as_array(self.int_buffer)[:len(int_slots)]
        self.real_names = [f"{c}.{v}" for (c, v) in real_slots]
        self.int_names = [f"{c}.{v}" for (c, v) in int_slots]

    def _compile(self, rates: Dict[str, int]) -> List[Callable[[int], None]]:
        """Turn the actions into closures over preallocated arrays (the hot loop calls them)."""
        operations: List[Callable[[int], None]] = []
        for action in self.actions:
            component = self.components[action.component]
            variables = component.variables
            rate = rates[action.component]
            for group in _type_groups(variables, action.variables):
                kind = variables[group[0]].type
                is_real = kind == "Real"
                vrs = _vr_array([variables[n].value_reference for n in group])
                what = f"{'reading' if action.kind == 'get' else 'setting'} {', '.join(group)}"
                if action.kind == "get":
                    slots = self.real_slots if is_real else self.int_slots
                    first = slots[(action.component, group[0])]
                    if is_real:
                        target = ctypes.cast(ctypes.addressof(self.real_buffer) + 8 * first,
                                             ctypes.POINTER(ctypes.c_double))
                        function = component.raw_get_real
                    else:
                        target = ctypes.cast(ctypes.addressof(self.int_buffer) + 4 * first,
                                             ctypes.POINTER(ctypes.c_int))
                        function = component.raw_get_boolean if kind == "Boolean" else component.raw_get_integer
                    operations.append(self._getter(component, function, component.handle, vrs, len(group),
                                                   target, rate, what))
                else:
                    slots = self.real_slots if is_real else self.int_slots
                    values = self.real_values if is_real else self.int_values
                    sources = np.array([slots[self.links[(action.component, n)]] for n in group], dtype=np.intp)
                    buffer = ((ctypes.c_double if is_real else ctypes.c_int) * len(group))()
                    staged = np.ctypeslib.as_array(buffer)
                    if is_real:
                        function = component.raw_set_real
                    else:
                        function = component.raw_set_boolean if kind == "Boolean" else component.raw_set_integer
                    operations.append(self._setter(component, function, component.handle, vrs, len(group), buffer,
                                                   staged, values, sources, rate, what))
        return operations

    @staticmethod
    def _getter(component, function, handle, vrs, count, target, rate, what):
        if rate == 1:
            def get(k: int) -> None:
                status = function(handle, vrs, count, target)
                if status > 1:
                    raise _StepFailure(component, what, status)
        else:
            def get(k: int) -> None:
                if k % rate == 0:
                    status = function(handle, vrs, count, target)
                    if status > 1:
                        raise _StepFailure(component, what, status)
        return get

    @staticmethod
    def _setter(component, function, handle, vrs, count, buffer, staged, values, sources, rate, what):
        take = values.take  # the ndarray method: numpy.take adds a Python-level wrapper call

        def set_inputs(k: int) -> None:
            if rate != 1 and k % rate:
                return
            take(sources, out=staged)
            status = function(handle, vrs, count, buffer)
            if status > 1:
                raise _StepFailure(component, what, status)
        return set_inputs

    # ------------------------------------------------------------------ run
    def initialize(self) -> None:
        """Initialize every component with the system's current parameters and start values.

        On a second run of the same master the components are first reset (``fmi2Reset``), so
        one instance per FMU serves many runs (campaigns) without unzipping or instantiating again.
        """
        system = self.system
        if self._runs:
            for component in self.components.values():
                component.reset()
        self._runs += 1
        for name, component in self.components.items():
            spec = system.components[name]
            values = dict(spec.parameters)
            values.update(spec.start)
            component.initialize(system.start, system.stop, values, system.source)

    def run(self, progress: Any = None, timeout: Optional[float] = None,
            stream_csv: Optional[Path] = None):
        """Simulate the whole horizon; see the module docstring for the algorithms."""
        from .result import Result

        system = self.system
        wall_start = _time.perf_counter()
        self.loop_iterations = []
        self.initialize()
        h = float(system.step)
        t0 = float(system.start)
        n_steps = int(round((system.stop - system.start) / h))
        rates = {name: spec.rate for name, spec in system.components.items()}
        operations = self._compile(rates)
        steppers = [(c, c.raw_do_step, c.handle, h * rates[name], rates[name])
                    for name, c in self.components.items()]
        record = system.record
        names = self.real_names + self.int_names
        if record:
            missing = [s for s in record if s not in names]
            if missing:  # recorded but never read by the schedule (e.g. unconnected outputs)
                raise ScenarioError(f"cannot record {', '.join(missing)}", system.source, "output.record")
            columns = [names.index(s) for s in record]
        else:
            order = {f"{c}.{v}": (ci, vi) for ci, (c, comp) in enumerate(self.components.items())
                     for vi, v in enumerate(comp.variables)}
            columns = sorted(range(len(names)), key=lambda i: order[names[i]])
        n_real = len(self.real_names)
        columns = [i for i in columns if i < n_real] + [i for i in columns if i >= n_real]
        recorder = Recorder([names[i] for i in columns], n_steps // system.decimation + 1, stream_csv)
        real_values, int_values = self.real_values, self.int_values
        real_columns = np.array([i for i in columns if i < n_real], dtype=np.intp)
        int_columns = np.array([i - n_real for i in columns if i >= n_real], dtype=np.intp)
        check_finite = not system.allow_nonfinite
        decimation = system.decimation
        loop_mode = self.loop_mode
        stop_reason, message, failed_component, t = "completed", "", None, t0
        deadline = None if timeout is None else wall_start + timeout
        try:
            for k in range(n_steps + 1):
                t = t0 + k * h
                if loop_mode:
                    self._iterate_loop(operations, k)
                else:
                    for operation in operations:
                        operation(k)
                if check_finite and not np.isfinite(real_values).all():
                    bad = self.real_names[int(np.flatnonzero(~np.isfinite(real_values))[0])]
                    component = self.components[bad.split(".", 1)[0]]
                    error = SimulationError(f"{bad} is not finite ({real_values[self.real_names.index(bad)]}) at "
                                            f"t = {t:.9g} s; FMU log: {component.last_messages() or '(empty)'}",
                                            component.name, t)
                    error.reason = "non_finite"
                    raise error
                if k % decimation == 0:
                    recorder.append(t, real_values.take(real_columns), int_values.take(int_columns))
                if k == n_steps:
                    break
                for component, do_step, handle, step, rate in steppers:
                    if rate == 1 or k % rate == 0:
                        status = do_step(handle, t, step, _fmi2True)
                        if status > 1:
                            raise _StepFailure(component, f"doStep({t:.9g}, {step:.9g})", status)
                if progress is not None and k % 256 == 0:
                    progress(k, n_steps)
                if deadline is not None and k % 64 == 0 and _time.perf_counter() > deadline:
                    error = SimulationError(f"wall-clock timeout of {timeout:g} s reached at t = {t:.9g} s",
                                            None, t)
                    error.reason = "timeout"
                    raise error
        except _StepFailure as failure:
            component = failure.component
            component.fatal = failure.status >= 4
            stop_reason = "fmu_error"
            failed_component = component.name
            message = (f"{component.name} failed {failure.what} at t = {t:.9g} s with status "
                       f"{STATUS_NAMES[failure.status] if failure.status < len(STATUS_NAMES) else failure.status}"
                       f"; FMU log: {component.last_messages() or '(empty)'}")
        except SimulationError as error:
            stop_reason = getattr(error, "reason", "error")
            failed_component = error.component
            message = str(error)
        finally:
            recorder.close()
        if progress is not None:
            progress(n_steps if stop_reason == "completed" else int(round((t - t0) / h)), n_steps)
        units = {}
        for signal in recorder.names:
            component, variable = signal.split(".", 1)
            units[signal] = self.components[component].variables[variable].unit
        result = Result(recorder.time, recorder.columns(), units=units, info={
            "algorithm": system.algorithm, "step": h, "start": t0, "stop": float(system.stop),
            "steps": int(round((t - t0) / h)) if stop_reason != "completed" else n_steps,
            "status": stop_reason, "message": message, "failed_component": failed_component,
            "wall_time": _time.perf_counter() - wall_start,
            "algebraic_loop": ("solved by fixed-point iteration: " + self.loop_description) if loop_mode else "none",
            "loop_iterations_max": max(self.loop_iterations) if self.loop_iterations else 0,
            "source": system.source,
        })
        if stop_reason != "completed":
            raise SimulationError(message, failed_component, t, result)
        return result

    def _iterate_loop(self, operations, k: int) -> None:
        system = self.system
        previous = np.full_like(self.real_values, np.nan)
        for iteration in range(1, system.loop_max_iterations + 1):
            for operation in operations:
                operation(k)
            change = np.abs(self.real_values - previous)
            if np.all(change <= system.loop_tolerance * (1.0 + np.abs(self.real_values))):
                self.loop_iterations.append(iteration)
                return
            previous[:] = self.real_values
        error = SimulationError(f"the algebraic loop did not converge in {system.loop_max_iterations} "
                                f"iterations at t = {system.start + k * system.step:.9g} s ({self.loop_description})",
                                None, system.start + k * system.step)
        error.reason = "algebraic_loop"
        raise error

    def close(self) -> None:
        for component in self.components.values():
            component.close()
