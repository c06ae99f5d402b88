"""The float runtime of kernels: :data:`FLOAT_OPS`, the ``ops`` a kernel runs with in Python.

A kernel (:mod:`ftc_fmu.core.kernels`) does its math through an ``ops`` argument. At run time that
is :data:`FLOAT_OPS`, whose math functions are the native FMUs' own C code (:mod:`ftc_fmu.core.libm`:
``exp`` is ``ftc_libm_exp`` of ftc_libm.c, musl's; the platform's C library is not used); to
build a native FMU the same kernel is called with the symbolic twin
(:class:`ftc_fmu.core.trace.SymbolicOps`), which records every operation to be written out as C.
Besides the math, this module holds what the float runtime needs: the transport-delay buffer
(:class:`DelayLine`), the error a failed ``ops.require`` raises (:class:`KernelRequirementError`)
and how its message quotes values (:func:`requirement_message`).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence, Tuple

import numpy as np

from .errors import FtcFmuError, shown
from .libm import FUNCTIONS as _libm
from .numbers import Numbers, parse_numbers
from .rng import make_rng


class DelayLine:
    """The inputs of the last :attr:`CAPACITY` pushes, for a transport delay (``ops.delay_*``).

    The value pushed ``n`` pushes ago is ``read(n)``; plain data, copied with the block's state.
    """

    CAPACITY = 65536

    __slots__ = ("values", "count")

    def __init__(self) -> None:
        self.values: list = []
        self.count = 0

    def push(self, value: float) -> None:
        if len(self.values) < self.CAPACITY:
            self.values.append(value)
        else:
            self.values[self.count % self.CAPACITY] = value
        self.count += 1

    def read(self, n: int) -> float:
        """The value pushed ``n`` pushes ago (``1 <= n <= min(count, CAPACITY)``), else 0.0."""
        n = int(n)
        if n < 1 or n > self.count or n > self.CAPACITY:
            return 0.0
        return self.values[(self.count - n) % self.CAPACITY]

    def __getstate__(self):
        return {"values": list(self.values), "count": self.count}

    def __setstate__(self, state) -> None:
        self.values, self.count = list(state["values"]), state["count"]

    def __deepcopy__(self, memo):
        copy = DelayLine()
        copy.values, copy.count = list(self.values), self.count
        return copy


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


class _ShownText(str):
    """A string value of a requirement message: ``{!r}`` shows it as the native runtime does."""

    def __repr__(self) -> str:
        return shown(str(self))


def requirement_message(template: str, values: Sequence[Any]) -> str:
    """``template.format(*values)``, string values quoted by ``{!r}`` as :func:`~ftc_fmu.core.errors.shown`."""
    return template.format(*(_ShownText(v) if isinstance(v, str) else v for v in values))


def _require(condition: Any, template: str, *values: Any, error: type = None) -> None:
    if not condition:
        raise (error or KernelRequirementError)(requirement_message(template, values))


def _round(x: float) -> int:
    return round(x)


def _index(values: Sequence[Any], i: Any) -> Any:
    return values[int(i)]


class FloatOps:
    """The run-time backend of kernels: Python floats and the native runtime's math functions.

    Every function here has a symbolic twin in :class:`ftc_fmu.core.trace.SymbolicOps` that emits the
    call of the same C function (ftc_libm.c, :mod:`ftc_fmu.core.libm`), so that the two agree bit
    for bit; the exact ones (sqrt, floor, ceil, copysign) are the math module's.
    """

    symbolic = False
    pi = math.pi
    inf = math.inf

    sin = staticmethod(_libm.sin)
    cos = staticmethod(_libm.cos)
    tan = staticmethod(_libm.tan)
    asin = staticmethod(_libm.asin)
    acos = staticmethod(_libm.acos)
    atan = staticmethod(_libm.atan)
    atan2 = staticmethod(_libm.atan2)
    sinh = staticmethod(_libm.sinh)
    cosh = staticmethod(_libm.cosh)
    tanh = staticmethod(_libm.tanh)
    exp = staticmethod(_libm.exp)
    expm1 = staticmethod(_libm.expm1)
    log = staticmethod(_libm.log)
    log1p = staticmethod(_libm.log1p)
    sqrt = staticmethod(math.sqrt)
    floor = staticmethod(math.floor)
    ceil = staticmethod(math.ceil)
    pow = staticmethod(_libm.pow)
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

    @staticmethod
    def is_one_of(value: Any, choices: Sequence[Any]) -> bool:
        """``value in choices``: for a string parameter, one of several of its choices."""
        return value in choices

    # ------------------------------------------------------------------ transport delay
    @staticmethod
    def delay_line() -> DelayLine:
        """A new, empty delay line (assign it to an attribute listed in ``kernel_delay_lines``)."""
        return DelayLine()

    @staticmethod
    def delay_push(line: DelayLine, value: float) -> None:
        line.push(value)

    @staticmethod
    def delay_read(line: DelayLine, n: Any) -> float:
        return line.read(n)

    @staticmethod
    def delay_count(line: DelayLine) -> int:
        return line.count

    @staticmethod
    def numbers(value: Any) -> Numbers:
        """The parsed numbers (:class:`~ftc_fmu.core.numbers.Numbers`) of a ``NumberRows`` parameter's text."""
        return value if isinstance(value, Numbers) else parse_numbers(value)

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
        """One ``rng.standard_normal()`` draw (numpy's ziggurat with the native runtime's exp and log1p)."""
        return _libm.standard_normal(rng)


#: The backend kernels run with in Python.
FLOAT_OPS = FloatOps()
