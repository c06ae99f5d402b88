"""Refusal parity of parameter *relations*: every ``ops.require`` of a block's ``kernel_check`` (and
of its string formats) is triggered by some parameter set, and the native FMU refuses exactly the
parameter sets the Python FMU refuses, with the same messages.

Parameter sets are drawn at random (seeded) around the defaults, within the declared ranges,
string parameters from their choices (options only the Python FMU has, ``native_options``, from
the values the native FMU takes); then, for every relation no random set triggered, sets that vary
only the parameters the relation reads (its condition and the conditions of the branches it sits
in, found in the traced kernel) towards the ends of their ranges.
"""

from __future__ import annotations

import math
import random
import re
import string
from pathlib import Path
from typing import Any, Dict, List, Tuple

import pytest

from ftc_fmu.core.formats import NumberRows
from ftc_fmu.core.trace import CondStatement, Node, Require, TraceNamespace, kernel_signatures, kernel_slots, trace_kernel
from ftc_fmu.fmu.registry import available_scripts, has_kernels, load_slave_class

from .fmi_helpers import open_fmu

KERNEL_FMUS = [name for name in available_scripts() if has_kernels(name)]
SAMPLES = 40
#: Sets tried per relation that no random set triggered, varying only what the relation reads.
TARGETED_TRIES = 200
#: Texts tried for a NumberRows parameter besides its default.
NUMBER_TEXTS = ("-1 1; 2 -2", "-2 2; 1 -1", "1 0.6", "1 0.5 0.2", "-3 2 1; 0.5 -1 0.5; 1 1 -2", "0 0; 1 1; 2 0",
                "1", "0.3 0.7", "-1 1 0; 2 -2 0")


def _requirement_templates(block_class: type) -> List[Tuple[str, List[str]]]:
    """``(template, parameters it reads)`` of every ``ops.require`` in ``kernel_check``."""
    templates: List[Tuple[str, List[str]]] = []
    slots = kernel_slots(block_class)
    rngs = {n: k for k, n in enumerate(block_class.kernel_rngs)}
    parameter_at = {slot.index: name for name, slot in slots.items()
                    if slot.storage == "v" and slot.index < len(block_class.parameters)}

    def reads(value, found: set, seen: set) -> None:
        if isinstance(value, (tuple, list)):
            for item in value:
                reads(item, found, seen)
        elif isinstance(value, Node) and id(value) not in seen:
            seen.add(id(value))
            if (value.op in ("load", "numbers") and value.args and value.args[0][0] == "v"
                    and value.args[0][1] in parameter_at):  # a parameter, or the parsed rows of one
                found.add(parameter_at[value.args[0][1]])
            reads(value.args, found, seen)

    def walk(region, conditions: Tuple[Any, ...]) -> None:
        for item in region.body:
            if isinstance(item, Require):
                found: set = set()
                reads((item.condition, *conditions), found, set())
                templates.append((item.template, sorted(found)))
            inner_conditions = conditions + ((item.condition,) if isinstance(item, CondStatement) else ())
            for child in ("then", "otherwise", "body"):
                inner = getattr(item, child, None)
                if inner is not None and hasattr(inner, "body"):
                    walk(inner, inner_conditions)

    root, _ = trace_kernel(block_class.kernel_check,
                           lambda tracer: TraceNamespace(block_class, slots, rngs, (), tracer))
    walk(root, ())
    return templates


def _pattern(template: str) -> re.Pattern:
    """A regex matching the messages ``template.format(...)`` gives."""
    parts = []
    for literal, field, _, _ in string.Formatter().parse(template):
        parts.append(re.escape(literal))
        if field is not None:
            parts.append(".*?")
    return re.compile("".join(parts))


def _draw(parameter, rng: random.Random, native_values: Dict[str, Tuple[Any, ...]],
          keep_default: float = 0.4) -> Any:
    if rng.random() < keep_default:
        return parameter.default
    if parameter.name in native_values:
        return rng.choice(native_values[parameter.name])
    if parameter.choices is not None:
        return rng.choice(parameter.choices)
    if parameter.kind is bool:
        return rng.random() < 0.5
    if parameter.kind is str:
        return rng.choice(NUMBER_TEXTS) if isinstance(parameter.format, NumberRows) else parameter.default
    low = parameter.min if parameter.min is not None else -1e6
    high = parameter.max if parameter.max is not None else 1e6
    if keep_default < 0.4 and rng.random() < 0.5:  # targeted: the ends of the range
        return rng.choice([low, high]) if parameter.kind is float else int(rng.choice([low, min(high, low + 12), high]))
    if parameter.kind is int:
        return rng.randint(int(low), int(min(high, low + 12)))
    span = max(abs(float(parameter.default)) * 3.0, 1.0)
    a, b = max(low, parameter.default - span), min(high, parameter.default + span)
    return rng.choice([a, b, rng.uniform(a, b), rng.uniform(a, b), parameter.default * 0.5,
                       min(max(-parameter.default, a), b), min(max(0.0, a), b)])


def _outcome(path: Path, values: Dict[str, Any]) -> Tuple[List[str], str]:
    """(log, status) of setting ``values`` in initialization mode and ending it."""
    with open_fmu(path, instance_name="probe") as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        for name, value in values.items():
            try:
                handle.set(**{name: value})
            except Exception:
                pass
        try:
            handle.fmu.exitInitializationMode()
            status = "ok"
        except Exception as exc:
            status = type(exc).__name__
        return list(handle.log), status


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_and_python_fmus_refuse_the_same_parameter_relations(fmu, native_fmu, name):
    block_class = load_slave_class(name).block_class
    templates = _requirement_templates(block_class)
    native_values = {option: tuple(allowed) for option, (allowed, _) in block_class.native_options.items()}
    by_name = {p.name: p for p in block_class.parameters}
    rng = random.Random(sum(map(ord, name)))
    fired = set()

    def probe(values: Dict[str, Any]) -> None:
        python = _outcome(fmu(name), values)
        native = _outcome(native_fmu(name), values)
        assert native == python, f"{name}, parameters {values}"
        for message in python[0]:
            for k, (template, _) in enumerate(templates):
                if _pattern(template).search(message):
                    fired.add(k)

    for _ in range(SAMPLES if templates else 3):
        probe({p.name: _draw(p, rng, native_values) for p in block_class.parameters})
    # the same relation on every channel counts once (channel numbers aside, the code is one)
    relation = [re.sub(r"\d+", "#", template) for template, _ in templates]
    for k, (template, reads) in enumerate(templates):
        if relation[k] in {relation[j] for j in fired} or not reads:
            continue
        for _ in range(TARGETED_TRIES):
            values = {p.name: (p.default if p.name not in native_values else native_values[p.name][0])
                      for p in block_class.parameters}
            values.update({r: _draw(by_name[r], rng, native_values, keep_default=0.15) for r in reads})
            probe(values)
            if k in fired:
                break
    missing = sorted(set(relation) - {relation[k] for k in fired})
    assert not missing, f"{name}: relations no parameter set triggered: {missing}"
