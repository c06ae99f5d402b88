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

Components (:func:`orchestrator.fmu.interfaces.make_component`): FMI 2.0 and 3.0 co-simulation FMUs,
whose step is ``doStep``, and Model Exchange FMUs (FMI 2.0 and 3.0), whose step is the
orchestrator's integration of the FMU over ``[t, t + h]`` with the component's solver
(:mod:`orchestrator.fmu.model_exchange`); each component gives the master its own lines for its
set/get calls and its step (``adapt_access``, ``step_lines``).

The hot loop makes one batched ``fmi2SetReal``/``fmi2GetReal`` call per component and action,
with value references resolved once, into one preallocated buffer (outputs are written in place,
inputs passed from their slots or gathered first). The steps run in chunks (up to the next
64-step clock check, or the recorder's room): by the compiled loop of :mod:`orchestrator.sim.stepper`
(C, one ctypes call per chunk) where a C compiler is, else by a generated Python function making
the same calls (one ctypes call per FMI call); both record the same rows, byte for byte.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import time as _time
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from ftc_fmu.core.schedule import Action, AlgebraicLoopError, Ports, gauss_seidel_schedule

from ..errors import ScenarioError, SimulationError
from ..fmu.component import Component
from ..fmu.interfaces import make_component
from ..fmu.status import DISCARD, STATUS_NAMES, status_function
from . import stepper
from .recorder import Recorder, RecordingError, csv_size_estimate, human_bytes, memory_estimate


def _type_groups(variables, names: List[str]) -> List[List[str]]:
    """``names`` split into Real, Integer/Enumeration and Boolean groups (non-empty, in that order)."""
    groups = [[n for n in names if variables[n].type == "Real"],
              [n for n in names if variables[n].type in ("Integer", "Enumeration")],
              [n for n in names if variables[n].type == "Boolean"]]
    return [g for g in groups if g]


def _available_memory() -> Optional[int]:
    """Bytes of memory available to this process (Linux ``MemAvailable``), None if unknown."""
    try:
        with open("/proc/meminfo") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_storage(system, names: List[str], integer_columns: int, rows: int, stream_csv: Optional[Path]) -> None:
    """Refuse, before anything runs, a run whose CSV would not fit on its disk (or, without a CSV,
    whose rows would not fit in memory); the message gives the estimate.

    Raises
    ------
    ScenarioError
        Naming the file, the estimate (bytes, rows, columns) and what to change.
    """
    change = "shorten the run (--stop), raise the step or output.decimation, or record fewer signals (output.record)"
    if stream_csv is not None:
        estimate = csv_size_estimate(names, rows, integer_columns)
        folder = Path(stream_csv).parent
        while not folder.exists() and folder != folder.parent:
            folder = folder.parent
        free = shutil.disk_usage(folder).free
        if estimate > free:
            raise ScenarioError(f"the run would write about {human_bytes(estimate)} to {stream_csv} ({rows} rows "
                                f"of {len(names) + 1} values), more than the {human_bytes(free)} free on its disk: "
                                f"{change}", system.source, "output")
        return
    needed = memory_estimate(len(names), rows)
    available = _available_memory()
    if available is not None and needed > available:
        raise ScenarioError(f"the run would keep about {human_bytes(needed)} of results in memory ({rows} rows of "
                            f"{len(names) + 1} values), more than the {human_bytes(available)} available: stream it "
                            f"to a CSV (run_scenario, ftc-fmu run) or {change}", system.source, "output")


def _interface_text(component) -> str:
    """``"FMI 2.0 co-simulation"``, ``"FMI 3.0 model-exchange (rk4, 10 substeps)"``, ..."""
    description = component.description
    text = f"FMI {description.fmi_major}.0 {description.interface}"
    solver = getattr(component, "solver", None)
    if description.interface == "model-exchange" and solver is not None:
        text += (f" ({solver}, {component.substeps} substeps)" if solver == "rk4"
                 else f" ({solver}, tolerance {component.tolerance:g})")
    return text


class _StepFailure(Exception):
    def __init__(self, component: Component, what: str, status: int, index: int = -1) -> None:
        self.component = component
        self.what = what
        self.status = status
        #: the failing call's index in the master's call list (see ``Master._fail``)
        self.index = index


def _vr_array(vrs: List[int]):
    return (ctypes.c_uint * max(1, len(vrs)))(*vrs)


def _slots_view(buffer, c_type, first: int, count: int):
    """Slots ``first .. first + count - 1`` of ``buffer`` as a ctypes array sharing its memory
    (passed to a C function like a pointer, and cheaper to pass than a ctypes pointer)."""
    return (c_type * count).from_buffer(buffer, ctypes.sizeof(c_type) * first)


class Master:
    """Instantiates the components of a validated :class:`~orchestrator.sim.system.System` and runs it."""

    def __init__(self, system) -> None:
        self.system = system
        self.components: Dict[str, Component] = {}
        self.loop_iterations: List[int] = []
        self._runs = 0
        try:
            for name in system.components:
                self.components[name] = make_component(name, system.description(name), system.components[name])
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

    def _exchange_lines(self, rates: Dict[str, int], bindings: Dict[str, Any],
                        ops: Optional[List[Dict[str, Any]]] = None) -> List[str]:
        """The straight-line code of one exchange at step ``k`` (unindented lines; ``bindings``
        receives the objects it uses).

        Every FMI call's arguments (function pointer, instance, value-reference array, count,
        buffer) are bound once as ctypes objects, i.e. fast locals of the generated function,
        and the functions are called through a prototype without ``argtypes`` (argument
        conversion would cost as much as the call). A get writes into its slots of the master's
        buffer in place; a set whose sources are consecutive slots in the order of its inputs
        (every single-input set) passes those slots of the buffer as they are, other sets gather
        them with one ``ndarray.take`` first. Each call's status is tested. ``ops`` receives the
        same calls as data, for the compiled loop (:mod:`orchestrator.sim.stepper`).
        """
        lines: List[str] = []
        for action in self.actions:
            component = self.components[action.component]
            variables = component.variables
            rate = rates[action.component]
            for group in _type_groups(variables, action.variables):
                i = len(self._failures)
                kind = variables[group[0]].type
                is_real = kind == "Real"
                self._failures.append((component, f"{'reading' if action.kind == 'get' else 'setting'} "
                                                  f"{', '.join(group)}"))
                bindings[f"vr{i}"] = _vr_array([variables[n].value_reference for n in group])
                bindings[f"h{i}"] = ctypes.c_void_p(component.handle)
                bindings[f"n{i}"] = ctypes.c_size_t(len(group))
                slots = self.real_slots if is_real else self.int_slots
                buffer = self.real_buffer if is_real else self.int_buffer
                c_type = ctypes.c_double if is_real else ctypes.c_int
                if action.kind == "get":
                    first = slots[(action.component, group[0])]
                    bindings[f"p{i}"] = _slots_view(buffer, c_type, first, len(group))
                    if is_real:
                        bindings[f"f{i}"] = component.raw_get_real
                    else:
                        bindings[f"f{i}"] = (component.raw_get_boolean if kind == "Boolean"
                                             else component.raw_get_integer)
                    call = [f"s = f{i}(h{i}, vr{i}, n{i}, p{i})"]
                    gather = None
                else:
                    sources = [slots[self.links[(action.component, n)]] for n in group]
                    if sources == list(range(sources[0], sources[0] + len(sources))):
                        bindings[f"p{i}"] = _slots_view(buffer, c_type, sources[0], len(group))
                        call = []
                        gather = None
                    else:
                        values = self.real_values if is_real else self.int_values
                        gathered = (c_type * len(group))()
                        bindings[f"p{i}"] = gathered
                        bindings[f"take{i}"] = values.take  # the ndarray method, not numpy.take's wrapper
                        bindings[f"src{i}"] = np.array(sources, dtype=np.intp)
                        bindings[f"dst{i}"] = np.ctypeslib.as_array(gathered)
                        call = [f"take{i}(src{i}, out=dst{i})"]
                        gather = bindings[f"src{i}"]
                    if is_real:
                        bindings[f"f{i}"] = component.raw_set_real
                    else:
                        bindings[f"f{i}"] = (component.raw_set_boolean if kind == "Boolean"
                                             else component.raw_set_integer)
                    call.append(f"s = f{i}(h{i}, vr{i}, n{i}, p{i})")
                bindings[f"f{i}"] = status_function(bindings[f"f{i}"])
                call = component.adapt_access(i, action.kind, group, call, bindings)  # FMI 3.0: its calls
                if ops is not None:  # (used only when every component is an FMI 2.0 co-simulation FMU)
                    ops.append({"index": i, "function": bindings[f"f{i}"], "instance": component.handle,
                                "vr": bindings[f"vr{i}"], "count": len(group), "values": bindings[f"p{i}"],
                                "gather": gather, "source": buffer, "is_real": is_real, "rate": rate})
                call.append(f"if s > 1: _fail({i}, s)")
                if rate != 1:
                    lines.append(f"if k % {rate} == 0:")
                    lines.extend("    " + line for line in call)
                else:
                    lines.extend(call)
        return lines

    def _advance_lines(self, rates: Dict[str, int], h: float, bindings: Dict[str, Any],
                       ops: Optional[List[Dict[str, Any]]] = None, names: Optional[List[str]] = None) -> List[str]:
        """The code of ``doStep(t, rate h)`` of every component (or of ``names``) due at step ``k``
        (unindented; ``ops``: the same calls as data)."""
        lines: List[str] = ["ct.value = t"]
        bindings.update({"ct": ctypes.c_double(0.0), "true": ctypes.c_int(1)})
        for name, component in self.components.items():
            if names is not None and name not in names:
                continue
            i = len(self._failures)
            rate = rates[name]
            self._failures.append((component, "doStep"))
            # FMI 2.0/3.0 doStep, or a Model Exchange component's integration over the step
            call = component.step_lines(i, bindings, h * rate) + [f"if s > 1: _fail({i}, s, t, {h * rate!r})"]
            if ops is not None and component.raw_do_step is not None:
                ops.append({"index": i, "function": component.raw_do_step, "instance": component.handle,
                            "step": h * rate, "rate": rate, "do_step": True})
            if rate != 1:
                lines.append(f"if k % {rate} == 0:")
                lines.extend("    " + line for line in call)
            else:
                lines.extend(call)
        return lines

    def _finite_test(self, bindings: Dict[str, Any]) -> str:
        """An expression true when a Real read this step is not finite (or, for a short buffer,
        when their sum overflowed: then the exact test decides).

        The exact test is ``values . 0 != 0`` (``x * 0`` is 0 for finite ``x`` and NaN
        otherwise); for up to 8 values a sum of the buffer's elements read from Python is cheaper
        than the numpy call, and ``s - s`` is NaN exactly when the sum is not finite, which it is
        whenever a value is not.
        """
        count = len(self.real_slots)
        bindings["_dot"] = self.real_values.dot
        bindings["_zeros"] = np.zeros_like(self.real_values)
        if count == 0:
            return "False"
        exact = "_dot(_zeros) != 0.0"
        if count > 8:
            return exact
        bindings["_rb"] = self.real_buffer
        total = " + ".join(f"_rb[{i}]" for i in range(count))
        return f"(_s := {total}) - _s != 0.0 and {exact}"

    def _compile(self, rates: Dict[str, int], h: float, t0: float, recorder: Recorder,
                 decimation: int, check_finite: bool):
        """Generate the run's two functions from the actions.

        ``exchange(k)``: the exchange of step ``k`` (sets and gets of the components due).
        ``steps(k0, k1, n)``: steps ``k0 .. k1 - 1`` of the run, each one exchange, the finite
        test of the Reals read, the row of the recorder's pending block ``n`` (then ``n + 1``)
        when ``k`` is a multiple of ``decimation``, and the doSteps; it returns ``(n, -1)``, or
        ``(n, k)`` when the Reals read at step ``k`` are not finite (that row not recorded). On
        any exception ``self._state`` holds ``[n, k, t]`` of the step it came from. The caller
        keeps ``k1 - k0`` small enough for the pending block (:meth:`Recorder.room`).
        """
        self._failures: List[Tuple[Component, str]] = []
        bindings: Dict[str, Any] = {"_fail": self._fail}
        exchange_ops: List[Dict[str, Any]] = []
        advance_ops: List[Dict[str, Any]] = []
        exchange_lines = self._exchange_lines(rates, bindings, exchange_ops)
        advance_lines = self._advance_lines(rates, h, bindings, advance_ops)
        exchange = self._generate("exchange", ["k"], ["    " + line for line in exchange_lines], bindings)
        # what the rest of a step needs, should a doStep complete it and ask to end the run
        self._step_rest = (rates, h, t0, bindings)
        times, blocks = recorder.pending_arrays()
        # the compiled loop calls FMI 2.0 functions (their signatures): only for FMI 2.0 instances
        fmi2 = all(getattr(c.raw_do_step, "__name__", "") == "fmi2DoStep" and c.description.fmi_major == 2
                   and c.description.interface == "co-simulation" for c in self.components.values())
        compiled = None if self.loop_mode or not fmi2 else stepper.load()
        if (compiled is not None and len(blocks) == 2 and blocks[0][1] is self.real_values
                and blocks[1][1] is self.int_values):
            return exchange, self._compiled_steps(compiled, exchange_ops, advance_ops, h, t0, times, blocks,
                                                  decimation, check_finite)
        bindings.update({"_exchange": exchange, "_iterate": self._iterate_loop, "_state": self._state,
                         "_t0": t0, "_h": h, "_times": times})
        body: List[str] = ["t = _t0 + k * _h"]
        body += ["_iterate(_exchange, k)"] if self.loop_mode else exchange_lines
        if check_finite:
            body += [f"if {self._finite_test(bindings)}:", "    return n, k"]
        record = ["_times[n] = t"]
        for index, (block, source) in enumerate(blocks):
            if source.shape[0]:
                bindings[f"_block{index}"], bindings[f"_source{index}"] = block, source
                record.append(f"_block{index}[n] = _source{index}")
        record.append("n += 1")
        body += record if decimation == 1 else [f"if k % {decimation} == 0:"] + ["    " + r for r in record]
        body += advance_lines
        lines = ["    k = k0", "    t = _t0 + k * _h", "    try:", "        for k in range(k0, k1):"]
        lines += ["            " + line for line in body]
        lines += ["    except BaseException:", "        _state[:] = (n, k, t)", "        raise", "    return n, -1"]
        steps = self._generate("steps", ["k0", "k1", "n"], lines, bindings)
        return exchange, steps

    def _compiled_steps(self, function, exchange_ops, advance_ops, h: float, t0: float, times, blocks,
                        decimation: int, check_finite: bool):
        """``steps(k0, k1, n)`` of :meth:`_compile` running the compiled loop (stepper.c) on the
        same calls (``exchange_ops``, ``advance_ops`` from :meth:`_exchange_lines` and
        :meth:`_advance_lines`) and the same buffers and pending block."""
        def address(obj) -> Optional[int]:
            if obj is None:
                return None
            if isinstance(obj, np.ndarray):
                return obj.ctypes.data
            return ctypes.addressof(obj)

        def table(specs):
            array = (stepper.Op * max(1, len(specs)))()
            for op, spec in zip(array, specs):
                op.function = ctypes.cast(spec["function"], ctypes.c_void_p).value
                op.instance = spec["instance"]
                op.rate = spec["rate"]
                if spec.get("do_step"):
                    op.is_do_step, op.step = 1, spec["step"]
                else:
                    op.vr, op.count, op.values = address(spec["vr"]), spec["count"], address(spec["values"])
                    op.gather, op.source, op.is_real = address(spec["gather"]), address(spec["source"]), spec["is_real"]
            return array

        specs = exchange_ops + advance_ops
        exchange_table, advance_table = table(exchange_ops), table(advance_ops)
        result = stepper.StepResult()
        (real_rows, reals), (int_rows, ints) = blocks
        arguments = (exchange_table, len(exchange_ops), advance_table, len(advance_ops))
        tail = (t0, h, reals.ctypes.data, reals.shape[0], int(check_finite), decimation, times.ctypes.data,
                real_rows.ctypes.data, ints.ctypes.data, ints.shape[0], int_rows.ctypes.data)
        keep = (specs, exchange_table, advance_table, times, real_rows, int_rows, reals, ints)
        state, fail = self._state, self._fail
        reference = ctypes.byref(result)

        def steps(k0: int, k1: int, n: int, _keep=keep):
            function(*arguments, k0, k1, *tail, n, reference)
            what = result.what
            if what == 0:
                return result.n, -1
            k = result.k
            if what == 2:
                return result.n, k
            t = t0 + k * h
            state[:] = (result.n, k, t)
            spec = specs[result.op]
            fail(spec["index"], result.status, t, spec.get("step"))
        return steps

    @staticmethod
    def _generate(name: str, arguments: List[str], lines: List[str], bindings: Dict[str, Any]):
        defaults = ", ".join(f"{key}={key}" for key in bindings)
        source = f"def {name}({', '.join(arguments)}, {defaults}):\n" + ("\n".join(lines) or "    pass") + "\n"
        namespace: Dict[str, Any] = {}
        exec(compile(source, f"<orchestrator {name}>", "exec"), dict(bindings), namespace)
        return namespace[name]

    def _fail(self, index: int, status: int, t: Optional[float] = None, step: Optional[float] = None) -> None:
        component, what = self._failures[index]
        if what == "doStep":
            what = f"doStep({t:.9g}, {step:.9g})"
        raise _StepFailure(component, what, status, index)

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
            stream_csv: Optional[Path] = None, on_start: Optional[Callable[[], None]] = None):
        """Simulate the whole horizon; see the module docstring for the algorithms."""
        from ..results.result import Result

        system = self.system
        wall_start = _time.perf_counter()
        self.loop_iterations = []
        h = float(system.step)
        t0 = float(system.start)
        n_steps = int(round((system.stop - system.start) / h))
        rates = {name: spec.rate for name, spec in system.components.items()}
        columns = self._recorded_columns()
        n_real = len(self.real_names)
        names = self.real_names + self.int_names
        real_values, int_values = self.real_values, self.int_values
        rows = n_steps // system.decimation + 1
        recorded_names = [names[i] for i in columns]
        check_storage(system, recorded_names, sum(1 for i in columns if i >= n_real), rows, stream_csv)
        if on_start is not None:
            on_start()
        self.initialize()
        recorder = Recorder(recorded_names, (real_values, int_values), columns, stream_csv)
        check_finite = not system.allow_nonfinite
        decimation = system.decimation
        self._state = [0, 0, t0]
        exchange, steps = self._compile(rates, h, t0, recorder, decimation, check_finite)
        stop_reason, message, failed_component, t = "completed", "", None, t0
        last_successful: Optional[float] = None
        deadline = None if timeout is None else wall_start + timeout
        try:
            # Steps 0 .. n_steps - 1 in chunks ending after each step k that is a multiple of 64
            # (where the wall clock is looked at; progress at multiples of 256), and short enough
            # for the recorder's pending block; then the exchange of the last communication point.
            k = 0
            while k < n_steps:
                end = min(n_steps, -(-k // 64) * 64 + 1)
                room = recorder.room()
                if decimation == 1:
                    end = min(end, k + room)
                else:
                    end = min(end, -(-k // decimation) * decimation + (room - 1) * decimation + 1)
                try:
                    n, bad = steps(k, end, recorder.pending)
                except BaseException:
                    n, k, t = self._state
                    recorder.commit(n, check=False)  # the rows of this chunk before the failure
                    raise
                t = t0 + (end - 1) * h
                if bad >= 0:
                    recorder.commit(n, check=False)
                    t = t0 + bad * h
                    raise self._not_finite(t)
                recorder.commit(n)
                last, k = end - 1, end
                if last % 64 == 0:
                    if progress is not None and last % 256 == 0:
                        progress(last, n_steps)
                    if deadline is not None and _time.perf_counter() > deadline:
                        error = SimulationError(f"wall-clock timeout of {timeout:g} s reached at t = {t:.9g} s",
                                                None, t)
                        error.reason = "timeout"
                        raise error
            t = t0 + n_steps * h
            if self.loop_mode:
                self._iterate_loop(exchange, n_steps)
            else:
                exchange(n_steps)
            if check_finite and self.real_values.dot(np.zeros_like(self.real_values)) != 0.0:
                raise self._not_finite(t)
            if n_steps % decimation == 0:
                recorder.append(t)
        except _StepFailure as failure:
            stop_reason, message, failed_component, t, last_successful = self._step_failure(
                failure, k, t, n_steps, exchange, recorder, check_finite)
        except SimulationError as error:
            stop_reason = getattr(error, "reason", "error")
            failed_component = error.component
            message = str(error)
        except RecordingError as error:
            stop_reason = "failed"
            message = str(error)
        finally:
            try:
                recorder.close()
            except RecordingError as error:
                if stop_reason in ("completed", "terminated"):
                    stop_reason, failed_component, message = "failed", None, str(error)
        if progress is not None:
            progress(n_steps if stop_reason == "completed" else int(round((t - t0) / h)), n_steps)
        units, info = self._run_info(recorder, stop_reason, message, failed_component, t, n_steps, wall_start,
                                     last_successful)
        result = Result(recorder.time, recorder.columns(), units=units, info=info)
        if recorder.path is not None:
            result.csv_path = recorder.path
        if stop_reason not in ("completed", "terminated"):
            raise SimulationError(message, failed_component, t, result)
        return result

    def _recorded_columns(self) -> List[int]:
        """The buffer positions (Reals, then Integers/Booleans) of the recorded signals, in recording
        order: ``output.record``'s, else every output read, component by component in file order."""
        system = self.system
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
        return columns

    def _step_failure(self, failure: "_StepFailure", k: int, t: float, n_steps: int, exchange, recorder: Recorder,
                      check_finite: bool) -> Tuple[str, str, Optional[str], float, Optional[float]]:
        """How the run ends after ``failure`` at step ``k`` (communication point ``t``): ``(status,
        message, failed component, last communication point, last successful time)``; an FMU that
        asks to terminate ends it as ``"terminated"`` (after finishing the step it completed)."""
        system = self.system
        h, t0 = float(system.step), float(system.start)
        rates = {name: spec.rate for name, spec in system.components.items()}
        last_successful: Optional[float] = None
        component = failure.component
        component.fatal = failure.status >= 4
        failed_component = component.name
        if failure.status == DISCARD and failure.what.startswith("doStep") and component.asks_to_terminate():
            # fmi2Discard + fmi2Terminated: the FMU ends the simulation (FMI 2.0, 4.2.3); every
            # row up to t is valid, the outputs after the refused step are not - unless the
            # FMU completed its step (its last successful time is t + h): then the others
            # finish that step and its communication point is the run's last row
            stop_reason = "terminated"
            last_successful = component.last_successful_time()
            how = {2: "fmi2Discard with fmi2Terminated = true", 3: "fmi3Discard with terminateSimulation = true"}[
                component.description.fmi_major]
            if component.description.interface == "model-exchange":
                how = "terminateSimulation = true (Model Exchange)"
            step_start = t
            step_end = t0 + (k + 1) * h
            if (rates[component.name] == 1 and last_successful is not None and k < n_steps
                    and abs(last_successful - step_end) <= 1e-9 * max(1.0, abs(step_end))):
                t = self._finish_terminated_step(failure.index, k, t, step_end, exchange, recorder,
                                                 check_finite)
            completed = (f" after completing the step (last successful time {t:.9g} s, the run's last row)"
                         if t != step_start else "")
            message = (f"{component.name} ended the simulation at t = {t:.9g} s: {failure.what} returned "
                       f"{how}{completed}; FMU log: {component.last_messages() or '(empty)'}")
        else:
            stop_reason = "fmu_error"
            message = (f"{component.name} failed {failure.what} at t = {t:.9g} s with status "
                       f"{STATUS_NAMES[failure.status] if failure.status < len(STATUS_NAMES) else failure.status}"
                       f"; FMU log: {component.last_messages() or '(empty)'}")
        return stop_reason, message, failed_component, t, last_successful

    def _run_info(self, recorder: Recorder, stop_reason: str, message: str, failed_component: Optional[str],
                  t: float, n_steps: int, wall_start: float,
                  last_successful: Optional[float]) -> Tuple[Dict[str, str], Dict[str, Any]]:
        """The units of the recorded signals, and the result's ``info`` (``summary.json``): how the run
        went, how each component ran, what was recorded."""
        system = self.system
        h, t0 = float(system.step), float(system.start)
        units = {}
        for signal in recorder.names:
            component, variable = signal.split(".", 1)
            units[signal] = self.components[component].variables[variable].unit
        info = {
            "algorithm": system.algorithm, "step": h, "start": t0, "stop": float(system.stop),
            "steps": int(round((t - t0) / h)) if stop_reason != "completed" else n_steps,
            "status": stop_reason, "message": message, "failed_component": failed_component,
            "wall_time": _time.perf_counter() - wall_start,
            "algebraic_loop": ("solved by fixed-point iteration: " + self.loop_description) if self.loop_mode else "none",
            "loop_iterations_max": max(self.loop_iterations) if self.loop_iterations else 0,
            "source": system.source,
            "backend": system.backend,
            "fmu_code": {name: c.code for name, c in self.components.items() if c.code is not None},
            # how each component ran: FMI version, interface, and a Model Exchange component's solver
            "interfaces": {name: _interface_text(c) for name, c in self.components.items()},
            "recorded_points": recorder.total_rows if recorder.failure is None else recorder.rows_written,
            "in_memory_every": recorder.keep_every,
        }
        if stop_reason == "terminated":
            # rows are whole-system communication points: the last one is t; the FMU may have
            # computed further on its own (fmi2LastSuccessfulTime, FMPy records a row there)
            info["terminated_at"] = t
            info["last_successful_time"] = last_successful
        if recorder.failure is not None:
            info["reason"] = str(recorder.failure)
            info["csv_rows"] = recorder.rows_written
        return units, info

    def _finish_terminated_step(self, index: int, k: int, t: float, step_end: float, exchange, recorder,
                                check_finite: bool) -> float:
        """The rest of step ``k`` (from ``t`` to ``step_end``) after the doStep of call ``index``
        completed it and asked to end the run: the later components' doSteps, then the exchange
        of ``step_end`` and its row (if ``k + 1`` is a recorded step). Returns the run's last
        communication point: ``step_end``, or ``t`` if any of that fails (nothing more is
        recorded then)."""
        rates, h, t0, bindings = self._step_rest
        order = list(self.components)
        later = order[order.index(self._failures[index][0].name) + 1:]
        lines = ["    t = _t0 + k * _h"] + ["    " + line for line in self._advance_lines(rates, h, bindings, None, later)]
        steps_after = self._generate("steps_after", ["k"], lines, {**bindings, "_t0": t0, "_h": h})
        try:
            steps_after(k)
            if self.loop_mode:
                self._iterate_loop(exchange, k + 1)
            else:
                exchange(k + 1)
            if check_finite and self.real_values.dot(np.zeros_like(self.real_values)) != 0.0:
                return t
        except (_StepFailure, SimulationError):
            return t
        if (k + 1) % self.system.decimation == 0:
            recorder.append(step_end)
        return step_end

    def _not_finite(self, t: float) -> SimulationError:
        """The error of a Real read at ``t`` that is not finite (the first of them named)."""
        real_values = self.real_values
        bad = self.real_names[int(np.flatnonzero(~np.isfinite(real_values))[0])]
        component = self.components[bad.split(".", 1)[0]]
        error = SimulationError(f"{bad} is not finite ({real_values[self.real_names.index(bad)]}) at "
                                f"t = {t:.9g} s; FMU log: {component.last_messages() or '(empty)'}",
                                component.name, t)
        error.reason = "non_finite"
        return error

    def _iterate_loop(self, exchange, k: int) -> None:
        system = self.system
        previous = np.full_like(self.real_values, np.nan)
        for iteration in range(1, system.loop_max_iterations + 1):
            exchange(k)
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
