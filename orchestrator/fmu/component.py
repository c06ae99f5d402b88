"""One FMI 2.0 co-simulation FMU instance, loaded with FMPy, with batched typed access.

(:class:`~orchestrator.fmu.description.FmuDescription` reads FMI 2.0 and 3.0 FMUs, co-simulation or
Model Exchange; the components of the other kinds are in ``component_fmi3.py`` and
``model_exchange.py``, chosen by ``interfaces.make_component``.)

``Component`` resolves value references once and calls the FMU's C functions directly through
ctypes with preallocated arrays, so the master's hot loop does no per-step lookups or
allocations. Log messages of the FMU are captured and attached to errors.
"""

from __future__ import annotations

import ctypes
import math
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from ..errors import ScenarioError
from .archives import extract_fmu
from .binary import check_binary
from .description import FmuDescription
from .status import ERROR, OK, status_function


def code_copy(path: Path) -> Optional[Dict[str, Any]]:
    """Which copy of its bundled code an ftc-fmu Python FMU will run in this process, or None.

    ``hash``: the content hash of the code the FMU carries (its private package name is
    ``_ftc_fmu_<hash>``); ``shared``: True when that code is already imported in this process
    (by another component or an earlier run: provably the same files), False when this FMU
    imports it first.
    """
    import sys

    from ftc_fmu.backends.python.bundle import code_identity

    identity = code_identity(path)
    if identity is None:
        return None
    return {"hash": identity["hash"], "shared": identity["package"] in sys.modules}


class Component:
    """An instantiated FMU: FMPy's ``FMU2Slave`` plus raw batched calls and a captured log.

    Parameters
    ----------
    name : str
        The component's name in the system.
    description : FmuDescription
        The FMU's checked model description.
    """

    def __init__(self, name: str, description: FmuDescription) -> None:
        from fmpy.fmi1 import calloc, free
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        self.name = name
        self.description = description
        self.variables = description.variables
        self.log: List[Tuple[int, str]] = []
        #: for our Python FMUs: which copy of the bundled code this instance runs (see code_copy)
        self.code = code_copy(description.path)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._on_log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        fmpy_class = self._fmpy_class(FMU2Slave)
        folder = extract_fmu(description.path)
        check_binary(description.path, folder, description.model_identifier, fmpy_class, 2,
                     "co-simulation" if fmpy_class is FMU2Slave else "Model Exchange")
        self.fmu = fmpy_class(guid=description.model_description.guid, unzipDirectory=folder,
                              modelIdentifier=description.model_identifier, instanceName=name)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.handle = self.fmu.component
        dll = self.fmu.dll
        self.raw_get_real = getattr(dll, "fmi2GetReal")
        self.raw_set_real = getattr(dll, "fmi2SetReal")
        self.raw_get_integer = getattr(dll, "fmi2GetInteger")
        self.raw_set_integer = getattr(dll, "fmi2SetInteger")
        self.raw_get_boolean = getattr(dll, "fmi2GetBoolean")
        self.raw_set_boolean = getattr(dll, "fmi2SetBoolean")
        self.raw_do_step = getattr(dll, "fmi2DoStep", None)  # absent from a Model Exchange-only FMU
        self.terminated = False
        #: set once exitInitializationMode returned: fmi2Terminate is only allowed from then on
        self.initialized = False
        #: set when the FMU returned fmi2Fatal: it may not be called again, not even to free it
        self.fatal = False

    def _fmpy_class(self, default):
        """The FMPy class to instantiate (``default``: FMPy's co-simulation class; the Model
        Exchange components return FMPy's model class)."""
        return default

    # ------------------------------------------------------------------ the master's generated code
    def adapt_access(self, index: int, kind: str, group: List[str], call: List[str],
                     bindings: Dict[str, Any]) -> List[str]:
        """The master's lines reading (``kind = "get"``) or setting ``group``: for an FMI 2.0 FMU
        the master's own ``call`` (FMI 3.0 components adapt them, see ``component_fmi3.py``)."""
        return call

    def c_access(self, index: int, kind: str, group: List[str], call: Dict[str, Any],
                 bindings: Dict[str, Any]) -> List[Dict[str, Any]]:
        """The calls of :meth:`adapt_access`'s lines as data, for the master's compiled loop
        (``orchestrator/sim/stepper.c``): ``call`` is the FMI 2.0 call the master made of them."""
        return [call]

    def c_step(self, index: int, bindings: Dict[str, Any], step: float) -> Optional[Dict[str, Any]]:
        """The call of :meth:`step_lines`'s lines as data for the compiled loop (``kind``,
        ``function``, ``instance`` and the arguments a kind needs), or None if that loop cannot make it."""
        if self.raw_do_step is None:
            return None
        return {"kind": "do_step2", "function": self.raw_do_step, "instance": self.handle}

    def step_lines(self, index: int, bindings: Dict[str, Any], step: float) -> List[str]:
        """The master's lines for ``fmi2DoStep(t, step)`` (``ct``: the communication point as a
        ``c_double``), leaving the status in ``s``."""
        i = index
        bindings[f"f{i}"] = status_function(self.raw_do_step)
        bindings[f"h{i}"] = ctypes.c_void_p(self.handle)
        bindings[f"dt{i}"] = ctypes.c_double(step)
        bindings[f"nsp{i}"] = ctypes.c_int(1)
        return [f"s = f{i}(h{i}, ct, dt{i}, nsp{i})"]

    # ------------------------------------------------------------------ log
    def _on_log(self, component, instance, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        self.log.append((int(status), text))

    def errors_since(self, mark: int) -> List[str]:
        """Log messages of status error or fatal logged after position ``mark`` of the log."""
        return [text for status, text in self.log[mark:] if status >= ERROR]

    def last_messages(self, count: int = 3) -> str:
        """The last ``count`` log messages (any status), joined."""
        return " | ".join(text for _, text in self.log[-count:])

    # ------------------------------------------------------------------ typed scalar access (setup only)
    def set_value(self, name: str, value: Any) -> None:
        """Set variable ``name`` (any type) through FMPy; used at setup, not in the hot loop."""
        variable = self.variables[name]
        vr = [variable.value_reference]
        if variable.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif variable.type in ("Integer", "Enumeration"):
            self.fmu.setInteger(vr, [int(value)])
        elif variable.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def get_value(self, name: str) -> Any:
        """Read variable ``name`` (any type) through FMPy."""
        variable = self.variables[name]
        vr = [variable.value_reference]
        if variable.type == "Real":
            return self.fmu.getReal(vr)[0]
        if variable.type in ("Integer", "Enumeration"):
            return self.fmu.getInteger(vr)[0]
        if variable.type == "Boolean":
            return bool(self.fmu.getBoolean(vr)[0])
        value = self.fmu.getString(vr)[0]
        return value.decode("utf-8") if isinstance(value, bytes) else value

    # ------------------------------------------------------------------ lifecycle
    def initialize(self, start_time: float, stop_time: float, values: Dict[str, Any],
                   source: Optional[str] = None) -> None:
        """setupExperiment, enterInitializationMode, set ``values``, exitInitializationMode.

        Raises :class:`ScenarioError` if the FMU refuses a value (an fmi2Error from the setter, or
        a logged error) or the initialization (e.g. a refused relation between parameters), with
        the FMU's own message.
        """
        from fmpy.fmi1 import FMICallException

        mark = len(self.log)
        try:
            self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
            self.fmu.enterInitializationMode()
            for name, value in values.items():
                try:
                    self.set_value(name, value)
                except FMICallException:
                    errors = self.errors_since(mark)
                    reason = errors[-1] if errors else self.last_messages(1)
                    raise ScenarioError(f"{self.name}.{name} = {value!r} was refused by the FMU: {reason}",
                                        source, f"components.{self.name}") from None
                errors = self.errors_since(mark)
                if errors:
                    raise ScenarioError(f"{self.name}.{name} = {value!r} was refused by the FMU: {errors[-1]}",
                                        source, f"components.{self.name}")
            self.fmu.exitInitializationMode()
            self.initialized = True
        except FMICallException as exc:
            errors = self.errors_since(mark)
            reason = errors[-1] if errors else f"{exc}: {self.last_messages()}"
            raise ScenarioError(f"{self.name} failed to initialize: {reason}", source,
                                f"components.{self.name}") from None
        errors = self.errors_since(mark)
        if errors:
            raise ScenarioError(f"{self.name} failed to initialize: {errors[-1]}", source, f"components.{self.name}")

    def asks_to_terminate(self) -> bool:
        """After a doStep returned fmi2Discard: True if ``fmi2GetBooleanStatus(fmi2Terminated)``
        returns fmi2OK with true, i.e. the FMU asks the master to end the simulation (FMI 2.0
        co-simulation, 4.2.3). Any other answer (an error, false) means a plain Discard.

        pythonfmu 0.7 answers true after *every* Discard of a failed Python ``do_step``, which
        logs the failure as an error first; so a Discard whose last log message is an error or
        fatal one is a failure, not a request to terminate.
        """
        if self.log and self.log[-1][0] >= ERROR:
            return False
        value = ctypes.c_int(0)
        function = getattr(self.fmu.dll, "fmi2GetBooleanStatus", None)
        if function is None:
            return False
        mark = len(self.log)
        try:
            status = function(self.handle, 3, ctypes.byref(value))  # fmi2Terminated = 3
        except Exception:  # an FMU without a usable prototype: not a termination request
            return False
        if status != OK:
            del self.log[mark:]  # "status not supported" would hide the doStep message
        return status == OK and bool(value.value)

    def last_successful_time(self) -> Optional[float]:
        """``fmi2GetRealStatus(fmi2LastSuccessfulTime)`` (s), or None if the FMU does not say."""
        value = ctypes.c_double(0.0)
        function = getattr(self.fmu.dll, "fmi2GetRealStatus", None)
        if function is None:
            return None
        mark = len(self.log)
        try:
            status = function(self.handle, 2, ctypes.byref(value))  # fmi2LastSuccessfulTime = 2
        except Exception:
            return None
        if status != OK:
            del self.log[mark:]
            return None
        return float(value.value) if math.isfinite(value.value) else None

    def reset(self) -> None:
        """fmi2Reset: back to the instantiated state, ready for :meth:`initialize` again."""
        self.fmu.reset()
        self.initialized = False
        self.log.clear()

    def close(self) -> None:
        """Terminate and free the instance (errors while closing are ignored)."""
        if self.terminated or self.fatal:
            return
        self.terminated = True
        if self.initialized:  # FMI 2.0: no fmi2Terminate in the Instantiated state
            try:
                self.fmu.terminate()
            except Exception:
                pass
        try:
            # FMPy's freeInstance also unloads the library (harmless for our own fmi2_python binary,
            # which has no teardown; pythonfmu's corrupted the heap at exit when left loaded).
            self.fmu.freeInstance()
        except Exception:
            pass
