"""Python functions generated from traced kernels: how a kernel block runs in Python.

A kernel block's kernels are traced once per class (:mod:`ftc_fmu.core.trace`) and written out as
straight-line Python, one statement per recorded operation, like the C of the native FMU: the
block and its Python FMU then run exactly the operations the native FMU runs (bit for bit), with
no ``ops`` indirection, and only what an output, a state or a check needs is computed.

Semantics are those of :data:`ftc_fmu.core.ops.FLOAT_OPS` (Python ints stay ints, a comparison
is a bool, a division by zero raises); ``tests/test_kernels.py`` checks that running the kernels
with ``FLOAT_OPS`` and running the generated functions give identical results.
"""

from __future__ import annotations

import linecache
import math
from typing import Any, Callable, Dict, List, Optional, Tuple

from .libm import FUNCTIONS
from .numbers import parse_numbers
from .ops import FLOAT_OPS, KernelRequirementError, requirement_message
from .trace import (CondStatement, DelayPush, DelayReset, FoldStatement, Node, Region, Require, SeedRng, Store,
                    TraceError, TraceNamespace, TraceWriter, kernel_signatures, kernel_slots, mark_live, trace_kernel,
                    walk)

_BINARY = {"+", "-", "*", "/", "%", "<", "<=", ">", ">=", "==", "!="}
#: Operations whose Python value is a bool.
_BOOLEAN = {"<", "<=", ">", ">=", "==", "!=", "&&", "||", "!"}
#: Python functions of the C calls the tracer records (``_m``: :data:`ftc_fmu.core.libm.FUNCTIONS`,
#: the native runtime's math functions).
_FUNCTIONS = {
    "sin": "_m.sin", "cos": "_m.cos", "tan": "_m.tan", "asin": "_m.asin", "acos": "_m.acos", "atan": "_m.atan",
    "atan2": "_m.atan2", "sinh": "_m.sinh", "cosh": "_m.cosh", "tanh": "_m.tanh", "exp": "_m.exp",
    "expm1": "_m.expm1", "log": "_m.log", "log1p": "_m.log1p", "sqrt": "_m.sqrt", "floor": "_m.floor",
    "ceil": "_m.ceil", "pow": "_m.pow", "copysign": "_m.copysign", "fabs": "abs", "rint": "round", "ftc_min": "min", "ftc_max": "max",
    "ftc_sign": "_sign", "ftc_isfinite": "_m.isfinite",
}


def _python_constant(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "_nan"
        if math.isinf(value):
            return "_inf" if value > 0 else "(-_inf)"
    text = repr(value)
    return f"({text})" if text.startswith("-") else text


class PythonWriter(TraceWriter):
    """Writes one traced kernel body as the body of a Python function."""

    def __init__(self, block_class: type, namespace: Dict[str, Any], root: Region,
                 integers: Optional["IntegerValues"] = None) -> None:
        super().__init__()
        self.block_class = block_class
        self.integers = integers
        self.namespace = namespace
        self.inline: Dict[int, str] = {}
        self.uses: Dict[int, List[Region]] = {}
        self.stored = set()
        self._count_uses(root)

    # A pure value used once, in the region that computes it, is written into its user's
    # expression instead of a temporary: fewer Python statements, the same IEEE operations.
    def _use(self, value: Any, region: Region) -> None:
        if isinstance(value, Node):
            self.uses.setdefault(id(value), []).append(region)

    def _count_uses(self, region: Region) -> None:
        for item in region.body:
            if isinstance(item, Node):
                if item.live:
                    operands = item.args[1:] if item.op in ("call",) else (
                        (item.args[1],) if item.op in ("index", "delay_read") else ((item.args[0],) if item.op == "one_of" else (
                            () if item.op in ("load", "arg", "draw", "phi", "carry", "loop_index", "numbers", "delay_count")
                            else item.args)))
                    for operand in operands:
                        self._use(operand, region)
            elif isinstance(item, Store):
                self.stored.add(item.name)
                self._use(item.value, region)
            elif isinstance(item, DelayPush):
                self._use(item.value, region)
            elif isinstance(item, SeedRng):
                for seed in item.seeds:
                    self._use(seed, region)
            elif isinstance(item, Require):
                self._use(item.condition, region)
                for value in item.values:
                    self._use(value, region)
            elif isinstance(item, CondStatement) and item.live:
                self._use(item.condition, region)
                self._count_uses(item.then)
                self._count_uses(item.otherwise)
                for phi, then_value, otherwise_value in zip(item.results, item.then_values, item.otherwise_values):
                    if phi.live:
                        self._use(then_value, item.then)
                        self._use(otherwise_value, item.otherwise)
            elif isinstance(item, FoldStatement) and item.live:
                self._use(item.count, region)
                for value in item.initial:
                    self._use(value, region)
                self._count_uses(item.body)
                for value in item.next_values:
                    self._use(value, item.body)

    def _inlinable(self, node: Node) -> bool:
        uses = self.uses.get(id(node), [])
        if len(uses) != 1 or node.op in ("arg", "draw", "phi", "carry", "loop_index", "numbers", "delay_read",
                                         "delay_count"):
            return False
        if node.op == "load" and (node.name in self.stored or node.args[0][0] == "time"):
            return False
        return uses[0] is node.region

    def constant(self, value: Any) -> str:
        """A name in the generated module's globals for a non-literal constant (tuple, class)."""
        name = f"_k{len(self.namespace)}"
        self.namespace[name] = value
        return name

    def operand(self, value: Any) -> str:
        if isinstance(value, Node):
            return self.inline.get(id(value)) or self.name(value)
        return _python_constant(value)

    def _choice_text(self, value: Any, other: Any) -> str:
        if not isinstance(value, Node) and isinstance(other, Node) and other.choices:
            return repr(other.choices[int(value)])
        return self.operand(value)

    def as_int(self, value: Any) -> str:
        """``value`` as a Python int (an index, a loop count): ``int(...)`` unless it is one."""
        if self.integers is not None and self.integers.is_int(value):
            return self.operand(value)
        return f"int({self.operand(value)})"

    def truth(self, value: Any) -> str:
        """``value`` as a bool (comparisons and logical operations already are)."""
        if isinstance(value, Node) and value.op in _BOOLEAN:
            return self.operand(value)
        return f"bool({self.operand(value)})"

    def expression(self, node: Node) -> str:
        op, args = node.op, node.args
        if op in ("==", "!=") and any(isinstance(a, Node) and a.choices for a in args):
            # a string parameter compared with one of its choices: the tracer holds the choice's
            # index (as C does); Python compares the text
            left, right = (self._choice_text(a, b) for a, b in (args, args[::-1]))
            return f"{left} {op} {right}"
        if op in _BINARY:
            return f"{self.operand(args[0])} {op} {self.operand(args[1])}"
        if op == "neg":
            return f"-{self.operand(args[0])}"
        if op == "&&":
            return f"({self.truth(args[0])} and {self.truth(args[1])})"
        if op == "||":
            return f"({self.truth(args[0])} or {self.truth(args[1])})"
        if op == "!":
            return f"(not {self.operand(args[0])})"
        if op == "where":
            return f"({self.operand(args[1])} if {self.operand(args[0])} else {self.operand(args[2])})"
        if op == "call":
            return f"{_FUNCTIONS[args[0]]}({', '.join(self.operand(a) for a in args[1:])})"
        if op == "index":
            return f"{self.constant(args[0])}[{self.as_int(args[1])}]"
        if op == "draw":
            function, rng = args
            generator = f"self.{self.block_class.kernel_rngs[rng]}"
            if function == "ftc_rng_random":
                return f"{generator}.random()"
            return f"_normal({generator})"
        if op == "one_of":
            return f"({self.operand(args[0])} in {self.constant(frozenset(args[2]))})"
        if op == "delay_read":
            return f"self.{self.block_class.kernel_delay_lines[args[0]]}.read({self.operand(args[1])})"
        if op == "delay_count":
            return f"self.{self.block_class.kernel_delay_lines[args[0]]}.count"
        if op == "numbers":
            return f"_numbers(self.{args[1]})"
        if op == "numbers_rows":
            return f"{self.operand(args[0])}.rows"
        if op == "numbers_columns":
            return f"{self.operand(args[0])}.columns"
        if op == "numbers_cell":
            return f"{self.operand(args[0])}.cell({self.operand(args[1])}, {self.operand(args[2])})"
        if op == "load":
            storage, _ = args[0]
            return "self.time" if storage == "time" else f"self.{node.name}"
        raise TraceError(f"cannot write node {op!r} as Python")

    def emit(self, region: Region, indent: int) -> None:
        pad = "    " * indent
        start = len(self.lines)
        for item in region.body:
            if isinstance(item, Node):
                if item.live and item.op not in ("arg", "phi", "carry", "loop_index"):
                    if self._inlinable(item):
                        self.inline[id(item)] = f"({self.expression(item)})"
                    else:
                        self.lines.append(f"{pad}{self.name(item)} = {self.expression(item)}")
            elif isinstance(item, Store):
                self.lines.append(f"{pad}self.{item.name} = {self.operand(item.value)}")
            elif isinstance(item, SeedRng):
                rng = self.block_class.kernel_rngs[item.rng]
                seeds = ", ".join(self.operand(s) for s in item.seeds)
                self.lines.append(f"{pad}self.{rng} = _default_rng({seeds})")
            elif isinstance(item, DelayReset):
                self.lines.append(f"{pad}self.{self.block_class.kernel_delay_lines[item.line]} = _delay_line()")
            elif isinstance(item, DelayPush):
                line = self.block_class.kernel_delay_lines[item.line]
                self.lines.append(f"{pad}self.{line}.push({self.operand(item.value)})")
            elif isinstance(item, Require):
                error = self.constant(item.error_class) if item.error_class else "_requirement"
                values = "".join(f"{self.operand(v)}, " for v in item.values)
                self.lines.append(f"{pad}if not {self.operand(item.condition)}:")
                self.lines.append(f"{pad}    raise {error}(_message({item.template!r}, ({values})))")
            elif isinstance(item, CondStatement) and item.live:
                self.emit_cond(item, indent)
            elif isinstance(item, FoldStatement) and item.live:
                carries = [self.name(c, "f") for c in item.carries]
                for name, value in zip(carries, item.initial):
                    self.lines.append(f"{pad}{name} = {self.operand(value)}")
                counter = self.name(item.index, "j")
                self.lines.append(f"{pad}for {counter} in range({self.as_int(item.count)}):")
                stop = _stopping_branch(item)
                if stop is not None:
                    self.emit_cond(stop, indent + 1, otherwise_break=True)
                else:
                    self.emit(item.body, indent + 1)
                if carries:
                    self.lines.append(f"{pad}    {', '.join(carries)}, = "
                                      f"{', '.join(self.operand(v) for v in item.next_values)},")
        if len(self.lines) == start:
            self.lines.append(f"{pad}pass")

    def emit_cond(self, item: CondStatement, indent: int, otherwise_break: bool = False) -> None:
        """``if``/``else`` assigning the branch's live results; ``otherwise_break``: the ``else``
        leaves the enclosing loop instead (see :func:`_stopping_branch`)."""
        pad = "    " * indent
        live = [(self.name(phi, "c"), k) for k, phi in enumerate(item.results) if phi.live]
        self.lines.append(f"{pad}if {self.operand(item.condition)}:")
        self._emit_branch(item.then, indent + 1, bool(live))
        for name, k in live:
            self.lines.append(f"{pad}    {name} = {self.operand(item.then_values[k])}")
        self.lines.append(f"{pad}else:")
        if otherwise_break:
            self.lines.append(f"{pad}    break")
            return
        self._emit_branch(item.otherwise, indent + 1, bool(live))
        for name, k in live:
            self.lines.append(f"{pad}    {name} = {self.operand(item.otherwise_values[k])}")

    def _emit_branch(self, region: Region, indent: int, assigns: bool) -> None:
        start = len(self.lines)
        self.emit(region, indent)
        if assigns and len(self.lines) == start + 1 and self.lines[-1].strip() == "pass":
            self.lines.pop()  # the branch's assignments follow


def _stopping_branch(fold: FoldStatement) -> Optional[CondStatement]:
    """The branch of a loop body ``cond(going, step, lambda: carries)`` whose ``going`` is a carry.

    Once ``going`` is false every later iteration leaves the carries as they are (the otherwise
    branch computes nothing and returns the carries unchanged), so the Python loop may stop there:
    the same values as running the remaining iterations (``ops.fold`` has a fixed count, as C's
    loop). None if the body is not of that form.
    """
    live = [item for item in fold.body.body if getattr(item, "live", True) and not (
        isinstance(item, Node) and item.op in ("phi", "loop_index"))]
    if len(live) != 1 or not isinstance(live[0], CondStatement):
        return None
    branch = live[0]
    if not (isinstance(branch.condition, Node) and branch.condition.op == "carry"
            and branch.condition.args[0] is fold):
        return None
    if any(getattr(item, "live", True) for item in branch.otherwise.body):
        return None
    for carry, value in zip(fold.carries, fold.next_values):
        if not (isinstance(value, Node) and value.op == "phi" and value.args[0] is branch
                and branch.otherwise_values[value.args[1]] is carry):
            return None
    return branch


class IntegerValues:
    """Which traced values are Python ints when the generated functions run (so that indexing a
    table and counting a loop need no ``int(...)``, which costs more than the arithmetic around it).

    An int is: an int constant; an int parameter or input (their setters convert); ``floor``,
    ``ceil``, ``rint`` (Python's return ints); a comparison or logical value (a bool); ``+ - * %``,
    negation, ``min``/``max``, ``abs`` and branch results of ints; a loop counter; a loop carry whose
    initial and next values are ints; and a kernel state every kernel stores only ints into (kernel
    states are written by the kernels alone; ``get_state``/``set_state`` keep their types). Carries
    and states are assumed ints until a value that is not one is stored (the largest consistent
    assignment).
    """

    def __init__(self, block_class: type, roots: List[Region]) -> None:
        self.int_slots = {p.name for p in block_class.parameters if p.kind is int and type(p.default) is int}
        self.int_slots |= {i.name for i in block_class.inputs if i.kind is int}
        continuous = {state.name for state in getattr(block_class, "continuous_states", ())}
        stores: Dict[str, List[Any]] = {}
        folds: List[FoldStatement] = []
        for root in roots:
            for item in walk(root):
                if isinstance(item, Store) and item.slot[0] == "s":
                    stores.setdefault(item.name, []).append(item.value)
                elif isinstance(item, FoldStatement):
                    folds.append(item)
        self.int_states = set(stores) - continuous
        self.int_carries = {id(c) for fold in folds for c in fold.carries}
        while True:
            self.memo: Dict[int, bool] = {}
            states = {name for name in self.int_states if all(self.is_int(v) for v in stores[name])}
            carries = {id(c) for fold in folds for c, first, after in zip(fold.carries, fold.initial, fold.next_values)
                       if id(c) in self.int_carries and self.is_int(first) and self.is_int(after)}
            if states == self.int_states and carries == self.int_carries:
                break
            self.int_states, self.int_carries = states, carries

    def is_int(self, value: Any) -> bool:
        """True if ``value`` (a node or a constant) is a Python int (or bool) at run time."""
        if not isinstance(value, Node):
            return isinstance(value, int)
        known = self.memo.get(id(value))
        if known is None:
            self.memo[id(value)] = False  # a cycle through a carry is settled by the carry's rule
            known = self.memo[id(value)] = self._rule(value)
        return known

    def _rule(self, node: Node) -> bool:
        op, args = node.op, node.args
        if op == "load":
            storage = args[0][0]
            if storage == "v":
                return node.name in self.int_slots
            return storage == "s" and node.name in self.int_states
        if op in _BOOLEAN or op == "one_of" or op == "loop_index":
            return True
        if op in ("+", "-", "*", "%", "where"):
            operands = args if op != "where" else args[1:]
            return all(self.is_int(a) for a in operands)
        if op == "neg":
            return self.is_int(args[0])
        if op == "call":
            if args[0] in ("floor", "ceil", "rint"):
                return True
            return args[0] in ("ftc_min", "ftc_max", "fabs") and all(self.is_int(a) for a in args[1:])
        if op == "phi":
            statement, k = args
            return self.is_int(statement.then_values[k]) and self.is_int(statement.otherwise_values[k])
        if op == "carry":
            return id(node) in self.int_carries
        return False


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def compile_kernels(block_class: type, constants: Optional[Dict[str, Any]] = None) -> Dict[str, Callable[..., None]]:
    """The four kernels of ``block_class`` as generated Python functions, by method name.

    ``constants`` gives some parameters fixed values: the kernels are then generated for that
    configuration (branches it decides are resolved).

    Raises
    ------
    TraceError
        If a kernel cannot be traced (the message names the kernel's line).
    """
    slots = kernel_slots(block_class)
    rngs = {name: k for k, name in enumerate(block_class.kernel_rngs)}
    namespace: Dict[str, Any] = {"_m": FUNCTIONS, "_normal": FUNCTIONS.standard_normal, "_sign": _sign, "_nan": math.nan, "_inf": math.inf,
                                 "_numbers": parse_numbers, "_delay_line": FLOAT_OPS.delay_line,
                                 "_message": requirement_message,
                                 "_default_rng": FLOAT_OPS.default_rng, "_requirement": KernelRequirementError}
    traced = []
    for method, arguments, writable in kernel_signatures(block_class):
        def stand_in(tracer, writable=writable):
            return TraceNamespace(block_class, slots, rngs, writable, tracer, extra=constants)
        try:
            root, _ = trace_kernel(getattr(block_class, method), stand_in, *arguments)
        except TraceError as exc:
            raise TraceError(f"{block_class.__name__}.{method}: {exc}") from None
        mark_live(root)
        traced.append((method, arguments, root))
    integers = IntegerValues(block_class, [root for _, _, root in traced])
    sources = []
    for method, arguments, root in traced:
        writer = PythonWriter(block_class, namespace, root, integers)
        writer.name_arguments(root)
        writer.emit(root, 1)
        parameters = "".join(f", {a}" for a in arguments)
        sources.append(f"def {method}(self{parameters}):\n" + "\n".join(writer.lines) + "\n")
    source = "\n".join(sources)
    filename = f"<kernels of {block_class.__module__}.{block_class.__qualname__}"
    filename += f" for {constants}>" if constants else ">"
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    exec(compile(source, filename, "exec"), namespace)
    return {method: namespace[method] for method, _, _ in kernel_signatures(block_class)}


def kernel_source(block_class: type) -> str:
    """The generated Python of ``block_class``'s kernels (for reading and debugging)."""
    compile_kernels(block_class)
    filename = f"<kernels of {block_class.__module__}.{block_class.__qualname__}>"
    return "".join(linecache.cache[filename][2])
