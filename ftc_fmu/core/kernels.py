"""Kernels: a block's math written once, run in Python and traced to C.

A :class:`KernelBlock` writes its equations as four methods over an ``ops`` argument::

    kernel_check(self, ops)            relations between parameters (ops.require)
    kernel_init(self, ops)             the initial state from the parameters
    kernel_outputs(self, ops)          every output from inputs, state and self.time
    kernel_advance(self, ops, t, h)    the state from t to t + h with the inputs valid at t

At run time the block calls them with :data:`~ftc_fmu.core.ops.FLOAT_OPS` (:mod:`ftc_fmu.core.ops`),
whose math functions are the native FMUs' own C code (:mod:`ftc_fmu.core.libm`: ``ops.exp`` is
``ftc_libm_exp`` of ftc_libm.c, musl's), so ``self`` is the block itself. To build a native FMU
the same methods are called with a symbolic ``ops`` and a namespace standing in for ``self``
(:mod:`ftc_fmu.core.trace`, :mod:`ftc_fmu.backends.native`): every operation is recorded and
written out as C that performs the same IEEE operations in the same order, which is why the native FMU agrees with the Python block bit for bit.

Rules a kernel follows (the tracer refuses anything else, naming the line):

* math through ``ops`` (``ops.exp``, ``ops.pow``, ``ops.min``/``ops.max``, ``ops.abs``); plain
  ``+ - * / %`` and comparisons are fine; ``%`` is Python's floor modulo in C as well;
* no Python ``if``/``and``/``or``/``min``/``max`` on values that depend on parameters, inputs or
  states: ``ops.where(c, a, b)`` (both evaluated), ``ops.cond(c, then, otherwise)`` (one branch
  evaluated, each a function without arguments), ``ops.logical_and/or/not``;
* loops whose count is a parameter: ``ops.fold(n, body, carry)``; loops over class constants
  (channel counts) are plain Python loops;
* the numbers of a ``NumberRows`` string parameter through ``ops.numbers(self.p)`` (``.rows``,
  ``.columns``, ``.cell(i, j)``, 0 outside);
* randomness only through ``ops.default_rng`` / ``ops.random`` / ``ops.standard_normal`` on a
  generator held in an attribute listed in :attr:`KernelBlock.kernel_rngs`;
* attributes written by a kernel are outputs or names listed in :attr:`KernelBlock.kernel_states`;
* a failure is ``ops.require(condition, template, *values, error=SomeError)``: the template is a
  ``str.format`` string with ``{}``, ``{:g}``, ``{:.Ng}``, ``{:.Nf}`` or ``{:.Ne}`` fields; ``error``
  is the exception class raised in Python (default :class:`KernelRequirementError`), whose name
  the native FMU writes in the same message. In ``kernel_check`` the message is prefixed with the
  block's name and raised as ``ParameterError``, as ``check_parameters`` always did.
"""

from __future__ import annotations

import os
from typing import Any, ClassVar, Dict, List, Optional, Sequence, Tuple

from .block import Block
from .errors import ParameterError
from .kernel_python import compile_kernels
from .ops import FLOAT_OPS, KernelRequirementError


class ContinuousState:
    """One continuous state of a plant: a kernel state integrated in time (Model Exchange).

    Parameters
    ----------
    name : str
        The kernel state (listed in ``kernel_states``) holding the value; also the FMI variable's
        name in a Model Exchange FMU (its derivative is ``der(<name>)``).
    unit : str
        Unit of the state.
    derivative_unit : str
        Unit of its time derivative.
    description : str
        What the state is.
    """

    __slots__ = ("name", "unit", "derivative_unit", "description")

    def __init__(self, name: str, unit: str, derivative_unit: str, description: str) -> None:
        self.name, self.unit, self.derivative_unit, self.description = name, unit, derivative_unit, description

    def __repr__(self) -> str:
        return f"ContinuousState({self.name!r}, {self.unit!r}, {self.derivative_unit!r}, {self.description!r})"


#: ``FTC_FMU_KERNELS=interpret`` runs kernels with :data:`FLOAT_OPS` instead of the generated
#: Python (slower; for stepping through a kernel in a debugger).
INTERPRET = os.environ.get("FTC_FMU_KERNELS", "") == "interpret"


class KernelBlock(Block):
    """A block whose math is written once as kernels (see the module docstring).

    At run time the kernels execute as Python generated from their trace
    (:mod:`ftc_fmu.core.kernel_python`), made once per class at its first instantiation:
    :meth:`compiled_check`, :meth:`compiled_init`, :meth:`compiled_outputs` and
    :meth:`compiled_advance`. ``Block.initialize``, ``update_outputs`` and ``advance`` are those
    functions themselves unless a subclass overrides them (e.g. for a Python-only option).

    Attributes
    ----------
    kernel_states : tuple of str
        Every attribute the kernels keep between calls besides parameters, inputs and outputs
        (integrator states, estimates, counters, modes): scalars.
    kernel_rngs : tuple of str
        Attributes holding a random generator made by ``ops.default_rng``.
    kernel_delay_lines : tuple of str
        Attributes holding a :class:`DelayLine` made by ``ops.delay_line()`` in ``kernel_init``.
    native_options : dict
        Parameter values the native FMU cannot run, ``{parameter: (allowed values, reason)}``;
        e.g. ``{"solver": (("rk4",), "scipy's solve_ivp runs in the Python FMU only")}``.
    continuous_states : tuple of ContinuousState
        A plant's states integrated in time, in the order of :meth:`kernel_derivatives` (kernel
        states). A block that declares them can also be built as a Model Exchange FMU.
    event_indicators : tuple of str
        What each value of :meth:`kernel_event_indicators` is (its sign change is a state event).
    """

    kernel_states: ClassVar[Tuple[str, ...]] = ()
    kernel_rngs: ClassVar[Tuple[str, ...]] = ()
    kernel_delay_lines: ClassVar[Tuple[str, ...]] = ()
    native_options: ClassVar[dict] = {}
    continuous_states: ClassVar[Tuple[ContinuousState, ...]] = ()
    event_indicators: ClassVar[Tuple[str, ...]] = ()

    def __new__(cls, **parameter_values: Any) -> "KernelBlock":
        # The class of the configuration's kernels is chosen here, before the instance exists:
        # CPython (3.11+) keeps an object's attributes inline only under the class that made it,
        # so an instance made by the generic class and switched later runs its kernels slower.
        specialized = cls._specialized_class_for(parameter_values)
        return object.__new__(specialized if specialized is not None else cls)

    @classmethod
    def _specialized_class_for(cls, parameter_values: Dict[str, Any]) -> Optional[type]:
        """The specialised class of the configuration ``parameter_values`` give (defaults for the
        rest); None where that is not known before construction (the instance then switches at
        :meth:`reset`, which also checks the values)."""
        if INTERPRET or "_generic_class" in cls.__dict__ or not cls._specializes():
            return None
        values = {p.name: p.default for p in cls.parameters}
        try:
            for name, value in parameter_values.items():
                values[name] = cls._parameter_by_name[name].check(value, cls.name)
        except Exception:  # an unknown name or an invalid value: __init__ raises the block's own error
            return None
        return cls._specialized_class(values)

    @classmethod
    def _specializes(cls) -> bool:
        return bool(cls.configuration_parameters()) or (
            cls.interprets_kernels.__func__ is not KernelBlock.interprets_kernels.__func__)

    @classmethod
    def interprets_kernels(cls, values: Dict[str, Any]) -> bool:
        """True where the parameter ``values`` (by name) need the kernels run as written, with
        :data:`FLOAT_OPS`, instead of the Python generated from their trace: e.g. where the
        generated code holds a table of the default parameters as constants and ``values`` give
        another. Override it for such a block (its native FMU refuses those values,
        :attr:`native_options`); the default is False."""
        return False

    @classmethod
    def _specialized_class(cls, values: Dict[str, Any]) -> type:
        """The generic class ``cls``'s subclass for the parameter ``values`` (by name): its kernels
        generated for the configuration they give (see :meth:`configuration_parameters`), or
        interpreted (:meth:`interprets_kernels`); made once per configuration."""
        names = cls.configuration_parameters()
        interpreted = cls.interprets_kernels(values)
        key = (*(values[n] for n in names), interpreted)
        cache = cls.__dict__.get("_specialized")
        if cache is None:
            cache = {}
            cls._specialized = cache
        specialized = cache.get(key)
        if specialized is None:
            specialized = type(cls.__name__, (cls,), {"__module__": cls.__module__, "__qualname__": cls.__qualname__,
                                                      "_generic_class": cls, "name": cls.name})
            _install_compiled_kernels(specialized, cls, {n: values[n] for n in names}, interpreted)
            cache[key] = specialized
        return specialized

    def __init__(self, **parameter_values: Any) -> None:
        cls = type(self)
        # a block with a configuration gets its kernels per configuration (at reset); the others once
        if "compiled_advance" not in cls.__dict__ and (INTERPRET or not cls._specializes()):
            _install_compiled_kernels(cls)
        super().__init__(**parameter_values)

    # ------------------------------------------------------------------ specialisation
    # A block's configuration (its fixed choice and Boolean parameters: effects, activations,
    # solvers, shapes) does not change during a run. The kernels are therefore generated once per
    # configuration with those parameters as constants: branches they decide are resolved when the
    # Python is generated, so a block computes only what its configuration needs. The operations
    # that remain are the ones the (generic) native FMU performs, in the same order.
    @classmethod
    def configuration_parameters(cls) -> Tuple[str, ...]:
        """The parameters the generated Python is specialised on: fixed choices and Booleans."""
        generic = cls.__dict__.get("_generic_class", cls)
        return tuple(p.name for p in generic.parameters
                     if not p.tunable and (p.kind is bool or (p.choices is not None and p.kind in (str, int))))

    def _select_kernels(self) -> None:
        """Switch this block to the class of its configuration's generated kernels."""
        if INTERPRET:
            return
        generic = type(self).__dict__.get("_generic_class", type(self))
        if not generic._specializes():
            return
        specialized = generic._specialized_class({p.name: getattr(self, p.name) for p in generic.parameters})
        if type(self) is not specialized:
            # a configuration changed after construction (e.g. by an FMU's importer). CPython (3.11+)
            # keeps attributes inline only under the class that made the object; under another
            # class every attribute access takes the slow path (2.5x): a plain dict of its own is
            # faster (about 1.3x the inline speed for a near-empty block)
            self.__class__ = specialized
            self.__dict__ = dict(self.__dict__)

    def reset(self, start_time: float = 0.0) -> None:
        self._select_kernels()
        super().reset(start_time)

    def set_parameter(self, name: str, value: Any) -> None:
        super().set_parameter(name, value)
        if "_generic_class" in type(self).__dict__ and name in type(self).configuration_parameters():
            self._select_kernels()

    def set_state(self, state: Dict[str, Any]) -> None:
        super().set_state(state)
        if "_generic_class" in type(self).__dict__:
            self._select_kernels()

    def kernel_check(self, ops: Any) -> None:
        """Relations between parameters: ``ops.require(condition, template, *values)``."""

    def kernel_init(self, ops: Any) -> None:
        """Set every kernel state from the parameters at ``self.time``."""

    def kernel_outputs(self, ops: Any) -> None:
        """Assign every output from the inputs, the kernel states and ``self.time``."""

    def kernel_advance(self, ops: Any, t: float, h: float) -> None:
        """Advance the kernel states from ``t`` to ``t + h`` (s) with the inputs valid at ``t``."""

    # ------------------------------------------------------------------ Model Exchange (plants)
    # A plant's right-hand side is one kernel: the co-simulation step (kernel_advance) integrates
    # it with ftc_fmu.core.integrators.rk4_ops, and a Model Exchange FMU hands it to the importer's
    # solver (fmi2GetDerivatives / fmi3GetContinuousStateDerivatives).
    def kernel_derivatives(self, ops: Any, t: Any, x: Sequence[Any]) -> Sequence[Any]:
        """``dx/dt`` at time ``t`` and continuous state ``x`` (order of :attr:`continuous_states`),
        the inputs at their present values."""
        raise NotImplementedError(f"{type(self).__name__} declares no right-hand side (kernel_derivatives)")

    def kernel_event_indicators(self, ops: Any, t: Any, x: Sequence[Any]) -> Sequence[Any]:
        """Values whose sign changes where the right-hand side switches (one per :attr:`event_indicators`)."""
        return ()

    def kernel_substeps(self, ops: Any, h: Any) -> Any:
        """The number of RK4 sub-steps ``kernel_advance`` takes over a step of ``h`` seconds."""
        raise NotImplementedError(f"{type(self).__name__} declares no RK4 sub-step count (kernel_substeps)")

    def rk4_substeps(self, h: float) -> int:
        """:meth:`kernel_substeps` on floats: how many :func:`~ftc_fmu.core.integrators.rk4_ops` steps
        the co-simulation step of ``h`` seconds takes."""
        return int(self.kernel_substeps(FLOAT_OPS, h))

    def kernel_me_inputs(self, ops: Any) -> None:
        """Before a Model Exchange FMU evaluates its outputs: make the kernel states that hold inputs
        over a co-simulation step (e.g. the half-car's held forces) those of the present inputs."""

    def kernel_event_update(self, ops: Any, t: Any) -> None:
        """At an event of a Model Exchange FMU: update discrete kernel states (latched flags)."""

    def continuous_state_values(self) -> Tuple[float, ...]:
        """The present values of :attr:`continuous_states` (floats)."""
        return tuple(getattr(self, s.name) for s in self.continuous_states)

    def derivatives_at(self, t: float, x: Sequence[float]) -> List[float]:
        """:meth:`kernel_derivatives` on floats (e.g. for ``scipy.integrate.solve_ivp``)."""
        return [float(v) for v in self.kernel_derivatives(FLOAT_OPS, t, tuple(float(v) for v in x))]

    def event_indicators_at(self, t: float, x: Sequence[float]) -> List[float]:
        """:meth:`kernel_event_indicators` on floats."""
        return [float(v) for v in self.kernel_event_indicators(FLOAT_OPS, t, tuple(float(v) for v in x))]

    # The kernels a Model Exchange FMU adds (traced by ftc_fmu.backends.native.codegen): each writes its
    # results into the kernel states _me_der_<k> / _me_ind_<k> that the ME model appends.
    def me_kernel_outputs(self, ops: Any) -> None:
        self.kernel_me_inputs(ops)
        self.kernel_outputs(ops)

    def me_kernel_derivatives(self, ops: Any, t: Any) -> None:
        x = tuple(getattr(self, s.name) for s in self.continuous_states)
        for k, value in enumerate(self.kernel_derivatives(ops, t, x)):
            setattr(self, f"_me_der_{k}", value)

    def me_kernel_event_indicators(self, ops: Any, t: Any) -> None:
        x = tuple(getattr(self, s.name) for s in self.continuous_states)
        for k, value in enumerate(self.kernel_event_indicators(ops, t, x)):
            setattr(self, f"_me_ind_{k}", value)

    def me_kernel_event_update(self, ops: Any, t: Any) -> None:
        self.kernel_event_update(ops, t)

    # The generated functions (replaced per class by _install_compiled_kernels).
    def compiled_check(self) -> None:
        self.kernel_check(FLOAT_OPS)

    def compiled_init(self) -> None:
        self.kernel_init(FLOAT_OPS)

    def compiled_outputs(self) -> None:
        self.kernel_outputs(FLOAT_OPS)

    def compiled_advance(self, t: float, h: float) -> None:
        self.kernel_advance(FLOAT_OPS, t, h)

    # ------------------------------------------------------------------ the Block interface
    def check_parameters(self) -> None:
        try:
            self.compiled_check()
        except KernelRequirementError as exc:
            raise ParameterError(f"{self.name}: {exc}") from None

    def initialize(self) -> None:
        self.compiled_init()

    def update_outputs(self) -> None:
        self.compiled_outputs()

    def advance(self, t: float, h: float) -> None:
        self.compiled_advance(t, h)


def _install_compiled_kernels(cls: type, traced: Optional[type] = None,
                              constants: Optional[Dict[str, Any]] = None, interpreted: bool = False) -> None:
    """Generate the kernel functions of ``traced`` (default ``cls``) with ``constants`` for some
    parameters, and make them ``cls``'s methods (``interpreted``: the kernels called with
    :data:`FLOAT_OPS` instead)."""
    if INTERPRET or interpreted:
        functions = {name: getattr(KernelBlock, "compiled_" + name.split("_", 1)[1])
                     for name in ("kernel_check", "kernel_init", "kernel_outputs", "kernel_advance")}
    else:
        functions = compile_kernels(traced or cls, constants)
    for method, function in functions.items():
        suffix = method.split("_", 1)[1]
        setattr(cls, "compiled_" + suffix, function)
        block_method = {"init": "initialize", "outputs": "update_outputs", "advance": "advance"}.get(suffix)
        if block_method is None:
            continue
        current = getattr(traced or cls, block_method)
        if current is getattr(KernelBlock, block_method) or getattr(current, "generated_kernel", False):
            function.generated_kernel = True
            setattr(cls, block_method, function)
