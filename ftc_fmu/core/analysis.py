"""What a block's kernels read and write, found by tracing them: for the model descriptions and the C model.

The kernels are traced (:mod:`ftc_fmu.core.trace`) with a namespace standing in for the block whose
variables sit in the slots of an FMU's variables (:func:`model_slots`). From the recorded operations:

* :func:`kernel_reads`: what each kernel reads before writing it (FMI 3.0's ``InitialUnknown``
  dependencies read ``kernel_init``'s);
* :func:`output_sources`: where each output's value comes from (the parameters, inputs and time it
  is computed from, and whether a kernel state is among them): FMI 3.0's ``Output`` dependencies.

Both are supersets of the true dependencies, never less. The C model of a native FMU
(:mod:`ftc_fmu.backends.native.codegen`) uses the same slots and kernel list.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, FrozenSet, Iterator, List, Sequence, Tuple

from .kernels import KernelBlock
from .trace import (CondStatement, FoldStatement, Node, Region, Slot, Store, TraceError, TraceNamespace,
                    trace_kernel)


class NativeModelError(TraceError):
    """A block cannot become a native FMU (no kernels, or a kernel that cannot be traced)."""


@dataclass(frozen=True)
class Variable:
    """One FMI variable of the model description, with the declaration it came from."""

    value_reference: int
    name: str
    type_name: str
    causality: str
    declaration: object
    #: fixed, tunable (parameters), discrete or continuous (FMI's default): a fixed parameter is
    #: refused once initialization has ended
    variability: str = "continuous"


def model_slots(block_class: type[KernelBlock], variables: Sequence[Variable],
                extra_states: Sequence[str] = ()) -> Dict[str, Slot]:
    """The slot of every name a kernel may use: the FMU's variables (``v``, at their value
    reference), the kernel states and ``extra_states`` (``s``, in order) and the time.

    Raises
    ------
    NativeModelError
        If a kernel state has the name of a variable.
    """
    slots: Dict[str, Slot] = {}
    for variable in variables:
        declaration = variable.declaration
        choices = (tuple(declaration.choices) if getattr(declaration, "kind", None) is str
                   and getattr(declaration, "choices", None) else None)
        integer = getattr(declaration, "kind", None) is int
        slots[variable.name] = Slot(variable.name, "v", variable.value_reference, choices, integer)
    for k, name in enumerate((*block_class.kernel_states, *extra_states)):
        if name in slots:
            raise NativeModelError(f"{block_class.__name__}: kernel state {name!r} has the name of a variable")
        slots[name] = Slot(name, "s", k)
    slots["time"] = Slot("time", "time", 0)
    return slots


def model_kernels(block_class: type[KernelBlock]) -> Tuple[Tuple[str, object, Tuple[str, ...], Tuple[str, ...]], ...]:
    """``(C name, kernel, C arguments, attributes it may write)`` of the four kernels."""
    states = tuple(block_class.kernel_states)
    return (
        ("ftc_model_check", block_class.kernel_check, (), ()),
        ("ftc_model_init", block_class.kernel_init, (), (*states, *block_class.kernel_rngs,
                                                         *block_class.kernel_delay_lines)),
        ("ftc_model_outputs", block_class.kernel_outputs, (), tuple(o.name for o in block_class.outputs)),
        ("ftc_model_advance", block_class.kernel_advance, ("t", "h"), states),
    )


def kernel_reads(block_class: type[KernelBlock], variables: Sequence[Variable]) -> Dict[str, FrozenSet[str]]:
    """What each kernel reads before writing it: ``{C kernel name: names}``.

    The names are those of ``variables`` (parameters, inputs, outputs), of kernel states, and
    ``"time"`` for the block's time. The kernels are traced as for the C model; a value read on a
    branch that a configuration never takes still counts (the sets may be larger than needed,
    never smaller).

    Raises
    ------
    NativeModelError
        If a kernel cannot be traced.
    """
    slots = model_slots(block_class, variables)
    rngs = {name: k for k, name in enumerate(block_class.kernel_rngs)}
    reads: Dict[str, FrozenSet[str]] = {}
    for c_name, function, arguments, writable in model_kernels(block_class):
        def namespace(tracer, writable=writable):
            return TraceNamespace(block_class, slots, rngs, writable, tracer)
        try:
            root, _ = trace_kernel(function, namespace, *arguments)
        except TraceError as exc:
            raise NativeModelError(f"{block_class.__name__}.{function.__name__}: {exc}") from None
        reads[c_name] = frozenset(node.name for node in root.body
                                  if isinstance(node, Node) and node.op == "load" and node.name)
    return reads


def _walk_sources(values: Sequence[object]) -> Tuple[FrozenSet[str], bool]:
    """``(names of the variables and "time" the traced values come from, whether a kernel state does)``.

    Kernel states, generators and delay lines count as state. Result k of a branch comes from
    the condition and the k-th value of each side; a value of a loop from everything the loop
    uses (more than it needs, never less).
    """
    names, uses_state, seen, stack = set(), False, set(), list(values)
    while stack:
        item = stack.pop()
        if id(item) in seen:
            continue
        seen.add(id(item))
        if isinstance(item, Node):
            if item.op == "load":
                storage = item.args[0][0]
                if storage == "s":
                    uses_state = True
                else:
                    names.add(item.name)
                continue
            if item.op == "numbers":
                names.add(item.args[1])
                continue
            if item.op in ("draw", "delay_read", "delay_count"):
                uses_state = True
            if item.op == "phi":  # result k of a branch: the condition and the k-th value of each side
                statement, k = item.args
                stack.extend((statement.condition, statement.then_values[k], statement.otherwise_values[k]))
                continue
            stack.extend(item.args)
        elif isinstance(item, CondStatement):
            stack.extend((item.condition, *item.then_values, *item.otherwise_values))
        elif isinstance(item, FoldStatement):
            stack.extend((item.count, *item.initial, *item.next_values))
        elif isinstance(item, (tuple, list)):
            stack.extend(item)
    return frozenset(names), uses_state


def _stores(region: Region) -> Iterator[Store]:
    for item in region.body:
        if isinstance(item, Store):
            yield item
        elif isinstance(item, CondStatement):
            yield from _stores(item.then)
            yield from _stores(item.otherwise)
        elif isinstance(item, FoldStatement):
            yield from _stores(item.body)


def output_sources(block_class: type[KernelBlock], variables: Sequence[Variable]) -> Dict[str, Tuple[FrozenSet[str], bool]]:
    """Where each output's value comes from: ``{output: (names read, whether a kernel state is read)}``.

    Traced from ``kernel_outputs`` backwards from the output's stores: the names are those of
    ``variables`` and ``"time"``; a kernel state (or generator, or delay line) read counts as the
    flag. An output the kernel does not store comes from everything the kernel reads.

    Raises
    ------
    NativeModelError
        If the kernel cannot be traced.
    """
    slots = model_slots(block_class, variables)
    rngs = {name: k for k, name in enumerate(block_class.kernel_rngs)}
    (_, function, arguments, writable), = [k for k in model_kernels(block_class) if k[0] == "ftc_model_outputs"]
    try:
        root, _ = trace_kernel(function, lambda tracer: TraceNamespace(block_class, slots, rngs, writable, tracer),
                               *arguments)
    except TraceError as exc:
        raise NativeModelError(f"{block_class.__name__}.{function.__name__}: {exc}") from None
    stores: Dict[str, List[object]] = {}
    for store in _stores(root):
        stores.setdefault(store.name, []).append(store.value)
    everything = _walk_sources([item for item in root.body])
    return {o.name: (_walk_sources(stores[o.name]) if o.name in stores else everything) for o in block_class.outputs}
