"""Kernels: a block's math written once, run in Python and traced to C.

A :class:`KernelBlock` writes its equations as four methods over an ``ops`` argument::

    kernel_check(self, ops)            relations between parameters (ops.require)
    kernel_init(self, ops)             the initial state from the parameters
    kernel_outputs(self, ops)          every output from inputs, state and self.time
    kernel_advance(self, ops, t, h)    the state from t to t + h with the inputs valid at t

At run time the block calls them with :data:`FLOAT_OPS`, whose functions are the C library's
(``math.exp`` is libm's ``exp``), so ``self`` is the block itself. To build a native FMU the same
methods are called with a symbolic ``ops`` and a namespace standing in for ``self`` (see
``ftc_fmu.native``): every operation is recorded and written out as C that performs the same IEEE
operations in the same order, which is why the native FMU agrees with the Python block bit for bit.

Rules a kernel follows (the tracer refuses anything else, naming the line):

* math through ``ops`` (``ops.exp``, ``ops.pow``, ``ops.min``/``ops.max``, ``ops.abs``); plain
  ``+ - * / %`` and comparisons are fine; ``%`` is Python's floor modulo in C as well;
* no Python ``if``/``and``/``or``/``min``/``max`` on values that depend on parameters, inputs or
  states: ``ops.where(c, a, b)`` (both evaluated), ``ops.cond(c, then, otherwise)`` (one branch
  evaluated, each a function without arguments), ``ops.logical_and/or/not``;
* loops whose count is a parameter: ``ops.fold(n, body, carry)``; loops over class constants
  (channel counts) are plain Python loops;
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

import math
from typing import Any, Callable, ClassVar, Sequence, Tuple

import numpy as np

from .block import Block
from .errors import FtcFmuError, ParameterError
from .rng import make_rng


class KernelRequirementError(FtcFmuError, ValueError):
    """An ``ops.require`` condition of a kernel does not hold (message from the kernel's template)."""


def _where(condition: Any, if_true: Any, if_false: Any) -> Any:
    return if_true if condition else if_false


def _cond(condition: Any, then: Callable[[], Any], otherwise: Callable[[], Any]) -> Any:
    return then() if condition else otherwise()


def _fold(count: int, body: Callable[..., Tuple[Any, ...]], carry: Tuple[Any, ...]) -> Tuple[Any, ...]:
    for j in range(int(count)):
        carry = body(j, *carry)
    return carry


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def _require(condition: Any, template: str, *values: Any, error: type = None) -> None:
    if not condition:
        raise (error or KernelRequirementError)(template.format(*values))


def _round(x: float) -> int:
    return round(x)


def _index(values: Sequence[Any], i: Any) -> Any:
    return values[int(i)]


class FloatOps:
    """The run-time backend of kernels: Python floats and the C library's math functions.

    Every function here has a symbolic twin in ``ftc_fmu.native.trace.SymbolicOps`` that emits the
    same C library call, so that the two agree bit for bit.
    """

    symbolic = False
    pi = math.pi
    inf = math.inf

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    tan = staticmethod(math.tan)
    asin = staticmethod(math.asin)
    acos = staticmethod(math.acos)
    atan = staticmethod(math.atan)
    atan2 = staticmethod(math.atan2)
    sinh = staticmethod(math.sinh)
    cosh = staticmethod(math.cosh)
    tanh = staticmethod(math.tanh)
    exp = staticmethod(math.exp)
    expm1 = staticmethod(math.expm1)
    log = staticmethod(math.log)
    log1p = staticmethod(math.log1p)
    sqrt = staticmethod(math.sqrt)
    floor = staticmethod(math.floor)
    ceil = staticmethod(math.ceil)
    pow = staticmethod(math.pow)
    copysign = staticmethod(math.copysign)
    abs = staticmethod(abs)
    #: Python's ``min(a, b)``/``max(a, b)``: ``b if b < a else a`` (C: the same comparison).
    min = staticmethod(min)
    max = staticmethod(max)
    sign = staticmethod(_sign)
    round = staticmethod(_round)
    where = staticmethod(_where)
    cond = staticmethod(_cond)
    fold = staticmethod(_fold)
    require = staticmethod(_require)
    index = staticmethod(_index)

    @staticmethod
    def logical_and(a: Any, b: Any) -> bool:
        return bool(a) and bool(b)

    @staticmethod
    def logical_or(a: Any, b: Any) -> bool:
        return bool(a) or bool(b)

    @staticmethod
    def logical_not(a: Any) -> bool:
        return not a

    @staticmethod
    def isfinite(x: float) -> bool:
        return math.isfinite(x)

    # ------------------------------------------------------------------ randomness
    @staticmethod
    def default_rng(seed: Any, *more: Any) -> np.random.Generator:
        """``numpy.random.default_rng(seed)``, or ``default_rng([seed, *more])`` when more are given."""
        if more:
            return np.random.default_rng([int(seed), *(int(m) for m in more)])
        return make_rng(int(seed))

    @staticmethod
    def random(rng: np.random.Generator) -> float:
        """One ``rng.random()`` draw in [0, 1)."""
        return rng.random()

    @staticmethod
    def standard_normal(rng: np.random.Generator) -> float:
        """One ``rng.standard_normal()`` draw."""
        return float(rng.standard_normal())


#: The backend kernels run with in Python.
FLOAT_OPS = FloatOps()


class KernelBlock(Block):
    """A block whose math is written once as kernels (see the module docstring).

    Attributes
    ----------
    kernel_states : tuple of str
        Every attribute the kernels keep between calls besides parameters, inputs and outputs
        (integrator states, estimates, counters, modes): scalars.
    kernel_rngs : tuple of str
        Attributes holding a random generator made by ``ops.default_rng``.
    native_options : dict
        Parameter values the native FMU cannot run, ``{parameter: (allowed values, reason)}``;
        e.g. ``{"solver": (("rk4",), "scipy's solve_ivp runs in the Python FMU only")}``.
    """

    kernel_states: ClassVar[Tuple[str, ...]] = ()
    kernel_rngs: ClassVar[Tuple[str, ...]] = ()
    native_options: ClassVar[dict] = {}

    def kernel_check(self, ops: Any) -> None:
        """Relations between parameters: ``ops.require(condition, template, *values)``."""

    def kernel_init(self, ops: Any) -> None:
        """Set every kernel state from the parameters at ``self.time``."""

    def kernel_outputs(self, ops: Any) -> None:
        """Assign every output from the inputs, the kernel states and ``self.time``."""

    def kernel_advance(self, ops: Any, t: float, h: float) -> None:
        """Advance the kernel states from ``t`` to ``t + h`` (s) with the inputs valid at ``t``."""

    # ------------------------------------------------------------------ the Block interface
    def check_parameters(self) -> None:
        try:
            self.kernel_check(FLOAT_OPS)
        except KernelRequirementError as exc:
            raise ParameterError(f"{self.name}: {exc}") from None

    def initialize(self) -> None:
        self.kernel_init(FLOAT_OPS)

    def update_outputs(self) -> None:
        self.kernel_outputs(FLOAT_OPS)

    def advance(self, t: float, h: float) -> None:
        self.kernel_advance(FLOAT_OPS, t, h)
