"""Markov-switching faults: exact transition matrices, the halfcar §4.1 sample path, stationary
statistics, seeding and state save/restore (blocks; the FMU side is in test_faults_fmu.py)."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.linalg import expm

from ftc_fmu.faults import ActuatorFault1, ActuatorFault2, SensorFault1, stationary_distribution, transition_matrix
from ftc_fmu.faults.markov import MarkovChain, parse_generator, time_in_mode_variance

from .conftest import REFERENCE_DIR

HALFCAR = dict(effect_1="markov_loe", markov_q_1="-1 1; 2 -2", markov_scaling_1="1 0.6",
               effect_2="markov_loe", markov_q_2="-1.5 1.5; 2 -2", markov_scaling_2="1 0.7", seed=0)


def markov_run(block, steps: int, h: float, outputs=("mode_1", "mode_2"), inputs=None):
    """Modes (and other outputs) at the communication points 0..steps-1."""
    block.reset(0.0)
    data = np.empty((steps, len(outputs)))
    for k in range(steps):
        if inputs is not None:
            block.set_inputs(**inputs(k))
        block.update_outputs()
        data[k] = [getattr(block, name) for name in outputs]
        block.step(k * h, h)
    return data


def test_transition_matrix_closed_form_and_expm():
    for q12, q21, h in ((1.0, 2.0, 1e-3), (1.5, 2.0, 0.5), (0.0, 3.0, 0.1)):
        q = np.array([[-q12, q12], [q21, -q21]])
        p = transition_matrix(q, h)
        assert np.allclose(p, expm(q * h), rtol=0, atol=1e-14)
        assert np.allclose(p.sum(axis=1), 1.0, atol=1e-15)
    q3 = parse_generator("-3 2 1; 0.5 -1 0.5; 1 1 -2")
    assert np.allclose(transition_matrix(q3, 0.01), expm(q3 * 0.01), atol=1e-15)
    chain = MarkovChain(q3, 2)
    assert chain.cumulative_rows(0.01) is chain.cumulative_rows(0.01)  # cached by h
    assert chain.cumulative_rows(0.01)[1][-1] == pytest.approx(1.0, abs=1e-14)
    assert np.allclose(stationary_distribution(q3) @ q3, 0.0, atol=1e-14)
    assert np.allclose(stationary_distribution(np.array([[-1.0, 1.0], [2.0, -2.0]])), [2 / 3, 1 / 3])


def test_halfcar_seed0_sample_path_matches_the_spec_and_the_reference():
    """halfcar_suspension.md §4.1: seed 0, DT = 1 ms, 5 s: front 61.2 % in mode 2 with 7 switches,
    rear 22.9 % with 9; the mode sequences and delivered forces of the reference traces."""
    h, steps = 1e-3, 5000
    reference = np.genfromtxt(REFERENCE_DIR / "halfcar" / "S1_active_faulty.csv", delimiter=",", names=True)
    commands = np.column_stack([reference["vf"][1:], reference["vr"][1:]])  # row k+1 holds v_k, u_k, mode_k
    data = markov_run(ActuatorFault2(**HALFCAR), steps, h, ("mode_1", "mode_2", "y_1", "y_2", "rho_1", "active_1"),
                      inputs=lambda k: {"u_1": commands[k, 0], "u_2": commands[k, 1]})
    front, rear = data[:, 0], data[:, 1]
    # the spec's shares are printed to 0.1 % (front 3063 of 5000 points = 61.26 %, rear 22.88 %)
    assert abs(100 * np.mean(front == 2) - 61.2) < 0.1 and np.count_nonzero(np.diff(front)) == 7
    assert abs(100 * np.mean(rear == 2) - 22.9) < 0.1 and np.count_nonzero(np.diff(rear)) == 9
    assert np.array_equal(front, reference["mf"][1:]) and np.array_equal(rear, reference["mr"][1:])
    s2 = np.genfromtxt(REFERENCE_DIR / "halfcar" / "S2_active_faulty.csv", delimiter=",", names=True)
    assert np.array_equal(front, s2["mf"][1:]) and np.array_equal(rear, s2["mr"][1:])
    assert np.max(np.abs(data[:, 2] - reference["uf"][1:])) < 1e-5   # CSV holds 9 significant digits
    assert np.max(np.abs(data[:, 3] - reference["ur"][1:])) < 1e-5
    assert np.array_equal(data[:, 4], np.where(front == 2, 0.6, 1.0))
    assert np.array_equal(data[:, 5], front == 2)


def test_halfcar_markov_statistics_over_1000_s():
    """halfcar_suspension.md §7.3 B: DT = 1 ms, 1000 s, seeds 0 to 4: time in mode 2 within
    +-0.05 of q12/(q12+q21) and switch rate within +-10 % of 2 q12 q21/(q12+q21).

    The spec's 0.05 is about 4 standard deviations of the time average: for a two-mode chain
    Var = 2 pi1 pi2 / ((q12 + q21) T), i.e. sd = 0.0122 (front) and 0.0118 (rear) at T = 1000 s.
    The same sampling as the reference also reproduces its reported extremes over the five seeds:
    switch rates 1.256 to 1.366/s (front) and 1.669 to 1.806/s (rear), worst share deviation 0.027.
    """
    h, steps = 1e-3, 1_000_000
    rates = {1.0: [], 1.5: []}
    deviations = []
    for seed in range(5):
        block = ActuatorFault2(**{**HALFCAR, "seed": seed})
        block.reset(0.0)
        front = np.empty(steps, dtype=np.int8)
        rear = np.empty(steps, dtype=np.int8)
        for k in range(steps):
            front[k] = block.chain_mode_1
            rear[k] = block.chain_mode_2
            block.advance(k * h, h)
        for modes, q12, q21 in ((front, 1.0, 2.0), (rear, 1.5, 2.0)):
            share = q12 / (q12 + q21)
            sd = math.sqrt(time_in_mode_variance(np.array([[-q12, q12], [q21, -q21]]), [0.0, 1.0], 1000.0))
            assert sd == pytest.approx(math.sqrt(2 * share * (1 - share) / ((q12 + q21) * 1000.0)), rel=1e-9)
            assert abs(np.mean(modes == 2) - share) < 0.05, (seed, q12)
            rate = np.count_nonzero(np.diff(modes)) / 1000.0
            assert abs(rate / (2 * q12 * q21 / (q12 + q21)) - 1.0) < 0.10, (seed, q12, rate)
            rates[q12].append(rate)
            deviations.append(abs(np.mean(modes == 2) - share))
    assert (round(min(rates[1.0]), 3), round(max(rates[1.0]), 3)) == (1.256, 1.366)
    assert (round(min(rates[1.5]), 3), round(max(rates[1.5]), 3)) == (1.669, 1.806)
    assert round(max(deviations), 3) == 0.027
    block.update_outputs()
    assert (block.mode_1, block.mode_2) == (block.chain_mode_1, block.chain_mode_2)


def test_three_mode_chain_time_in_mode_matches_the_stationary_distribution():
    """A 3-mode chain (the Taylor expm path of the kernels) at h = 10 ms over T = 4000 s, seed 11.

    Tolerance per mode: 4 sd of the time average, sd^2 = 2 int_0^inf C(tau) dtau / T from the
    fundamental matrix of Q (for these rates sd = 0.005 to 0.007). The observed switch count is
    compared with its exact expectation n sum_i pi_i (1 - P_ii(h)) within 4 sqrt of it, a
    Poisson-like bound that is generous because switches are anti-correlated (a switch
    cannot follow within the same step).
    """
    text = "-3 2 1; 0.5 -1 0.5; 1 1 -2"
    q = parse_generator(text)
    h, horizon = 0.01, 4000.0
    steps = int(horizon / h)
    block = ActuatorFault1(effect_1="markov_loe", markov_q_1=text, markov_scaling_1="1 0.5 0.2", seed=11)
    block.reset(0.0)
    modes = np.empty(steps, dtype=np.int8)
    for k in range(steps):
        modes[k] = block.chain_mode_1
        block.advance(k * h, h)
    pi = stationary_distribution(q)
    for mode in (1, 2, 3):
        indicator = [1.0 if m == mode else 0.0 for m in (1, 2, 3)]
        sd = math.sqrt(time_in_mode_variance(q, indicator, horizon))
        assert 0.003 < sd < 0.01
        assert abs(np.mean(modes == mode) - pi[mode - 1]) < 4 * sd, mode
    p = transition_matrix(q, h)
    expected = steps * float(np.sum(pi * (1.0 - np.diag(p))))
    assert abs(np.count_nonzero(np.diff(modes)) - expected) < 4 * math.sqrt(expected)


def test_same_seed_reproduces_and_another_seed_differs():
    first = markov_run(ActuatorFault2(**HALFCAR), 3000, 1e-3)
    again = markov_run(ActuatorFault2(**HALFCAR), 3000, 1e-3)
    other = markov_run(ActuatorFault2(**{**HALFCAR, "seed": 1}), 3000, 1e-3)
    assert np.array_equal(first, again) and not np.array_equal(first, other)


def test_same_seed_gives_the_same_run_in_another_process():
    script = textwrap.dedent("""
        import numpy as np
        from ftc_fmu.faults import ActuatorFault2, SensorFault1
        block = ActuatorFault2(effect_1="markov_loe+noise", markov_q_1="-4 4; 3 -3", markov_scaling_1="1 0.3",
                               noise_std_1=0.5, effect_2="bias", bias_offset_2=1.0, activation_2="markov", markov_q_2="-2 2; 5 -5",
                               seed=42)
        sensor = SensorFault1(effect_1="loss_of_accuracy+noise", loa_shape_1="random", loa_amplitude_1=0.2,
                              noise_std_1=0.1, meas_noise_std_1=0.05, activation_1="probability",
                              probability_per_hour_1=0.999, seed=9)
        values = []
        for k in range(2000):
            block.set_inputs(u_1=1.0, u_2=2.0)
            sensor.set_inputs(u_1=3.0)
            values.append([block.output_values()["y_1"], block.output_values()["y_2"], sensor.output_values()["y_1"]])
            block.step(k * 1e-3, 1e-3)
            sensor.step(k * 1e-3, 1e-3)
        print(np.array(values).tobytes().hex())
    """)
    outputs = [subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
               for _ in range(2)]
    assert outputs[0] == outputs[1] and len(outputs[0]) > 1000
    values = np.frombuffer(bytes.fromhex(outputs[0].strip())).reshape(-1, 3)
    assert len(np.unique(values[:, 0])) > 100 and len(np.unique(values[:, 1])) == 2


def test_block_state_restore_mid_run_reproduces_the_rest_exactly():
    block = ActuatorFault2(effect_1="markov_loe+noise", markov_q_1="-4 4; 3 -3", markov_scaling_1="1 0.3",
                           noise_std_1=0.5, effect_2="stuck_hold", activation_2="markov", markov_q_2="-2 2; 5 -5",
                           seed=5)
    h = 1e-3

    def run(k0, n):
        rows = []
        for k in range(k0, k0 + n):
            block.set_inputs(u_1=math.sin(0.01 * k), u_2=math.cos(0.01 * k))
            rows.append(list(block.output_values().values()))
            block.step(k * h, h)
        return rows

    block.reset(0.0)
    run(0, 700)
    state = block.get_state()
    first = run(700, 1500)
    block.set_state(state)
    second = run(700, 1500)
    block.set_state(state)
    third = run(700, 1500)
    assert first == second == third
    assert len({tuple(r) for r in first}) > 100


def test_markov_activation_of_a_sensor_fault_sets_the_onset_for_onset_relative_kinds():
    """A drift ramp from the onset restarts from zero at every departure from mode 1."""
    h = 1e-3
    block = SensorFault1(effect_1="drift", drift_rate_1=2.0, drift_origin_1="onset", activation_1="markov",
                         markov_q_1="-3 3; 6 -6", seed=4)
    block.reset(0.0)
    previous_active, onset = False, None
    checked = 0
    for k in range(5000):
        t = block.time
        out = block.output_values()
        assert out["active_1"] == (out["mode_1"] == 2)
        if out["active_1"]:
            if not previous_active:
                onset = t
            assert out["f_1"] == pytest.approx(2.0 * (t - onset), abs=1e-12)
            checked += 1
        else:
            assert out["f_1"] == 0.0
        previous_active = out["active_1"]
        block.step(k * h, h)
    assert checked > 500
