"""Kernels: the generated Python equals the interpreted kernels bit for bit; the tracer's rules."""

from __future__ import annotations

import math
from typing import Any, Dict, List, Tuple

import pytest

from ftc_fmu.core import Experiment, Input, Output, Parameter
from ftc_fmu.core.kernel_python import kernel_source
from ftc_fmu.core.kernels import KernelBlock
from ftc_fmu.core.ops import FLOAT_OPS
from ftc_fmu.core.trace import TraceError
from ftc_fmu.fmu.registry import available_scripts, has_kernels, load_slave_class

KERNEL_FMUS = [name for name in available_scripts() if has_kernels(name)]
STEPS = 400


def _inputs(block_class: type, k: int) -> Dict[str, Any]:
    """Inputs at their start values, Reals nudged by a small deterministic signal."""
    values = {}
    for i, port in enumerate(block_class.inputs):
        if port.kind is float:
            values[port.name] = port.start + 0.01 * math.sin(0.37 * k + 1.3 * i)
    return values


def _observe(block: KernelBlock, names: Tuple[str, ...]) -> List[Any]:
    return [getattr(block, n) for n in names]


def _run(block_class: type, interpreted: bool) -> List[Any]:
    """Outputs and kernel states at every step (or the exception that ended the run)."""
    block = block_class()
    h = block_class.default_experiment.step_size
    names = tuple(o.name for o in block_class.outputs) + tuple(block_class.kernel_states)
    trace: List[Any] = []
    try:
        if interpreted:
            block.kernel_check(FLOAT_OPS)
            block.time = 0.0
            block.kernel_init(FLOAT_OPS)
        for k in range(STEPS):
            for name, value in _inputs(block_class, k).items():
                setattr(block, name, value)
            if interpreted:
                block.kernel_outputs(FLOAT_OPS)
                trace.append(_observe(block, names))
                block.kernel_advance(FLOAT_OPS, k * h, h)
                block.time = k * h + h
            else:
                block.update_outputs()
                trace.append(_observe(block, names))
                block.compiled_advance(k * h, h)
                block.time = k * h + h
    except Exception as exc:  # both ways must fail alike
        trace.append((type(exc).__name__, str(exc)))
    return trace


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_generated_python_equals_the_interpreted_kernels(name):
    block_class = load_slave_class(name).block_class
    generated, interpreted = _run(block_class, False), _run(block_class, True)
    assert len(generated) == len(interpreted)
    for k, (a, b) in enumerate(zip(generated, interpreted)):
        assert repr(a) == repr(b), f"{name}: step {k} differs"


class _Gain(KernelBlock):
    parameters = (Parameter("k", 2.0, "", "gain", min=-10.0, max=10.0),
                  Parameter("n", 3, "", "repeats", min=0, max=10, kind=int))
    inputs = (Input("u", 0.0, "", "input"),)
    outputs = (Output("y", "", "output", depends_on=("u",)),)
    kernel_states = ("acc",)
    default_experiment = Experiment(0.0, 1.0, 0.1)

    def kernel_init(self, ops):
        self.acc = 0.0

    def kernel_outputs(self, ops):
        self.y = ops.fold(self.n, lambda j, y: (y + self.k * self.u,), (0.0,))[0]

    def kernel_advance(self, ops, t, h):
        self.acc = ops.cond(self.u > 0.0, lambda: self.acc + 1.0 / self.u, lambda: self.acc)


def test_a_small_block_runs_and_its_source_is_readable():
    block = _Gain(k=1.5)
    block.u = 2.0
    assert block.output_values()["y"] == 9.0
    block.step(0.0, 0.1)
    assert block.acc == 0.5
    block.u = 0.0  # the division sits in the branch that does not run
    block.step(0.1, 0.1)
    assert block.acc == 0.5
    assert "for j" in kernel_source(_Gain) and "if " in kernel_source(_Gain)


@pytest.mark.parametrize("body, message", [
    ("self.y = self.u if self.u > 0 else 0.0", "Python if/and/or/not/min/max"),
    ("self.y = max(self.u, 0.0)", "Python if/and/or/not/min/max"),
    ("self.y = float(self.u)", "float()"),
    ("self.z = self.u", "not an output or kernel state"),
    ("self.y = ops.hypot(self.u, 1.0)", "ops.hypot does not exist"),
])
def test_untraceable_kernels_are_refused_naming_the_line(body, message):
    namespace: Dict[str, Any] = {}
    exec(f"def kernel_outputs(self, ops):\n    {body}\n", namespace)
    block_class = type("Bad", (_Gain,), {"kernel_outputs": namespace["kernel_outputs"]})
    with pytest.raises(TraceError, match=message):
        block_class()


def test_every_c_function_of_the_tracer_has_its_python_twin():
    from ftc_fmu.core.kernel_python import _FUNCTIONS
    from ftc_fmu.backends.native.emit_c import _CALLS

    assert set(_CALLS) == set(_FUNCTIONS)


_TABLE = (10.0, 11.0, 12.0, 13.0)


class _Lookup(KernelBlock):
    """Indexes a table with an int state, with a float-valued state, and searches in a loop."""

    parameters = (Parameter("mode", "int", "", "how the state `i` is kept", choices=("int", "float")),
                  Parameter("reach", 3, "", "largest move of the search", min=0, max=3, kind=int))
    inputs = (Input("u", 0.0, "", "where the search goes"),)
    outputs = (Output("y", "", "table at the state", depends_on=()),
               Output("z", "", "table at the float state", depends_on=()))
    kernel_states = ("i", "f")
    default_experiment = Experiment(0.0, 1.0, 0.1)

    def kernel_init(self, ops):
        self.i = 0
        self.f = 0.0  # a float: indexing it needs int() in the generated Python

    def kernel_outputs(self, ops):
        self.y = ops.index(_TABLE, self.i)
        self.z = ops.index(_TABLE, self.f)

    def kernel_advance(self, ops, t, h):
        def body(j, i, going):
            def move():
                ahead = i + 1
                better = ops.logical_and(ahead <= 3, ops.logical_not(ops.index(_TABLE, ops.min(ahead, 3)) > self.u))
                return ops.where(better, ahead, i), better
            return ops.cond(going, move, lambda: (i, going))

        self.i = ops.fold(self.reach, body, (self.i, True))[0]
        self.f = ops.where(ops.logical_and(self.u > 11.5, self.f < 3.0), self.f + 1.0, self.f)


def test_generated_indexing_and_searching_equal_the_interpreted_kernels():
    """An int state indexes without int(), a float state with it; a fold whose going-flag turns
    false stops early in Python: the same values as running the kernels as written."""
    source = kernel_source(_Lookup)
    assert "[int((self.f))]" in source and "[(self.i)]" in source
    assert "break" in source
    for u in (9.0, 10.5, 11.7, 12.2, 20.0):
        generated, interpreted = _Lookup(), _Lookup()
        for k in range(4):
            for block in (generated, interpreted):
                block.u = u
            generated.step(k * 0.1, 0.1)
            interpreted.kernel_advance(FLOAT_OPS, k * 0.1, 0.1)
            generated.update_outputs()
            interpreted.kernel_outputs(FLOAT_OPS)
            assert (generated.i, generated.f, generated.y, generated.z) == (
                interpreted.i, interpreted.f, interpreted.y, interpreted.z)
            assert type(generated.i) is type(interpreted.i)
    assert generated.i == 3 and generated.y == 13.0 and generated.z == 13.0


def test_a_configured_block_is_made_by_its_configurations_class():
    """The class of the configuration's kernels is chosen at construction (CPython keeps the
    attributes inline only under the class that made the object); a configuration set later
    switches the class at the next reset."""
    block = _Lookup(mode="float")
    specialized = type(block)
    assert specialized is not _Lookup and specialized.__dict__["_generic_class"] is _Lookup
    assert type(_Lookup(mode="float")) is specialized
    later = _Lookup()
    assert type(later) is not specialized
    later.set_parameter("mode", "float")
    later.reset()
    assert type(later) is specialized
    with pytest.raises(Exception, match="mode"):
        _Lookup(mode="neither")
