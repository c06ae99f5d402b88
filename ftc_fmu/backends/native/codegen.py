"""The C model of a kernel block: ``model.h`` and ``model.c`` for the generic FMI runtime.

From the block's declarations (the same ones its modelDescription.xml comes from) this writes the
variable table (value reference = index, type, causality, range and the texts the Python FMU uses
in its refusals), the default values, and the four kernels traced to C.
"""

from __future__ import annotations

import re
from typing import Dict, List, Sequence, Tuple
from xml.etree.ElementTree import Element

from ...core import Block
from ...core.analysis import NativeModelError, Variable, model_kernels, model_slots
from ...core.formats import NumberRows, StageSet
from ...core.kernels import KernelBlock
from ...core.ports import Input, Parameter
from ...core.trace import Slot, TraceError, TraceNamespace, trace_kernel, trace_numbers_check
from ...fmu.declaration import me_value_references
from .channels_c import ChannelTable, channel_call_loops
from .emit_c import c_double, c_string, write_kernel, write_tables

_TYPE_CODES = {"Real": "FTC_REAL", "Integer": "FTC_INTEGER", "Boolean": "FTC_BOOLEAN", "String": "FTC_STRING"}
_CAUSALITY_CODES = {"parameter": "FTC_PARAMETER", "input": "FTC_INPUT", "output": "FTC_OUTPUT"}
#: A variable's variability as the runtime's ftc_variability (a fixed parameter is refused after
#: initialization; FMI's default variability is continuous).
_VARIABILITY_CODES = {"fixed": "FTC_FIXED", "tunable": "FTC_TUNABLE", "discrete": "FTC_DISCRETE",
                      "continuous": "FTC_CONTINUOUS"}


#: FMI 3.0's variable elements by the FMI 2.0 type name the runtime uses.
_FMI3_TYPES = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "String": "String"}


def variables_from_model_description(root: Element, block_class: type[Block]) -> List[Variable]:
    """The variables of ``root`` (an FMI 2.0 or 3.0 modelDescription) in value-reference order.

    Their value references are checked to be 0..N-1; FMI 3.0's independent variable (the time,
    which the runtime keeps apart) is left out.
    """
    declarations: Dict[str, object] = {p.name: p for p in (*block_class.parameters, *block_class.inputs,
                                                            *block_class.outputs)}
    variables = []
    for scalar in root.find("ModelVariables"):
        name = scalar.get("name")
        if scalar.get("causality") in ("independent", "local"):  # time; Model Exchange states, derivatives
            continue
        type_name = scalar[0].tag if scalar.tag == "ScalarVariable" else _FMI3_TYPES[scalar.tag]
        variables.append(Variable(int(scalar.get("valueReference")), name, type_name, scalar.get("causality"),
                                  declarations[name], scalar.get("variability", "continuous")))
    variables.sort(key=lambda v: v.value_reference)
    if [v.value_reference for v in variables] != list(range(len(variables))):
        raise NativeModelError("the native runtime needs value references 0..N-1")
    return variables


def c_names(prefix: str, names: Sequence[str]) -> List[str]:
    """C identifiers ``<prefix><name>`` of ``names`` (other characters become ``_``; repeats get ``_2``, ...)."""
    out: List[str] = []
    for name in names:
        base = prefix + re.sub(r"[^A-Za-z0-9_]", "_", name)
        candidate, k = base, 1
        while candidate in out:
            k += 1
            candidate = f"{base}_{k}"
        out.append(candidate)
    return out


def _enum(type_name: str, comment: str, names: Sequence[str]) -> List[str]:
    """``typedef enum { name = 0, ... } type_name;``: the C names of the slots of one array, by index."""
    if not names:
        return []
    return [f"/* {comment} */", "typedef enum {",
            *(f"    {name} = {k}," for k, name in enumerate(names)), f"}} {type_name};", ""]


def _unit_text(unit: str) -> str:
    return f" {unit}" if unit not in ("", "1") else ""


def _spellings(block_class: type[Block], parameter: Parameter) -> List[Tuple[str, int]]:
    """The texts a string parameter stores (after its format canonicalised them), with their codes."""
    return [(choice, k) for k, choice in enumerate(parameter.choices or ())]


class FormatTables:
    """The C data of the string formats of one model: stage sets, number rows and their checks."""

    def __init__(self, slot_names: Dict[str, List[str]]) -> None:
        self.slot_names = slot_names
        self.lines: List[str] = []
        self.stage_sets: List[Tuple[StageSet, str]] = []
        self.numbers: Dict[int, int] = {}        # value reference -> slot in inst->state.numbers
        self.checks: List[Tuple[object, str]] = []
        self.functions: List[str] = []
        self.max_rows = self.max_columns = self.max_length = 1

    def stage_set(self, fmt: StageSet) -> str:
        for known, name in self.stage_sets:
            if known == fmt:
                return f"&{name}"
        k = len(self.stage_sets)
        name = f"ftc_stage_set_{k}"
        names = [n for g in fmt.groups for n in g]
        groups = [g for g, group in enumerate(fmt.groups) for _ in group]
        aliases_from = [a for a, _ in fmt.aliases] or [""]
        aliases_to = [b for _, b in fmt.aliases] or [""]
        self.lines += [
            f"static const char *const {name}_names[] = {{{', '.join(c_string(n) for n in names)}}};",
            f"static const int {name}_groups[] = {{{', '.join(str(g) for g in groups)}}};",
            f"static const char *const {name}_solo[] = {{{', '.join(c_string(n) for n in fmt.solo) or c_string('')}}};",
            f"static const char *const {name}_from[] = {{{', '.join(c_string(a) for a in aliases_from)}}};",
            f"static const char *const {name}_to[] = {{{', '.join(c_string(a) for a in aliases_to)}}};",
            f"static const ftc_stage_set {name} = {{{len(names)}, {name}_names, {name}_groups, {len(fmt.groups)}, "
            f"{len(fmt.solo)}, {name}_solo, {len(fmt.aliases)}, {name}_from, {name}_to, {c_string(fmt.allowed)}}};"]
        self.stage_sets.append((fmt, name))
        return f"&{name}"

    def number_rows(self, fmt: NumberRows, value_reference: int, tables: List[Tuple[float, ...]]) -> Tuple[int, str]:
        slot = self.numbers.setdefault(value_reference, len(self.numbers))
        self.max_rows = max(self.max_rows, fmt.max_rows)
        self.max_columns = max(self.max_columns, fmt.max_columns)
        self.max_length = max(self.max_length, fmt.max_length)
        if fmt.check is None:
            return slot, "NULL"
        for known, name in self.checks:
            if known is fmt.check:
                return slot, name
        name = f"ftc_check_numbers_{len(self.checks)}"
        root = trace_numbers_check(fmt.check)
        self.functions.append("static " + write_kernel(name, root, (), tables, self.numbers, candidate=True,
                                                         slot_names=self.slot_names))
        self.checks.append((fmt.check, name))
        return slot, name


def _variable_entry(block_class: type[Block], variable: Variable, vr_name: str, formats: "FormatTables",
                    tables: List[Tuple[float, ...]]) -> Tuple[str, str]:
    declaration = variable.declaration
    has_min = has_max = 0
    minimum = maximum = 0.0
    unit_text = allowed_text = ""
    n_choices = n_spellings = 0
    choices_name = spellings_name = codes_name = "NULL"
    allow_nonfinite = 0
    stage_set, numbers_slot, numbers_what, rows, columns, length, check, default_text = "NULL", -1, "", 0, 0, 0, "NULL", ""
    lines = []
    if isinstance(declaration, Parameter):
        unit_text = _unit_text(declaration.unit)
        allowed_text = declaration.range_text()
        if declaration.kind in (int, float) and declaration.min is not None:
            has_min, minimum = 1, float(declaration.min)
        if declaration.kind in (int, float) and declaration.max is not None:
            has_max, maximum = 1, float(declaration.max)
        if declaration.choices is not None:
            choices = [str(c) for c in declaration.choices]
            n_choices = len(choices)
            choices_name = f"ftc_choices_{variable.value_reference}"
            lines.append(f"static const char *const {choices_name}[] = {{{', '.join(c_string(c) for c in choices)}}};")
            if declaration.kind is str:
                table = _spellings(block_class, declaration)
                n_spellings = len(table)
                spellings_name = f"ftc_spellings_{variable.value_reference}"
                codes_name = f"ftc_codes_{variable.value_reference}"
                lines.append(f"static const char *const {spellings_name}[] = "
                             f"{{{', '.join(c_string(s) for s, _ in table)}}};")
                lines.append(f"static const int {codes_name}[] = {{{', '.join(str(c) for _, c in table)}}};")
        if isinstance(declaration.format, StageSet):
            stage_set = formats.stage_set(declaration.format)
        elif isinstance(declaration.format, NumberRows):
            fmt = declaration.format
            numbers_slot, check = formats.number_rows(fmt, variable.value_reference, tables)
            numbers_what, rows, columns, length = fmt.what, fmt.max_rows, fmt.max_columns, fmt.max_length
            default_text = declaration.default
        elif declaration.kind is str and declaration.choices is None:
            raise NativeModelError(f"{block_class.__name__}: string parameter {declaration.name!r} has neither "
                                   f"choices nor a format (ftc_fmu.core.formats): the native runtime cannot store it")
    elif isinstance(declaration, Input):
        allow_nonfinite = int(declaration.allow_nonfinite)
        if declaration.kind is str:
            raise NativeModelError(f"{block_class.__name__}: string input {declaration.name!r} is not supported")
    # designated initializers: a field left out is 0 / NULL
    fields = [f".name = {c_string(variable.name)}", f".type = {_TYPE_CODES[variable.type_name]}",
              f".causality = {_CAUSALITY_CODES[variable.causality]}"]
    if has_min:
        fields.append(f".has_min = 1, .min = {c_double(minimum)}")
    if has_max:
        fields.append(f".has_max = 1, .max = {c_double(maximum)}")
    fields.append(f".unit_text = {c_string(unit_text)}, .allowed_text = {c_string(allowed_text)}")
    if n_choices:
        fields.append(f".n_choices = {n_choices}, .choices = {choices_name}")
    if n_spellings:
        fields.append(f".n_spellings = {n_spellings}, .spellings = {spellings_name}, .spelling_codes = {codes_name}")
    if allow_nonfinite:
        fields.append(".allow_nonfinite = 1")
    if stage_set != "NULL":
        fields.append(f".stage_set = {stage_set}")
    fields.append(f".numbers_slot = {numbers_slot}")
    if numbers_slot >= 0:
        fields.append(f".numbers_what = {c_string(numbers_what)}, .numbers_max_rows = {rows}, "
                      f".numbers_max_columns = {columns}, .numbers_max_length = {length}, .numbers_check = {check}, "
                      f".default_text = {c_string(default_text)}")
    fields.append(f".variability = {_VARIABILITY_CODES[variable.variability]}")
    entry = f"    [{vr_name}] = {{{', '.join(fields)}}},"
    return "\n".join(lines), entry


def _default(variable: Variable) -> float:
    declaration = variable.declaration
    if isinstance(declaration, Parameter):
        value = declaration.default
        if declaration.kind is str:
            return float(list(declaration.choices).index(value)) if declaration.choices else 0.0
        return float(value)
    if isinstance(declaration, Input):
        return float(declaration.start)
    return 0.0


def _native_option_checks(block_class: type[KernelBlock], slots: Dict[str, Slot], fmu_name: str,
                          value_names: Sequence[str]) -> str:
    """C refusing, at initialization, the parameter values only the Python FMU can run."""
    lines = []
    for name, (allowed, reason) in block_class.native_options.items():
        slot = slots[name]
        vr = value_names[slot.index]
        codes = [float(slot.choices.index(a)) if slot.choices else float(a) for a in allowed]
        condition = " || ".join(f"inst->values[{vr}] == {c_double(c)}" for c in codes)
        shown = (f"ftc_message_text(inst, ftc_variables[{vr}].choices[(int)inst->values[{vr}]]);"
                 if slot.choices else f"ftc_message_repr(inst, inst->values[{vr}], {int(slot.integer)});")
        allowed_text = ", ".join(repr(a) for a in allowed)
        tail = (f" is not available in the native FMU ({reason}); allowed here: {allowed_text}. Use the Python "
                f"FMU of {fmu_name} (ftc-fmu build --backend python {fmu_name}) for this option")
        lines += [f"    if (!({condition})) {{",
                  "        ftc_message_begin(inst);",
                  f"        ftc_message_text(inst, {c_string(name + ' = ')});",
                  f"        {shown}",
                  f"        ftc_message_text(inst, {c_string(tail)});",
                  "        return 1;",
                  "    }"]
    return "\n".join(lines)


def me_extra_states(block_class: type[KernelBlock]) -> Tuple[str, ...]:
    """The kernel states a Model Exchange model appends: the derivatives, then the event indicators."""
    return (*(f"_me_der_{k}" for k in range(len(block_class.continuous_states))),
            *(f"_me_ind_{k}" for k in range(len(block_class.event_indicators))))


def _me_kernels(block_class: type[KernelBlock]) -> Tuple[Tuple[str, object, Tuple[str, ...], Tuple[str, ...]], ...]:
    """The kernels of a Model Exchange model: the four (outputs after ``kernel_me_inputs``), then
    the derivatives, the event indicators and the event update."""
    states = tuple(block_class.kernel_states)
    n = len(block_class.continuous_states)
    extra = me_extra_states(block_class)
    check, init, _, advance = model_kernels(block_class)
    return (check, init,
            ("ftc_model_outputs", block_class.me_kernel_outputs, (), (*states, *(o.name for o in block_class.outputs))),
            advance,
            ("ftc_model_derivatives", block_class.me_kernel_derivatives, ("t",), extra[:n]),
            ("ftc_model_event_indicators", block_class.me_kernel_event_indicators, ("t",), extra[n:]),
            ("ftc_model_event_update", block_class.me_kernel_event_update, ("t",), states))


def _check_me_counts(block_class: type[KernelBlock], fmu_name: str) -> None:
    """The right-hand side and the event indicators give as many values as declared (on a default block)."""
    block = block_class()
    block.reset(block_class.default_experiment.start_time)
    x = block.continuous_state_values()
    for what, values, declared in (("kernel_derivatives", block.derivatives_at(block.time, x), "continuous_states"),
                                   ("kernel_event_indicators", block.event_indicators_at(block.time, x),
                                    "event_indicators")):
        if len(values) != len(getattr(block_class, declared)):
            raise NativeModelError(f"{block_class.__name__}.{what} (FMU {fmu_name}) gives {len(values)} values, but "
                                   f"the block declares {len(getattr(block_class, declared))} {declared}")


def generate_model(block_class: type[Block], fmu_name: str, model_description: Element,
                   interface: str = "cs") -> Dict[str, str]:
    """``{"model.h": ..., "model.c": ...}`` for ``block_class``, whose modelDescription is given.

    ``interface="me"`` makes the model of a Model Exchange FMU: the kernel states get the
    derivatives and event indicators appended, and model.c has the kernels
    ``ftc_model_derivatives``, ``ftc_model_event_indicators`` and ``ftc_model_event_update``
    (``runtime/ftc_me.c`` calls them) and its outputs kernel calls ``kernel_me_inputs`` first.

    Raises
    ------
    NativeModelError
        If the block has no kernels or one of its kernels cannot be traced.
    """
    if not (isinstance(block_class, type) and issubclass(block_class, KernelBlock)):
        raise NativeModelError(f"{block_class.__name__} (FMU {fmu_name}) writes its math as plain Python, not as "
                               f"kernels (ftc_fmu.core.kernels.KernelBlock): it can be built as a Python FMU only")
    me = interface == "me"
    variables = variables_from_model_description(model_description, block_class)
    extra = me_extra_states(block_class) if me else ()
    if me:
        _check_me_counts(block_class, fmu_name)
    slots = model_slots(block_class, variables, extra)
    rngs = {name: k for k, name in enumerate(block_class.kernel_rngs)}
    states = [*block_class.kernel_states, *extra]
    kernels = _me_kernels(block_class) if me else model_kernels(block_class)
    value_names = c_names("vr_", [v.name for v in variables])
    state_names = c_names("st_", states)
    slot_names = {"v": value_names, "s": state_names}
    tables: List[Tuple[float, ...]] = []
    formats = FormatTables(slot_names)
    table_entries = []
    declarations = []
    for variable, vr_name in zip(variables, value_names):
        declaration, entry = _variable_entry(block_class, variable, vr_name, formats, tables)
        if declaration:
            declarations.append(declaration)
        table_entries.append(entry)
    functions = []
    # per-channel functions where there is more than one channel (with one, the kernel is its one copy)
    channel_kernels = getattr(block_class, "channel_kernels", {})
    if me or getattr(block_class, "n_channels", 0) < 2:
        channel_kernels = {}
    channels = ChannelTable(getattr(block_class, "n_channels", 0))
    for c_name, function, arguments, writable in kernels:
        def namespace(tracer, writable=writable):
            return TraceNamespace(block_class, slots, rngs, writable, tracer)

        def trace(kernel, name=function.__name__):
            try:
                return trace_kernel(kernel, namespace, *arguments)[0]
            except TraceError as exc:
                raise NativeModelError(f"{block_class.__name__}.{name} (FMU {fmu_name}): {exc}") from None
        written = None
        if function.__name__ in channel_kernels:
            written = _channel_kernel(block_class, c_name, channel_kernels[function.__name__], arguments, trace,
                                      channels, tables, formats, slot_names)
        if written is not None:
            parts, text = written
            functions += parts
        else:
            text = write_kernel(c_name, trace(function), arguments, tables, formats.numbers, slot_names=slot_names)
        if c_name == "ftc_model_check" and block_class.native_options:
            extra = _native_option_checks(block_class, slots, fmu_name, value_names)
            text = text.replace("    return 0;\n}\n", extra + "\n    return 0;\n}\n")
        functions.append(_section_comment(block_class, c_name, function) + text)
    experiment = block_class.default_experiment
    guid = model_description.get("guid") or model_description.get("instantiationToken")  # FMI 2.0 or 3.0
    header = "\n".join([
        f"/* {fmu_name}: generated by ftc-fmu from {block_class.__module__}.{block_class.__qualname__}; do not edit. */",
        "#ifndef FTC_MODEL_H", "#define FTC_MODEL_H",
        f"#define MODEL_IDENTIFIER {fmu_name}",
        f"#define FTC_GUID {c_string(guid)}",
        f"#define FTC_BLOCK_NAME {c_string(block_class.name)}",
        f"#define FTC_N_VALUES {len(variables)}",
        f"#define FTC_N_STATES {len(states)}",
        f"#define FTC_N_RNGS {len(block_class.kernel_rngs)}",
        f"#define FTC_N_NUMBERS {len(formats.numbers)}",
        f"#define FTC_N_DELAYS {len(block_class.kernel_delay_lines)}",
        f"#define FTC_NUMBERS_MAX_ROWS {formats.max_rows}",
        f"#define FTC_NUMBERS_MAX_COLUMNS {formats.max_columns}",
        f"#define FTC_NUMBERS_TEXT {formats.max_length}",
        f"#define FTC_DEFAULT_START_TIME {c_double(experiment.start_time)}",
        *(_me_header(block_class, model_description) if me else ()),
        "#endif", ""])
    defaults = ", ".join(c_double(_default(v)) for v in variables)
    source = "\n".join([
        f"/* {fmu_name}: generated by ftc-fmu from {block_class.__module__}.{block_class.__qualname__}; do not edit.",
        " * Each statement is one operation of the block's kernels, in the order Python performs them. */",
        '#include "ftc_runtime.h"', "",
        *_enum("ftc_value_reference", "the FMI variables: value reference = index in inst->values", value_names),
        *_enum("ftc_state_slot", "the kernel states: index in inst->states", state_names),
        *formats.lines, *declarations, "",
        *formats.functions, "",
        "/* the variable table: type, causality, range and the texts of the refusals, by value reference */",
        "const ftc_variable ftc_variables[FTC_N_VALUES] = {", *table_entries, "};", "",
        f"const double ftc_defaults[FTC_N_VALUES] = {{{defaults}}};", "",
        write_tables(tables),
        *(_me_tables(block_class) if me else ()),
        *(channels.declaration() if channels.fields else ()),
        *functions])
    return {"model.h": header, "model.c": source}


def _channel_kernel(block_class: type[KernelBlock], c_name: str, spelled: Tuple[object, Tuple[Tuple[str, ...], ...]],
                    arguments: Tuple[str, ...], trace, channels: ChannelTable, tables: List[Tuple[float, ...]],
                    formats: FormatTables, slot_names: Dict[str, List[str]]) -> "Tuple[List[str], str] | None":
    """A kernel written per channel (``channel_kernels``): its channel functions and the kernel calling them.

    Each part is traced for every channel and written once (:class:`ChannelTable`); None when the
    channels' texts differ in more than their slots, messages and indices (the kernel is then
    written out channel after channel, as any kernel).
    """
    shared, loops = spelled
    fields = dict(channels.fields)
    parts = []
    for loop in loops:
        for part in loop:
            texts = []
            for i in range(1, block_class.n_channels + 1):
                root = trace(lambda ns, ops, *a, part=part, i=i: getattr(ns, part)(ops, i, *a), part)
                texts.append(write_kernel(f"ftc_{part}", root, arguments, tables, formats.numbers,
                                          slot_names=slot_names))
            text = channels.template(texts)
            if text is None:
                channels.fields = fields
                return None
            text = text.replace("(ftc_instance *inst", "(ftc_instance *inst, const ftc_channel *ch", 1)
            method = getattr(block_class, part)
            summary = (method.__doc__ or part).strip().splitlines()[0]
            summary = re.sub(r":\w+:`([^`]*)`", r"\1", summary).replace("``", "")  # reST markup out
            parts.append(f"/* ---- ftc_{part}: {summary} (one channel, "
                         f"ch = &ftc_channels[i - 1]); traced from {method.__module__}.{method.__qualname__} */\n"
                         f"static {text}")
    body = (lambda ns, ops, *a: getattr(ns, shared)(ops, *a)) if shared else (lambda ns, ops, *a: None)
    text = write_kernel(c_name, trace(body), arguments, tables, formats.numbers, slot_names=slot_names)
    head, tail = text.rsplit("    return 0;\n}\n", 1)
    return parts, head + channel_call_loops(loops, block_class.n_channels, arguments) + "    return 0;\n}\n" + tail


#: What each kernel function of model.c does, for the comment that opens its section.
_KERNEL_ROLES = {
    "ftc_model_check": "refuse parameter values before initialization (returns 1 with a message)",
    "ftc_model_init": "the kernel states at the start time",
    "ftc_model_outputs": "the outputs at inst->state.time from the inputs and kernel states",
    "ftc_model_advance": "the kernel states from t to t + h (one communication step)",
    "ftc_model_derivatives": "the derivatives of the continuous states (Model Exchange)",
    "ftc_model_event_indicators": "the event indicators (Model Exchange)",
    "ftc_model_event_update": "the kernel states after an event (Model Exchange)",
}


def _section_comment(block_class: type[KernelBlock], c_name: str, function: object) -> str:
    """The comment that opens the section of one kernel in model.c: what it computes, traced from where."""
    role = _KERNEL_ROLES.get(c_name, "")
    source = f"{getattr(function, '__module__', block_class.__module__)}.{getattr(function, '__qualname__', c_name)}"
    return f"/* ---- {c_name}: {role}; traced from {source} */\n"


def _me_header(block_class: type[KernelBlock], model_description: Element) -> List[str]:
    fmi_version = 3 if model_description.get("fmiVersion", "").startswith("3") else 2
    state_vr, derivative_vr, indicator_vr = me_value_references(block_class, fmi_version)
    n, m, k = len(block_class.continuous_states), len(block_class.event_indicators), len(block_class.kernel_states)
    return ["#define FTC_MODEL_EXCHANGE 1",
            f"#define FTC_N_CONTINUOUS {n}",
            f"#define FTC_N_EVENT_INDICATORS {m}",
            f"#define FTC_DERIVATIVE_SLOT {k}",
            f"#define FTC_INDICATOR_SLOT {k + n}",
            f"#define FTC_STATE_VR {state_vr}",
            f"#define FTC_DERIVATIVE_VR {derivative_vr}",
            f"#define FTC_INDICATOR_VR {indicator_vr}"]


def _me_tables(block_class: type[KernelBlock]) -> List[str]:
    slots = [block_class.kernel_states.index(s.name) for s in block_class.continuous_states]
    return ["/* the kernel state of each continuous state */",
            f"const int ftc_continuous_slots[FTC_N_CONTINUOUS] = {{{', '.join(map(str, slots))}}};", ""]
