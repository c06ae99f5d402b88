"""Writing traced kernels out as C.

One statement per recorded operation, in the order Python performed them, each a ``const double``:
the C compiler (run with ``-ffp-contract=off -fno-builtin``) then performs exactly the IEEE
operations the Python block performs. Only what a store, a requirement, a seeding or a random
draw needs is written (dead values are dropped: a kernel may compute more than one output needs).
"""

from __future__ import annotations

import math
import re
import string
from typing import Any, Dict, List, Optional, Tuple

from .trace import CondStatement, FoldStatement, Node, Region, Require, SeedRng, Store, TraceError

#: C operators of the binary nodes, and the helpers of ftc_kernel.h for the rest.
_BINARY = {"+": "+", "-": "-", "*": "*", "/": "/"}
_COMPARE = {"<": "<", "<=": "<=", ">": ">", ">=": ">=", "==": "==", "!=": "!="}
_CALLS = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "expm1", "log",
          "log1p", "sqrt", "floor", "ceil", "pow", "copysign", "fabs", "rint", "ftc_min", "ftc_max", "ftc_sign",
          "ftc_isfinite"}
_STORAGE = {"v": "inst->values", "s": "inst->states"}
_FORMAT_SPEC = re.compile(r"^(\.(\d+))?([gef])?$")


def c_double(value: float) -> str:
    """A C literal of exactly ``value`` (Python's shortest repr, which C parses back exactly)."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    text = repr(float(value))
    return f"({text})" if text.startswith("-") else text


def c_string(text: str) -> str:
    """A C string literal of ``text`` (UTF-8, escaped)."""
    out = []
    for byte in text.encode("utf-8"):
        char = chr(byte)
        if char in '"\\':
            out.append("\\" + char)
        elif 32 <= byte < 127:
            out.append(char)
        else:
            out.append(f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


# ---------------------------------------------------------------------------- liveness
def _walk(region: Region):
    for item in region.body:
        yield item
        if isinstance(item, CondStatement):
            yield from _walk(item.then)
            yield from _walk(item.otherwise)
        elif isinstance(item, FoldStatement):
            yield from _walk(item.body)


def _mark(value: Any) -> None:
    if not isinstance(value, Node) or value.live:
        return
    value.live = True
    _mark_enclosing(value.region)
    if value.op in ("phi", "carry", "loop_index"):
        _mark_statement(value.args[0])
    elif value.op == "call":
        for argument in value.args[1:]:
            _mark(argument)
    elif value.op == "index":
        _mark(value.args[1])
    elif value.op not in ("load", "arg", "draw"):
        for argument in value.args:
            _mark(argument)


def _mark_enclosing(region: Region) -> None:
    if region.owner is not None:
        _mark_statement(region.owner)


def _mark_statement(statement: Any) -> None:
    if statement.live:
        return
    statement.live = True
    if isinstance(statement, CondStatement):
        _mark_enclosing(statement.then.parent)
        _mark(statement.condition)
        for value in (*statement.then_values, *statement.otherwise_values):
            _mark(value)
    else:
        _mark_enclosing(statement.body.parent)
        _mark(statement.count)
        for value in (*statement.initial, *statement.next_values):
            _mark(value)


def mark_live(root: Region) -> None:
    """Mark every node and statement a side effect needs (stores, requirements, seeds, draws)."""
    items = list(_walk(root))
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
        elif isinstance(region_item, Node) and region_item.op == "draw":
            _mark(region_item)
    for item in items:  # a branch or loop holding a side effect runs even if it computes nothing used
        if isinstance(item, Require):
            _mark_enclosing(item.region)
        elif isinstance(item, Node) and item.op == "draw":
            _mark_enclosing(item.region)


# ---------------------------------------------------------------------------- emission
class KernelWriter:
    """Writes one traced kernel as the body of a C function."""

    def __init__(self, tables: List[Tuple[float, ...]]) -> None:
        self.names: Dict[int, str] = {}
        self.counter = 0
        self.lines: List[str] = []
        self.tables = tables

    def name(self, node: Node, prefix: str = "t") -> str:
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

    def operand(self, value: Any) -> str:
        if isinstance(value, Node):
            if value.op == "loop_index":
                return f"((double){self.name(value, 'j')})"
            return self.name(value)
        return c_double(value)

    def truth(self, value: Any) -> str:
        return f"({self.operand(value)} != 0.0)"

    def expression(self, node: Node) -> str:
        op, args = node.op, node.args
        if op in _BINARY:
            return f"{self.operand(args[0])} {_BINARY[op]} {self.operand(args[1])}"
        if op in _COMPARE:
            return f"(double)({self.operand(args[0])} {_COMPARE[op]} {self.operand(args[1])})"
        if op == "%":
            return f"ftc_pymod({self.operand(args[0])}, {self.operand(args[1])})"
        if op == "neg":
            return f"-{self.operand(args[0])}"
        if op == "&&":
            return f"(double)({self.truth(args[0])} && {self.truth(args[1])})"
        if op == "||":
            return f"(double)({self.truth(args[0])} || {self.truth(args[1])})"
        if op == "!":
            return f"(double)({self.operand(args[0])} == 0.0)"
        if op == "where":
            return f"{self.truth(args[0])} ? {self.operand(args[1])} : {self.operand(args[2])}"
        if op == "call":
            function = args[0]
            if function not in _CALLS:
                raise TraceError(f"no C function for {function!r}")
            return f"{function}({', '.join(self.operand(a) for a in args[1:])})"
        if op == "index":
            table, index = args
            if table not in self.tables:
                self.tables.append(table)
            return f"ftc_table_{self.tables.index(table)}[(long){self.operand(index)}]"
        if op == "draw":
            function, rng = args
            return f"{function}(&inst->rngs[{rng}])"
        if op == "load":
            storage, index = args[0]
            if storage == "time":
                return "inst->state.time"
            return f"{_STORAGE[storage]}[{index}]"
        raise TraceError(f"cannot write node {op!r} as C")

    def emit(self, region: Region, indent: int) -> None:
        pad = "    " * indent
        for item in region.body:
            if isinstance(item, Node):
                if item.live and item.op not in ("arg", "phi", "carry", "loop_index"):
                    self.lines.append(f"{pad}const double {self.name(item)} = {self.expression(item)};")
            elif isinstance(item, Store):
                storage, index = item.slot
                self.lines.append(f"{pad}{_STORAGE[storage]}[{index}] = {self.operand(item.value)};  /* {item.name} */")
            elif isinstance(item, SeedRng):
                seeds = ", ".join(self.operand(s) for s in item.seeds)
                self.lines.append(f"{pad}{{ const double seeds[] = {{{seeds}}}; "
                                  f"ftc_seed_rng(&inst->rngs[{item.rng}], seeds, {len(item.seeds)}); }}")
            elif isinstance(item, Require):
                self.emit_require(item, pad)
            elif isinstance(item, CondStatement):
                if item.live:
                    self.emit_cond(item, indent)
            elif isinstance(item, FoldStatement):
                if item.live:
                    self.emit_fold(item, indent)

    def emit_require(self, item: Require, pad: str) -> None:
        self.lines.append(f"{pad}if (!{self.truth(item.condition)}) {{")
        self.lines.append(f"{pad}    ftc_message_begin(inst);")
        automatic = 0
        for literal, field, spec, conversion in string.Formatter().parse(item.template):
            if literal:
                self.lines.append(f"{pad}    ftc_message_text(inst, {c_string(literal)});")
            if field is None:
                continue
            if field:
                index = int(field)
            else:
                index, automatic = automatic, automatic + 1
            value = item.values[index]
            match = _FORMAT_SPEC.match(spec or "")
            if match is None or conversion not in (None, "r"):
                raise TraceError(f"ops.require template {item.template!r}: field {{{field}:{spec}}} is not "
                                 f"supported (use {{}}, {{:g}}, {{:.Ng}}, {{:.Nf}}, {{:.Ne}})")
            precision, kind = match.group(2), match.group(3)
            if kind:
                self.lines.append(f"{pad}    ftc_message_number(inst, {self.operand(value)}, "
                                  f"{c_string('%' + ('.' + precision if precision else '') + kind)});")
            else:
                integer = isinstance(value, Node) and value.integer
                if not isinstance(value, Node) and float(value).is_integer() and isinstance(value, int):
                    integer = True
                self.lines.append(f"{pad}    ftc_message_repr(inst, {self.operand(value)}, {int(integer)});")
        self.lines.append(f"{pad}    return ftc_kernel_failure(inst, {c_string(item.error)});")
        self.lines.append(f"{pad}}}")

    def emit_cond(self, item: CondStatement, indent: int) -> None:
        pad = "    " * indent
        results = [self.name(phi, "c") for phi in item.results]
        if results:
            self.lines.append(f"{pad}double {', '.join(results)};")
        self.lines.append(f"{pad}if {self.truth(item.condition)} {{")
        self.emit(item.then, indent + 1)
        for name, value in zip(results, item.then_values):
            self.lines.append(f"{pad}    {name} = {self.operand(value)};")
        self.lines.append(f"{pad}}} else {{")
        self.emit(item.otherwise, indent + 1)
        for name, value in zip(results, item.otherwise_values):
            self.lines.append(f"{pad}    {name} = {self.operand(value)};")
        self.lines.append(f"{pad}}}")

    def emit_fold(self, item: FoldStatement, indent: int) -> None:
        pad = "    " * indent
        carries = [self.name(c, "f") for c in item.carries]
        for name, value in zip(carries, item.initial):
            self.lines.append(f"{pad}double {name} = {self.operand(value)};")
        counter = self.name(item.index, "j")
        self.lines.append(f"{pad}for (long {counter} = 0; {counter} < (long){self.operand(item.count)}; ++{counter}) {{")
        self.emit(item.body, indent + 1)
        nexts = [self.operand(v) for v in item.next_values]
        temporaries = []
        for name, value in zip(carries, nexts):
            temporary = f"{name}_next"
            temporaries.append(temporary)
            self.lines.append(f"{pad}    const double {temporary} = {value};")
        for name, temporary in zip(carries, temporaries):
            self.lines.append(f"{pad}    {name} = {temporary};")
        self.lines.append(f"{pad}}}")


def write_kernel(name: str, root: Region, arguments: Tuple[str, ...], tables: List[Tuple[float, ...]]) -> str:
    """The C function ``int name(ftc_instance *inst, double args...)`` of a traced kernel body."""
    mark_live(root)
    writer = KernelWriter(tables)
    for item in root.body:
        if isinstance(item, Node) and item.op == "arg":
            writer.name(item)
    writer.emit(root, 1)
    parameters = "".join(f", double {a}" for a in arguments)
    unused = "".join(f"    (void){a};\n" for a in arguments)
    body = "\n".join(writer.lines)
    return f"int {name}(ftc_instance *inst{parameters})\n{{\n{unused}{body}\n    return 0;\n}}\n"


def write_tables(tables: List[Tuple[float, ...]]) -> str:
    """``static const double ftc_table_k[]`` for every constant table the kernels index."""
    lines = []
    for k, table in enumerate(tables):
        values = ", ".join(c_double(v) for v in table)
        lines.append(f"static const double ftc_table_{k}[{len(table)}] = {{{values}}};")
    return "\n".join(lines) + ("\n" if lines else "")
