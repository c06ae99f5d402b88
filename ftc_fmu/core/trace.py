"""Tracing kernels: run a block's kernel methods on symbols and record every operation.

:class:`SymbolicOps` is the twin of :class:`ftc_fmu.core.kernels.FloatOps`: the same functions,
but each builds a :class:`Node` of a graph instead of computing a float. :class:`TraceNamespace`
stands in for the block's ``self``: reading a parameter, input, output or kernel state gives a
node that loads it; writing an output or state records a store. The recorded kernel is a tree of
:class:`Region` s (a body with nested branches and loops) that :mod:`ftc_fmu.backends.native.emit_c` writes
out as C, one IEEE operation per statement, in the order Python performed them.

Anything a kernel does that C could not repeat exactly (a Python ``if`` on a traced value,
``min``/``max`` of traced values, ``float(x)``) raises :class:`TraceError` naming the kernel line.
"""

from __future__ import annotations

import inspect
import math
import sys
import traceback
import types
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from .errors import FtcFmuError
from .libm import FUNCTIONS as _libm


class TraceError(FtcFmuError, TypeError):
    """A kernel did something that cannot be traced to C (the message names the line)."""


def _kernel_line() -> str:
    """``file:line`` of the innermost frame outside this module (the kernel's line)."""
    for frame in reversed(traceback.extract_stack()):
        if frame.filename != __file__:
            return f"{frame.filename}:{frame.lineno}: {frame.line}"
    return "?"


# ---------------------------------------------------------------------------- the graph
class Node:
    """One value of the traced graph (a C ``double``), with Python's operators.

    Attributes
    ----------
    op : str
        The operation (``"+"``, ``"call"``, ``"load"``, ``"const"``, ...).
    args : tuple
        Operand nodes (and, for some ops, plain data such as a function name).
    region : Region
        Where the node was created; it may be used there and in regions nested inside.
    choices : tuple of str, optional
        For a string parameter: its choices (the node's value is the index of the choice).
    integer : bool
        True where the value is an integer parameter (formatting of messages).
    """

    __slots__ = ("op", "args", "region", "choices", "integer", "name", "live", "__weakref__")

    def __init__(self, op: str, args: tuple, region: "Region", choices: Optional[tuple] = None,
                 integer: bool = False) -> None:
        self.op = op
        self.args = args
        self.region = region
        self.choices = choices
        self.integer = integer
        self.name = ""
        self.live = False
        region.body.append(self)

    # -- Python semantics that C cannot repeat
    def __bool__(self) -> bool:
        raise TraceError(f"a Python if/and/or/not/min/max on a traced value; use ops.where, ops.cond, "
                         f"ops.logical_and/or/not or ops.min/max instead, at {_kernel_line()}")

    def __float__(self) -> float:
        raise TraceError(f"float() of a traced value; keep it symbolic, at {_kernel_line()}")

    def __int__(self) -> int:
        raise TraceError(f"int() of a traced value; use ops.round/ops.floor, at {_kernel_line()}")

    __index__ = __int__

    def __hash__(self) -> int:
        return id(self)

    def __repr__(self) -> str:
        return f"<Node {self.op} #{id(self) & 0xffff:x}>"

    # -- arithmetic
    def __add__(self, other): return _binary("+", self, other)
    def __radd__(self, other): return _binary("+", other, self)
    def __sub__(self, other): return _binary("-", self, other)
    def __rsub__(self, other): return _binary("-", other, self)
    def __mul__(self, other): return _binary("*", self, other)
    def __rmul__(self, other): return _binary("*", other, self)
    def __truediv__(self, other): return _binary("/", self, other)
    def __rtruediv__(self, other): return _binary("/", other, self)
    def __mod__(self, other): return _binary("%", self, other)
    def __rmod__(self, other): return _binary("%", other, self)
    def __pow__(self, other): return _call("pow", self, other)
    def __rpow__(self, other): return _call("pow", other, self)
    def __neg__(self): return _unary("neg", self)
    def __pos__(self): return self
    def __abs__(self): return _call("fabs", self)
    def __round__(self, ndigits=None):
        if ndigits is not None:
            raise TraceError(f"round(x, ndigits) cannot be traced, at {_kernel_line()}")
        return _call("rint", self)

    # -- comparisons (values 1.0 / 0.0)
    def __lt__(self, other): return _compare("<", self, other)
    def __le__(self, other): return _compare("<=", self, other)
    def __gt__(self, other): return _compare(">", self, other)
    def __ge__(self, other): return _compare(">=", self, other)
    def __eq__(self, other): return _compare("==", self, other)  # type: ignore[override]
    def __ne__(self, other): return _compare("!=", self, other)  # type: ignore[override]


@dataclass(eq=False)
class Region:
    """A straight-line body of nodes and statements (kernel body, branch or loop body)."""

    parent: Optional["Region"]
    owner: Any = None  # the CondStatement or FoldStatement this region belongs to
    body: List[Any] = field(default_factory=list)

    def encloses(self, other: "Region") -> bool:
        """True if ``other`` is this region or nested inside it."""
        region: Optional[Region] = other
        while region is not None:
            if region is self:
                return True
            region = region.parent
        return False


@dataclass(eq=False)
class Store:
    """``slot = value`` at this point of the body (slot: ``("v", index)``, ``("s", index)``)."""

    slot: Tuple[str, int]
    value: Any
    name: str
    live: bool = True


@dataclass(eq=False)
class Require:
    """Fail with a formatted message unless ``condition`` holds."""

    condition: Any
    template: str
    values: Tuple[Any, ...]
    error: str
    region: Optional[Region] = None
    error_class: Optional[type] = None
    live: bool = True


@dataclass(eq=False)
class SeedRng:
    """Seed generator slot ``rng`` from ``seed`` (and more entropy words)."""

    rng: int
    seeds: Tuple[Any, ...]
    live: bool = True


@dataclass(eq=False)
class CondStatement:
    """``if (condition) {then} else {otherwise}``, each branch assigning ``results``."""

    condition: Any
    then: Region
    otherwise: Region
    then_values: Tuple[Any, ...] = ()
    otherwise_values: Tuple[Any, ...] = ()
    results: Tuple[Node, ...] = ()
    live: bool = False


@dataclass(eq=False)
class FoldStatement:
    """``for (j = 0; j < count; ++j) {body; carry = next}``."""

    count: Any
    index: Optional[Node]
    body: Region
    initial: Tuple[Any, ...] = ()
    carries: Tuple[Node, ...] = ()
    next_values: Tuple[Any, ...] = ()
    live: bool = False


class NumbersRef:
    """What ``ops.numbers(...)`` gives while tracing: the parsed rows of a string parameter."""

    def __init__(self, node: Node) -> None:
        self.node = node

    @property
    def rows(self) -> Node:
        return Node("numbers_rows", (self.node,), _tracer().region)

    @property
    def columns(self) -> Node:
        return Node("numbers_columns", (self.node,), _tracer().region)

    def cell(self, i: Any, j: Any) -> Node:
        return Node("numbers_cell", (self.node, _operand(i), _operand(j)), _tracer().region)


class DelayRef:
    """A delay line held in slot ``index`` (what reading a ``kernel_delay_lines`` attribute gives)."""

    def __init__(self, index: int, name: str) -> None:
        self.index = index
        self.name = name


class NewDelayLine:
    """What ``ops.delay_line()`` gives while tracing: assign it to a ``kernel_delay_lines`` attribute."""


@dataclass(eq=False)
class DelayReset:
    """Empty delay line ``line``."""

    line: int
    live: bool = True


@dataclass(eq=False)
class DelayPush:
    """Push ``value`` into delay line ``line``."""

    line: int
    value: Any
    region: Optional[Region] = None
    live: bool = True


class RngRef:
    """A generator held in slot ``index`` (what reading a ``kernel_rngs`` attribute gives)."""

    def __init__(self, index: int, name: str) -> None:
        self.index = index
        self.name = name

    def __getattr__(self, name: str):
        raise TraceError(f"generator {self.name!r}: use ops.random({self.name}) or ops.standard_normal(...) "
                         f"instead of .{name}, at {_kernel_line()}")


class RngSeed:
    """What ``ops.default_rng(...)`` gives while tracing: assign it to a ``kernel_rngs`` attribute."""

    def __init__(self, seeds: Tuple[Any, ...]) -> None:
        self.seeds = seeds


# ---------------------------------------------------------------------------- the recorder
class Tracer:
    """Holds the region being recorded; one per traced kernel."""

    current: Optional["Tracer"] = None

    def __init__(self) -> None:
        self.root = Region(None)
        self.region = self.root

    def __enter__(self) -> "Tracer":
        if Tracer.current is not None:
            raise RuntimeError("kernels are traced one at a time")
        Tracer.current = self
        return self

    def __exit__(self, *exc: Any) -> None:
        Tracer.current = None


def _tracer() -> Tracer:
    if Tracer.current is None:
        raise TraceError("a traced value was used outside the kernel that made it")
    return Tracer.current


def _operand(value: Any) -> Any:
    """A node, or a Python number kept as a constant (bools become 1.0/0.0)."""
    if isinstance(value, Node):
        tracer = _tracer()
        if not value.region.encloses(tracer.region):
            raise TraceError(f"a value computed inside an ops.cond branch or ops.fold body is used outside it; "
                             f"return it from the branch/body instead, at {_kernel_line()}")
        return value
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        if isinstance(value, int) and abs(value) > 2**53:
            raise TraceError(f"integer constant {value} is not exact as a double, at {_kernel_line()}")
        return value  # Python's type is kept: generated Python computes with it as the block does
    if hasattr(value, "dtype") and getattr(value, "shape", None) == ():  # numpy scalar
        return float(value)
    raise TraceError(f"{type(value).__name__} value {value!r} cannot be traced (numbers only), at {_kernel_line()}")


def _binary(op: str, a: Any, b: Any) -> Node:
    return Node(op, (_operand(a), _operand(b)), _tracer().region)


def _unary(op: str, a: Any) -> Node:
    return Node(op, (_operand(a),), _tracer().region)


def _call(function: str, *args: Any) -> Node:
    return Node("call", (function, *(_operand(a) for a in args)), _tracer().region)


def _choice_code(node: Node, other: Any) -> Any:
    if isinstance(other, str):
        if node.choices is None:
            raise TraceError(f"comparison of a number with the string {other!r}, at {_kernel_line()}")
        if other not in node.choices:
            raise TraceError(f"{other!r} is not one of the choices {node.choices}, at {_kernel_line()}")
        return node.choices.index(other)
    return other


def _compare(op: str, a: Any, b: Any) -> Node:
    if isinstance(a, Node) and a.choices is not None:
        b = _choice_code(a, b)
    if isinstance(b, Node) and b.choices is not None:
        a = _choice_code(b, a)
    return Node(op, (_operand(a), _operand(b)), _tracer().region)


def _remove(body: List[Any], item: Any) -> None:
    """Remove ``item`` from ``body`` by identity (``==`` on nodes builds a comparison)."""
    for position in range(len(body) - 1, -1, -1):
        if body[position] is item:
            del body[position]
            return
    raise ValueError("item not in body")


#: Operations whose value is a bool in Python (and 0/1 in C).
_BOOLEAN_OPS = ("<", "<=", ">", ">=", "==", "!=", "&&", "||", "!", "one_of")


def _truth(value: Any) -> Any:
    """``value`` as a Boolean: a comparison or logical node as it is, anything else compared with 0."""
    if isinstance(value, Node) and value.op in _BOOLEAN_OPS:
        return value
    return _compare("!=", value, 0)


def _is_constant(value: Any) -> bool:
    return not isinstance(value, Node)


class SymbolicOps:
    """The tracing backend: every function of :class:`~ftc_fmu.core.kernels.FloatOps`, on nodes.

    Functions of Python numbers only are computed in Python (they are constants of the kernel),
    with the functions the C code calls (:mod:`ftc_fmu.core.libm`), so that the C code sees
    exactly the value Python computed.
    """

    symbolic = True
    pi = math.pi
    inf = math.inf

    def __getattr__(self, name: str):
        raise TraceError(f"ops.{name} does not exist; see ftc_fmu.core.kernels.FloatOps, at {_kernel_line()}")

    @staticmethod
    def _math(name: str, python: Callable[..., float], *args: Any) -> Any:
        if all(_is_constant(a) for a in args):
            return python(*args)
        return _call(name, *args)

    def sin(self, x): return self._math("sin", _libm.sin, x)
    def cos(self, x): return self._math("cos", _libm.cos, x)
    def tan(self, x): return self._math("tan", _libm.tan, x)
    def asin(self, x): return self._math("asin", _libm.asin, x)
    def acos(self, x): return self._math("acos", _libm.acos, x)
    def atan(self, x): return self._math("atan", _libm.atan, x)
    def atan2(self, y, x): return self._math("atan2", _libm.atan2, y, x)
    def sinh(self, x): return self._math("sinh", _libm.sinh, x)
    def cosh(self, x): return self._math("cosh", _libm.cosh, x)
    def tanh(self, x): return self._math("tanh", _libm.tanh, x)
    def exp(self, x): return self._math("exp", _libm.exp, x)
    def expm1(self, x): return self._math("expm1", _libm.expm1, x)
    def log(self, x): return self._math("log", _libm.log, x)
    def log1p(self, x): return self._math("log1p", _libm.log1p, x)
    def sqrt(self, x): return self._math("sqrt", math.sqrt, x)
    def floor(self, x): return self._math("floor", math.floor, x)
    def ceil(self, x): return self._math("ceil", math.ceil, x)
    def pow(self, x, y): return self._math("pow", _libm.pow, x, y)
    def copysign(self, x, y): return self._math("copysign", math.copysign, x, y)
    def abs(self, x): return self._math("fabs", abs, x)
    def min(self, a, b): return self._math("ftc_min", min, a, b)
    def max(self, a, b): return self._math("ftc_max", max, a, b)
    def round(self, x): return self._math("rint", round, x)

    def sign(self, x):
        return self._math("ftc_sign", lambda v: 1.0 if v > 0 else (-1.0 if v < 0 else 0.0), x)

    def isfinite(self, x):
        return self._math("ftc_isfinite", math.isfinite, x)

    def logical_and(self, a, b):
        if _is_constant(a) and _is_constant(b):
            return bool(a) and bool(b)
        for x, y in ((a, b), (b, a)):  # one side known: the result is known, or the other side
            if _is_constant(x):
                return _truth(y) if x else False
        return _binary("&&", a, b)

    def logical_or(self, a, b):
        if _is_constant(a) and _is_constant(b):
            return bool(a) or bool(b)
        for x, y in ((a, b), (b, a)):
            if _is_constant(x):
                return True if x else _truth(y)
        return _binary("||", a, b)

    def logical_not(self, a):
        if _is_constant(a):
            return not a
        return _unary("!", a)

    def where(self, condition, if_true, if_false):
        if _is_constant(condition):
            return if_true if condition else if_false
        return Node("where", (_operand(condition), _operand(if_true), _operand(if_false)), _tracer().region)

    def index(self, values: Sequence[Any], i: Any):
        """``values[i]`` for a tuple of constants (a C table) and a traced index."""
        if _is_constant(i):
            return values[int(i)]
        if not all(_is_constant(v) for v in values):
            raise TraceError(f"ops.index needs a table of constants, at {_kernel_line()}")
        return Node("index", (tuple(values), _operand(i)), _tracer().region)

    # ------------------------------------------------------------------ control flow
    def cond(self, condition, then: Callable[[], Any], otherwise: Callable[[], Any]):
        if _is_constant(condition):
            return then() if condition else otherwise()
        tracer = _tracer()
        outer = tracer.region
        statement = CondStatement(_operand(condition), Region(outer), Region(outer))
        statement.then.owner = statement.otherwise.owner = statement
        outer.body.append(statement)
        values = []
        for region, branch in ((statement.then, then), (statement.otherwise, otherwise)):
            tracer.region = region
            try:
                result = branch()
                single = not isinstance(result, tuple)
                values.append(tuple(_operand(v) for v in ((result,) if single else result)))
            finally:
                tracer.region = outer
        if len(values[0]) != len(values[1]):
            raise TraceError(f"ops.cond branches return {len(values[0])} and {len(values[1])} values, "
                             f"at {_kernel_line()}")
        statement.then_values, statement.otherwise_values = values
        statement.results = tuple(Node("phi", (statement, k), outer) for k in range(len(values[0])))
        for phi in statement.results:
            _remove(outer.body, phi)
        return statement.results[0] if single else statement.results

    def fold(self, count, body: Callable[..., Tuple[Any, ...]], carry: Tuple[Any, ...]):
        if not isinstance(carry, tuple):
            raise TraceError(f"ops.fold carry must be a tuple, at {_kernel_line()}")
        if _is_constant(count) and int(count) == 0:
            return carry
        tracer = _tracer()
        outer = tracer.region
        statement = FoldStatement(_operand(count), None, Region(outer), tuple(_operand(c) for c in carry))
        statement.body.owner = statement
        outer.body.append(statement)
        statement.carries = tuple(Node("carry", (statement, k), outer) for k in range(len(carry)))
        for node in statement.carries:
            _remove(outer.body, node)
        tracer.region = statement.body
        try:
            statement.index = Node("loop_index", (statement,), statement.body)
            result = body(statement.index, *statement.carries)
            if not isinstance(result, tuple) or len(result) != len(carry):
                raise TraceError(f"ops.fold body must return a tuple of {len(carry)} values, at {_kernel_line()}")
            statement.next_values = tuple(_operand(v) for v in result)
        finally:
            tracer.region = outer
        return statement.carries

    def require(self, condition, template: str, *values: Any, error: Optional[type] = None):
        if _is_constant(condition):
            if not condition:
                raise TraceError(f"ops.require fails for every parameter value: {template!r}, at {_kernel_line()}")
            return
        region = _tracer().region
        error_name = error.__name__ if error is not None else "KernelRequirementError"
        region.body.append(Require(_operand(condition), template, tuple(values), error_name, region, error))

    def numbers(self, value: Any) -> NumbersRef:
        """The parsed numbers of a ``NumberRows`` parameter (or of the value a format checks)."""
        if isinstance(value, NumbersRef):
            return value
        if not (isinstance(value, Node) and value.op == "load" and value.name):
            raise TraceError(f"ops.numbers needs a NumberRows string parameter, at {_kernel_line()}")
        tracer = _tracer()
        node = Node("numbers", (value.args[0], value.name), tracer.root)
        _remove(tracer.root.body, node)
        tracer.root.body.insert(0, node)
        return NumbersRef(node)

    def is_one_of(self, value: Any, choices: Sequence[Any]):
        """``value in choices`` for a string parameter (traced as a table of its choice indices)."""
        if _is_constant(value):
            return value in choices
        if not (isinstance(value, Node) and value.choices):
            raise TraceError(f"ops.is_one_of needs a string parameter with choices, at {_kernel_line()}")
        unknown = [c for c in choices if c not in value.choices]
        if unknown:
            raise TraceError(f"{unknown[0]!r} is not one of the choices of {value.name}, at {_kernel_line()}")
        members = tuple(choice in choices for choice in value.choices)
        return Node("one_of", (_operand(value), members, tuple(choices)), _tracer().region)

    # ------------------------------------------------------------------ transport delay
    def delay_line(self) -> NewDelayLine:
        return NewDelayLine()

    def delay_push(self, line: Any, value: Any) -> None:
        region = _tracer().region
        region.body.append(DelayPush(self._line(line).index, _operand(value), region))

    def delay_read(self, line: Any, n: Any) -> Node:
        return Node("delay_read", (self._line(line).index, _operand(n)), _tracer().region)

    def delay_count(self, line: Any) -> Node:
        return Node("delay_count", (self._line(line).index,), _tracer().region)

    @staticmethod
    def _line(line: Any) -> DelayRef:
        if not isinstance(line, DelayRef):
            raise TraceError(f"delay operations need an attribute listed in kernel_delay_lines, at {_kernel_line()}")
        return line

    # ------------------------------------------------------------------ randomness
    def default_rng(self, seed, *more):
        return RngSeed((seed, *more))

    def random(self, rng: RngRef):
        return self._draw("ftc_rng_random", rng)

    def standard_normal(self, rng: RngRef):
        return self._draw("ftc_rng_standard_normal", rng)

    @staticmethod
    def _draw(function: str, rng: Any) -> Node:
        if not isinstance(rng, RngRef):
            raise TraceError(f"draws need a generator attribute listed in kernel_rngs, at {_kernel_line()}")
        return Node("draw", (function, rng.index), _tracer().region)


SYMBOLIC_OPS = SymbolicOps()


# ---------------------------------------------------------------------------- the stand-in for self
@dataclass
class Slot:
    """Where a named value lives in the C instance: ``("v", i)`` values, ``("s", i)`` states."""

    name: str
    storage: str
    index: int
    choices: Optional[tuple] = None
    integer: bool = False


class TraceNamespace:
    """Stands in for the block's ``self`` while a kernel is traced.

    Reading a slot gives its current node (a load, or the value stored last); writing a writable
    slot records a store. Other attributes come from the block class: methods are bound to this
    namespace (so kernels may call helper methods), constants are returned as they are.
    """

    def __init__(self, block_class: type, slots: Dict[str, Slot], rngs: Dict[str, int],
                 writable: Sequence[str], tracer: Tracer, extra: Optional[Dict[str, Any]] = None,
                 delays: Optional[Dict[str, int]] = None) -> None:
        object.__setattr__(self, "_block_class", block_class)
        object.__setattr__(self, "_delays", dict(delays if delays is not None else
                                                 {n: k for k, n in enumerate(getattr(block_class, "kernel_delay_lines", ()))}))
        object.__setattr__(self, "_slots", slots)
        object.__setattr__(self, "_rngs", rngs)
        object.__setattr__(self, "_writable", frozenset(writable))
        object.__setattr__(self, "_tracer", tracer)
        object.__setattr__(self, "_bound", dict(extra or {}))

    def __getattr__(self, name: str) -> Any:
        bound = self._bound
        if name in bound:
            return bound[name]
        if name in self._slots:
            slot = self._slots[name]
            node = Node("load", ((slot.storage, slot.index),), self._tracer.root,
                        choices=slot.choices, integer=slot.integer)
            node.name = name
            # loads sit at the top of the kernel body, where every region can see them
            _remove(self._tracer.root.body, node)
            self._tracer.root.body.insert(self._first_position(), node)
            bound[name] = node
            return node
        if name in self._rngs:
            ref = RngRef(self._rngs[name], name)
            bound[name] = ref
            return ref
        if name in self._delays:
            line = DelayRef(self._delays[name], name)
            bound[name] = line
            return line
        try:
            attribute = inspect.getattr_static(self._block_class, name)
        except AttributeError:
            raise TraceError(f"{self._block_class.__name__} has no attribute {name!r} a kernel could read, "
                             f"at {_kernel_line()}") from None
        if isinstance(attribute, (staticmethod, classmethod)):
            return attribute.__get__(None, self._block_class)
        if isinstance(attribute, types.FunctionType):
            return types.MethodType(attribute, self)
        if isinstance(attribute, property):
            return attribute.fget(self)
        return getattr(self._block_class, name)

    def _first_position(self) -> int:
        body = self._tracer.root.body
        position = 0
        while position < len(body) and isinstance(body[position], Node) and body[position].op == "load":
            position += 1
        return position

    def __setattr__(self, name: str, value: Any) -> None:
        tracer = self._tracer
        if name in self._rngs and name in self._writable:
            if not isinstance(value, RngSeed):
                raise TraceError(f"{name} must be assigned ops.default_rng(...), at {_kernel_line()}")
            if tracer.region is not tracer.root:
                raise TraceError(f"generator {name} seeded inside ops.cond/ops.fold, at {_kernel_line()}")
            tracer.root.body.append(SeedRng(self._rngs[name], tuple(_operand(s) for s in value.seeds)))
            return
        if name in self._delays and name in self._writable:
            if not isinstance(value, NewDelayLine) or tracer.region is not tracer.root:
                raise TraceError(f"{name} must be assigned ops.delay_line() in kernel_init, at {_kernel_line()}")
            tracer.root.body.append(DelayReset(self._delays[name]))
            return
        if name not in self._writable:
            kind = "an output or kernel state this kernel may write"
            raise TraceError(f"kernel writes self.{name}, which is not {kind} "
                             f"(writable here: {', '.join(sorted(self._writable)) or 'none'}), at {_kernel_line()}")
        if tracer.region is not tracer.root:
            raise TraceError(f"self.{name} assigned inside ops.cond/ops.fold; return the value instead, "
                             f"at {_kernel_line()}")
        slot = self._slots[name]
        operand = _operand(value)
        unchanged = (isinstance(operand, Node) and operand.op == "load" and operand.args[0] == (slot.storage, slot.index)
                     and self._bound.get(name) is operand)
        if not unchanged:  # self.x = self.x (what a resolved branch often leaves) writes nothing
            tracer.root.body.append(Store((slot.storage, slot.index), operand, name))
        self._bound[name] = operand


# ---------------------------------------------------------------------------- writing a trace out
class TraceWriter:
    """What the writers of a traced kernel share: a name per value, and the lines written.

    :class:`ftc_fmu.core.kernel_python.PythonWriter` writes a trace as Python,
    :class:`ftc_fmu.backends.native.emit_c.KernelWriter` as C; both name a loaded variable
    ``b_<name>``, an argument by its own name and every other value ``<prefix><k>`` (``t1``,
    ``c2``, ``f3``, ``j4``) in the order they are first named.
    """

    def __init__(self) -> None:
        self.names: Dict[int, str] = {}
        self.counter = 0
        self.lines: List[str] = []

    def name(self, node: Node, prefix: str = "t") -> str:
        """The name of ``node``'s value in the written code (made on first use)."""
        key = id(node)
        if key not in self.names:
            if node.op == "load" and node.name:
                self.names[key] = f"b_{node.name}"
            elif node.op == "arg":
                self.names[key] = node.name
            else:
                self.counter += 1
                self.names[key] = f"{prefix}{self.counter}"
        return self.names[key]

    def name_arguments(self, root: Region) -> None:
        """Name the kernel's arguments (``t``, ``h``) first, before any value of its body."""
        for item in root.body:
            if isinstance(item, Node) and item.op == "arg":
                self.name(item)


# ---------------------------------------------------------------------------- liveness
def walk(region: Region):
    """Every item of ``region`` and of its nested branches and loops, depth first in recorded order."""
    for item in region.body:
        yield item
        if isinstance(item, CondStatement):
            yield from walk(item.then)
            yield from walk(item.otherwise)
        elif isinstance(item, FoldStatement):
            yield from walk(item.body)


def _mark(value: Any) -> None:
    if not isinstance(value, Node) or value.live:
        return
    value.live = True
    _mark_enclosing(value.region)
    if value.op == "phi":  # one result of a branch: the branch and this result's two values
        statement, k = value.args
        _mark_statement(statement)
        _mark(statement.then_values[k])
        _mark(statement.otherwise_values[k])
    elif value.op in ("carry", "loop_index"):
        _mark_statement(value.args[0])
    elif value.op == "call":
        for argument in value.args[1:]:
            _mark(argument)
    elif value.op == "index":
        _mark(value.args[1])
    elif value.op == "one_of":
        _mark(value.args[0])
    elif value.op in ("delay_read", "delay_count"):
        if len(value.args) > 1:
            _mark(value.args[1])
    elif value.op not in ("load", "arg", "draw", "numbers"):
        for argument in value.args:
            _mark(argument)


def _mark_enclosing(region: Region) -> None:
    if region.owner is not None:
        _mark_statement(region.owner)


def _mark_statement(statement: Any) -> None:
    if statement.live:
        return
    statement.live = True
    if isinstance(statement, CondStatement):  # its results' values are marked per live result
        _mark_enclosing(statement.then.parent)
        _mark(statement.condition)
    else:
        _mark_enclosing(statement.body.parent)
        _mark(statement.count)
        for value in (*statement.initial, *statement.next_values):
            _mark(value)


def mark_live(root: Region) -> None:
    """Mark every node and statement a side effect needs (stores, requirements, seeds, draws)."""
    items = list(walk(root))
    for item in items:
        if isinstance(item, (Node, CondStatement, FoldStatement)):
            item.live = False
    for region_item in items:
        if isinstance(region_item, Store):
            _mark(region_item.value)
        elif isinstance(region_item, Require):
            _mark(region_item.condition)
            for value in region_item.values:
                _mark(value)
        elif isinstance(region_item, SeedRng):
            for value in region_item.seeds:
                _mark(value)
        elif isinstance(region_item, DelayPush):
            _mark(region_item.value)
        elif isinstance(region_item, Node) and region_item.op == "draw":
            _mark(region_item)
    for item in items:  # a branch or loop holding a side effect runs even if it computes nothing used
        if isinstance(item, (Require, DelayPush)):
            _mark_enclosing(item.region)
        elif isinstance(item, Node) and item.op == "draw":
            _mark_enclosing(item.region)


def kernel_slots(block_class: type) -> Dict[str, Slot]:
    """Slots of a kernel block by name: parameters, inputs and outputs (``"v"``, in declaration
    order), kernel states (``"s"``) and the time."""
    slots: Dict[str, Slot] = {}
    ports = (*block_class.parameters, *block_class.inputs, *block_class.outputs)
    for index, port in enumerate(ports):
        kind = getattr(port, "kind", float)
        choices = tuple(port.choices) if kind is str and getattr(port, "choices", None) else None
        slots[port.name] = Slot(port.name, "v", index, choices, kind is int)
    for index, name in enumerate(block_class.kernel_states):
        if name in slots:
            raise TraceError(f"{block_class.__name__}: kernel state {name!r} has the name of a variable")
        slots[name] = Slot(name, "s", index)
    slots["time"] = Slot("time", "time", 0)
    return slots


#: The kernels of a block: (method name, C/Python function name, scalar arguments, what it writes).
def kernel_signatures(block_class: type) -> Tuple[Tuple[str, Tuple[str, ...], Tuple[str, ...]], ...]:
    """``(method, arguments, writable)`` of each of the four kernels of ``block_class``."""
    states = tuple(block_class.kernel_states)
    return (("kernel_check", (), ()),
            ("kernel_init", (), (*states, *block_class.kernel_rngs, *getattr(block_class, "kernel_delay_lines", ()))),
            ("kernel_outputs", (), tuple(o.name for o in block_class.outputs)),
            ("kernel_advance", ("t", "h"), states))


def trace_numbers_check(check: Callable[..., Any]) -> Region:
    """Trace a ``NumberRows`` check ``check(ops, numbers)`` on the candidate numbers of a set."""
    tracer = Tracer()
    with tracer:
        node = Node("numbers", (("candidate", 0), "candidate"), tracer.root)
        check(SYMBOLIC_OPS, NumbersRef(node))
    return tracer.root


def trace_kernel(function: Callable[..., Any], namespace_factory: Callable[[Tracer], TraceNamespace],
                 *arguments: str) -> Tuple[Region, Tracer]:
    """Trace ``function(namespace, ops, *argument nodes)``; returns the recorded body.

    ``arguments`` name scalar C arguments of the kernel (``"t"``, ``"h"``): each becomes a node.
    """
    tracer = Tracer()
    with tracer:
        namespace = namespace_factory(tracer)
        argument_nodes = []
        for name in arguments:
            node = Node("arg", (name,), tracer.root)
            node.name = name
            argument_nodes.append(node)
        function(namespace, SYMBOLIC_OPS, *argument_nodes)
    return tracer.root, tracer
