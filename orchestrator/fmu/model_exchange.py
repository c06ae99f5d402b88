"""Model Exchange FMUs (FMI 2.0 and 3.0) as co-simulation components, integrated by the orchestrator.

A Model Exchange (ME) FMU computes derivatives; the orchestrator integrates it over each
communication step with the solver the scenario chooses for that component, so it behaves
towards the master exactly like a co-simulation FMU (``CONVENTIONS.md``): its inputs are held
over ``[t, t + h)`` (zero-order hold), and after the step of ``(t, h)`` every output refers to
``t + h``.

Scenario keys of a component (``[components.NAME]``)::

    interface = "model-exchange"   # only needed when the FMU has both interfaces
    solver = "rk4"                 # classical Runge-Kutta 4, fixed step ...
    substeps = 10                  # ... h / substeps per sub-step (default 10)
    # or
    solver = "cvode"               # SUNDIALS CVode (BDF, FMPy's fmpy.sundials.CVodeSolver) ...
    tolerance = 1e-6               # ... relative tolerance (default 1e-6; absolute: tolerance x nominal)

Without ``solver`` an ME component runs with ``"cvode"``.

RK4 (``solver = "rk4"``), per sub-step ``dt = h / substeps`` with the states ``x`` and the
derivative ``f`` of the FMU (``fmi2GetDerivatives`` / ``fmi3GetContinuousStateDerivatives`` after
setting the time and the states)::

    k1 = f(t,          x)
    k2 = f(t + dt/2,   x + 0.5 * dt * k1)
    k3 = f(t + dt/2,   x + 0.5 * dt * k2)
    k4 = f(t + dt,     x + dt * k3)
    x  = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

with the operations in the order of our co-simulation plants' kernels
(``ftc_fmu/plants/mass_spring_damper.py``, ``kernel_advance``), so an ME plant whose derivatives
are computed as the CS plant's kernel computes them gives, with the same ``substeps``, the CS
plant's states bit for bit. Events: after every sub-step the FMU is told
``completedIntegratorStep`` and its event indicators are compared with those before the sub-step;
a sign change, a step event or a time event that falls in the sub-step is handled at the end of
the sub-step (event mode, discrete-state iteration, back to continuous-time mode). A fixed-step
solver does not locate a state event more finely than one sub-step.

CVode (``solver = "cvode"``): FMPy's ``CVodeSolver`` integrates from ``t`` to ``t + h`` with root
finding on the event indicators; it stops at state events (located by CVode), at time events
(``nextEventTime``) and at step events (``completedIntegratorStep``), which are handled as above,
and is re-initialized at a communication point where an input changed (the right-hand side jumps
there) and after an event. CVode bounds the local error of each integration; a closed loop whose
inputs change at every communication point restarts it at every step, so the error of a run of
``N`` steps is bounded by about ``N`` times the tolerance (far less for a damped plant).

Discrete inputs: FMI allows setting a discrete (Integer, Boolean, or ``variability="discrete"``)
input in event mode only. An ME FMU with such inputs therefore waits at every communication point
in event mode (the master sets its inputs and reads its outputs there) and each step starts with
an event iteration (the new inputs take effect at ``t``) before continuous-time mode; an FMU with
continuous inputs only stays in continuous-time mode. ``terminateSimulation`` from
the FMU ends the run as ``"terminated"`` at the communication point before the step (like a CS FMU
that returns ``terminateSimulation``).

The master's compiled step loop (``orchestrator/sim/stepper.c``) makes all of this in C with the
same FMI calls in the same order (``me_step``: ``_integrate``, ``_rk4``, ``_cvode_step``,
``_after_step``, ``_event_iteration``), so results.csv is the same byte for byte: the component's
time, next time event and request to terminate live in a :class:`MeState` shared with it, and its
CVode (:class:`CompiledCVode`) is set up as FMPy's ``CVodeSolver`` sets up its own, in the same
SUNDIALS library, with the C loop's right-hand side and root functions. A call that fails there is
logged with this module's words (``before_fail``).
"""

from __future__ import annotations

import ctypes
import math
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ..errors import FmuLoadError, ScenarioError
from .archives import extract_fmu
from .binary import check_binary
from .component import Component
from .component_fmi3 import Fmi3Component, with_fmi2_names
from .description import FmuDescription
from .status import DISCARD, ERROR, OK, STATUS_NAMES, status_function

#: The values of an ME component's ``solver`` key.
SOLVERS = ("rk4", "cvode")
DEFAULT_SOLVER = "cvode"
DEFAULT_SUBSTEPS = 10
DEFAULT_TOLERANCE = 1e-6


def check_solver_settings(spec, interface: str, source: Optional[str]) -> None:
    """Check the ``solver``, ``substeps`` and ``tolerance`` keys of component ``spec`` (a
    :class:`~orchestrator.sim.system.ComponentSpec`) whose FMU runs ``interface``.

    Raises
    ------
    ScenarioError
        One line naming the key and what is allowed.
    """
    entry = spec.entry
    given = [key for key in ("solver", "substeps", "tolerance") if getattr(spec, key) is not None]
    if interface != "model-exchange":
        if given:
            raise ScenarioError(f"{given[0]} is only for Model Exchange components (the orchestrator integrates "
                                f"them); {spec.name} runs as a co-simulation FMU, which integrates itself: remove "
                                f"{', '.join(given)}", source, f"{entry}.{given[0]}")
        return
    solver = spec.solver if spec.solver is not None else DEFAULT_SOLVER
    if solver not in SOLVERS:
        raise ScenarioError(f"solver = {spec.solver!r} is not allowed: expected 'rk4' (with substeps = an integer "
                            f">= 1) or 'cvode' (with tolerance = a number in (0, 1))", source, f"{entry}.solver")
    if spec.substeps is not None:
        if solver != "rk4":
            raise ScenarioError(f"substeps is for solver = 'rk4'; solver = 'cvode' chooses its own steps (set "
                                f"tolerance instead)", source, f"{entry}.substeps")
        if isinstance(spec.substeps, bool) or not isinstance(spec.substeps, int) or spec.substeps < 1:
            raise ScenarioError(f"substeps = {spec.substeps!r} is not allowed: expected an integer >= 1 (RK4 "
                                f"sub-steps per communication step)", source, f"{entry}.substeps")
    if spec.tolerance is not None:
        if solver != "cvode":
            raise ScenarioError(f"tolerance is for solver = 'cvode'; solver = 'rk4' has a fixed step (set substeps "
                                f"instead)", source, f"{entry}.tolerance")
        value = spec.tolerance
        if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                or not 0.0 < value < 1.0):
            raise ScenarioError(f"tolerance = {value!r} is not allowed: expected a number in (0, 1) (CVode's "
                                f"relative tolerance)", source, f"{entry}.tolerance")


class MeState(ctypes.Structure):
    """A Model Exchange component as the master's compiled loop sees it (``ftc_me`` in
    ``orchestrator/sim/stepper.c``): its FMU's functions and buffers, its solver, and where its
    integration stands (the component's ``time``, next time event and request to terminate live
    here, for Python and C alike)."""

    _fields_ = [("instance", ctypes.c_void_p), ("set_time", ctypes.c_void_p), ("set_x", ctypes.c_void_p),
                ("get_dx", ctypes.c_void_p), ("get_z", ctypes.c_void_p), ("completed", ctypes.c_void_p),
                ("get_x", ctypes.c_void_p), ("get_nominals", ctypes.c_void_p), ("enter_event_mode", ctypes.c_void_p),
                ("enter_continuous_time_mode", ctypes.c_void_p), ("update_discrete_states", ctypes.c_void_p),
                ("fmi_major", ctypes.c_int), ("needs_completed", ctypes.c_int), ("solver", ctypes.c_int),
                ("python_steps", ctypes.c_int), ("event_points", ctypes.c_int), ("nx", ctypes.c_long),
                ("nz", ctypes.c_long), ("x", ctypes.c_void_p), ("dx", ctypes.c_void_p), ("z", ctypes.c_void_p),
                ("scratch", ctypes.c_void_p), ("substeps", ctypes.c_long), ("time", ctypes.c_double),
                ("next_event_defined", ctypes.c_int), ("next_event_time", ctypes.c_double),
                ("terminate_requested", ctypes.c_int),
                ("failed_call", ctypes.c_int), ("failed_status", ctypes.c_int), ("failed_time", ctypes.c_double),
                ("failed_input", ctypes.c_long),
                ("cvode_mem", ctypes.c_void_p), ("cvode", ctypes.c_void_p), ("cvode_reinit", ctypes.c_void_p),
                ("cvode_root_info", ctypes.c_void_p), ("y", ctypes.c_void_p), ("y_data", ctypes.c_void_p),
                ("abstol_data", ctypes.c_void_p), ("reltol", ctypes.c_double), ("discrete", ctypes.c_int),
                ("stale", ctypes.c_int), ("n_inputs", ctypes.c_long), ("input_vr", ctypes.c_void_p),
                ("input_get", ctypes.c_void_p), ("input_type", ctypes.c_void_p), ("inputs", ctypes.c_void_p),
                ("last_inputs", ctypes.c_void_p), ("roots", ctypes.c_void_p), ("error_code", ctypes.c_int),
                ("error_function", ctypes.c_char * 128), ("error_file", ctypes.c_char * 256),
                ("error_message", ctypes.c_char * 512)]


#: ``MeState.failed_call``: a call of the compiled loop's integration that failed, logged as the Python
#: path logs it: checked by ``_check`` ("<solver>: <call> returned <status> at t = ..."), ...
_CHECKED_CALLS = {1: "setTime", 2: "setContinuousStates", 3: "getDerivatives", 4: "completedIntegratorStep",
                  5: "getEventIndicators", 7: "getContinuousStates"}
_CVODE_FAILED, _ITERATIONS = 6, 10
#: ... or made through FMPy, which raises FMICallException ("fmi2<Call> failed with status ...")
_FMPY_CALLS = {100: "GetContinuousStates", 101: "SetContinuousStates", 102: "GetNominalsOfContinuousStates",
               103: "EnterEventMode", 104: "EnterContinuousTimeMode", 105: "DiscreteStates", 106: "input"}
#: ``MeState.input_type`` of an input the compiled CVode reads, by FMI 2.0 type / FMI 3.0 type
_INPUT_TYPES = {2: {"Real": (0, "Real"), "Integer": (1, "Integer"), "Enumeration": (1, "Integer"),
                    "Boolean": (1, "Boolean")},
                3: {"Float64": (0, "Float64"), "Int32": (1, "Int32"), "Boolean": (2, "Boolean")}}


class CompiledCVode:
    """CVode for the compiled loop: set up with the calls, settings and order of FMPy's
    ``CVodeSolver`` (``fmpy/sundials/__init__.py``; the same SUNDIALS library), but with the
    right-hand side, root and error functions of ``stepper.c``, which call the FMU directly
    (``functions``: their addresses); ``component``'s :class:`MeState` is their user data."""

    def __init__(self, component, functions: Dict[str, Any], start_time: float, max_step: float,
                 max_steps: int = 100000) -> None:
        from fmpy.sundials import (CV_BDF, CVodeCreate, CVodeGetRootInfo, CVodeInit, CVodeReInit, CVodeRootInit,
                                   CVodeSetLinearSolver, CVodeSetMaxNumSteps, CVodeSetMaxStep,
                                   CVodeSetNoInactiveRootWarn, CVodeSVtolerances, CVode, CVRhsFn, CVRootFn,
                                   N_VNew_Serial, NV_DATA_S, SUN_COMM_NULL, SUNContext, SUNContext_Create,
                                   SUNContext_PushErrHandler, SUNDenseMatrix, SUNErrHandlerFn, SUNLinSol_Dense)
        from fmpy.sundials.libraries import sundials_cvode

        me, fmu = component._me, component.fmu
        self.discrete = component.nx == 0
        nx = 1 if self.discrete else component.nx
        self.sunctx = SUNContext()
        SUNContext_Create(SUN_COMM_NULL, ctypes.byref(self.sunctx))
        self.x = N_VNew_Serial(nx, self.sunctx)
        self.abstol = N_VNew_Serial(nx, self.sunctx)
        px, pabstol = NV_DATA_S(self.x), NV_DATA_S(self.abstol)
        abstol = np.ctypeslib.as_array(pabstol, (nx,))
        if self.discrete:
            np.ctypeslib.as_array(px, (nx,))[:] = 1.0
            abstol[:] = 1.0
        else:
            fmu.getContinuousStates(px, nx)
            fmu.getNominalsOfContinuousStates(pabstol, nx)
        abstol *= component.tolerance
        self.cvode_mem = CVodeCreate(CV_BDF, self.sunctx)
        # the C functions, through FMPy's prototypes of them
        self.f_ = ctypes.cast(functions["rhs"], CVRhsFn)
        self.g_ = ctypes.cast(functions["root"], CVRootFn)
        self.ehfun_ = ctypes.cast(functions["error"], SUNErrHandlerFn)
        CVodeInit(self.cvode_mem, self.f_, start_time, self.x)
        CVodeSVtolerances(self.cvode_mem, component.tolerance, self.abstol)
        CVodeRootInit(self.cvode_mem, component.nz, self.g_)
        self.A = SUNDenseMatrix(nx, nx, self.sunctx)
        self.LS = SUNLinSol_Dense(self.x, self.A, self.sunctx)
        CVodeSetLinearSolver(self.cvode_mem, self.LS, self.A)
        CVodeSetMaxStep(self.cvode_mem, max_step)
        CVodeSetMaxNumSteps(self.cvode_mem, max_steps)
        CVodeSetNoInactiveRootWarn(self.cvode_mem)
        SUNContext_PushErrHandler(self.sunctx, self.ehfun_, ctypes.cast(ctypes.pointer(me), ctypes.c_void_p))
        sundials_cvode.CVodeSetUserData(ctypes.c_void_p(self.cvode_mem), ctypes.cast(ctypes.pointer(me),
                                                                                     ctypes.c_void_p))
        self._free = sundials_cvode.CVodeFree
        # what stepper.c's me_cvode needs
        dll, prefix = fmu.dll, f"fmi{component.fmi_major}"
        me.cvode_mem = self.cvode_mem
        me.cvode, me.cvode_reinit, me.cvode_root_info = (ctypes.cast(f, ctypes.c_void_p).value
                                                         for f in (CVode, CVodeReInit, CVodeGetRootInfo))
        me.y = ctypes.cast(self.x, ctypes.c_void_p).value
        me.y_data = ctypes.cast(px, ctypes.c_void_p).value
        me.abstol_data = ctypes.cast(pabstol, ctypes.c_void_p).value
        me.reltol, me.discrete, me.stale = component.tolerance, int(self.discrete), 1
        inputs = [v for v in component.variables.values() if v.causality == "input"]
        self.input_vr = (ctypes.c_uint * max(1, len(inputs)))(*[v.value_reference for v in inputs])
        types, getters = [], []
        for v in inputs:
            code, suffix = component.compiled_input(v)
            types.append(code)
            getters.append(ctypes.cast(getattr(dll, f"{prefix}Get{suffix}"), ctypes.c_void_p).value)
        self.input_type = (ctypes.c_int * max(1, len(inputs)))(*types)
        self.input_get = (ctypes.c_void_p * max(1, len(inputs)))(*getters)
        self.inputs = (ctypes.c_double * max(1, len(inputs)))()
        self.last_inputs = (ctypes.c_double * max(1, len(inputs)))()
        self.roots = (ctypes.c_int * max(1, component.nz))()
        me.n_inputs, me.input_vr = len(inputs), ctypes.addressof(self.input_vr)
        me.input_type, me.input_get = ctypes.addressof(self.input_type), ctypes.addressof(self.input_get)
        me.inputs, me.last_inputs = ctypes.addressof(self.inputs), ctypes.addressof(self.last_inputs)
        me.roots = ctypes.addressof(self.roots)
        self._step, self._me = functions["cvode_step"], me

    def step(self, t: float, h: float) -> int:
        """``stepper.c``'s ``me_cvode`` over ``(t, h)``, called from Python: 0, 2 (the FMU asks to
        terminate) or 3 (a call failed: ``MeState.failed_call``)."""
        return self._step(ctypes.addressof(self._me), t, h)

    def __del__(self) -> None:
        try:
            self._free(ctypes.byref(ctypes.c_void_p(self.cvode_mem)))
        except Exception:
            pass


class _Events:
    """Stand-in for FMPy's ``Input`` in ``CVodeSolver``: the master holds the inputs, so nothing to apply."""

    def apply(self, *args, **kwargs) -> None:
        pass


class _ModelExchange:
    """What the FMI 2.0 and 3.0 Model Exchange components share (mixed in before the component class)."""

    fmi_major = 2

    # the integration's time, next time event and request to terminate: in the state the compiled
    # loop shares (MeState)
    @property
    def time(self) -> float:
        return self._me.time

    @time.setter
    def time(self, value: float) -> None:
        self._me.time = value

    @property
    def next_event_time(self) -> Optional[float]:
        return self._me.next_event_time if self._me.next_event_defined else None

    @next_event_time.setter
    def next_event_time(self, value: Optional[float]) -> None:
        self._me.next_event_defined = value is not None
        self._me.next_event_time = 0.0 if value is None else value

    @property
    def _terminate_requested(self) -> bool:
        return bool(self._me.terminate_requested)

    @_terminate_requested.setter
    def _terminate_requested(self, value: bool) -> None:
        self._me.terminate_requested = bool(value)

    def _setup_solver(self, spec) -> None:
        self._me = MeState()
        md = self.description.model_description
        self.solver = (getattr(spec, "solver", None) or DEFAULT_SOLVER) if spec is not None else DEFAULT_SOLVER
        self.substeps = int(getattr(spec, "substeps", None) or DEFAULT_SUBSTEPS)
        self.tolerance = float(getattr(spec, "tolerance", None) or DEFAULT_TOLERANCE)
        self.nx = int(md.numberOfContinuousStates or 0)
        self.nz = int(md.numberOfEventIndicators or 0)
        self.needs_completed = bool(getattr(md.modelExchange, "needsCompletedIntegratorStep", True))
        dll = self.fmu.dll
        prefix = f"fmi{self.fmi_major}"
        derivatives = "fmi2GetDerivatives" if self.fmi_major == 2 else "fmi3GetContinuousStateDerivatives"
        self._set_time = status_function(getattr(dll, f"{prefix}SetTime"))
        self._set_x = status_function(getattr(dll, f"{prefix}SetContinuousStates"))
        self._get_x = status_function(getattr(dll, f"{prefix}GetContinuousStates"))
        self._get_dx = status_function(getattr(dll, derivatives))
        self._get_z = status_function(getattr(dll, f"{prefix}GetEventIndicators"))
        self._completed = status_function(getattr(dll, f"{prefix}CompletedIntegratorStep"))
        self._h = ctypes.c_void_p(self.handle)
        n = max(1, self.nx)
        self._x = (ctypes.c_double * n)()
        self._dx = (ctypes.c_double * n)()
        self._z = (ctypes.c_double * max(1, self.nz))()
        self.x = np.ctypeslib.as_array(self._x)[:self.nx]
        self.dx = np.ctypeslib.as_array(self._dx)[:self.nx]
        self.z = np.ctypeslib.as_array(self._z)[:self.nz]
        self._nx = ctypes.c_size_t(self.nx)
        self._nz = ctypes.c_size_t(self.nz)
        self._enter_event = (ctypes.c_int if self.fmi_major == 2 else ctypes.c_bool)(0)
        self._stop = (ctypes.c_int if self.fmi_major == 2 else ctypes.c_bool)(0)
        self._true = (ctypes.c_int if self.fmi_major == 2 else ctypes.c_bool)(1)
        self._cvode = None
        self._compiled_cvode: Optional[CompiledCVode] = None  # the compiled loop's, in its runs
        self._terminate_requested = False
        self.next_event_time = None
        self.time = 0.0
        #: discrete inputs may be set in event mode only: such a component waits at every
        #: communication point in event mode, and each step starts with an event iteration
        self.event_points = any(v.causality == "input" and (v.variability == "discrete" or v.type != "Real")
                                for v in self.variables.values())
        me = self._me
        me.instance = self.handle
        update = "fmi2NewDiscreteStates" if self.fmi_major == 2 else "fmi3UpdateDiscreteStates"
        for field, function in (("set_time", self._set_time), ("set_x", self._set_x), ("get_dx", self._get_dx),
                                ("get_z", self._get_z), ("completed", self._completed), ("get_x", self._get_x),
                                ("get_nominals", getattr(dll, f"{prefix}GetNominalsOfContinuousStates")),
                                ("enter_event_mode", getattr(dll, f"{prefix}EnterEventMode")),
                                ("enter_continuous_time_mode", getattr(dll, f"{prefix}EnterContinuousTimeMode")),
                                ("update_discrete_states", getattr(dll, update))):
            setattr(me, field, ctypes.cast(function, ctypes.c_void_p).value)
        me.fmi_major, me.needs_completed = self.fmi_major, int(self.needs_completed)
        me.solver, me.event_points = SOLVERS.index(self.solver), int(self.event_points)
        me.nx, me.nz, me.substeps = self.nx, self.nz, self.substeps
        self._scratch = (ctypes.c_double * (5 * max(1, self.nx) + max(1, self.nz)))()
        me.x, me.dx, me.z = ctypes.addressof(self._x), ctypes.addressof(self._dx), ctypes.addressof(self._z)
        me.scratch = ctypes.addressof(self._scratch)

    # ------------------------------------------------------------------ lifecycle
    def initialize(self, start_time: float, stop_time: float, values: Dict[str, Any],
                   source: Optional[str] = None) -> None:
        """The FMU's initialization (as a CS FMU's), then the initial event iteration and
        continuous-time mode; the solver starts at ``start_time``."""
        super().initialize(start_time, stop_time, values, source)
        self._terminate_requested = False
        self.time = float(start_time)
        try:
            self._event_iteration()
            if not self.event_points:
                self.fmu.enterContinuousTimeMode()
        except Exception as exc:
            raise ScenarioError(f"{self.name} failed its initial event iteration: "
                                f"{self.last_messages() or exc}", source, f"components.{self.name}") from None
        if self._terminate_requested:
            raise ScenarioError(f"{self.name} asked to terminate during its initial event iteration: "
                                f"{self.last_messages() or '(no log)'}", source, f"components.{self.name}")
        self._check(self._get_x(self._h, self._x, self._nx), "getContinuousStates")
        if self.nz:
            self._check(self._get_z(self._h, self._z, self._nz), "getEventIndicators")
        self._cvode = None
        if self.solver == "cvode":
            self._cvode = self._make_cvode(start_time, stop_time)
            self._inputs = [n for n, v in self.variables.items() if v.causality == "input"]
            self._last_inputs = None
            self._cvode_stale = True

    def _make_cvode(self, start_time: float, stop_time: float):
        from fmpy.sundials import CVodeSolver

        self._max_step = float(stop_time - start_time)
        fmu = self.fmu
        return CVodeSolver(nx=self.nx, nz=self.nz, get_x=fmu.getContinuousStates, set_x=fmu.setContinuousStates,
                           get_dx=fmu.getDerivatives if self.fmi_major == 2 else fmu.getContinuousStateDerivatives,
                           get_z=fmu.getEventIndicators, get_nominals=fmu.getNominalsOfContinuousStates,
                           set_time=fmu.setTime, input=_Events(), startTime=start_time,
                           maxStep=float(stop_time - start_time), relativeTolerance=self.tolerance,
                           maxNumSteps=100000)

    def reset(self) -> None:
        self._cvode = None
        super().reset()

    def asks_to_terminate(self) -> bool:
        """True if the FMU asked to terminate (``terminateSimulation``) during the last step."""
        return self._terminate_requested

    def last_successful_time(self) -> Optional[float]:
        return self.time

    # ------------------------------------------------------------------ the master's generated code
    def step_lines(self, index: int, bindings: Dict[str, Any], step: float) -> List[str]:
        """The master's line integrating this component over ``(t, step)``; status in ``s``."""
        bindings[f"me{index}"] = self.integrate
        return [f"s = me{index}(t, {step!r})"]

    def c_step(self, index: int, bindings: Dict[str, Any], step: float) -> Optional[Dict[str, Any]]:
        """The integration as data for the compiled loop: ``stepper.c``'s ``me_step`` makes it, RK4 or
        CVode, events and the event iteration included, with the FMI calls of :meth:`integrate` in
        its order. Only a CVode component with an input the C code does not read (an FMI 3.0 type
        other than Float64, Int32, Boolean) hands each step to Python (``go_on``). ``before_fail``
        logs the call that failed, as :meth:`integrate` would; ``prepare`` sets up the C loop's CVode."""
        spec = {"kind": "model_exchange", "instance": self.handle, "me": self._me, "go_on": self.go_on,
                "before_fail": self._log_compiled_failure}
        self._me.python_steps = 0
        self._compiled_cvode = None
        if self.solver == "cvode":
            readable = all(self.compiled_input(v) is not None for v in self.variables.values()
                           if v.causality == "input")
            if readable:
                spec["prepare"] = self._prepare_compiled_cvode
            else:
                self._me.python_steps = 1
        return spec

    def compiled_input(self, variable) -> Optional[Tuple[int, str]]:
        """How the compiled CVode reads input ``variable`` to see it change: ``(MeState.input_type,
        the suffix of its fmi2Get/fmi3Get function)``, or None if it cannot."""
        kind = variable.type if self.fmi_major == 2 else variable.fmi_type
        return _INPUT_TYPES[self.fmi_major].get(kind)

    def _prepare_compiled_cvode(self, functions: Dict[str, Any]) -> None:
        """Before a run of the compiled loop (after :meth:`initialize`): its own CVode."""
        self._compiled_cvode = CompiledCVode(self, functions, self.time, self._max_step)

    def _compiled_failure(self) -> Optional[str]:
        """The log line of the call of the compiled loop's integration that failed (as the Python
        path words it), or None."""
        me = self._me
        if not me.failed_call:
            return None
        code = me.failed_status
        me.failed_call, call = 0, me.failed_call
        if call == _CVODE_FAILED:
            text = (f"CVode error (code {me.error_code}) in module {me.error_function.decode()}, function "
                    f"{me.error_file.decode()}: {me.error_message.decode()}")
            return f"{self.solver} failed: {' '.join(text.split())}"
        if call == _ITERATIONS:
            return f"the event iteration did not end after 1000 iterations at t = {me.failed_time:.9g} s"
        if call in _FMPY_CALLS:  # FMPy's FMICallException
            name = _FMPY_CALLS[call]
            if name == "DiscreteStates":
                name = "NewDiscreteStates" if self.fmi_major == 2 else "UpdateDiscreteStates"
            elif name == "input":
                inputs = [v for v in self.variables.values() if v.causality == "input"]
                name = "Get" + self.compiled_input(inputs[me.failed_input])[1]
            label = ["ok", "warning", "discard", "error", "fatal", "pending"][code] if code in range(5) \
                else "illegal return code"
            return f"fmi{self.fmi_major}{name} failed with status {code} ({label})."
        name = STATUS_NAMES[code] if 0 <= code < len(STATUS_NAMES) else str(code)
        return f"{self.solver}: {_CHECKED_CALLS[call]} returned {name} at t = {me.failed_time:.9g} s"

    def _log_compiled_failure(self, status: int) -> int:
        text = self._compiled_failure()
        if text is not None:
            self.log.append((ERROR, text))
        return status

    # ------------------------------------------------------------------ integration
    def integrate(self, t: float, h: float) -> int:
        """Integrate from ``t`` to ``t + h`` with the inputs held; the FMI status (OK, DISCARD with
        :meth:`asks_to_terminate`, or ERROR with the reason in the log)."""
        return self._guarded(self._integrate, t, h)

    def go_on(self, t: float, h: float) -> int:
        """The step ``(t, h)`` the compiled loop handed to Python (``MeState.python_steps``)."""
        return self.integrate(t, h)

    def _guarded(self, integration, *arguments) -> int:
        try:
            integration(*arguments)
        except _Failure as failure:
            self.log.append((ERROR, str(failure)))
            return ERROR
        except RuntimeError as exc:  # CVode's own failure (FMPy raises RuntimeError)
            self.log.append((ERROR, f"{self.solver} failed: {' '.join(str(exc).split())}"))
            return ERROR
        except Exception as exc:  # an FMI call FMPy reports as an exception
            self.log.append((ERROR, f"{' '.join(str(exc).split())}"))
            return ERROR
        return DISCARD if self._terminate_requested else OK

    def _integrate(self, t: float, h: float) -> None:
        if self.event_points:  # the inputs set at t (discrete ones in event mode) take effect
            changed = self._event_iteration()
            if self._terminate_requested:
                return
            self.fmu.enterContinuousTimeMode()
            self._check(self._get_x(self._h, self._x, self._nx), "getContinuousStates")
            if self.nz:
                self._check(self._get_z(self._h, self._z, self._nz), "getEventIndicators")
            if changed:  # (a changed input restarts CVode anyway)
                self._cvode_stale = True
                self._me.stale = 1
        if self.solver == "rk4":
            self._rk4(t, h)
        else:
            self._cvode_step(t, h)
        if self.event_points and not self._terminate_requested:
            self.fmu.enterEventMode()  # where the master sets the next inputs

    def _check(self, status: int, what: str, time: Optional[float] = None) -> None:
        if status > 1:
            name = STATUS_NAMES[status] if status < len(STATUS_NAMES) else str(status)
            raise _Failure(f"{self.solver}: {what} returned {name} at t = {self.time if time is None else time:.9g} s")

    def _rk4(self, t: float, h: float) -> None:
        """RK4 over ``substeps`` sub-steps (see the module docstring). The states are Python floats
        (IEEE doubles, the same operations as on numpy arrays, without numpy's per-call cost on a
        few states); the FMU is called through its C functions with preallocated buffers. (The
        compiled loop makes the same operations in C: ``stepper.c``, ``me_rk4``.)"""
        n = self.nx
        substeps = self.substeps
        dt = h / substeps
        half = 0.5 * dt
        sixth = dt / 6.0
        handle, x_buffer, dx_buffer, size = self._h, self._x, self._dx, self._nx
        set_time, set_x, get_dx, double = self._set_time, self._set_x, self._get_dx, ctypes.c_double

        def f(time: float, x: List[float]) -> List[float]:
            status = set_time(handle, double(time))
            if status > 1:
                self._check(status, "setTime", time)
            x_buffer[:n] = x
            status = set_x(handle, x_buffer, size)
            if status > 1:
                self._check(status, "setContinuousStates", time)
            status = get_dx(handle, dx_buffer, size)
            if status > 1:
                self._check(status, "getDerivatives", time)
            return dx_buffer[:n]

        x = x_buffer[:n]
        for j in range(substeps):
            tj = t + j * dt
            k1 = f(tj, x)
            k2 = f(tj + half, [a + half * b for a, b in zip(x, k1)])
            k3 = f(tj + half, [a + half * b for a, b in zip(x, k2)])
            k4 = f(tj + dt, [a + dt * b for a, b in zip(x, k3)])
            x = [a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
            end = t + h if j == substeps - 1 else tj + dt
            self.time = end
            self._check(set_time(handle, double(end)), "setTime")
            x_buffer[:n] = x
            self._check(set_x(handle, x_buffer, size), "setContinuousStates")
            if self._after_step(end) and self._terminate_requested:
                return
            x = x_buffer[:n]  # an event may have changed the states

    def _cvode_step(self, t: float, h: float) -> None:
        if self._compiled_cvode is not None:  # this run's CVode is the compiled loop's: go on with it
            if self._compiled_cvode.step(t, h) > 2:
                raise _Failure(self._compiled_failure())
            return
        end = t + h
        solver = self._cvode
        inputs = [self.get_value(name) for name in self._inputs]
        if self._cvode_stale or inputs != self._last_inputs:
            solver.reset(t)  # an input jumped at this communication point: CVode starts afresh
            self._last_inputs = inputs
            self._cvode_stale = False
        time = t
        while time < end and not math.isclose(time, end, rel_tol=1e-12, abs_tol=1e-15):
            target = end
            if self.next_event_time is not None and time < self.next_event_time < end:
                target = self.next_event_time
            root, _, reached = solver.step(time, target)
            time = min(reached, end) if not math.isclose(reached, end, rel_tol=1e-12, abs_tol=1e-15) else end
            self.time = time
            self._check(self._set_time(self._h, ctypes.c_double(time)), "setTime")
            changed = self._after_step(time, root=bool(root))
            if self._terminate_requested:
                return
            if changed:
                solver.reset(time)
                self._last_inputs = [self.get_value(name) for name in self._inputs]

    def _after_step(self, time: float, root: bool = False) -> bool:
        """``completedIntegratorStep`` and the event check at the end of a (sub-)step at ``time``
        (``root``: CVode located a state event there); True if an event was handled."""
        step_event = False
        if self.needs_completed:
            self._check(self._completed(self._h, self._true, ctypes.byref(self._enter_event),
                                        ctypes.byref(self._stop)), "completedIntegratorStep")
            if self._stop.value:
                self._terminate_requested = True
                return True
            step_event = bool(self._enter_event.value)
        state_event = False
        if self.nz:
            before = self.z.copy()
            self._check(self._get_z(self._h, self._z, self._nz), "getEventIndicators")
            state_event = root or bool(np.any((before > 0) != (self.z > 0)))
        time_event = self.next_event_time is not None and time >= self.next_event_time - 1e-12 * max(1.0, abs(time))
        if not (step_event or state_event or time_event):
            return False
        return self._handle_event()

    def _handle_event(self) -> bool:
        """The event found at the end of a (sub-)step: event mode, the event iteration, back to
        continuous-time mode with the FMU's states and event indicators; True."""
        self.fmu.enterEventMode()
        self._event_iteration()
        if self._terminate_requested:
            return True
        self.fmu.enterContinuousTimeMode()
        self._check(self._get_x(self._h, self._x, self._nx), "getContinuousStates")
        if self.nz:
            self._check(self._get_z(self._h, self._z, self._nz), "getEventIndicators")
        return True

    def _event_iteration(self) -> bool:
        """The discrete-state iteration of event mode (``newDiscreteStates`` /
        ``updateDiscreteStates`` until no update is needed); records ``nextEventTime``. True if
        the FMU changed its continuous states (or their nominals)."""
        update = getattr(self.fmu, "newDiscreteStates" if self.fmi_major == 2 else "updateDiscreteStates")
        self.next_event_time = None
        changed = False
        for _ in range(1000):
            needed, terminate, nominals, values, defined, next_time = update()
            changed = changed or bool(nominals) or bool(values)
            if terminate:
                self._terminate_requested = True
                return changed
            self.next_event_time = float(next_time) if defined else None
            if not needed:
                return changed
        raise _Failure(f"the event iteration did not end after 1000 iterations at t = {self.time:.9g} s")


class _Failure(Exception):
    pass


class ModelExchange2Component(_ModelExchange, Component):
    """An FMI 2.0 Model Exchange FMU run as a component (FMPy's ``FMU2Model``)."""

    fmi_major = 2

    def __init__(self, name: str, description: FmuDescription, spec: Any = None) -> None:
        super().__init__(name, description)
        self._setup_solver(spec)

    def _fmpy_class(self, default):
        from fmpy.fmi2 import FMU2Model

        return FMU2Model


class ModelExchange3Component(_ModelExchange, Fmi3Component):
    """An FMI 3.0 Model Exchange FMU run as a component (FMPy's ``FMU3Model``)."""

    fmi_major = 3

    def __init__(self, name: str, description: FmuDescription, spec: Any = None) -> None:
        super().__init__(name, description)
        self._setup_solver(spec)

    def _instantiate(self):
        from fmpy.fmi3 import FMU3Model

        folder = extract_fmu(self.description.path)
        check_binary(self.description.path, folder, self.description.model_identifier, FMU3Model, 3, "Model Exchange")
        fmu = with_fmi2_names(FMU3Model)(guid=self.description.model_description.guid, unzipDirectory=folder,
                                          modelIdentifier=self.description.model_identifier, instanceName=self.name)
        try:
            fmu.instantiate(loggingOn=True, logMessage=self._on_log3)
        except Exception:
            fmu.freeLibrary()
            raise FmuLoadError(f"{self.description.path}: fmi3InstantiateModelExchange failed for component "
                               f"{self.name}: {self.last_messages() or 'the FMU logged nothing'}") from None
        return fmu


def model_exchange_component(name: str, description: FmuDescription, spec: Any = None):
    """The ME component of ``description``'s FMU (FMI 2.0 or 3.0), with ``spec``'s solver settings."""
    if description.fmi_major == 2:
        return ModelExchange2Component(name, description, spec)
    return ModelExchange3Component(name, description, spec)
