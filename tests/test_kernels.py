"""Kernels: the generated Python equals the interpreted kernels bit for bit; the tracer's rules."""

from __future__ import annotations

import math
from typing import Any, Dict, List, Tuple

import pytest

from ftc_fmu.core import Experiment, Input, Output, Parameter
from ftc_fmu.core.kernel_python import kernel_source
from ftc_fmu.core.kernels import FLOAT_OPS, KernelBlock
from ftc_fmu.core.trace import TraceError
from ftc_fmu.fmi.build import available_scripts, has_kernels, load_slave_class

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
    from ftc_fmu.native.emit_c import _CALLS

    assert set(_CALLS) == set(_FUNCTIONS)
