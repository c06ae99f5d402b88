"""Quadrotor attitude acceptance (spec ``sensor_fault_mimo.md`` §7): the scenario files run monolithically.

``quad_nominal`` (three AB-AFTC gain pairs and the BSMC) and ``quad_mixed`` (AB-AFTC and BSMC under
the four gyro faults of Fig. 8) are each run once noise-free and once with the gyro noise streams
(seed 2015 -> default_rng(2015 + axis index)), 50 s at h = 1 ms. To keep memory low, a run is kept
as its §7.2 metrics (from every communication point) and its signals every 10 ms, the rate of the
reference traces.
"""

from __future__ import annotations

import functools
from typing import Dict, Tuple

import numpy as np
import pytest

from .conftest import REFERENCE_DIR
from .test_mimo_scenarios import AXES, FAULT_ONSET, QUADROTOR_SCENARIOS, loop_names, monolithic_run, quadrotor_metrics

# Appendix A (noise-free; deg, N / N m, deg/s): max|e1| t>=2, RMS e1, max|u|, mean|e1| L5,
# mean|f_s - fs_hat| L5, max|e1| post.
APPENDIX_A = {
    ("quad_nominal", "aftc_a01"): ((2.855, 4.282, 3.494), (1.176, 1.804, 1.768), (0.04549, 0.0765, 0.02794),
                                   (0.6544, 0.9816, 0.8008), (0.08616, 0.1293, 0.1055), None),
    ("quad_nominal", "aftc_a05"): ((2.114, 3.171, 2.587), (0.7866, 1.257, 1.427), (0.04771, 0.0817, 0.03108),
                                   (0.3769, 0.5653, 0.4612), (0.3141, 0.4711, 0.3844), None),
    ("quad_nominal", "aftc"): ((1.524, 2.286, 1.865), (0.5367, 0.9229, 1.233), (0.05047, 0.08821, 0.035),
                               (0.1984, 0.2976, 0.2428), (0.4694, 0.7042, 0.5745), None),
    ("quad_nominal", "bsmc"): ((0.04814, 0.1451, 0.2512), (0.3682, 0.7451, 1.161), (0.1077, 0.1523, 0.05245),
                               (0.04148, 0.04252, 0.04572), None, None),
    ("quad_mixed", "aftc"): ((1.524, 2.285, 5.693), (0.4996, 0.9186, 1.505), (0.05047, 0.08821, 0.035),
                             (0.2049, 0.3185, 0.5033), (0.472, 0.6924, 3.086), (1.469, 2.275, 5.693)),
    ("quad_mixed", "bsmc"): ((1.551, 7.139, 4.603), (1.379, 4.114, 2.431), (0.1077, 0.1523, 0.05245),
                             (1.535, 6.771, 1.672), None, (1.551, 7.139, 4.603)),
}
KEYS = ("max_e1_t2", "rms_e1", "max_u", "mean_e1_l5", "mean_fs_error_l5", "max_e1_post")

# §7.2 (noise on, seed 2015), as printed.
SECTION_7_2 = {
    ("quad_nominal", "aftc_a01"): ("2.85/4.29/3.54", "1.17/1.80/1.77", "0.047/0.079/0.033", "0.65/0.99/0.81", "0.38/1.00/1.51", None),
    ("quad_nominal", "aftc_a05"): ("2.11/3.19/2.62", "0.78/1.26/1.43", "0.049/0.084/0.037", "0.38/0.58/0.47", "0.61/1.34/1.78", None),
    ("quad_nominal", "aftc"): ("1.52/2.31/1.92", "0.53/0.93/1.23", "0.053/0.092/0.041", "0.20/0.31/0.26", "0.76/1.57/1.98", None),
    ("quad_nominal", "bsmc"): ("0.24/0.73/1.19", "0.40/0.89/1.42", "0.118/0.154/0.054", "0.21/0.59/0.99", None, None),
    ("quad_mixed", "aftc"): ("1.52/2.29/5.77", "0.50/0.92/1.50", "0.053/0.092/0.041", "0.20/0.32/0.48", "0.71/1.51/3.69",
                             "1.46/2.28/5.77"),
    ("quad_mixed", "bsmc"): ("1.74/7.68/5.56", "1.51/4.48/2.63", "0.118/0.154/0.054", "1.70/7.32/2.22", None, "1.74/7.68/5.56"),
}

REFERENCE_FILES = {("quad_nominal", "aftc_a01"): "quad_none_AFTC_a1_0_1_b1_40",
                   ("quad_nominal", "aftc_a05"): "quad_none_AFTC_a1_0_5_b1_8",
                   ("quad_nominal", "aftc"): "quad_none_AFTC_a1_1_b1_4", ("quad_nominal", "bsmc"): "quad_none_BSMC",
                   ("quad_mixed", "aftc"): "quad_fig8_AFTC_a1_1_b1_4", ("quad_mixed", "bsmc"): "quad_fig8_BSMC"}
#: Reference column -> our signal, ``{l}`` the loop, ``{a}`` the axis, ``{i}`` the channel.
COLUMNS = {"x1": "plant_{l}.{a}", "x2": "plant_{l}.{a}_dot", "y2": "gyro_{l}.y_{i}", "e1": "{l}.e1_{a}",
           "e2": "{l}.e2_{a}", "u": "{l}.u_{a}", "fs": "gyro_{l}.f_{i}", "fs_hat": "{l}.fs_hat_{a}",
           "D_hat": "{l}.delta_hat_{a}"}


@functools.lru_cache(maxsize=None)
def run(name: str, noise: bool) -> Tuple[Dict[str, Dict[str, np.ndarray]], Dict[str, np.ndarray]]:
    """(metrics per loop, signals every 10 ms) of the scenario's monolithic run (cached)."""
    record = [template.format(l=loop, a=axis, i=i) for loop in loop_names(name)
              for i, axis in enumerate(AXES, 1) for template in COLUMNS.values()]
    result = monolithic_run(name, noise=noise, record=record)
    metrics = {loop: quadrotor_metrics(result, loop, FAULT_ONSET.get(name)) for loop in loop_names(name)}
    finite = all(np.all(np.isfinite(v)) for v in result.values())
    decimated = {key: values[::10].copy() for key, values in result.items()}
    decimated["all_finite"] = np.array(finite)
    return metrics, decimated


def _matches_printed(got: float, text: str) -> bool:
    """Within 2 % of a value printed in the spec, plus half a unit of its last printed digit."""
    want = float(text)
    decimals = len(text.split(".")[1]) if "." in text else 0
    return abs(got - want) <= 0.02 * abs(want) + 0.5 * 10.0 ** -decimals


@pytest.mark.parametrize("name", QUADROTOR_SCENARIOS)
def test_noise_free_runs_match_appendix_a(name):
    """Every tabulated noise-free metric, every axis: 2 % relative or 1e-4 absolute (spec §7.3)."""
    metrics, _ = run(name, False)
    for loop, values in metrics.items():
        for key, wanted in zip(KEYS, APPENDIX_A[(name, loop)]):
            if wanted is None:
                continue
            for axis, got, want in zip(AXES, values[key], wanted):
                assert abs(got - want) <= max(0.02 * abs(want), 1e-4), (name, loop, key, axis, got, want)


@pytest.mark.parametrize("name", QUADROTOR_SCENARIOS)
def test_noisy_runs_reproduce_section_7_2(name):
    """Specified noise streams: the script's §7.2 metrics within 2 % (+ half a printed digit)."""
    metrics, _ = run(name, True)
    for loop, values in metrics.items():
        for key, text in zip(KEYS, SECTION_7_2[(name, loop)]):
            if text is None:
                continue
            for axis, got, want in zip(AXES, values[key], text.split("/")):
                assert _matches_printed(got, want), (name, loop, key, axis, got, want)


def test_q1_nominal_aftc():
    m = run("quad_nominal", True)[0]["aftc"]
    assert np.all(m["max_e1_t2"] <= (2.0, 3.0, 2.5))
    assert np.all(m["mean_e1_l5"] <= (0.3, 0.45, 0.4))
    assert np.all(m["max_u"] <= (0.07, 0.12, 0.05))


def test_q2_gain_study_ordering():
    m = run("quad_nominal", True)[0]
    assert np.all(m["aftc"]["rms_e1"] < m["aftc_a05"]["rms_e1"])
    assert np.all(m["aftc_a05"]["rms_e1"] < m["aftc_a01"]["rms_e1"])


def test_q3_mixed_faults_aftc():
    m = run("quad_mixed", True)[0]["aftc"]
    assert np.all(m["max_e1_post"] <= (2.0, 3.0, 7.0))
    assert np.all(m["mean_e1_l5"] <= (0.3, 0.45, 0.8))
    assert np.all(m["mean_fs_error_l5"][:2] <= (1.2, 2.2))


def test_q4_mixed_faults_bsmc_degrades():
    m = run("quad_mixed", True)[0]
    bsmc, aftc = m["bsmc"]["mean_e1_l5"], m["aftc"]["mean_e1_l5"]
    assert np.all(bsmc >= (1.2, 5.0, 1.5))
    assert np.all(bsmc[:2] >= 3.0 * aftc[:2]) and bsmc[2] >= 2.0 * aftc[2]


@pytest.mark.parametrize("noise", (True, False))
def test_q5_no_divergence_and_bounded_commands(noise):
    for name in QUADROTOR_SCENARIOS:
        metrics, signals = run(name, noise)
        assert bool(signals["all_finite"]), name
        for loop, values in metrics.items():
            assert np.all(values["max_u"] <= 0.2), (name, loop)


def test_mixed_faults_are_the_spec_ones():
    """Fig. 8 faults through the fault library: roll bias 3 deg/s from 10 s, pitch drift 0.005 t
    from 12 s (0.06 rad/s at onset), yaw +-5 deg/s square wave (0.15 Hz) from 15 s and kappa 0.3
    from 30 s, checked on the equivalent faults f_i = (kappa - 1) x + b of the noise-free run."""
    signals = run("quad_mixed", False)[1]
    t = signals["time"]
    f1, f2, f3 = (signals[f"gyro_aftc.f_{i}"] for i in (1, 2, 3))
    x3 = signals["plant_aftc.psi_dot"]
    assert np.all(f1[t < 10.0 - 1e-9] == 0.0) and np.allclose(f1[t >= 10.0 - 1e-9], np.radians(3.0), atol=1e-15)
    on = t >= 12.0 - 1e-9
    assert np.all(f2[~on] == 0.0) and np.allclose(f2[on], 0.005 * t[on], atol=1e-12)
    loa = (t >= 15.0 - 1e-9) & (t < 30.0 - 1e-9)
    square = np.where(np.floor(2 * 0.15 * (t[loa] - 15.0) + 1e-9) % 2 == 0, 1.0, -1.0) * np.radians(5.0)
    assert np.allclose(f3[loa], square, atol=1e-12)
    late = t >= 30.0 - 1e-9
    square = np.where(np.floor(2 * 0.15 * (t[late] - 15.0) + 1e-9) % 2 == 0, 1.0, -1.0) * np.radians(5.0)
    assert np.allclose(f3[late], (0.3 - 1.0) * x3[late] + square, atol=1e-12)


#: Rate offset a_i h 2 A_i / 6 (rad/s) at a wind switch (see the test below): a = (a3, a6, a8),
#: A = (30, 45, 60) deg/s, h = 1 ms.
_SWITCH_RATE_OFFSET = np.array([1.455497, 1.455497, 0.890603]) * 1e-3 * 2 * np.radians([30.0, 45.0, 60.0]) / 6
#: BSMC per axis: k_i / Phi + c1 + c2 (the gain from e2 to b_i u inside the boundary layer) and b_i.
_BSMC_E2_GAIN = np.array([4.5, 6.6, 5.0]) / 0.01 + 5.0
_INPUT_GAIN = np.array([53.6649, 53.6649, 140.2525])


@pytest.mark.parametrize("name", QUADROTOR_SCENARIOS)
def test_noisy_runs_follow_the_reference_traces(name):
    """The reference script's traces (noise on, every 10 ms), every column of every axis.

    Until the first wind switch (t < 5 s) the runs agree to the CSV's 10 significant digits
    (1e-8 absolute + 1e-9 relative): same gyro noise streams, same step order, same RK4, and the
    same Omega_r in the controller (the rotor speed of the command applied over the previous step,
    our plant's ``omega_r`` output). The reference evaluates the wind square wave at the RK4 stage
    times; our plant holds its inputs over the step (spec §6.3), so at each switch (every 5 s, on a
    communication point) the last RK4 stage differs by a_i 2 A_i and the rates by
    h a_i 2 A_i / 6 = (2.5e-4, 3.8e-4, 3.1e-4) rad/s, which the loops then damp. Bounds:

    * every column within 2e-3 of its peak magnitude (the rate offset is 1e-3 of the rates' peaks;
      the factor 2 covers its passage through the AFTC's gains);
    * the BSMC command, whose boundary layer is a high gain k_i / Phi = 450 ... 660 on e2, within
      1.5 (k_i / Phi + c1 + c2) x (rate offset) / b_i (2e-3 ... 5e-3 N, 2-3 % of its peak).
    """
    _, signals = run(name, True)
    for loop in loop_names(name):
        reference = np.genfromtxt(REFERENCE_DIR / "sensor_fault_mimo" / f"{REFERENCE_FILES[(name, loop)]}.csv",
                                  delimiter=",", names=True)
        assert np.allclose(signals["time"], reference["t"], atol=1e-12)
        early = reference["t"] < 5.0 - 1e-9
        for i, axis in enumerate(AXES, 1):
            for column, template in COLUMNS.items():
                ours = signals[template.format(l=loop, a=axis, i=i)]
                theirs = reference[f"{column}_{i}"]
                assert np.allclose(ours[early], theirs[early], rtol=1e-9, atol=1e-8), (name, loop, column, axis)
                if loop == "bsmc" and column == "u":
                    bound = 1.5 * _BSMC_E2_GAIN[i - 1] * _SWITCH_RATE_OFFSET[i - 1] / _INPUT_GAIN[i - 1]
                else:
                    bound = 2e-3 * max(np.max(np.abs(theirs)), 1e-12)
                assert np.max(np.abs(ours - theirs)) <= bound, (name, loop, column, axis)


def test_omega_r_zero_moves_the_mixed_fault_metrics_by_a_few_percent():
    """Spec Q10: omega_r_mode = 1 (Omega_r = 0 in plant and controller) turns the Fig. 8 AB-AFTC roll
    RMS from 0.497 to 0.525 deg (+5.7 %; other metrics move by 0-8 %) and keeps the bounds of Q3, Q4."""
    overrides = {f"plant_{loop}.omega_r_mode": 1 for loop in loop_names("quad_mixed")}
    result = monolithic_run("quad_mixed", overrides=overrides, noise=True)
    assert np.all(result["plant_aftc.omega_r"] == 0.0)
    zero = {loop: quadrotor_metrics(result, loop, 10.0) for loop in loop_names("quad_mixed")}
    mixer = run("quad_mixed", True)[0]
    assert _matches_printed(mixer["aftc"]["rms_e1"][0], "0.497")
    assert _matches_printed(zero["aftc"]["rms_e1"][0], "0.525")
    assert 0.02 <= zero["aftc"]["rms_e1"][0] / mixer["aftc"]["rms_e1"][0] - 1.0 <= 0.06
    assert np.all(zero["aftc"]["max_e1_post"] <= (2.0, 3.0, 7.0))
    assert np.all(zero["aftc"]["mean_e1_l5"] <= (0.3, 0.45, 0.8))
    assert np.all(zero["bsmc"]["mean_e1_l5"] >= (1.2, 5.0, 1.5))
