"""``BlockSlave``: the one slave class that turns any :class:`~ftc_fmu.core.Block` into an FMU.

An FMU slave script is a few lines::

    from ftc_fmu.fmi import slave_class
    from ftc_fmu.plants.mass_spring_damper import MassSpringDamper

    MassSpringDamperSlave = slave_class(MassSpringDamper, "mass_spring_damper")

The FMU's binary is our own FMI 2.0 wrapper (``ftc_fmu/backends/python/wrapper/fmi2_python.c``), which calls
the methods below; it never turns a Python exception into fmi2Fatal, so this class reports
failures through FMI statuses:

* parameters: causality ``parameter``, variability ``fixed`` or ``tunable``, range-checked at set
  time: an out-of-range value is refused (the old value stays) and ``fmi2Set*`` returns fmi2Error
  after logging a message naming the variable, the value and the allowed range; a refused
  relation between parameters (``Block.check_parameters``) makes ``fmi2ExitInitializationMode``
  return fmi2Error with the block's message;
* inputs: ``continuous`` Reals, ``discrete`` Integers/Booleans/Strings; a refused input value
  (NaN, out of range) is fmi2Error from the setter, the old value staying;
* outputs: ``initial="calculated"``, listed in ``InitialUnknowns``, with truthful
  ``ModelStructure/Outputs`` dependencies; a direct-feedthrough output is evaluated when read, from
  the inputs set last; a failing evaluation is fmi2Error from ``fmi2Get*`` (values read as NaN);
* a Python exception in ``doStep`` is fmi2Error with a message naming the block, the instance,
  the time and the cause; a step of ``h <= 0``, NaN or Inf, or from a point that is not the FMU's
  time, is fmi2Error too; after any fmi2Error the binary keeps the instance in FMI's error state
  (it refuses further steps until a state is restored or the instance reset);
* setting an output, an unknown value reference, or a ``fixed`` parameter after
  ``fmi2ExitInitializationMode`` is refused with a message naming the FMI function (the native
  runtime's words: ``ftc_fmu/backends/native/runtime/ftc_instance.c``);
* ``getFMUstate``/``setFMUstate`` (and serialization in a data-only format, see
  :mod:`ftc_fmu.backends.python.state_codec`) capture the whole block: integrator states, RNG state,
  filters, estimates, Markov modes.
"""

from __future__ import annotations

import math
import sys
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from ...core import Block
from ...fmu.declaration import TYPE_NAMES, FmuDeclaration, fmi_variables
from .state_codec import StateFormatError, decode_state, encode_state

#: FMI 2.0 status codes as the wrapper reads them.
OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
_CATEGORIES = {OK: "logAll", WARNING: "logStatusWarning", DISCARD: "logStatusDiscard", ERROR: "logStatusError"}
#: A communication point is the FMU's time if it differs by at most this times max(1 s, |time|)
#: (the native runtime's FTC_TIME_TOLERANCE: a master's t0 + k h against the FMU's sum of steps).
TIME_TOLERANCE = 1e-9
_INFINITY = math.inf


_SLAVE_CLASSES: Dict[tuple, type] = {}


def slave_class(block_class: type[Block], fmu_name: str) -> type["BlockSlave"]:
    """The slave class of FMU ``fmu_name`` wrapping ``block_class``, for a slave script::

        MassSpringDamperSlave = slave_class(MassSpringDamper, "mass_spring_damper")

    The class is named after the FMU (``mass_spring_damper`` -> ``MassSpringDamperSlave``) and
    belongs to the calling script's module; it is made once per (module, FMU, block).
    """
    if not (isinstance(block_class, type) and issubclass(block_class, Block)):
        raise TypeError(f"slave_class({block_class!r}, {fmu_name!r}): the first argument must be a Block subclass")
    if not fmu_name.isidentifier():
        raise ValueError(f"slave_class(..., {fmu_name!r}): the FMU name must be a valid identifier "
                         f"(letters, digits and underscores)")
    module = sys._getframe(1).f_globals.get("__name__", "__main__")
    key = (module, fmu_name, block_class)
    if key not in _SLAVE_CLASSES:
        name = "".join(part.capitalize() for part in fmu_name.split("_")) + "Slave"
        _SLAVE_CLASSES[key] = type(name, (BlockSlave,), {"block_class": block_class, "fmu_name": fmu_name,
                                                          "__module__": module, "__qualname__": name})
    return _SLAVE_CLASSES[key]


class BlockSlave(FmuDeclaration):
    """FMI 2.0 co-simulation slave wrapping one block instance (driven by ``fmi2_python.c``).

    Subclasses set :attr:`block_class` (the block) and :attr:`fmu_name` (the model identifier and
    FMU file name, unique among all FMUs): the :class:`~ftc_fmu.fmu.declaration.FmuDeclaration`.

    Parameters
    ----------
    instance_name : str
        The FMI instance name.
    resources : str
        The FMU's resources folder (a path).
    visible, logging_on : bool
        ``fmi2Instantiate``'s flags; with ``logging_on`` false only warnings and errors are logged.
    """

    def __init__(self, instance_name: str = "instance", resources: str = "", visible: bool = False,
                 logging_on: bool = False, **_: Any) -> None:
        self.instance_name = instance_name
        self.resources = resources
        self.visible = visible
        self.logging_on = logging_on
        #: (status, category, message) tuples the wrapper hands to the FMI logger after each call
        self._fmi_log: List[Tuple[int, str, str]] = []
        block_class = self.block_class
        self.block = block_class()
        self._start_time = block_class.default_experiment.start_time
        self._outputs_stale = True
        self._needs_reset = False
        self._initialized = False
        self.variables = fmi_variables(block_class)
        getters: Dict[str, Dict[int, Callable[[], Any]]] = {kind: {} for kind in TYPE_NAMES.values()}
        setters: Dict[str, Dict[int, Callable[[Any], bool]]] = {kind: {} for kind in TYPE_NAMES.values()}
        for variable in self.variables:
            if variable.causality == "parameter":
                getters[variable.type_name][variable.value_reference] = self._getter(variable.name)
                setters[variable.type_name][variable.value_reference] = self._parameter_setter(variable.name)
            elif variable.causality == "input":
                getters[variable.type_name][variable.value_reference] = self._getter(variable.name)
                setters[variable.type_name][variable.value_reference] = self._input_setter(variable.name)
            else:
                getters[variable.type_name][variable.value_reference] = self._output_getter(variable.name)
        # instance attributes: the wrapper looks these up once per instance
        self.get_real = self._typed_getter(getters["Real"], "Real", float("nan"), None)
        self.get_integer = self._typed_getter(getters["Integer"], "Integer", 0, int)
        self.get_boolean = self._typed_getter(getters["Boolean"], "Boolean", False, bool)
        self.get_string = self._typed_getter(getters["String"], "String", "", str)
        self.set_real = self._typed_setter(setters["Real"], "Real")
        self.set_integer = self._typed_setter(setters["Integer"], "Integer")
        self.set_boolean = self._typed_setter(setters["Boolean"], "Boolean")
        self.set_string = self._typed_setter(setters["String"], "String")

    # ------------------------------------------------------------------ log
    def log(self, message: str, status: int = ERROR, category: Optional[str] = None) -> None:
        """Queue ``message`` for the FMI logger (an OK-status message only with logging on)."""
        if status == OK and not self.logging_on:
            return
        self._fmi_log.append((int(status), category or _CATEGORIES.get(status, "logAll"), str(message)))

    def _where(self) -> str:
        return f"{self.block.name} (instance {self.instance_name!r})"

    def _report(self, action: str, exc: BaseException) -> str:
        message = (f"{self._where()} failed {action} at t = {self.block.time:.9g} s: "
                   f"{type(exc).__name__}: {exc}")
        self.log(message, ERROR)
        return message

    # ------------------------------------------------------------------ variable access
    def _getter(self, name: str) -> Callable[[], Any]:
        block = self.block
        return lambda: getattr(block, name)

    def _parameter_setter(self, name: str) -> Callable[[Any], bool]:
        action = f"setting parameter {name!r}"

        def set_parameter(value: Any) -> bool:
            try:
                self.block.set_parameter(name, value)
            except Exception as exc:
                self._report(action, exc)
                return False
            self._needs_reset = self._needs_reset or not self._initialized
            self._outputs_stale = True
            return True
        return set_parameter

    def _input_setter(self, name: str) -> Callable[[Any], bool]:
        block = self.block
        action = f"setting input {name!r}"
        check = block._input_by_name[name].check

        def set_input(value: Any) -> bool:
            try:  # the hot path
                setattr(block, name, check(value, block.name))
            except Exception as exc:
                self._report(action, exc)
                return False
            self._outputs_stale = True
            return True
        return set_input

    def _output_getter(self, name: str) -> Callable[[], Any]:
        block = self.block
        return lambda: getattr(block, name)

    def _evaluate_outputs(self) -> bool:
        """Evaluate the outputs if inputs, parameters or the state changed; False on failure."""
        try:
            if self._needs_reset:
                self.block.reset(self._start_time)
                self._needs_reset = False
            self.block.update_outputs()
        except Exception as exc:
            self._report("evaluating outputs", exc)
            return False
        self._outputs_stale = False
        return True

    def _typed_getter(self, getters: Dict[int, Callable[[], Any]], kind: str, missing: Any,
                      convert: Optional[type]) -> Callable[[Sequence[int]], Any]:
        """``get_<type>(vrs)``: a list of values, or ERROR after logging why."""
        outputs = {vr for vr, variable in enumerate(self.variables) if variable.causality == "output"}

        def get(vrs: Sequence[int]) -> Any:
            status = OK
            if self._outputs_stale and not outputs.isdisjoint(vrs) and not self._evaluate_outputs():
                status = ERROR
            try:
                values = [getters[vr]() for vr in vrs]
            except KeyError:
                bad = [vr for vr in vrs if vr not in getters]
                self.log(f"fmi2Get{kind}: no {kind} variable of this FMU has value reference{'s' if len(bad) > 1 else ''} "
                         f"{', '.join(map(str, bad))}", ERROR)
                return ERROR
            if status != OK:
                return ERROR
            return [convert(v) for v in values] if convert else values
        return get

    def _typed_setter(self, setters: Dict[int, Callable[[Any], bool]], kind: str) -> Callable[..., int]:
        """``set_<type>(vrs, values)``: OK, or ERROR if any value was refused (each is logged).

        Refused: a value reference no ``kind`` variable has, an output, a ``fixed`` parameter after
        initialization (a ``tunable`` one stays settable), a value the variable does not allow.
        """
        function = f"fmi2Set{kind}"
        of_kind = {v.value_reference: v for v in self.variables if v.type_name == kind}

        def set_values(vrs: Sequence[int], values: Sequence[Any]) -> int:
            status = OK
            for vr, value in zip(vrs, values):
                setter = setters.get(vr)
                if setter is None or (self._initialized and of_kind[vr].variability == "fixed"):
                    variable = of_kind.get(vr)
                    if variable is None:
                        why = f"no {kind} variable of this FMU has value reference {vr}"
                    elif variable.causality == "output":
                        why = f"value reference {vr} ({variable.name!r}) is an output: it cannot be set"
                    else:
                        why = (f"value reference {vr} ({variable.name!r}) is a fixed parameter: it cannot be set "
                               f"after fmi2ExitInitializationMode")
                    self.log(f"{function}: {why}", ERROR)
                    status = ERROR
                elif not setter(value):
                    status = ERROR
            return status
        return set_values

    # ------------------------------------------------------------------ FMI calls
    def setup_experiment(self, start_time: float, stop_time: Optional[float], tolerance: Optional[float]) -> int:
        self._start_time = float(start_time)
        return OK

    def enter_initialization_mode(self) -> int:
        self._initialized = False
        self._needs_reset = True
        return OK

    def exit_initialization_mode(self) -> int:
        self._needs_reset = False
        self._outputs_stale = True
        try:
            self.block.reset(self._start_time)
        except Exception as exc:
            self._report("initializing", exc)
            return ERROR
        self._initialized = True
        return OK

    def do_step(self, current_time: float, step_size: float) -> int:
        """One step from ``current_time`` (s, the FMU's time) of ``step_size`` (s, finite, > 0)."""
        block = self.block
        # 0 < step_size < inf (False for NaN) and |current_time - time| <= TIME_TOLERANCE: written
        # without calls, this runs every step (benchmarks/model_cost.py); the full rule
        # (TIME_TOLERANCE * max(1 s, |time|)) only where that fails
        if not (0.0 < step_size < _INFINITY and -TIME_TOLERANCE <= current_time - block.time <= TIME_TOLERANCE):
            time = block.time
            if not (0.0 < step_size < _INFINITY):
                self.log(f"fmi2DoStep: communicationStepSize = {step_size!r} s is not allowed: expected a finite "
                         f"step > 0 s", ERROR)
                return ERROR
            if not (abs(current_time - time) <= TIME_TOLERANCE * max(1.0, abs(time))):
                self.log(f"fmi2DoStep: currentCommunicationPoint = {current_time!r} s is not the FMU's time: "
                         f"expected {time!r} s", ERROR)
                return ERROR
        try:
            block.step(current_time, step_size)
        except Exception as exc:
            self.log(f"{self._where()} failed in doStep at t = {current_time:.9g} s with h = {step_size:.9g} s: "
                     f"{type(exc).__name__}: {exc}", ERROR)
            return ERROR
        self._outputs_stale = True
        return OK

    def terminate(self) -> int:
        return OK

    # ------------------------------------------------------------------ state save/restore
    def _get_fmu_state(self) -> Dict[str, Any]:
        return {"block": self.block.get_state(), "outputs_stale": self._outputs_stale,
                "needs_reset": self._needs_reset, "initialized": self._initialized, "start_time": self._start_time}

    def _set_fmu_state(self, state: Dict[str, Any]) -> int:
        try:
            block_state = state["block"]
            flags = (bool(state["outputs_stale"]), bool(state["needs_reset"]), bool(state["initialized"]),
                     float(state["start_time"]))
        except (TypeError, KeyError, ValueError) as exc:
            self.log(f"{self._where()} refused setFMUstate: not a state of this FMU ({type(exc).__name__}: {exc})",
                     ERROR)
            return ERROR
        self.block.set_state(block_state)
        self._outputs_stale, self._needs_reset, self._initialized, self._start_time = flags
        return OK

    def _fmu_state_to_bytes(self, state: Dict[str, Any]) -> bytes:
        return encode_state({"fmu": self.fmu_name, "state": state})

    def _fmu_state_from_bytes(self, data: bytes) -> Dict[str, Any]:
        try:
            document = decode_state(data)
        except StateFormatError as exc:
            raise StateFormatError(f"{self._where()}: {exc}") from None
        if not isinstance(document, dict) or document.get("fmu") != self.fmu_name:
            name = document.get("fmu") if isinstance(document, dict) else None
            raise StateFormatError(f"{self._where()}: refusing to restore a state of FMU {name!r}; "
                                   f"this is {self.fmu_name!r}")
        return document["state"]
