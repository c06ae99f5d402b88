"""Sensor faults: the four kinds of sensor_fault_mimo.md §4 (bias, drift, loss of accuracy, loss of
effectiveness), stacking, noise streams, freeze, against the spec's formulas and reference traces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftc_fmu.faults import SensorFault1, SensorFault2, SensorFault3

from .conftest import REFERENCE_DIR

DEG = math.pi / 180.0
PEND_NOISE = dict(meas_noise_mean_1=0.01, meas_noise_std_1=0.05, seed=2015)
#: sensor_fault_mimo.md §4.1, pendulum scenarios (all faults at t_F = 8 s), as sensor_fault_1 parameters.
PENDULUM = {
    "none_BSMC": dict(effect_1="none"),
    "bias_BSMC": dict(effect_1="bias", t_on_1=8.0, bias_offset_1=1.0),
    "drift_BSMC": dict(effect_1="drift", t_on_1=8.0, drift_rate_1=0.05, drift_origin_1="absolute", drift_t_ref_1=0.0),
    "loss_of_accuracy_BSMC": dict(effect_1="loss_of_accuracy", t_on_1=8.0, loa_amplitude_1=0.5, loa_frequency_1=0.3),
    "loss_of_effectiveness_BSMC": dict(effect_1="loss_of_effectiveness", t_on_1=8.0, kappa_offset_1=0.25),
    "loe_kappa0_75_BSMC": dict(effect_1="loss_of_effectiveness", t_on_1=8.0, kappa_offset_1=0.75),
    "bias_AFTC_a1_1_b1_8": dict(effect_1="bias", t_on_1=8.0, bias_offset_1=1.0),
    "loss_of_accuracy_AFTC_a1_1_b1_8": dict(effect_1="loss_of_accuracy", t_on_1=8.0, loa_amplitude_1=0.5,
                                            loa_frequency_1=0.3),
    "loss_of_effectiveness_AFTC_a1_1_b1_8": dict(effect_1="loss_of_effectiveness", t_on_1=8.0, kappa_offset_1=0.25),
}
#: Fig. 8 of the quadrotor: roll bias 3 deg/s from 10 s; pitch drift 0.005 rad/s^2 (t_ref = 0) from 12 s; yaw
#: loss of accuracy +-5 deg/s at 0.15 Hz from 15 s, stacked with loss of effectiveness kappa = 0.3 from 30 s.
QUAD_FIG8 = dict(
    effect_1="bias", t_on_1=10.0, bias_offset_1=3 * DEG,
    effect_2="drift", t_on_2=12.0, drift_rate_2=0.005, drift_origin_2="absolute", drift_t_ref_2=0.0,
    effect_3="loss_of_accuracy+loss_of_effectiveness", t_on_3=15.0, loa_amplitude_3=5 * DEG, loa_frequency_3=0.15,
    kappa_profile_3="step", kappa_offset_3=1.0, kappa_amplitude_3=0.3 - 1.0, kappa_t0_3=30.0,
    meas_noise_mean_1=0.005, meas_noise_mean_2=0.015, meas_noise_mean_3=0.025,
    meas_noise_std_1=0.01, meas_noise_std_2=0.03, meas_noise_std_3=0.05, seed=2015)


def replay(block, trace, channels, h=1e-3):
    """Drive ``block`` at step ``h`` with the trace's true velocities ``x2_i`` at the recorded points.

    The traces are recorded every 10 ms; the block steps every 1 ms (one noise draw per step),
    its outputs are read at the recorded points only. Returns ``y`` and ``f``, one column per channel.
    """
    stride = int(round((trace["t"][1] - trace["t"][0]) / h))
    block.reset(0.0)
    rows = len(trace)
    y, f = np.empty((rows, channels)), np.empty((rows, channels))
    for k in range(stride * (rows - 1) + 1):
        if k % stride == 0:
            row = k // stride
            assert abs(block.time - trace["t"][row]) < 1e-9
            block.set_inputs(**{f"u_{i}": trace[f"x2_{i}"][row] for i in range(1, channels + 1)})
            out = block.output_values()
            y[row] = [out[f"y_{i}"] for i in range(1, channels + 1)]
            f[row] = [out[f"f_{i}"] for i in range(1, channels + 1)]
        block.step(k * h, h)
    return y, f


def _load(name):
    return np.genfromtxt(REFERENCE_DIR / "sensor_fault_mimo" / f"{name}.csv", delimiter=",", names=True)


@pytest.mark.parametrize("scenario", sorted(PENDULUM))
def test_pendulum_sensor_faults_and_noise_reproduce_the_reference(scenario):
    """Equivalent fault f = fs and measurement y = y2 (fault + the seed-2015 noise stream) at every
    recorded point; the CSVs carry 10 significant digits, hence 1e-9 relative + 1e-9 absolute."""
    trace = _load(f"pend_{scenario}")
    y, f = replay(SensorFault1(**PENDULUM[scenario], **PEND_NOISE), trace, 1)
    assert np.allclose(f[:, 0], trace["fs_1"], rtol=1e-9, atol=1e-9)
    assert np.allclose(y[:, 0], trace["y2_1"], rtol=1e-9, atol=1e-9)
    if scenario != "none_BSMC":
        assert np.all(trace["fs_1"][trace["t"] < 8.0] == 0.0) and np.any(trace["fs_1"][trace["t"] >= 8.0] != 0.0)


@pytest.mark.parametrize("name, parameters", [
    ("quad_fig8_BSMC", QUAD_FIG8), ("quad_fig8_AFTC_a1_1_b1_4", QUAD_FIG8),
    ("quad_none_BSMC", {k: v for k, v in QUAD_FIG8.items() if k.startswith(("meas", "seed"))}),
])
def test_quadrotor_stacked_gyro_faults_reproduce_the_reference(name, parameters):
    """Three gyros in one sensor_fault_3: seeds 2015, 2016, 2017 per channel as the spec's streams."""
    trace = _load(name)
    y, f = replay(SensorFault3(**parameters), trace, 3)
    for i in range(3):
        assert np.allclose(f[:, i], trace[f"fs_{i + 1}"], rtol=1e-9, atol=1e-9), i
        assert np.allclose(y[:, i], trace[f"y2_{i + 1}"], rtol=1e-9, atol=1e-9), i


def hold(block, steps, value=2.0, h=1e-3):
    """Outputs with the true value held at ``value`` (sensor_fault_mimo §7.3 unit checks)."""
    block.reset(0.0)
    rows = []
    for k in range(steps):
        block.set_input("u_1", value)
        rows.append(dict(block.output_values(), t=block.time))
        block.step(k * h, h)
    return {key: np.array([r[key] for r in rows]) for key in rows[0]}


def test_unit_checks_of_each_kind_with_the_velocity_held_at_2():
    """§7.3 unit checks: bias -> 2 + b0 after t_on; drift (t_ref = 0) -> 2 + lambda t; loss of
    accuracy -> +-A square wave at f, +A right after t_on; LoE -> 2 kappa; LoA + LoE -> 2 kappa +- A;
    f = (kappa - 1) x2 + b exactly."""
    n = 6000
    out = hold(SensorFault1(effect_1="bias", t_on_1=1.0, bias_offset_1=0.7), n)
    on = out["t"] >= 1.0
    assert np.all(out["y_1"][on] == 2.7) and np.all(out["y_1"][~on] == 2.0) and np.array_equal(out["active_1"], on)
    out = hold(SensorFault1(effect_1="drift", t_on_1=1.0, drift_rate_1=0.05, drift_origin_1="absolute"), n)
    on = out["t"] >= 1.0
    assert np.array_equal(out["y_1"][on], 2.0 + 0.05 * out["t"][on]) and np.all(out["y_1"][~on] == 2.0)
    out = hold(SensorFault1(effect_1="drift", t_on_1=1.0, drift_rate_1=0.05), n)  # default origin: the onset
    assert np.array_equal(out["f_1"][on], 0.05 * (out["t"][on] - 1.0))
    out = hold(SensorFault1(effect_1="loss_of_accuracy", t_on_1=1.0, loa_amplitude_1=0.5, loa_frequency_1=0.4), n)
    tau = out["t"] - 1.0
    expected = np.where(tau < 0, 0.0, np.where(np.floor(0.8 * tau) % 2 == 0, 0.5, -0.5))
    assert np.array_equal(out["f_1"], expected) and out["f_1"][np.argmax(on)] == 0.5
    switches = out["t"][1:][np.diff(out["f_1"]) != 0]
    assert np.allclose(switches, [1.0, 2.25, 3.5, 4.75], atol=1e-3)  # every 1/(2 f) = 1.25 s after t_on
    out = hold(SensorFault1(effect_1="loss_of_effectiveness", t_on_1=1.0, kappa_offset_1=0.25), n)
    assert np.all(out["y_1"][on] == 0.5) and np.all(out["kappa_1"][on] == 0.25)
    out = hold(SensorFault1(effect_1="loss_of_effectiveness+loss_of_accuracy", t_on_1=1.0, kappa_offset_1=0.3,
                            loa_amplitude_1=0.1, loa_frequency_1=0.4, loa_initial_sign_1=-1), n)
    assert np.allclose(out["y_1"][on], 2 * 0.3 - expected[on] / 5.0, rtol=0, atol=1e-15)
    assert np.array_equal(out["f_1"], (out["kappa_1"] - 1.0) * 2.0 + out["bias_1"])
    assert np.allclose(out["y_1"], 2.0 + out["f_1"] + out["noise_1"], rtol=0, atol=1e-15)  # up to rounding


def test_measurement_noise_statistics_over_1e5_steps():
    """§7.3 asks for the sample mean and std within 2 % of (noise_mean, noise_std) over 1e5 steps.

    The std passes at 2 % (its standard error is sigma / sqrt(2 n) = 0.22 % of sigma), but the
    mean's standard error is sigma / sqrt(n) = 1.6e-4 = 1.6 % of the mean 0.01, so 2 % is only
    1.3 standard errors: seed 2015 itself (the spec's seed) is 2.2 % off. The test checks the mean
    within 4 standard errors instead, and the streams exactly against the reference traces above.
    """
    n = 100_000
    block = SensorFault1(**PEND_NOISE)
    out = hold(block, n)
    noise = out["noise_1"]
    assert np.allclose(out["y_1"] - 2.0, noise, rtol=0, atol=1e-15)
    assert abs(noise.std() / 0.05 - 1.0) < 0.02
    assert abs(noise.mean() - 0.01) < 4 * 0.05 / math.sqrt(n)
    assert np.allclose((noise - 0.01) / 0.05, np.random.default_rng(2015).standard_normal(n), rtol=0, atol=1e-12)


def test_noise_fault_freeze_and_random_loss_of_accuracy():
    h, n = 1e-3, 20_000
    # the noise fault has its own draws w_k and leaves the measurement-noise stream z_k untouched
    plain = hold(SensorFault1(meas_noise_std_1=0.1, seed=3), n)
    noisy = hold(SensorFault1(effect_1="noise", t_on_1=5.0, noise_mean_1=0.2, noise_std_1=0.3,
                              meas_noise_std_1=0.1, seed=3), n)
    on = noisy["t"] >= 5.0
    assert np.array_equal(noisy["y_1"][~on], plain["y_1"][~on]) and np.array_equal(noisy["active_1"], on)
    extra = noisy["y_1"][on] - plain["y_1"][on]
    assert abs(extra.mean() - 0.2) < 4 * 0.3 / math.sqrt(extra.size)
    assert abs(extra.std() - 0.3) < 4 * 0.3 / math.sqrt(2 * extra.size)
    assert np.all(noisy["f_1"] == 0.0)  # noise is not part of the equivalent fault
    # freeze holds the measurement of the last point before the onset, noise included
    block = SensorFault1(effect_1="freeze", t_on_1=1.0005, t_off_1=1.5, meas_noise_std_1=0.01, seed=8)
    block.reset(0.0)
    rows = []
    for k in range(2000):
        block.set_input("u_1", math.sin(3.0 * block.time))
        rows.append((block.time, block.output_values()["y_1"], block.active_1, block.f_1, block.u_1))
        block.step(k * h, h)
    t, y, active, f, u = map(np.array, zip(*rows))
    first = np.argmax(active)
    assert t[first] == pytest.approx(1.001) and np.all(active == ((t >= 1.0005) & (t < 1.5)))
    assert np.all(y[active] == y[first - 1]) and np.array_equal(f[active], y[active] - u[active])
    assert not np.all(y[~active] == y[first - 1])
    # random loss of accuracy: bounded by A, uniform on [-A, A] (sd A/sqrt(3); the standard error of
    # the sample sd is A/sqrt(15 n) for a uniform), redrawn every step
    out = hold(SensorFault1(effect_1="loss_of_accuracy", activation_1="always", loa_shape_1="random",
                            loa_amplitude_1=0.3, seed=1), n)
    b = out["bias_1"]
    assert np.all(np.abs(b) <= 0.3) and len(np.unique(b)) == n
    assert abs(b.std() - 0.3 / math.sqrt(3)) < 4 * 0.3 / math.sqrt(15 * n)
    assert abs(b.mean()) < 4 * 0.3 / math.sqrt(3 * n)


def test_each_channel_stream_is_independent_of_the_other_channels():
    base = dict(meas_noise_std_1=1.0, meas_noise_std_2=1.0, seed=50)
    a = hold(SensorFault2(**base), 3000)
    b = hold(SensorFault2(**base, effect_1="noise+loss_of_accuracy", loa_shape_1="random", loa_amplitude_1=1.0,
                          noise_std_1=1.0, activation_1="markov", markov_q_1="-20 20; 20 -20"), 3000)
    assert np.array_equal(a["y_2"], b["y_2"]) and not np.array_equal(a["y_1"], b["y_1"])
    inactive = ~b["active_1"]
    assert 100 < inactive.sum() < 2900  # channel 1's own faults leave its measurement noise unchanged
    assert np.array_equal(a["y_1"][inactive], b["y_1"][inactive])
    single = hold(SensorFault1(meas_noise_std_1=1.0, seed=51), 3000)
    assert np.array_equal(single["noise_1"], a["noise_2"])  # channel 2 of seed 50 = default_rng(51)


def test_freeze_relatches_the_last_healthy_measurement_at_every_markov_onset():
    h = 1e-3
    block = SensorFault1(effect_1="freeze", activation_1="markov", markov_q_1="-8 8; 8 -8",
                         meas_noise_std_1=0.01, seed=12)
    block.reset(0.0)
    rows = []
    for k in range(4000):
        block.set_input("u_1", math.cos(2.0 * block.time))
        out = block.output_values()
        rows.append((out["y_1"], out["active_1"], out["mode_1"], out["noise_1"]))
        block.step(k * h, h)
    y, active, mode, noise = map(np.array, zip(*rows))
    assert np.array_equal(active, mode == 2) and np.all(noise[active] == 0.0)
    onsets = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    assert len(onsets) > 10
    for start in onsets:
        stop = start + (np.argmax(~active[start:]) if (~active[start:]).any() else len(y) - start)
        assert np.all(y[start:stop] == y[start - 1]), start
