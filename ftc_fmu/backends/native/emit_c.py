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

from ...core.trace import (CondStatement, DelayPush, DelayReset, FoldStatement, Node, Region, Require, SeedRng,
                           Store, TraceError, TraceWriter, mark_live)

#: C operators of the binary nodes, and the helpers of ftc_kernel.h for the rest.
_BINARY = {"+": "+", "-": "-", "*": "*", "/": "/"}
_COMPARE = {"<": "<", "<=": "<=", ">": ">", ">=": ">=", "==": "==", "!=": "!="}
_CALLS = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "expm1", "log",
          "log1p", "sqrt", "floor", "ceil", "pow", "copysign", "fabs", "rint", "ftc_min", "ftc_max", "ftc_sign",
          "ftc_isfinite"}
#: The C library's names the tracer records, and the functions of the runtime's own libm
#: (ftc_libm.c) the C code calls instead: no result depends on the platform's C library.
_LIBM = {name: f"ftc_libm_{name}" for name in ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh",
                                          "tanh", "exp", "expm1", "log", "log1p", "sqrt", "floor", "ceil", "pow",
                                          "copysign", "fabs", "rint")}
_STORAGE = {"v": "inst->values", "s": "inst->states"}
_FORMAT_SPEC = re.compile(r"^(\.(\d+))?([gef])?$")


def c_double(value: float) -> str:
    """A C literal of exactly ``value`` (Python's shortest repr, which C parses back exactly)."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    text = repr(float(value))  # ints and bools of the kernel become doubles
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


# ---------------------------------------------------------------------------- emission
class KernelWriter(TraceWriter):
    """Writes one traced kernel as the body of a C function."""

    def __init__(self, tables: List[Tuple[float, ...]], numbers_slots: Optional[Dict[int, int]] = None,
                 slot_names: Optional[Dict[str, List[str]]] = None) -> None:
        super().__init__()
        self.numbers_slots = numbers_slots or {}
        self.tables = tables
        self.slot_names = slot_names or {}

    def slot(self, storage: str, index: int) -> str:
        """``inst->values[vr_x]`` / ``inst->states[st_x]``: a value or kernel state by its C name."""
        names = self.slot_names.get(storage)
        return f"{_STORAGE[storage]}[{names[index] if names else index}]"

    def value_name(self, index: int) -> str:
        """The C name of value reference ``index`` (``vr_<name>``), or the number."""
        names = self.slot_names.get("v")
        return names[index] if names else str(index)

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
            return f"{_LIBM.get(function, function)}({', '.join(self.operand(a) for a in args[1:])})"
        if op == "index":
            table, index = args
            if table not in self.tables:
                self.tables.append(table)
            return f"ftc_table_at(ftc_table_{self.tables.index(table)}, {len(table)}, {self.operand(index)})"
        if op == "draw":
            function, rng = args
            return f"{function}(&inst->rngs[{rng}])"
        if op == "one_of":
            value, members, _ = args
            table = tuple(1.0 if m else 0.0 for m in members)
            if table not in self.tables:
                self.tables.append(table)
            return f"ftc_table_at(ftc_table_{self.tables.index(table)}, {len(table)}, {self.operand(value)})"
        if op == "delay_read":
            return f"ftc_delay_read(&inst->state.delays[{args[0]}], {self.operand(args[1])})"
        if op == "delay_count":
            return f"(double)inst->state.delays[{args[0]}].count"
        if op == "numbers_rows":
            return f"(double){self.operand(args[0])}->rows"
        if op == "numbers_columns":
            return f"(double){self.operand(args[0])}->columns"
        if op == "numbers_cell":
            return f"ftc_cell({self.operand(args[0])}, {self.operand(args[1])}, {self.operand(args[2])})"
        if op == "load":
            storage, index = args[0]
            if storage == "time":
                return "inst->state.time"
            return self.slot(storage, index)
        raise TraceError(f"cannot write node {op!r} as C")

    def emit(self, region: Region, indent: int) -> None:
        pad = "    " * indent
        for item in region.body:
            if isinstance(item, Node):
                if item.live and item.op == "numbers":
                    (storage, index), _ = item.args
                    source = "candidate" if storage == "candidate" else f"&inst->state.numbers[{self.numbers_slots[index]}]"
                    self.lines.append(f"{pad}const ftc_numbers *{self.name(item)} = {source};")
                elif item.live and item.op not in ("arg", "phi", "carry", "loop_index"):
                    self.lines.append(f"{pad}const double {self.name(item)} = {self.expression(item)};")
            elif isinstance(item, Store):
                storage, index = item.slot
                self.lines.append(f"{pad}{self.slot(storage, index)} = {self.operand(item.value)};")
            elif isinstance(item, SeedRng):
                seeds = ", ".join(self.operand(s) for s in item.seeds)
                self.lines.append(f"{pad}{{ const double seeds[] = {{{seeds}}}; "
                                  f"ftc_seed_rng(&inst->rngs[{item.rng}], seeds, {len(item.seeds)}); }}")
            elif isinstance(item, Require):
                self.emit_require(item, pad)
            elif isinstance(item, DelayReset):
                self.lines.append(f"{pad}inst->state.delays[{item.line}].count = 0;")
            elif isinstance(item, DelayPush):
                self.lines.append(f"{pad}ftc_delay_push(&inst->state.delays[{item.line}], {self.operand(item.value)});")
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
            if isinstance(value, Node) and value.op == "load" and value.choices:
                storage, index = value.args[0]
                text = f"ftc_choice_text(&ftc_variables[{self.value_name(index)}], {self.operand(value)})"
                self.lines.append(f"{pad}    ftc_message_string(inst, {text}, {int(conversion == 'r')});")
            elif isinstance(value, Node) and value.op == "load" and value.args[0][1] in self.numbers_slots:
                text = f"inst->state.numbers[{self.numbers_slots[value.args[0][1]]}].text"
                self.lines.append(f"{pad}    ftc_message_string(inst, {text}, {int(conversion == 'r')});")
            elif kind:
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
        live = [k for k, phi in enumerate(item.results) if phi.live]  # results something reads
        results = [self.name(item.results[k], "c") for k in live]
        if results:
            self.lines.append(f"{pad}double {', '.join(results)};")
        self.lines.append(f"{pad}if {self.truth(item.condition)} {{")
        self.emit(item.then, indent + 1)
        for name, k in zip(results, live):
            self.lines.append(f"{pad}    {name} = {self.operand(item.then_values[k])};")
        self.lines.append(f"{pad}}} else {{")
        self.emit(item.otherwise, indent + 1)
        for name, k in zip(results, live):
            self.lines.append(f"{pad}    {name} = {self.operand(item.otherwise_values[k])};")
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


def write_kernel(name: str, root: Region, arguments: Tuple[str, ...], tables: List[Tuple[float, ...]],
                 numbers_slots: Optional[Dict[int, int]] = None, candidate: bool = False,
                 slot_names: Optional[Dict[str, List[str]]] = None) -> str:
    """The C function ``int name(ftc_instance *inst, double args...)`` of a traced kernel body.

    ``numbers_slots`` maps the value reference of each ``NumberRows`` parameter to its slot in
    ``inst->state.numbers``; ``candidate`` adds the ``const ftc_numbers *candidate`` argument of a
    format check; ``slot_names`` gives the C names of the values (``"v"``: ``vr_<name>`` by value
    reference) and kernel states (``"s"``: ``st_<name>``) the code addresses them by (default:
    their numbers).
    """
    mark_live(root)
    writer = KernelWriter(tables, numbers_slots, slot_names)
    writer.name_arguments(root)
    writer.emit(root, 1)
    parameters = "".join(f", double {a}" for a in arguments) + (", const ftc_numbers *candidate" if candidate else "")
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
