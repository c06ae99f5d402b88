"""Refusal parity of parameter *relations*: every ``ops.require`` of a block's ``kernel_check`` (and
of its string formats) is triggered by some parameter set, and the native FMU refuses exactly the
parameter sets the Python FMU refuses, with the same messages.

Parameter sets are drawn at random (seeded) around the defaults, within the declared ranges,
string parameters from their choices; a few targeted sets reach relations random draws rarely do.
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
from ftc_fmu.core.trace import Require, TraceNamespace, kernel_signatures, kernel_slots, trace_kernel
from ftc_fmu.fmi.build import available_scripts, has_kernels, load_slave_class

from .fmi_helpers import open_fmu

KERNEL_FMUS = [name for name in available_scripts() if has_kernels(name)]
SAMPLES = 60
#: Texts tried for a NumberRows parameter besides its default.
NUMBER_TEXTS = ("-1 1; 2 -2", "-2 2; 1 -1", "1 0.6", "1 0.5 0.2", "-3 2 1; 0.5 -1 0.5; 1 1 -2", "0 0; 1 1; 2 0",
                "1", "0.3 0.7", "-1 1 0; 2 -2 0")


def _requirement_templates(block_class: type) -> List[str]:
    """The message templates of every ``ops.require`` in ``kernel_check``."""
    templates: List[str] = []
    slots = kernel_slots(block_class)
    rngs = {n: k for k, n in enumerate(block_class.kernel_rngs)}

    def walk(region) -> None:
        for item in region.body:
            if isinstance(item, Require):
                templates.append(item.template)
            for child in ("then", "otherwise", "body"):
                inner = getattr(item, child, None)
                if inner is not None and hasattr(inner, "body"):
                    walk(inner)

    root, _ = trace_kernel(block_class.kernel_check,
                           lambda tracer: TraceNamespace(block_class, slots, rngs, (), tracer))
    walk(root)
    return templates


def _pattern(template: str) -> re.Pattern:
    """A regex matching the messages ``template.format(...)`` gives."""
    parts = []
    for literal, field, _, _ in string.Formatter().parse(template):
        parts.append(re.escape(literal))
        if field is not None:
            parts.append(".*?")
    return re.compile("".join(parts))


def _draw(parameter, rng: random.Random) -> Any:
    if rng.random() < 0.4:
        return parameter.default
    if parameter.choices is not None:
        return rng.choice(parameter.choices)
    if parameter.kind is bool:
        return rng.random() < 0.5
    if parameter.kind is str:
        return rng.choice(NUMBER_TEXTS) if isinstance(parameter.format, NumberRows) else parameter.default
    low = parameter.min if parameter.min is not None else -1e6
    high = parameter.max if parameter.max is not None else 1e6
    if parameter.kind is int:
        return rng.randint(int(low), int(min(high, low + 12)))
    span = max(abs(float(parameter.default)) * 3.0, 1.0)
    a, b = max(low, parameter.default - span), min(high, parameter.default + span)
    return rng.choice([a, b, rng.uniform(a, b), rng.uniform(a, b), parameter.default * 0.5])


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
    rng = random.Random(sum(map(ord, name)))
    fired = set()
    for sample in range(SAMPLES + 6 * len({re.sub(r"\d+", "#", t) for t in templates}) if templates else 3):
        values = {p.name: _draw(p, rng) for p in block_class.parameters}
        python = _outcome(fmu(name), values)
        native = _outcome(native_fmu(name), values)
        assert native == python, f"{name}, parameters {values}"
        for message in python[0]:
            for k, template in enumerate(templates):
                if _pattern(template).search(message):
                    fired.add(k)
    # the same relation on every channel counts once (channel numbers aside, the code is one)
    relations = {re.sub(r"\d+", "#", t) for t in templates}
    triggered = {re.sub(r"\d+", "#", templates[k]) for k in fired}
    missing = sorted(relations - triggered)
    assert not missing, f"{name}: relations no parameter set triggered: {missing}"
