"""FMI 3.0 co-simulation components: one FMU instance, loaded with FMPy, with batched typed access.

:class:`Fmi3Component` is the FMI 3.0 counterpart of :class:`~orchestrator.fmu.component.Component`
and behaves the same towards the master (``CONVENTIONS.md``: after ``doStep(t, h)`` every output
refers to ``t + h``): it is instantiated with ``fmi3InstantiateCoSimulation(eventModeUsed = false,
earlyReturnAllowed = false)``, so after ``fmi3ExitInitializationMode`` it is in Step Mode and is
only ever stepped, set and read. The lifecycle (initialization with the same error reporting: the
status name and the FMU's own log lines) is :class:`Component`'s.

Value types. The master exchanges Reals through a ``double`` buffer and Integers, Enumerations and
Booleans through an ``int`` (32-bit) buffer. FMI 3.0 types map onto them:

================================================  =====================  ==========================
FMI 3.0 type                                      orchestrator type      exchanged as
================================================  =====================  ==========================
Float64                                           Real                   directly (one call)
Float32                                           Real                   staged, widened to double
Int32                                             Integer                directly (one call)
Int8, UInt8, Int16, UInt16                        Integer                staged, widened
UInt32, Int64, UInt64                             Integer                staged; a value outside
                                                                         the 32-bit range stops the
                                                                         run naming the variable
Enumeration (Int64 access)                        Enumeration            staged, as Int64
Boolean (1 byte)                                  Boolean                staged
String                                            String                 parameters only
Binary, Clock, arrays (``<Dimension>``)           not supported          left out of ``variables``
================================================  =====================  ==========================

"Staged": the group is read into (or written from) a preallocated array of the FMU's own type and
copied into the master's buffer with ``ndarray.put``/``take`` (no allocation per step). Output
dependencies come from the FMI 3.0 ``ModelStructure`` (``<Output dependencies="...">`` value
references, resolved by FMPy); an output without ``dependencies`` depends on every input.

The master's generated ``exchange``/``advance`` functions call :meth:`Fmi3Component.adapt_access`
and :meth:`Fmi3Component.step_lines` to get this component's calls (see ``sim/master.py``). The
table of types (:data:`~orchestrator.fmu.description.FMI3_TYPES`) and the reading of the variables
(:func:`~orchestrator.fmu.description.fmi3_variables`) are in ``description.py``; the FMI 3.0 Model
Exchange component is in ``model_exchange.py``.
"""

from __future__ import annotations

import ctypes
import functools
import math
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ..errors import FmuLoadError
from .archives import extract_fmu
from .binary import check_binary
from .component import Component, code_copy
from .description import FMI3_TYPES, FmuDescription
from .status import ERROR, status_function

#: The FMI 3.0 type the master's buffer holds as it is, per orchestrator type (one call, no staging).
_DIRECT = {"Real": "Float64", "Integer": "Int32"}
#: Integer types whose values may not fit the master's 32-bit integer buffer (checked when read).
_WIDE = ("UInt32", "Int64", "UInt64", "Enumeration")
_INT32 = (-2**31, 2**31 - 1)


@functools.lru_cache(maxsize=None)
def with_fmi2_names(base):
    """FMPy's FMI 3.0 class ``base`` with the FMI 2.0 lifecycle names that :class:`Component` calls:
    ``setupExperiment`` keeps the start and stop time, ``enterInitializationMode()`` passes them on."""

    class Fmi3WithFmi2Names(base):
        _experiment: Tuple[float, Optional[float]] = (0.0, None)

        def setupExperiment(self, tolerance=None, startTime=0.0, stopTime=None):
            self._experiment = (startTime, stopTime)

        def enterInitializationMode(self, tolerance=None, startTime=None, stopTime=None):
            start, stop = self._experiment
            return super().enterInitializationMode(tolerance=tolerance, startTime=start, stopTime=stop)

    Fmi3WithFmi2Names.__name__ = base.__name__  # FMPy picks the fmi3* functions by the class name
    return Fmi3WithFmi2Names


class Fmi3Component(Component):
    """An instantiated FMI 3.0 co-simulation FMU: FMPy's ``FMU3Slave`` plus raw batched calls.

    Parameters
    ----------
    name : str
        The component's name in the system.
    description : FmuDescription
        The FMU's checked model description (FMI 3.0, co-simulation interface).
    """

    def __init__(self, name: str, description: FmuDescription) -> None:
        self.name = name
        self.description = description
        self.variables = description.variables
        self.log: List[Tuple[int, str]] = []
        self.code = code_copy(description.path)
        self.terminated = False
        self.initialized = False
        self.fatal = False
        self._log_callback = None
        self.fmu = self._instantiate()
        self.handle = self.fmu.component
        dll = self.fmu.dll
        self.raw_get_real = getattr(dll, "fmi3GetFloat64")
        self.raw_set_real = getattr(dll, "fmi3SetFloat64")
        self.raw_get_integer = getattr(dll, "fmi3GetInt32")
        self.raw_set_integer = getattr(dll, "fmi3SetInt32")
        self.raw_get_boolean = getattr(dll, "fmi3GetBoolean")
        self.raw_set_boolean = getattr(dll, "fmi3SetBoolean")
        self.raw_do_step = getattr(dll, "fmi3DoStep", None)  # absent from a Model Exchange-only FMU
        # doStep's output arguments, preallocated (read after a step by asks_to_terminate and
        # last_successful_time)
        self._event_needed = ctypes.c_bool(False)
        self._terminate = ctypes.c_bool(False)
        self._early_return = ctypes.c_bool(False)
        self._last_time = ctypes.c_double(math.nan)

    # ------------------------------------------------------------------ loading
    def _instantiate(self):
        from fmpy.fmi3 import FMU3Slave

        folder = extract_fmu(self.description.path)
        check_binary(self.description.path, folder, self.description.model_identifier, FMU3Slave, 3, "co-simulation")
        fmu = with_fmi2_names(FMU3Slave)(guid=self.description.model_description.guid, unzipDirectory=folder,
                                          modelIdentifier=self.description.model_identifier, instanceName=self.name)
        try:
            fmu.instantiate(loggingOn=True, eventModeUsed=False, earlyReturnAllowed=False, logMessage=self._on_log3)
        except Exception:
            fmu.freeLibrary()
            raise FmuLoadError(f"{self.description.path}: fmi3InstantiateCoSimulation failed for component "
                               f"{self.name}: {self.last_messages() or 'the FMU logged nothing'}") from None
        return fmu

    def _on_log3(self, environment, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        self.log.append((int(status), text))

    # ------------------------------------------------------------------ typed scalar access (setup only)
    def set_value(self, name: str, value: Any) -> None:
        """Set variable ``name`` (any supported FMI 3.0 type) through FMPy; used at setup only."""
        variable = self.variables[name]
        vr = [variable.value_reference]
        fmi_type = variable.fmi_type
        setter = getattr(self.fmu, f"set{FMI3_TYPES[fmi_type][2]}")
        if fmi_type in ("Float64", "Float32"):
            setter(vr, [float(value)])
        elif fmi_type == "Boolean":
            setter(vr, [bool(value)])
        elif fmi_type == "String":
            setter(vr, [str(value)])
        else:
            setter(vr, [int(value)])

    def get_value(self, name: str) -> Any:
        """Read variable ``name`` (any supported FMI 3.0 type) through FMPy."""
        variable = self.variables[name]
        value = getattr(self.fmu, f"get{FMI3_TYPES[variable.fmi_type][2]}")([variable.value_reference])[0]
        return bool(value) if variable.fmi_type == "Boolean" else value

    # ------------------------------------------------------------------ FMU state
    def save_state(self):
        """``fmi3GetFMUState``: an opaque copy of the instance's state (free it with :meth:`free_state`)."""
        return self.fmu.getFMUState()

    def restore_state(self, state) -> None:
        """``fmi3SetFMUState``: back to a state saved by :meth:`save_state`."""
        self.fmu.setFMUState(state)

    def free_state(self, state) -> None:
        """``fmi3FreeFMUState``."""
        self.fmu.freeFMUState(state)

    # ------------------------------------------------------------------ after a refused step
    def asks_to_terminate(self) -> bool:
        """True if the last ``fmi3DoStep`` returned ``terminateSimulation = true`` (the FMU asks the
        master to end the simulation; FMI 3.0 co-simulation)."""
        return bool(self._terminate.value)

    def last_successful_time(self) -> Optional[float]:
        """The ``lastSuccessfulTime`` (s) the last ``fmi3DoStep`` returned, or None."""
        value = self._last_time.value
        return float(value) if math.isfinite(value) else None

    def reset(self) -> None:
        """fmi3Reset: back to the instantiated state, ready for :meth:`initialize` again."""
        super().reset()
        self._terminate.value = False
        self._last_time.value = math.nan

    # ------------------------------------------------------------------ the master's generated code
    def adapt_access(self, index: int, kind: str, group: List[str], call: List[str],
                     bindings: Dict[str, Any]) -> List[str]:
        """The master's lines for reading (``kind = "get"``) or setting ``group`` as FMI 3.0 calls.

        ``call`` is what the master generated for an FMI 2.0 FMU: its last line is the FMI call
        ``s = f{i}(h{i}, vr{i}, n{i}, p{i})`` (any lines before it, e.g. gathering the values to set
        into ``p{i}``, are kept). ``p{i}`` is, for a get, the group's slots in the master's buffer,
        for a set the values to send (a ctypes array).
        A group of the type the master's buffer holds (Float64 or Int32) is one call with FMI 3.0's
        extra ``nValues`` argument; any other is one staged call per FMI 3.0 type in the group.
        Every line leaves the status in ``s``; the master checks the last one.
        """
        i = index
        by_type: Dict[str, List[int]] = {}
        for position, name in enumerate(group):
            by_type.setdefault(self.variables[name].fmi_type, []).append(position)
        orchestrator_type = self.variables[group[0]].type
        prefix = "get" if kind == "get" else "set"
        if list(by_type) == [_DIRECT.get(orchestrator_type)]:
            function = getattr(self.fmu.dll, f"fmi3{prefix.capitalize()}{_DIRECT[orchestrator_type]}")
            bindings[f"f{i}"] = status_function(function)
            return call[:-1] + [f"s = f{i}(h{i}, vr{i}, n{i}, p{i}, n{i})"]
        lines = list(call[:-1])
        buffer_type = ctypes.c_double if orchestrator_type == "Real" else ctypes.c_int
        # the values: for a get the group's slots in the master's buffer, for a set the values to
        # send (the master's gathered copy, or its slots), as a numpy view
        values = bindings[f"p{i}"]
        if isinstance(values, ctypes.Array):
            view = np.ctypeslib.as_array(values)
        else:
            view = np.ctypeslib.as_array(ctypes.cast(values, ctypes.POINTER(buffer_type)), shape=(len(group),))
        bindings[f"out{i}" if kind == "get" else f"in{i}"] = view
        for j, (fmi_type, positions) in enumerate(by_type.items()):
            _, value_type, suffix = FMI3_TYPES[fmi_type]
            key = f"{i}_{j}"
            stage = (value_type * len(positions))()
            bindings[f"f{key}"] = status_function(getattr(self.fmu.dll, f"fmi3{prefix.capitalize()}{suffix}"))
            bindings[f"vr{key}"] = (ctypes.c_uint * len(positions))(
                *[self.variables[group[p]].value_reference for p in positions])
            bindings[f"n{key}"] = ctypes.c_size_t(len(positions))
            bindings[f"b{key}"] = stage
            bindings[f"B{key}"] = np.ctypeslib.as_array(stage)
            bindings[f"P{key}"] = np.array(positions, dtype=np.intp)
            bindings[f"type{key}"] = fmi_type
            if kind == "get":
                lines.append(f"s = f{key}(h{i}, vr{key}, n{key}, b{key}, n{key})")
                lines.append(f"if s > 1: _fail({i}, s)")
                if fmi_type in _WIDE:
                    bindings[f"wide{key}"] = self._range_check([group[p] for p in positions], bindings[f"B{key}"])
                    lines.append(f"if wide{key}(): _fail({i}, {ERROR})")
                lines.append(f"out{i}.put(P{key}, B{key})")
            else:
                lines.append(f"in{i}.take(P{key}, out=B{key})")
                lines.append(f"s = f{key}(h{i}, vr{key}, n{key}, b{key}, n{key})")
                lines.append(f"if s > 1: _fail({i}, s)")
        return lines

    def c_access(self, index: int, kind: str, group: List[str], call: Dict[str, Any],
                 bindings: Dict[str, Any]) -> List[Dict[str, Any]]:
        """The calls of :meth:`adapt_access`'s lines as data for the compiled loop: one direct call
        (``call`` with FMI 3.0's function), or one staged call per FMI 3.0 type of the group (the
        first also gathers the values to set, as ``call`` would)."""
        i = index
        if f"f{i}_0" not in bindings:
            return [dict(call, kind="call3", function=bindings[f"f{i}"])]
        specs = []
        j = 0
        while f"f{i}_{j}" in bindings:
            key = f"{i}_{j}"
            first = call if j == 0 else dict(call, gather=None, n_gather=0)
            specs.append(dict(first, kind="call3", function=bindings[f"f{key}"], vr=bindings[f"vr{key}"],
                              count=len(bindings[f"P{key}"]), stage=bindings[f"b{key}"],
                              stage_type=bindings[f"type{key}"],
                              positions=bindings[f"P{key}"], is_get=kind == "get",
                              range_check=bindings.get(f"wide{key}")))
            j += 1
        return specs

    def c_step(self, index: int, bindings: Dict[str, Any], step: float) -> Optional[Dict[str, Any]]:
        """``fmi3DoStep`` as data for the compiled loop (its output arguments: this instance's)."""
        if self.raw_do_step is None:
            return None
        return {"kind": "do_step3", "function": self.raw_do_step, "instance": self.handle,
                "event_needed": self._event_needed, "terminate": self._terminate,
                "early_return": self._early_return, "last_time": self._last_time}

    def _range_check(self, names: List[str], values: np.ndarray):
        """A function returning True (after logging why) when a value of ``names`` does not fit the
        master's 32-bit integer buffer."""
        low, high = _INT32

        def out_of_range() -> bool:
            if values.min() >= low and values.max() <= high:
                return False
            bad = next(n for n, v in zip(names, values.tolist()) if not low <= v <= high)
            value = values[names.index(bad)]
            self.log.append((ERROR, f"{bad} = {int(value)} does not fit the orchestrator's 32-bit integer "
                                    f"connections ({self.variables[bad].fmi_type}; allowed [{low}, {high}])"))
            return True
        return out_of_range

    def step_lines(self, index: int, bindings: Dict[str, Any], step: float) -> List[str]:
        """The master's lines for ``fmi3DoStep(ct, step)`` (``ct``: the communication point, a
        ``c_double`` of the generated ``advance``), leaving the status in ``s``.

        ``noSetFMUStatePriorToCurrentPoint`` is true; with ``terminateSimulation = true`` the step
        counts as refused (status discard), so the master ends the run as ``"terminated"`` at the
        communication point before it, or at the step's end where ``lastSuccessfulTime`` is that
        end, as for an FMI 2.0 FMU (:meth:`asks_to_terminate`).
        """
        i = index
        bindings[f"f{i}"] = status_function(self.raw_do_step)
        bindings[f"h{i}"] = ctypes.c_void_p(self.handle)
        bindings[f"dt{i}"] = ctypes.c_double(step)
        bindings[f"nsp{i}"] = ctypes.c_bool(True)
        bindings[f"ev{i}"] = ctypes.pointer(self._event_needed)
        bindings[f"te{i}"] = ctypes.pointer(self._terminate)
        bindings[f"er{i}"] = ctypes.pointer(self._early_return)
        bindings[f"ls{i}"] = ctypes.pointer(self._last_time)
        bindings[f"tv{i}"] = self._terminate
        return [f"s = f{i}(h{i}, ct, dt{i}, nsp{i}, ev{i}, te{i}, er{i}, ls{i})",
                f"if tv{i}.value and s < 2: s = 2"]
