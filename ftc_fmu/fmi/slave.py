"""``BlockSlave``: the one pythonfmu slave that turns any :class:`~ftc_fmu.core.Block` into an FMU.

An FMU slave script in ``fmus/`` is a few lines::

    from ftc_fmu.fmi import slave_class
    from ftc_fmu.plants.mass_spring_damper import MassSpringDamper

    MassSpringDamperSlave = slave_class(MassSpringDamper, "mass_spring_damper")

What this layer guarantees for every block:

* parameters: causality ``parameter``, variability ``fixed`` or ``tunable``, range-checked at set
  time: an out-of-range value is refused (the old value stays), an fmi2Error message naming the
  variable, the value and the allowed range is logged at once, and the next ``fmi2DoStep``
  returns fmi2Discard with the same message;
* inputs: ``continuous`` Reals, ``discrete`` Integers/Booleans/Strings;
* outputs: ``initial="calculated"``, listed in ``InitialUnknowns``, with truthful
  ``ModelStructure/Outputs`` dependencies; a direct-feedthrough output is evaluated when read, from
  the inputs set last;
* ``getFMUstate``/``setFMUstate`` (and serialization) capture the whole block: integrator states,
  RNG state, filters, estimates, Markov modes;
* a Python exception in the block is logged as an fmi2Error message that names the block, the
  instance, the time and the cause; ``fmi2DoStep`` then returns fmi2Discard, and a Real output
  whose evaluation failed reads as NaN.

Why errors are not raised into pythonfmu: its native layer turns any Python exception into
fmi2Fatal and then releases the slave's references twice (once on the error, once in
fmi2FreeInstance), which corrupts the importing Python process. So no exception leaves this
class; errors are logged and reported through the status of the next ``fmi2DoStep``.
"""

from __future__ import annotations

import pickle
import sys
from typing import Any, ClassVar, Dict, List, Optional

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from ..core import Block
from .model_description import complete_model_description

_VARIABLE_CLASS = {float: Real, int: Integer, bool: Boolean, str: String}

#: Extra references to the globals of every slave script module. pythonfmu 0.7's native loader
#: re-executes the slave script on each fmi2Instantiate and then releases one reference to the
#: module's ``__dict__`` that it never owned; without these pins a second instance of the same FMU
#: in one process frees the module's globals and crashes. Each class creation (which the loader's
#: re-execution repeats) and each instantiation adds one pin, so the count never falls.
_MODULE_GLOBALS_PINS: list = []


def _pin_module_globals(module_name: str) -> None:
    module = sys.modules.get(module_name)
    if module is not None:
        _MODULE_GLOBALS_PINS.append(module.__dict__)


_SLAVE_CLASSES: Dict[tuple, type] = {}


def slave_class(block_class: type, fmu_name: str) -> type:
    """The slave class of FMU ``fmu_name`` wrapping ``block_class``, for a script in ``fmus/``::

        MassSpringDamperSlave = slave_class(MassSpringDamper, "mass_spring_damper")

    The class is named after the FMU (``mass_spring_damper`` -> ``MassSpringDamperSlave``), so
    class names are unique across FMUs, and belongs to the calling script's module. It is made
    once per process: pythonfmu's loader re-executes the script on every fmi2Instantiate and
    leaks a reference to each class it finds there, so a class statement in the script would
    leave one class object behind per instance.
    """
    script_globals = sys._getframe(1).f_globals
    # Every execution of the script (its import, and each re-execution by pythonfmu's loader just
    # before it releases one reference to these globals) adds one pin: the count never falls.
    _MODULE_GLOBALS_PINS.append(script_globals)
    module = script_globals.get("__name__", "__main__")
    key = (module, fmu_name, block_class)
    if key not in _SLAVE_CLASSES:
        name = "".join(part.capitalize() for part in fmu_name.split("_")) + "Slave"
        _SLAVE_CLASSES[key] = type(name, (BlockSlave,), {"block_class": block_class, "fmu_name": fmu_name,
                                                          "__module__": module, "__qualname__": name})
    return _SLAVE_CLASSES[key]


def _drop_repeated_path(resources: Optional[str]) -> None:
    """pythonfmu inserts the resources folder into ``sys.path`` on every instantiation; keep one."""
    if resources and sys.path.count(resources) > 1:
        first = sys.path.index(resources)
        sys.path[first + 1:] = [p for p in sys.path[first + 1:] if p != resources]


class BlockSlave(Fmi2Slave):
    """FMI 2.0 co-simulation slave wrapping one block instance.

    Subclasses set :attr:`block_class` (the block) and :attr:`fmu_name` (the model identifier and
    FMU file name, unique among all FMUs).
    """

    block_class: ClassVar[type[Block]] = Block
    fmu_name: ClassVar[str] = ""
    author = "ftc-fmu"
    license = "MIT"
    version = "0.1.0"

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        _pin_module_globals(cls.__module__)

    def __init__(self, **kwargs: Any) -> None:
        _pin_module_globals(type(self).__module__)
        _drop_repeated_path(kwargs.get("resources"))
        super().__init__(**kwargs)
        block_class = self.block_class
        self.modelName = self.fmu_name or type(self).__name__
        self.description = block_class.description
        experiment = block_class.default_experiment
        self.default_experiment = DefaultExperiment(
            start_time=experiment.start_time, stop_time=experiment.stop_time, step_size=experiment.step_size)
        self.block = block_class()
        self._start_time = experiment.start_time
        self._outputs_stale = True
        self._needs_reset = False
        self._register_block_variables()
        self._getters: Dict[type, Dict[int, Any]] = {kind: {} for kind in _VARIABLE_CLASS.values()}
        self._setters: Dict[type, Dict[int, Any]] = {kind: {} for kind in _VARIABLE_CLASS.values()}
        for vr, variable in self.vars.items():
            self._getters[type(variable)][vr] = variable.getter
            if variable.setter is not None:
                self._setters[type(variable)][vr] = variable.setter
        # Instance attributes shadow pythonfmu's get_/set_ methods (which the native layer calls).
        self.get_real = self._typed_getter(Real, float("nan"))
        self.get_integer = self._typed_getter(Integer, 0)
        self.get_boolean = self._typed_getter(Boolean, False)
        self.get_string = self._typed_getter(String, "")
        self.set_real = self._typed_setter(Real)
        self.set_integer = self._typed_setter(Integer)
        self.set_boolean = self._typed_setter(Boolean)
        self.set_string = self._typed_setter(String)

    # ------------------------------------------------------------------ variables
    def _register_block_variables(self) -> None:
        block = self.block
        for parameter in block.parameters:
            variable_class = _VARIABLE_CLASS[parameter.kind]
            self.register_variable(variable_class(
                parameter.name,
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.tunable if parameter.tunable else Fmi2Variability.fixed,
                description=self._describe(parameter.description, parameter.unit, parameter.range_text()),
                getter=self._getter(parameter.name),
                setter=self._parameter_setter(parameter.name),
            ), nested=False)
        for port in block.inputs:
            variable_class = _VARIABLE_CLASS[port.kind]
            self.register_variable(variable_class(
                port.name,
                causality=Fmi2Causality.input,
                variability=Fmi2Variability.continuous if port.kind is float else Fmi2Variability.discrete,
                description=self._describe(port.description, port.unit),
                getter=self._getter(port.name),
                setter=self._input_setter(port.name),
            ), nested=False)
        for port in block.outputs:
            variable_class = _VARIABLE_CLASS[port.kind]
            self.register_variable(variable_class(
                port.name,
                causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous if port.kind is float else Fmi2Variability.discrete,
                initial=Fmi2Initial.calculated,
                description=self._describe(port.description, port.unit),
                getter=self._output_getter(port.name),
            ), nested=False)

    @staticmethod
    def _describe(text: str, unit: str, allowed: str = "") -> str:
        parts = [text]
        if unit and unit != "1":
            parts.append(f"[{unit}]")
        if allowed:
            parts.append(f"({allowed})")
        return " ".join(p for p in parts if p)

    def _getter(self, name: str):
        block = self.block
        return lambda: getattr(block, name)

    def _parameter_setter(self, name: str):
        action = f"setting parameter {name!r}"

        def set_parameter(value: Any) -> None:
            if self._guarded(action, self.block.set_parameter, name, value):
                self._needs_reset = self._needs_reset or not self._initialized
                self._outputs_stale = True
        return set_parameter

    def _input_setter(self, name: str):
        block = self.block
        action = f"setting input {name!r}"
        check = block._input_by_name[name].check

        def set_input(value: Any) -> None:
            try:  # the hot path: inlined rather than through _guarded
                setattr(block, name, check(value, block.name))
            except Exception:
                self._guarded(action, block.set_input, name, value)  # logs and records the failure
                return
            self._outputs_stale = True
        return set_input

    def _output_getter(self, name: str):
        block = self.block
        action = f"evaluating outputs for {name!r}"

        def get_output() -> Any:
            if self._outputs_stale:
                try:
                    self._evaluate_outputs()
                except Exception as exc:
                    self._report(action, exc)
                    value = getattr(block, name)
                    return float("nan") if isinstance(value, float) else value
            return getattr(block, name)
        return get_output

    def _evaluate_outputs(self) -> None:
        if self._needs_reset:
            self.block.reset(self._start_time)
            self._needs_reset = False
        self.block.update_outputs()
        self._outputs_stale = False

    def _guarded(self, action: str, function, *args: Any) -> bool:
        """Run ``function``; on an exception log an fmi2Error naming block, instance, time, cause.

        Returns True on success. A failure is remembered and makes the next doStep fail.
        """
        try:
            function(*args)
            return True
        except Exception as exc:
            self._report(action, exc)
            return False

    def _report(self, action: str, exc: Exception) -> None:
        message = (f"{self.block.name} (instance {self.instance_name!r}) failed {action} at "
                   f"t = {self.block.time:.9g} s: {type(exc).__name__}: {exc}")
        self.log(message, Fmi2Status.error)
        self._failure = message

    # ------------------------------------------------------------------ typed access (the hot path)
    # pythonfmu's own get_/set_ methods check every variable's type and raise on a bad value
    # reference (which would become fmi2Fatal). These use per-type tables built once, and refuse
    # a bad value reference with a logged error instead.
    def _typed_getter(self, kind: type, missing: Any):
        """``get_<type>(vrs)`` over the table of ``kind``; Integer/Boolean/String values converted."""
        getters = self._getters[kind]
        convert = {Integer: int, Boolean: bool, String: str}.get(kind)

        def get(vrs: List[int]) -> List[Any]:
            try:
                values = [getters[vr]() for vr in vrs]
            except KeyError as exc:
                self._refuse(f"reading value reference {exc.args[0]}: it is not a {kind.__name__} variable")
                values = [getters[vr]() if vr in getters else missing for vr in vrs]
            return [convert(v) for v in values] if convert else values
        return get

    def _typed_setter(self, kind: type):
        """``set_<type>(vrs, values)`` over the table of ``kind``."""
        setters = self._setters[kind]

        def set_values(vrs: List[int], values: List[Any]) -> None:
            for vr, value in zip(vrs, values):
                setter = setters.get(vr)
                if setter is None:
                    self._refuse(f"setting value reference {vr}: it is not a settable {kind.__name__} variable")
                else:
                    setter(value)
        return set_values

    def _refuse(self, what: str) -> None:
        message = f"{self.block.name} (instance {self.instance_name!r}) refused {what}"
        self.log(message, Fmi2Status.error)
        self._failure = message

    # ------------------------------------------------------------------ FMI calls
    _initialized = False
    #: The first error logged since the last successful doStep, reported by the next doStep.
    _failure: Optional[str] = None

    def setup_experiment(self, start_time: float, stop_time: Optional[float], tolerance: Optional[float]) -> None:
        self._start_time = float(start_time)

    def enter_initialization_mode(self) -> None:
        self._initialized = False
        self._needs_reset = True

    def exit_initialization_mode(self) -> None:
        self._guarded("initializing", self.block.reset, self._start_time)
        self._needs_reset = False
        self._initialized = True
        self._outputs_stale = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._failure is not None:
            self.log(f"refusing doStep at t = {current_time:.9g} s after an earlier error: {self._failure}",
                     Fmi2Status.error)
            return False
        try:
            self.block.step(current_time, step_size)
        except Exception as exc:
            self.log(f"{self.block.name} (instance {self.instance_name!r}) failed in doStep at "
                     f"t = {current_time:.9g} s with h = {step_size:.9g} s: {type(exc).__name__}: {exc}",
                     Fmi2Status.error)
            self._failure = f"doStep at t = {current_time:.9g} s failed: {type(exc).__name__}: {exc}"
            return False
        self._outputs_stale = True
        return True

    # ------------------------------------------------------------------ state save/restore
    def _get_fmu_state(self) -> Dict[str, Any]:
        return {"block": self.block.get_state(), "outputs_stale": self._outputs_stale,
                "failure": self._failure, "needs_reset": self._needs_reset,
                "initialized": self._initialized, "start_time": self._start_time}

    def _set_fmu_state(self, state: Dict[str, Any]) -> None:
        self.block.set_state(state["block"])
        self._outputs_stale = state["outputs_stale"]
        self._failure = state["failure"]
        self._needs_reset = state["needs_reset"]
        self._initialized = state["initialized"]
        self._start_time = state["start_time"]

    @staticmethod
    def _fmu_state_to_bytes(state: Dict[str, Any]) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> Dict[str, Any]:
        return pickle.loads(state)

    # ------------------------------------------------------------------ model description
    def to_xml(self, model_options: Dict[str, str] = dict()):
        return complete_model_description(super().to_xml(model_options), self.block_class)
