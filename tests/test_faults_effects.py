"""Fault effects, time profiles and activations against their formulas (blocks, no FMI)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftc_fmu.core import libm

from ftc_fmu.core.errors import ParameterError
from ftc_fmu.faults import (ACTUATOR_EFFECTS, ActuatorFault1, ActuatorFault2, ActuatorFault4, Profile,
                            SensorFault1, actuator_fault_block, dead_zone, hazard_rate, sensor_fault_block)
from ftc_fmu.core.ops import FLOAT_OPS
from ftc_fmu.faults.effects import loss_of_accuracy_square

from .conftest import REFERENCE_DIR


def run(block, steps: int, h: float, inputs=None, outputs=("y_1",), start: float = 0.0):
    """Step ``block`` from ``start``; ``inputs(t)`` gives the input values at each point.

    Returns the block's time at each communication point (``t_k + h`` as the block computes it,
    within an ulp of ``start + k h``) and one array per output, one row per point.
    """
    block.reset(start)
    data = {name: [] for name in outputs}
    times = []
    for t_k in start + h * np.arange(steps):  # the master's grid, as BlockDiagram passes it
        t = block.time
        times.append(t)
        if inputs is not None:
            block.set_inputs(**inputs(t))
        values = block.output_values()
        for name in outputs:
            data[name].append(values[name])
        block.step(float(t_k), h)
    return np.array(times), {k: np.array(v) for k, v in data.items()}


# ---------------------------------------------------------------------------------- profiles

def test_profile_shapes_follow_their_formulas():
    t = np.array([-1.0, 0.0, 0.999, 1.0, 1.5, 2.0, 3.7])
    step = Profile("step", offset=1.0, amplitude=-0.4, t0=1.0)
    assert [step.value(x) for x in t] == [1.0, 1.0, 1.0, 0.6, 0.6, 0.6, 0.6]  # t0 itself is after the step
    sine = Profile("sine", offset=0.5, amplitude=0.2, omega=3.0, phase=0.3, t0=0.5)
    assert [sine.value(x) for x in t] == [0.5 + 0.2 * math.sin(3.0 * (x - 0.5) + 0.3) for x in t]
    ramp = Profile("ramp", offset=0.1, amplitude=2.0, t0=1.0)
    assert [ramp.value(x) for x in t] == [0.1, 0.1, 0.1, 0.1, 0.1 + 2.0 * 0.5, 0.1 + 2.0, 0.1 + 2.0 * 2.7]
    square = Profile("square", offset=0.0, amplitude=0.5, omega=math.pi, t0=1.0)  # period 2 s
    assert [square.value(x) for x in (1.0, 1.9, 2.0, 2.9, 3.0, 3.5)] == [0.5, 0.5, -0.5, -0.5, 0.5, 0.5]
    assert Profile("constant", offset=0.7, amplitude=5.0).value(123.0) == 0.7
    assert step.bounds() == (0.6, 1.0) and sine.bounds() == (0.3, 0.7) and square.bounds() == (-0.5, 0.5)
    assert ramp.bounds() == (0.1, math.inf)
    cosine = Profile("sine", offset=0.5, amplitude=0.2, phase=math.pi / 2)
    assert all(abs(cosine.value(x) - (0.5 + 0.2 * math.cos(x))) < 1e-15 for x in t)


# ---------------------------------------------------------------------------------- actuator effects

def test_loe_factor_gain_and_bias():
    block = ActuatorFault4(effect_1="loe", rho_offset_1=0.4,
                           effect_2="gain", gain_profile_2="sine", gain_amplitude_2=0.8,      # AGV: 1 + 0.8 sin t
                           effect_3="bias", bias_profile_3="ramp", bias_amplitude_3=100.0, bias_t0_3=1.0,  # drift 100/s
                           activation_3="window", t_on_3=1.0,
                           effect_4="loe", rho_offset_4=0.8, activation_4="always")            # traction 1 - eta_T
    u = lambda t: {f"u_{i}": 3.0 * math.cos(t) + i for i in range(1, 5)}
    names = [f"{p}_{i}" for i in range(1, 5) for p in ("y", "rho", "bias", "active", "mode")]
    t, out = run(block, 3000, 1e-3, u, names)
    uu = {i: np.array([3.0 * math.cos(x) + i for x in t]) for i in range(1, 5)}
    sin_t = np.array([libm.FUNCTIONS.sin(x) for x in t])  # the blocks' sin (musl's, issue 26), not glibc's
    assert np.array_equal(out["y_1"], 0.4 * uu[1]) and np.all(out["rho_1"] == 0.4)
    assert np.array_equal(out["y_2"], (1.0 + 0.8 * sin_t) * uu[2])
    assert np.array_equal(out["rho_2"], 1.0 + 0.8 * sin_t)
    on = t >= 1.0
    assert np.array_equal(out["y_3"][~on], uu[3][~on])
    assert np.allclose(out["y_3"][on], uu[3][on] + 100.0 * (t[on] - 1.0), rtol=0, atol=1e-12)
    assert np.allclose(np.diff(out["bias_3"][on]), 100.0 * 1e-3, rtol=1e-9)  # drift slope
    assert np.array_equal(out["active_3"], on) and np.array_equal(out["mode_3"], on.astype(int))
    assert np.array_equal(out["y_4"], 0.8 * uu[4]) and out["active_4"].all()


@pytest.mark.parametrize("case, rho0, rho1, w_rho, b0, b1, checks", [
    (1, 0.8, 0.1, 1.0, 0.5, 0.2, {4.999: 10.0, 5.0: 7.597808, 6.0: 8.412619, 10.0: 7.788165}),
    (2, 0.6, 0.1, 2.0, 1.0, 0.3, {4.999: 10.0, 5.0: 6.541078, 6.0: 6.751478, 10.0: 7.661224}),
])
def test_arm_loe_plus_bias_check_values_and_reference_trace(case, rho0, rho1, w_rho, b0, b1, checks):
    """pure_feedback_arm.md §4.1: u_f = rho(t) u + b(t) from t_f = 5 s, absolute time, and its trace.

    The check values are printed to 7 significant digits (tolerance 5e-7); the reference CSV
    holds u and u_f to 10 digits (tolerance 1e-8 N m on |u_f| <= 85 N m).
    """
    params = dict(effect_1="loe_bias", t_on_1=5.0, rho_profile_1="sine", rho_offset_1=rho0, rho_amplitude_1=rho1,
                  rho_omega_1=w_rho, bias_profile_1="sine", bias_offset_1=b0, bias_amplitude_1=b1,
                  bias_phase_1=math.pi / 2)
    block = ActuatorFault1(**params)
    assert block.effect_1 == "loe+bias"
    for t, expected in checks.items():
        block.reset(0.0)
        block.time = t
        block.set_input("u_1", 10.0)
        assert block.output_values()["y_1"] == pytest.approx(expected, abs=5e-7)
    data = np.genfromtxt(REFERENCE_DIR / "pure_feedback_arm" / f"case{case}.csv", delimiter=",", names=True)
    commands = iter(data["u"])
    _, out = run(ActuatorFault1(**params), len(data), 1e-3, lambda t: {"u_1": next(commands)}, ("y_1",))
    assert np.max(np.abs(out["y_1"] - data["uf"])) < 1e-8


def test_dead_zone_on_both_sides_of_each_breakpoint():
    """high_order_deadzone.md §4: constant slopes (Example 1) and u-dependent slopes (Example 2)."""
    inputs = [-1.0, -0.2 - 1e-9, -0.2, -0.1, 0.0, 0.2999, 0.3, 0.3 + 1e-9, 2.0]
    expected = [0.7 * (-0.8), 0.7 * (-1e-9), 0.0, 0.0, 0.0, 0.0, 0.0, 0.8 * 1e-9, 0.8 * 1.7]
    block = ActuatorFault1(effect_1="dead_zone", h_l0_1=0.7, h_r0_1=0.8, b_l_1=-0.2, b_r_1=0.3)
    for u, y in zip(inputs, expected):
        block.set_input("u_1", u)
        assert block.output_values()["y_1"] == pytest.approx(y, rel=1e-6, abs=1e-15), u
    example2 = ActuatorFault1(effect_1="dead_zone", h_l0_1=0.8, h_l_sin_1=0.2, h_r0_1=0.75, h_r_cos_1=0.2,
                              b_l_1=-0.7, b_r_1=0.5)
    for u in (-3.0, -0.7001, -0.7, -0.6999, 0.0, 0.4999, 0.5, 0.5001, 4.0):
        example2.set_input("u_1", u)
        if u >= 0.5:
            y = (0.75 + 0.2 * math.cos(u)) * (u - 0.5)
        elif u <= -0.7:
            y = (0.8 + 0.2 * math.sin(u)) * (u + 0.7)
        else:
            y = 0.0
        assert example2.output_values()["y_1"] == y, u
        assert dead_zone(FLOAT_OPS, u, 0.8, 0.2, 0.75, 0.2, -0.7, 0.5) == y
    assert (0.75 + 0.2 * math.cos(4.0)) * 3.5 > 0  # sanity: slope positive where evaluated


def test_saturation_stuck_and_stage_order():
    u = lambda t: {"u_1": 4.0 * math.sin(3.0 * t), "u_2": 4.0 * math.sin(3.0 * t)}
    block = ActuatorFault2(effect_1="saturation", sat_min_1=-1.0, sat_max_1=2.5,
                           effect_2="stuck_hold", t_on_2=0.5004)
    t, out = run(block, 2000, 1e-3, u, ("y_1", "y_2", "active_2"))
    uu = 4.0 * np.sin(3.0 * t)
    assert np.array_equal(out["y_1"], np.clip(uu, -1.0, 2.5))
    onset = np.argmax(t >= 0.5004)            # first point of the window: t = 0.501 s
    assert t[onset] == pytest.approx(0.501)
    assert np.array_equal(out["y_2"][:onset], uu[:onset])
    assert np.all(out["y_2"][onset:] == uu[onset])  # the input at the onset, held
    stuck = ActuatorFault1(effect_1="stuck_value", stuck_value_1=-2.0, t_on_1=1.0, t_off_1=1.5)
    t, out = run(stuck, 2000, 1e-3, lambda t: {"u_1": t}, ("y_1", "active_1"))
    window = (t >= 1.0) & (t < 1.5)
    assert np.all(out["y_1"][window] == -2.0) and np.array_equal(out["y_1"][~window], t[~window])
    assert np.array_equal(out["active_1"], window)
    # dead_zone -> loe -> bias -> saturation, in that order
    chain = ActuatorFault1(effect_1="saturation+bias+loe+dead_zone", b_l_1=-0.5, b_r_1=0.5, h_l0_1=2.0, h_r0_1=2.0,
                           rho_offset_1=0.5, bias_offset_1=0.25, sat_min_1=-1.0, sat_max_1=1.0)
    assert chain.effect_1 == "dead_zone+loe+bias+saturation"
    for u_value in (-3.0, -0.6, 0.0, 0.7, 1.2, 5.0):
        chain.set_input("u_1", u_value)
        expected = min(max(0.5 * dead_zone(FLOAT_OPS, u_value, 2.0, 0.0, 2.0, 0.0, -0.5, 0.5) + 0.25, -1.0), 1.0)
        assert chain.output_values()["y_1"] == expected


def test_actuator_noise_statistics_and_labels():
    """Noise N(mean, std^2), one draw per step: over n = 1e5 samples the mean is within 4 standard
    errors (4 sigma / sqrt(n)) and the standard deviation within 4 sigma / sqrt(2 n) (Gaussian)."""
    n = 100_000
    block = ActuatorFault1(effect_1="noise", noise_mean_1=20.0, noise_std_1=5.0, seed=7)
    _, out = run(block, n, 1e-3, lambda t: {"u_1": 1.0}, ("y_1", "active_1"))
    noise = out["y_1"] - 1.0
    assert abs(noise.mean() - 20.0) < 4 * 5.0 / math.sqrt(n)
    assert abs(noise.std() - 5.0) < 4 * 5.0 / math.sqrt(2 * n)
    assert len(np.unique(noise)) == n and out["active_1"].all()


# ---------------------------------------------------------------------------------- activation

def test_window_edges_are_inclusive_at_t_on_and_exclusive_at_t_off():
    block = ActuatorFault1(effect_1="bias", bias_offset_1=1.0, t_on_1=0.25, t_off_1=0.75)
    t, out = run(block, 1000, 1e-3, None, ("y_1", "active_1", "mode_1", "bias_1"), start=0.0)
    k_on, k_off = 250, 750
    assert t[k_on] == pytest.approx(0.25, abs=1e-15) and t[k_off] == pytest.approx(0.75, abs=1e-15)
    assert np.array_equal(out["active_1"], (t >= 0.25) & (t < 0.75))
    assert not out["active_1"][k_on - 1] and out["active_1"][k_on] and out["active_1"][k_off - 1]
    assert not out["active_1"][k_off]
    assert np.array_equal(out["y_1"], np.where((t >= 0.25) & (t < 0.75), 1.0, 0.0))
    assert np.array_equal(out["mode_1"], out["active_1"].astype(int))
    always = ActuatorFault1(effect_1="bias", bias_offset_1=1.0, activation_1="always", t_on_1=5.0, t_off_1=6.0)
    _, out = run(always, 10, 0.1, None, ("active_1",), start=-1.0)
    assert out["active_1"].all()
    inert = ActuatorFault1(effect_1="none", activation_1="always")
    _, out = run(inert, 10, 0.1, lambda t: {"u_1": t}, ("y_1", "active_1", "mode_1"))
    assert not out["active_1"].any() and not out["mode_1"].any()


def test_probability_per_hour_onset_distribution_and_switching():
    """Onset = t_on + Exp(lambda), lambda = -ln(1 - p)/3600: P(onset within 1 h) = p.

    Over 4000 seeds the fraction is binomial with sd sqrt(p (1 - p)/4000) = 0.0079 for p = 0.5;
    the test allows 4 sd. The hazard gives P(onset within 2 h) = 1 - (1 - p)^2 = 0.75.
    """
    p, n = 0.5, 4000
    onsets = []
    for seed in range(n):
        block = ActuatorFault1(effect_1="bias", activation_1="probability", probability_per_hour_1=p, t_on_1=10.0,
                               seed=seed)
        onsets.append(block.onset_1)
    onsets = np.array(onsets) - 10.0
    assert onsets.min() >= 0.0
    tolerance = 4 * math.sqrt(p * (1 - p) / n)
    assert abs(np.mean(onsets < 3600.0) - p) < tolerance
    assert abs(np.mean(onsets < 7200.0) - 0.75) < 4 * math.sqrt(0.75 * 0.25 / n)
    assert hazard_rate(FLOAT_OPS, p) == pytest.approx(math.log(2) / 3600.0)
    # the channel switches on at the first communication point at or after the drawn onset
    block = ActuatorFault1(effect_1="bias", bias_offset_1=1.0, activation_1="probability",
                           probability_per_hour_1=1.0 - 1e-6, t_on_1=0.0, t_off_1=1e30, seed=3)
    onset = block.onset_1
    assert 0.0 < onset < 100.0
    t, out = run(block, int(onset / 0.01) + 100, 0.01, None, ("active_1", "y_1"))
    assert np.array_equal(out["active_1"], t >= onset) and 0 < out["active_1"].sum() < 101
    assert np.array_equal(out["y_1"], out["active_1"].astype(float))
    certain = ActuatorFault1(effect_1="bias", activation_1="probability", probability_per_hour_1=1.0, t_on_1=2.0)
    never = ActuatorFault1(effect_1="bias", activation_1="probability", probability_per_hour_1=0.0)
    assert certain.onset_1 == 2.0 and never.onset_1 == math.inf


def test_stuck_hold_relatches_at_every_onset_of_an_intermittent_fault():
    block = ActuatorFault1(effect_1="stuck_hold", activation_1="markov", markov_q_1="-5 5; 5 -5", seed=1)
    t, out = run(block, 5000, 1e-3, lambda t: {"u_1": t}, ("y_1", "active_1", "mode_1"))
    active = out["active_1"]
    assert np.array_equal(active, out["mode_1"] == 2)
    onsets = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    assert len(onsets) > 5
    for start in onsets:
        end = start + np.argmax(~active[start:]) if (~active[start:]).any() else len(t)
        assert np.all(out["y_1"][start:end] == t[start])
    assert np.array_equal(out["y_1"][~active], t[~active])


# ---------------------------------------------------------------------------------- invalid parameters

@pytest.mark.parametrize("name, value, message", [
    ("rho_offset_1", 1.2, "ActuatorFault1.rho_offset_1 = 1.2 is not allowed: expected a finite float in [0, 1]"),
    ("rho_offset_1", -0.1, "expected a finite float in [0, 1]"),
    ("markov_q_1", "-1 1; 2 -1", "row 2 sums to 1"),
    ("markov_q_1", "-1 1 0; 2 -2 0", "that is square"),
    ("markov_q_1", "1 -1; 2 -2", "Q[1,2] = -1"),
    ("markov_q_1", "-1 1 0 0 0; 0 -1 1 0 0; 0 0 -1 1 0; 0 0 0 -1 1; 1 0 0 0 -1", "with 1 to 4 rows"),
    ("markov_q_1", "-1 x; 2 -2", "of numbers"),
    ("markov_scaling_1", "1 1.5", "factors in [0, 1]"),
    ("b_l_1", 0.2, "ActuatorFault1.b_l_1 = 0.2 is not allowed"),
    ("b_r_1", -0.2, "ActuatorFault1.b_r_1 = -0.2 is not allowed"),
    ("noise_std_1", -1.0, "ActuatorFault1.noise_std_1 = -1.0 is not allowed: expected a finite float in [0, 1e+12]"),
    ("probability_per_hour_1", 1.5, "expected a finite float in [0, 1]"),
    ("effect_1", "loe+gain", "'loe' and 'gain' exclude each other"),
    ("effect_1", "stuck_hold+bias", "stand-alone effects cannot be combined"),
    ("effect_1", "lo", "unknown or misplaced effect 'lo'"),
    ("rho_profile_1", "triangle", "is not allowed: expected one of 'constant'"),
])
def test_invalid_actuator_parameters_are_refused_at_set_time(name, value, message):
    block = ActuatorFault1()
    before = getattr(block, name)
    with pytest.raises(ParameterError, match=None) as error:
        block.set_parameter(name, value)
    assert message in str(error.value) and name in str(error.value)
    assert getattr(block, name) == before


@pytest.mark.parametrize("parameters, message", [
    (dict(effect_1="loe", rho_profile_1="sine", rho_offset_1=0.95, rho_amplitude_1=0.1),
     "effectiveness rho(t) = 0.95 + 0.1*sin(1*(t - 0) + 0) takes values in [0.85, 1.05], outside the allowed [0, 1]"),
    (dict(effect_1="loe", rho_profile_1="ramp", rho_offset_1=1.0, rho_amplitude_1=-0.01), "[-inf, 1]"),
    (dict(effect_1="dead_zone", b_l_1=0.0, b_r_1=0.0), "b_l_1 = 0 must be below b_r_1 = 0"),
    (dict(effect_1="dead_zone", h_l0_1=0.1, h_l_sin_1=0.2), "|h_l_sin_1| must not exceed h_l0_1"),
    (dict(effect_1="saturation", sat_min_1=1.0, sat_max_1=1.0), "sat_min_1 = 1 must be below sat_max_1 = 1"),
    (dict(effect_1="bias", t_on_1=2.0, t_off_1=1.0), "t_on_1 = 2 s must be before t_off_1 = 1 s"),
    (dict(effect_1="markov_loe", markov_q_1="-1 1; 1 -1", markov_scaling_1="1 0.5 0.2"),
     "markov_scaling_1 = '1 0.5 0.2' has 3 factors but markov_q_1 has 2 modes"),
    (dict(effect_1="markov_loe", markov_mode0_1=3), "markov_mode0_1 = 3 is not a mode of markov_q_1"),
])
def test_invalid_parameter_relations_are_refused_at_reset(parameters, message):
    with pytest.raises(ParameterError) as error:
        ActuatorFault1(**parameters)
    assert str(error.value).startswith("ActuatorFault1: channel 1: ") and message in str(error.value)


def test_invalid_sensor_parameters_are_refused():
    block = SensorFault1()
    for name, value in (("kappa_offset_1", 1.1), ("meas_noise_std_1", -0.05), ("noise_std_1", -1.0),
                        ("loa_amplitude_1", -0.5), ("loa_initial_sign_1", 0), ("effect_1", "freeze+bias")):
        with pytest.raises(ParameterError, match=name):
            block.set_parameter(name, value)
    with pytest.raises(ParameterError, match=r"kappa\(t\) = 0.5 \+ 0.6\*\[t >= 0\] takes values in \[0.5, 1.1\]"):
        SensorFault1(effect_1="loss_of_effectiveness", kappa_profile_1="step", kappa_offset_1=0.5, kappa_amplitude_1=0.6)
    # unused parameter relations are not held against a channel
    assert ActuatorFault1(effect_1="bias", sat_min_1=1.0, sat_max_1=0.0).effect_1 == "bias"


def test_effect_names_and_block_factory():
    assert "loe+bias" in ACTUATOR_EFFECTS and "loe_bias" in ACTUATOR_EFFECTS
    assert len(set(ACTUATOR_EFFECTS)) == len(ACTUATOR_EFFECTS)
    assert actuator_fault_block(2) is ActuatorFault2
    seven = actuator_fault_block(7)(effect_7="loe", rho_offset_7=0.5)
    seven.set_input("u_7", 2.0)
    assert seven.output_values()["y_7"] == 1.0 and type(seven).__name__ == "ActuatorFault7"
    assert [p.name for p in sensor_fault_block(2).inputs] == ["u_1", "u_2", "trigger_1", "trigger_label_1",
                                                              "trigger_2", "trigger_label_2"]
    assert [p.optional for p in sensor_fault_block(2).inputs] == [False, False, True, True, True, True]
    for bad in (0, 17, 2.0):
        with pytest.raises(ValueError, match="channel count"):
            actuator_fault_block(bad)
    assert loss_of_accuracy_square(FLOAT_OPS, 13.0, 8.0, 0.5, 0.3, 1) == -0.5  # switching instant: the new half period


def test_transport_delay_holds_the_input_of_n_steps_before():
    from ftc_fmu.faults import ActuatorFault1

    block = ActuatorFault1(effect_1="delay", delay_1=0.003, activation_1="window", t_on_1=0.004)
    outputs = []
    for k in range(8):
        block.set_input("u_1", float(k))
        outputs.append(block.output_values()["y_1"])
        block.step(k * 1e-3, 1e-3)
    # no delay before the onset at 4 ms; from then on y_k = u_(k-3)
    assert outputs == [0.0, 1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 4.0]
    assert block.output_values()["active_1"]


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=200, deadline=None)
@given(rows=st.one_of(
    st.lists(st.lists(st.floats(-5, 5, allow_nan=False), min_size=2, max_size=2), min_size=2, max_size=2),
    st.tuples(st.floats(-1, 5), st.floats(-1, 5)).map(lambda q: [[-q[0], q[0]], [q[1], -q[1]]])))
def test_generator_matrices_are_accepted_exactly_when_they_are_valid(rows):
    """A 2x2 generator is valid iff off-diagonal rates are >= 0 and each row sums to zero."""
    from ftc_fmu.core import ParameterError
    from ftc_fmu.faults import ActuatorFault1

    text = "; ".join(" ".join(repr(v) for v in row) for row in rows)
    valid = all(rows[i][1 - i] >= 0 for i in range(2)) and all(abs(sum(row)) <= 1e-9 for row in rows)
    block = ActuatorFault1()
    if valid:
        block.set_parameter("markov_q_1", text)
    else:
        with pytest.raises(ParameterError, match="markov_q_1"):
            block.set_parameter("markov_q_1", text)


@settings(max_examples=200, deadline=None)
@given(b_l=st.floats(-10, 10, allow_nan=False), b_r=st.floats(-10, 10, allow_nan=False))
def test_dead_zone_breakpoints_are_checked(b_l, b_r):
    """b_l <= 0 and b_r >= 0 are checked at set time, b_l < b_r at reset."""
    from ftc_fmu.core import ParameterError
    from ftc_fmu.faults import ActuatorFault1

    block = ActuatorFault1(effect_1="dead_zone")
    if b_l > 0 or b_r < 0:
        with pytest.raises(ParameterError):
            block.set_parameters(b_l_1=b_l, b_r_1=b_r)
        return
    block.set_parameters(b_l_1=b_l, b_r_1=b_r)
    if b_l < b_r:
        block.reset()
    else:
        with pytest.raises(ParameterError, match="b_l_1 .* must be below b_r_1"):
            block.reset()
