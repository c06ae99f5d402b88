"""The block core: declarations, parameter checks, inputs, integrators."""

import math

import numpy as np
import pytest

from ftc_fmu.controllers.pid import PID
from ftc_fmu.core import (Block, BlockDefinitionError, Input, InputValueError, Output, Parameter,
                          ParameterError, UnknownNameError, make_integrator, rk4_step)
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper, analytic_response
from ftc_fmu.sources.signal import SignalSource


def test_out_of_range_parameter_names_parameter_value_and_range():
    block = MassSpringDamper()
    with pytest.raises(ParameterError) as info:
        block.set_parameter("m", -2.0)
    message = str(info.value)
    assert "MassSpringDamper.m" in message and "-2.0" in message and "[1e-09, 1e+09]" in message and "kg" in message


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "3", True])
def test_non_finite_or_mistyped_parameter_is_refused(value):
    with pytest.raises(ParameterError, match="MassSpringDamper.k"):
        MassSpringDamper(k=value)


def test_unknown_parameter_suggests_the_close_name():
    with pytest.raises(UnknownNameError, match="did you mean 'k'"):
        MassSpringDamper().set_parameter("kk", 1.0)


def test_choice_parameter_lists_allowed_values():
    with pytest.raises(ParameterError, match="one of 'constant', 'step'"):
        SignalSource(shape="triangle")


def test_integer_parameter_rejects_fractions():
    with pytest.raises(ParameterError, match="substeps"):
        MassSpringDamper(substeps=2.5)


def test_relations_between_parameters_are_checked_at_reset():
    with pytest.raises(ParameterError, match="u_min = 5 must be below u_max = 1"):
        PID(u_min=5.0, u_max=1.0)


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_input_is_refused_with_its_name(value):
    with pytest.raises(InputValueError, match=r"MassSpringDamper\.f = (nan|inf).*finite"):
        MassSpringDamper().set_input("f", value)


def test_bad_table_is_refused_with_the_point():
    with pytest.raises(ParameterError, match="point 2"):
        SignalSource(shape="table", table="0 0; 0 1")


def test_block_definition_errors():
    with pytest.raises(BlockDefinitionError, match="same name"):
        type("Bad", (Block,), {"parameters": (Parameter("u", 1.0),), "inputs": (Input("u"),)})
    with pytest.raises(BlockDefinitionError, match="not inputs"):
        type("Bad2", (Block,), {"outputs": (Output("y", depends_on=("nope",)),)})


def test_step_advances_exactly_h_and_outputs_refer_to_the_new_time():
    block = SignalSource(shape="ramp", slope=2.0)
    for k in range(5):
        block.step(block.time, 0.1)
    assert block.time == pytest.approx(0.5, abs=1e-15)
    assert block.output_values()["y"] == pytest.approx(1.0)


def test_rk4_has_fourth_order_global_error():
    """Halving the step divides the RK4 error on x' = -x by about 2**4 = 16."""
    f = lambda t, x: -x
    errors = []
    for substeps in (16, 32, 64):
        x = rk4_step(f, 0.0, np.array([1.0]), 2.0, substeps)
        errors.append(abs(x[0] - math.exp(-2.0)))
    ratios = [errors[i] / errors[i + 1] for i in range(2)]
    assert all(15.0 < r < 17.5 for r in ratios), ratios


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_adaptive_solver_option_for_stiff_plants():
    """The adaptive option integrates a stiff plant where explicit RK4 at the same step blows up."""
    stiff = MassSpringDamper(m=1.0, c=2e4, k=1.0, x0=1.0, solver="Radau")
    explicit = MassSpringDamper(m=1.0, c=2e4, k=1.0, x0=1.0, substeps=1)
    for k in range(100):
        stiff.step(k * 0.01, 0.01)
        explicit.step(k * 0.01, 0.01)
    # overdamped: x decays slowly with rate k/c = 5e-5 1/s
    assert stiff.output_values()["x"] == pytest.approx(math.exp(-5e-5 * 1.0), rel=1e-5)
    assert not abs(explicit.output_values()["x"]) < 10.0


def test_block_state_restore_reproduces_hidden_rng_state():
    source = SignalSource(shape="noise", seed=7, amplitude=0.5)
    for k in range(10):
        source.step(k * 0.01, 0.01)
    saved = source.get_state()
    first = []
    for k in range(10, 20):
        source.step(k * 0.01, 0.01)
        first.append(source.output_values()["y"])
    for _ in range(2):  # the same state may be restored many times
        source.set_state(saved)
        again = []
        for k in range(10, 20):
            source.step(k * 0.01, 0.01)
            again.append(source.output_values()["y"])
        assert again == first


def test_analytic_reference_matches_a_fine_block_run():
    block = MassSpringDamper(substeps=20)
    h = 1e-3
    for k in range(2000):
        block.step(k * h, h)
    expected = analytic_response(np.array([2.0]), 1.0, 0.4, 4.0, 1.0, 0.0)[0]
    assert block.output_values()["x"] == pytest.approx(expected, abs=1e-12)
