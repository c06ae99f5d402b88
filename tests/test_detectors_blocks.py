"""The detector blocks on hand-computed sequences: threshold with hysteresis and persistence, CUSUM
with and without reset, EWMA, isolation; the observer's recursion and its shape checks; the RK4-exact
discrete model of a plant, whose observer residual is zero to round-off.

Expected values are worked out by hand in the comments (or by the plain reference below, written
from the formulas of ``ftc_fmu/detectors/evaluator.py``'s docstring with ``if`` statements, not
from the kernels).
"""

from __future__ import annotations

import math
import random
from typing import Dict, List, Sequence

import numpy as np
import pytest

from ftc_fmu.core import ParameterError
from ftc_fmu.detectors import (ObserverResidual, ResidualEvaluator1, ResidualEvaluator3, number_rows,
                               residual_evaluator_block, rk4_discrete_model, zoh_discrete_model)
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper

EPS = np.finfo(float).eps


def _run(block, residuals: Sequence[Sequence[float]], h: float = 0.1) -> List[Dict[str, object]]:
    """The block's outputs at each sample of ``residuals`` (one tuple of r_i per sample)."""
    rows = []
    for k, sample in enumerate(residuals):
        block.set_inputs(**{f"r_{i + 1}": value for i, value in enumerate(sample)})
        rows.append(block.output_values())
        block.output_values()  # reading the outputs again changes nothing
        block.step(k * h, h)
    return rows


def _column(rows, name: str) -> list:
    return [row[name] for row in rows]


# ---------------------------------------------------------------------------- threshold
def test_threshold_with_hysteresis_and_persistence_on_a_hand_computed_sequence():
    # scale 2: z = r / 2; over: |z| > 1 (|r| > 2); under: |z| < 0.5 (|r| < 1); raise at the 2nd
    # consecutive over sample, clear at the 3rd consecutive under sample
    block = ResidualEvaluator1(scale_1=2.0, on_level_1=1.0, off_level_1=0.5, persistence_on_1=2, persistence_off_1=3)
    r = [0.5, 3.0, 1.5, 3.0, 2.5, 1.5, 0.5, 0.8, -3.0, 0.2, 0.1, 0.0, -2.1, -2.2]
    # |z|   .25  1.5  .75  1.5  1.25 .75  .25  .4   1.5  .1   .05  0    1.05  1.1
    # over   -    1    -    1    2    .    .    .    .    .    .    .    1     2    (consecutive count, not alarming)
    # under  .    .    .    .    .    -    1    2    -    1    2    3    .     .    (consecutive count, alarming)
    # k = 2 breaks the first run (0.75 is not over); k = 4 raises; 0.75 at k = 5 is neither (hysteresis:
    # the alarm holds); 1.5 at k = 8 restarts the under count; k = 11 clears; k = 13 raises again
    expected = [False, False, False, False, True, True, True, True, True, True, True, False, False, True]
    rows = _run(block, [(v,) for v in r])
    assert _column(rows, "alarm_1") == expected
    assert _column(rows, "any_alarm") == expected
    assert _column(rows, "statistic_1") == [abs(v) / 2.0 for v in r]
    assert set(_column(rows, "limit_1")) == {1.0}
    assert _column(rows, "isolated") == [1 if a else 0 for a in expected]
    assert set(_column(rows, "g_pos_1")) == {0.0} and set(_column(rows, "g_neg_1")) == {0.0}


def test_threshold_without_persistence_is_the_raw_comparison_with_strict_levels():
    block = ResidualEvaluator1(on_level_1=1.0, off_level_1=1.0)
    rows = _run(block, [(v,) for v in (1.0, 1.0000001, 1.0, 0.9999999, -1.5, -1.0)])
    # over needs |z| > 1, under |z| < 1: exactly 1 keeps the present state
    assert _column(rows, "alarm_1") == [False, True, True, False, True, True]


# ---------------------------------------------------------------------------- CUSUM
CUSUM_Z = [1.0, 1.0, 1.0, 0.0, 2.0, -1.0, -3.0, -3.0, 0.5, 0.5]


def test_cusum_without_reset_on_a_hand_computed_sequence():
    block = ResidualEvaluator1(method_1="cusum", cusum_drift_1=0.5, cusum_threshold_1=2.0)
    rows = _run(block, [(z,) for z in CUSUM_Z])
    # g+ = max(0, g+ + z - 0.5): .5, 1, 1.5, 1, 2.5, 1, 0, 0, 0, 0
    # g- = max(0, g- - z - 0.5): 0, 0, 0, 0, 0, .5, 3, 5.5, 4.5, 3.5
    assert _column(rows, "g_pos_1") == [0.5, 1.0, 1.5, 1.0, 2.5, 1.0, 0.0, 0.0, 0.0, 0.0]
    assert _column(rows, "g_neg_1") == [0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 3.0, 5.5, 4.5, 3.5]
    assert _column(rows, "statistic_1") == [0.5, 1.0, 1.5, 1.0, 2.5, 1.0, 3.0, 5.5, 4.5, 3.5]
    assert _column(rows, "alarm_1") == [False, False, False, False, True, False, True, True, True, True]
    assert set(_column(rows, "limit_1")) == {2.0}


def test_cusum_with_reset_restarts_both_sums_at_every_detection():
    block = ResidualEvaluator1(method_1="cusum", cusum_drift_1=0.5, cusum_threshold_1=2.0, cusum_reset_1=True)
    rows = _run(block, [(z,) for z in CUSUM_Z])
    # k = 4: g+ = 2.5 > 2 raises the alarm (output 2.5), both sums restart from 0;
    # k = 5: g+ = max(0, 0 - 1 - .5) = 0, g- = max(0, 0 + 1 - .5) = .5: under, cleared (M = 1);
    # k = 6: g- = .5 + 3 - .5 = 3 raises again, restart; k = 7: g- = 0 + 3 - .5 = 2.5, over with the
    # alarm on: held, restart again; k = 8: g- = max(0, 0 - .5 - .5) = 0 clears; k = 9: 0
    assert _column(rows, "g_pos_1") == [0.5, 1.0, 1.5, 1.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0]
    assert _column(rows, "g_neg_1") == [0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 3.0, 2.5, 0.0, 0.0]
    assert _column(rows, "alarm_1") == [False, False, False, False, True, False, True, True, False, False]


def test_cusum_with_reset_holds_the_alarm_through_persistence_off_and_clears_after_the_change():
    block = ResidualEvaluator1(method_1="cusum", cusum_drift_1=0.5, cusum_threshold_1=2.0, cusum_reset_1=True,
                               persistence_off_1=3)
    rows = _run(block, [(z,) for z in [1.5] * 8 + [0.0] * 5])
    # z = 1.5: each sample adds 1; g+ = 1, 2, 3 (over: raised, restart), 1, 2, 3 (over, restart), 1, 2;
    # the under samples between crossings (2 in a row: k = 3, 4 and 6, 7) never reach 3: the alarm
    # holds; then z = 0: g+ = 1.5, 1, .5 ...: k = 8 is the third under sample since the crossing at
    # k = 5 -> cleared at k = 8
    assert _column(rows, "g_pos_1") == [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0, 1.5, 1.0, 0.5, 0.0, 0.0]
    assert _column(rows, "alarm_1") == [False, False] + [True] * 6 + [False] * 5


def test_cusum_persistence_counts_samples_over_the_threshold():
    block = ResidualEvaluator1(method_1="cusum", cusum_drift_1=0.5, cusum_threshold_1=2.0, persistence_on_1=3,
                               persistence_off_1=2)
    rows = _run(block, [(z,) for z in CUSUM_Z])
    # over (stat > 2) at k = 4, 6, 7, 8, 9: k = 4 alone is 1 sample; 6, 7, 8 are three in a row -> raised at 8
    assert _column(rows, "alarm_1") == [False] * 8 + [True, True]


# ---------------------------------------------------------------------------- EWMA
def test_ewma_with_its_l_sigma_limit_on_a_hand_computed_sequence():
    block = ResidualEvaluator1(method_1="ewma", ewma_lambda_1=0.5, ewma_limit_1=2.0, ewma_sigma_1=1.0,
                               persistence_off_1=2)
    rows = _run(block, [(z,) for z in (2.0, 2.0, 0.0, 0.0, -4.0, 0.0, 0.0)])
    # w = .5 z + .5 w: 1, 1.5, .75, .375, -1.8125, -.90625, -.453125 (exact in binary)
    # limit = 2 * 1 * sqrt(.5 / 1.5) = 1.1547...: over at k = 1 and k = 4; cleared at the 2nd under sample
    assert _column(rows, "statistic_1") == [1.0, 1.5, 0.75, 0.375, 1.8125, 0.90625, 0.453125]
    assert _column(rows, "limit_1")[0] == pytest.approx(2.0 / math.sqrt(3.0), rel=1e-15)
    assert _column(rows, "alarm_1") == [False, True, True, False, True, True, False]


# ---------------------------------------------------------------------------- isolation
def test_isolation_is_the_alarming_channel_with_the_largest_normalised_residual():
    block = ResidualEvaluator3(scale_1=1.0, scale_2=2.0, scale_3=4.0,
                               **{f"{p}_{i}": 1.0 for p in ("on_level", "off_level") for i in (1, 2, 3)})
    rows = _run(block, [(1.5, 4.0, 5.0),     # |z| = 1.5, 2, 1.25: all alarm, channel 2 largest
                        (1.5, 1.0, 5.0),     # 1.5, .5, 1.25: channels 1 and 3 alarm, 1 largest
                        (0.0, 0.0, 0.0),     # none
                        (2.0, 4.0, 0.0),     # 2, 2: a tie, the lower index
                        (0.0, 0.0, -8.0)])   # only channel 3 (two-sided: |z| = 2)
    assert _column(rows, "isolated") == [2, 1, 0, 1, 3]
    assert _column(rows, "any_alarm") == [True, True, False, True, True]
    assert [(r["alarm_1"], r["alarm_2"], r["alarm_3"]) for r in rows] == [
        (True, True, True), (True, False, True), (False, False, False), (True, True, False), (False, False, True)]


def test_isolation_counts_only_alarming_channels():
    # channel 1 has a large residual but persistence 3 keeps it quiet for two samples
    block = residual_evaluator_block(2)(on_level_1=1.0, off_level_1=1.0, persistence_on_1=3,
                                        on_level_2=1.0, off_level_2=1.0)
    rows = _run(block, [(10.0, 2.0), (10.0, 2.0), (10.0, 2.0)])
    assert _column(rows, "isolated") == [2, 2, 1]


# ---------------------------------------------------------------------------- against a plain reference
def _reference(method: str, z: Sequence[float], p: Dict[str, float]) -> List[bool]:
    """The alarms of one channel, from the docstring's definitions, with plain ``if`` statements."""
    alarms, alarm, over_count, under_count = [], False, 0, 0
    g_pos = g_neg = w = 0.0
    for value in z:
        if method == "threshold":
            statistic = abs(value)
            over, under = statistic > p["on"], statistic < p["off"]
        elif method == "cusum":
            g_pos = max(0.0, g_pos + value - p["drift"])
            g_neg = max(0.0, g_neg - value - p["drift"])
            statistic = max(g_pos, g_neg)
            over = statistic > p["h"]
            under = not over
        else:
            w = p["lam"] * value + (1.0 - p["lam"]) * w
            over = abs(w) > p["L"] * p["sigma"] * math.sqrt(p["lam"] / (2.0 - p["lam"]))
            under = not over
        if alarm:
            under_count = under_count + 1 if under else 0
            if under_count >= p["M"]:
                alarm, under_count = False, 0
        else:
            over_count = over_count + 1 if over else 0
            if over_count >= p["N"]:
                alarm, over_count = True, 0
        if method == "cusum" and p["reset"] and alarm and over:
            g_pos = g_neg = 0.0
        alarms.append(alarm)
    return alarms


@pytest.mark.parametrize("method", ["threshold", "cusum", "cusum_reset", "ewma"])
def test_every_method_follows_the_reference_on_random_residuals(method):
    rng = random.Random(30 + len(method))
    for trial in range(20):
        p = {"on": rng.uniform(0.5, 2.0), "drift": rng.uniform(0.0, 1.0), "h": rng.uniform(0.5, 5.0),
             "lam": rng.uniform(0.05, 1.0), "L": rng.uniform(1.0, 3.0), "sigma": rng.uniform(0.5, 1.0),
             "N": rng.randint(1, 4), "M": rng.randint(1, 4), "reset": method == "cusum_reset"}
        p["off"] = p["on"] * rng.uniform(0.3, 1.0)
        scale = rng.uniform(0.5, 2.0)
        # a residual with changes in its mean, so that every method raises and clears alarms
        r = [scale * (rng.gauss(0.0, 1.0) + (4.0 if (k // 40) % 2 else 0.0)) for k in range(400)]
        block = ResidualEvaluator1(method_1=method.split("_")[0], scale_1=scale, on_level_1=p["on"],
                                   off_level_1=p["off"], cusum_drift_1=p["drift"], cusum_threshold_1=p["h"],
                                   cusum_reset_1=p["reset"], ewma_lambda_1=p["lam"], ewma_limit_1=p["L"],
                                   ewma_sigma_1=p["sigma"], persistence_on_1=p["N"], persistence_off_1=p["M"])
        alarms = _column(_run(block, [(v,) for v in r]), "alarm_1")
        assert alarms == _reference(method.split("_")[0], [v / scale for v in r], p), (method, trial, p)
        assert any(alarms) and not all(alarms)


def test_the_evaluator_state_restores_the_rest_of_a_run():
    block = ResidualEvaluator1(method_1="cusum", persistence_on_1=2)
    r = [(1.5,)] * 5 + [(0.0,)] * 5
    _run(block, r[:3])
    saved = block.get_state()
    first = _run(block, r[3:])
    block.set_state(saved)
    assert _run(block, r[3:]) == first


def test_hysteresis_levels_in_the_wrong_order_are_refused_naming_both():
    with pytest.raises(ParameterError, match=r"ResidualEvaluator1: channel 1: off_level_1 = 2 must not exceed "
                                             r"on_level_1 = 1"):
        ResidualEvaluator1(on_level_1=1.0, off_level_1=2.0)
    with pytest.raises(ParameterError, match=r"method_1 = 'cusm' is not allowed: expected one of 'threshold', "
                                             r"'cusum', 'ewma'"):
        ResidualEvaluator1(method_1="cusm")


# ---------------------------------------------------------------------------- observer
def test_observer_recursion_on_a_hand_computed_scalar_model():
    # A = .5, B = 1, C = 2, D = .5, L = .25, x0 = 1; u = 1, y = 3 (every number exact in binary)
    block = ObserverResidual(A="0.5", B="1", C="2", D="0.5", L="0.25", x_hat0="1")
    block.set_inputs(u_1=1.0, y_1=3.0)
    out = block.output_values()
    assert (out["y_hat_1"], out["r_1"], out["x_hat_1"]) == (2.5, 0.5, 1.0)     # 2*1 + .5*1; 3 - 2.5
    block.step(0.0, 1.0)
    out = block.output_values()
    assert (out["x_hat_1"], out["y_hat_1"], out["r_1"]) == (1.625, 3.75, -0.75)  # .5 + 1 + .25*.5
    block.step(1.0, 1.0)
    assert block.output_values()["x_hat_1"] == 1.625                          # .8125 + 1 - .1875
    # the ports beyond the model's sizes are 0
    assert all(out[f"r_{j}"] == 0.0 and out[f"y_hat_{j}"] == 0.0 for j in (2, 3, 4))
    assert all(out[f"x_hat_{i}"] == 0.0 for i in range(2, 9))


def test_observer_of_a_mimo_model_follows_the_matrix_recursion():
    rng = np.random.default_rng(30)
    n, m, p = 5, 3, 2
    a, b = rng.normal(size=(n, n)) * 0.3, rng.normal(size=(n, m))
    c, d, gain = rng.normal(size=(p, n)), rng.normal(size=(p, m)), rng.normal(size=(n, p)) * 0.1
    x = rng.normal(size=n)
    block = ObserverResidual(A=number_rows(a), B=number_rows(b), C=number_rows(c), D=number_rows(d),
                             L=number_rows(gain), x_hat0=number_rows(x))
    for k in range(50):
        u, y = rng.normal(size=m), rng.normal(size=p)
        block.set_inputs(**{f"u_{q + 1}": u[q] for q in range(m)}, **{f"y_{j + 1}": y[j] for j in range(p)})
        out = block.output_values()
        y_hat = c @ x + d @ u
        np.testing.assert_allclose([out[f"y_hat_{j + 1}"] for j in range(p)], y_hat, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose([out[f"r_{j + 1}"] for j in range(p)], y - y_hat, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose([out[f"x_hat_{i + 1}"] for i in range(n)], x, rtol=1e-13, atol=1e-13)
        x = a @ x + b @ u + gain @ (y - y_hat)
        block.step(k * 0.01, 0.01)


@pytest.mark.parametrize("values, message", [
    ({"B": "1; 2; 3"}, r"parameter B is 3 x 1; expected n = 2 rows \(one per state of A\)"),
    ({"C": "1 0 0"}, r"parameter C is 1 x 3; expected one row per output and n = 2 columns"),
    ({"D": "0 0"}, r"parameter D is 1 x 2; expected p x m = 1 x 1 \(the rows of C by the columns of B\), or 0"),
    ({"D": "1; 2"}, r"parameter D is 2 x 1; expected p x m = 1 x 1"),
    ({"L": "1 2"}, r"parameter L is 1 x 2; expected n x p = 2 x 1 \(the states of A by the rows of C\)"),
    ({"C": "1 0; 0 1"}, r"parameter L is 2 x 1; expected n x p = 2 x 2"),
    ({"x_hat0": "1 2 3"}, r"parameter x_hat0 has 3 numbers; expected n = 2 \(one per state of A\), or 0"),
    ({"x_hat0": "1"}, r"parameter x_hat0 has 1 numbers; expected n = 2"),
])
def test_observer_shapes_are_checked_against_each_other_naming_the_parameter(values, message):
    with pytest.raises(ParameterError, match="ObserverResidual: " + message):
        ObserverResidual(**values)


@pytest.mark.parametrize("name, text, message", [
    ("A", "1 2", r"parameter ObserverResidual.A = '1 2' is not allowed: expected a square state matrix .* that is "
                 r"square \(n x n\): it has 1 rows of 2 numbers"),
    ("A", "; ".join(["1 " * 9] * 9), r"expected a square state matrix .* with 1 to 8 rows; it has 9"),
    ("B", "1 2 3 4 5; 1 2 3 4 5", r"parameter ObserverResidual.B = .* with at most 4 numbers per row"),
    ("C", "1 0; 1 0; 1 0; 1 0; 1 0", r"parameter ObserverResidual.C = .* with 1 to 4 rows; it has 5"),
    ("L", "1 x", r"parameter ObserverResidual.L = '1 x' is not allowed: .* of numbers"),
])
def test_observer_matrix_texts_are_checked_at_set_time(name, text, message):
    block = ObserverResidual()
    with pytest.raises(ParameterError, match=message):
        block.set_parameter(name, text)


def test_zero_feedthrough_and_initial_state_may_be_written_as_0():
    block = ObserverResidual(A="1 0 0; 0 1 0; 0 0 1", B="1; 1; 1", C="1 1 1; 0 1 0", D="0", L="0 0; 0 0; 0 0",
                             x_hat0="0")
    block.set_inputs(u_1=2.0, y_1=1.0, y_2=1.0)
    assert block.output_values()["r_1"] == 1.0
    block.step(0.0, 1.0)
    assert block.output_values()["y_hat_1"] == 6.0 and block.output_values()["y_hat_2"] == 2.0


# ---------------------------------------------------------------------------- the RK4-exact model
MSD = {"m": 1.0, "c": 0.4, "k": 4.0}


def _msd_matrices(m: float, c: float, k: float):
    return np.array([[0.0, 1.0], [-k / m, -c / m]]), np.array([[0.0], [1.0 / m]])


def test_the_rk4_discrete_model_is_the_plant_step_on_unit_states_and_inputs():
    """The columns of (Ad, Bd) are the plant's RK4 step from the unit states (f = 0) and from rest
    under a unit force: the matrix polynomial is the integrator's map, to round-off."""
    h, substeps = 0.05, 3
    ad, bd = rk4_discrete_model(*_msd_matrices(**MSD), h, substeps)
    columns = []
    for x0, v0, f in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        plant = MassSpringDamper(**MSD, x0=x0, v0=v0, substeps=substeps)
        plant.set_inputs(f=f)
        plant.step(0.0, h)
        columns.append(plant.state)
    np.testing.assert_allclose(np.column_stack(columns[:2]), ad, rtol=0, atol=4 * EPS)
    np.testing.assert_allclose(columns[2], bd[:, 0], rtol=0, atol=4 * EPS)
    # and the zero-order hold differs by the integrator's error, (w h)^5 / 120 per sub-step in size
    ad_zoh, _ = zoh_discrete_model(*_msd_matrices(**MSD), h)
    assert 1e-9 < np.max(np.abs(ad_zoh - ad)) < 1e-7


def _open_loop_residuals(model, h: float, substeps: int, steps: int) -> np.ndarray:
    """|r| of an observer of ``model`` (ad, bd) on the mass-spring-damper under a random force."""
    ad, bd = model
    plant = MassSpringDamper(**MSD, x0=0.3, v0=-0.2, substeps=substeps)
    observer = ObserverResidual(A=number_rows(ad), B=number_rows(bd), C="1 0; 0 1", D="0", L="0 0; 0 0",
                                x_hat0="0.3 -0.2")
    rng = np.random.default_rng(7)
    residuals = []
    for k in range(steps):
        plant.update_outputs()
        f = float(rng.normal())
        plant.set_inputs(f=f)
        observer.set_inputs(u_1=f, y_1=plant.x, y_2=plant.v)
        out = observer.output_values()
        residuals.append((out["r_1"], out["r_2"]))
        plant.step(k * h, h)
        observer.step(k * h, h)
    return np.abs(np.array(residuals))


def test_observer_of_the_rk4_model_has_a_residual_of_round_off_where_the_exact_hold_has_the_integrator_error():
    h, substeps, steps = 0.1, 1, 200
    matrices = _msd_matrices(**MSD)
    exact = _open_loop_residuals(rk4_discrete_model(*matrices, h, substeps), h, substeps, steps)
    zoh = _open_loop_residuals(zoh_discrete_model(*matrices, h), h, substeps, steps)
    # round-off: a few ulp of the states (|x|, |v| < 1 here) per step, not amplified (L = 0, the
    # plant's own damping); the zero-order hold's model error is (0.2)^5/120 ~ 3e-6 per step
    assert exact.max() < 1e-14
    assert zoh.max() > 1e-6
