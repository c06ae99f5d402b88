"""Unit tests of the hosys blocks (spec ``high_order_deadzone.md``): PPF, barrier, RBF basis,
controller at t = 0, adaptive-law step, plants' right-hand sides, reference, parameter checks.

No co-simulation: every check is against a formula or a number of spec §7.2 "Unit-level checks".
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftc_fmu.controllers import hosys_ppf_nn as ctrl_sets
from ftc_fmu.controllers.hosys_ppf import XI_MARGIN, barrier, ppf_settling_time, ppf_value
from ftc_fmu.controllers.hosys_ppf_nn import (PpfNnController3, PpfNnController4, parameter_values,
                                              ppf_nn_controller_class)
from ftc_fmu.controllers.rbf import rbf_centres, rbf_energy
from ftc_fmu.core import Experiment, ParameterError, rk4_step
from ftc_fmu.plants.hosys_coupled_pendulum import CoupledPendulumCartPlant
from ftc_fmu.plants.hosys_plant3 import HighOrderPlant3
from ftc_fmu.plants.hosys_rk4 import StateEscapeError, rk4_floats
from ftc_fmu.sources import hosys_two_tone as ref_sets
from ftc_fmu.sources.hosys_two_tone import TwoToneReference


# ---------------------------------------------------------------------------- performance function
def test_settling_times_are_the_papers_constants():
    """Spec §7.2: T(3, 0.05, 2) = 25.6724 and T(3.5, 0.35, 2) = 31.2559, each +-1e-4."""
    assert ppf_settling_time(3.0, 0.05, 2.0) == pytest.approx(25.6724, abs=1e-4)
    assert ppf_settling_time(3.5, 0.35, 2.0) == pytest.approx(31.2559, abs=1e-4)
    # and the controllers expose them (with their validated defaults) as outputs
    assert PpfNnController4().output_values()["settling_time_1"] == pytest.approx(25.6724, abs=1e-4)
    assert PpfNnController3().output_values()["settling_time_1"] == pytest.approx(31.2559, abs=1e-4)
    # the other stages of the validated sets (spec §5.4 tables)
    ex2 = PpfNnController3().output_values()
    assert (ex2["settling_time_2"], ex2["settling_time_3"]) == pytest.approx((3515.3, 90.25), abs=0.05)
    assert ppf_settling_time(4.5, 0.3, 3.0) == pytest.approx(311.17, abs=0.01)  # paper set, stage 2


@pytest.mark.parametrize("rho0, rhoinf, l", [(3.0, 0.05, 2.0), (3.5, 0.35, 2.0), (10.0, 0.5, 1.0), (2.0, 0.5, 0.0)])
def test_ppf_starts_at_rho0_ends_at_rhoinf_and_never_increases(rho0, rhoinf, l):
    T = ppf_settling_time(rho0, rhoinf, l)
    assert ppf_value(0.0, rho0, rhoinf, l, T) == pytest.approx(rho0, rel=1e-14)
    assert ppf_value(T, rho0, rhoinf, l, T) == pytest.approx(rhoinf, rel=1e-14)
    assert ppf_value(T * (1 + 1e-9) + 1.0, rho0, rhoinf, l, T) == rhoinf
    grid = np.linspace(0.0, T, 20001)
    values = np.array([ppf_value(t, rho0, rhoinf, l, T) for t in grid])
    assert np.all(np.diff(values) <= 0.0)
    assert np.all(values >= rhoinf)


def test_ppf_is_within_its_final_band_long_before_T():
    """Spec §5.1: rho_1 of Example 1 is 0.0565 at t = 3 s (the exp(-l t) factor)."""
    T = ppf_settling_time(3.0, 0.05, 2.0)
    assert ppf_value(3.0, 3.0, 0.05, 2.0, T) == pytest.approx(0.0565, abs=5e-5)


def test_barrier_values_clamp_and_violation_flag():
    xi, r, mu, bad = barrier(-0.5, 3.5)
    assert xi == pytest.approx(-1.0 / 7.0)
    assert r == pytest.approx(math.log(0.75))
    assert mu == pytest.approx(2.0 / (3.5 * (1.0 - xi * xi)))
    assert not bad
    for e in (1.0, 2.0):
        xi, r, mu, bad = barrier(e, 1.0)
        assert bad and xi == e
        limit = 1.0 - XI_MARGIN
        assert r == pytest.approx(math.log((1.0 + limit) / (1.0 - limit))) and math.isfinite(mu)
    xi, r, mu, bad = barrier(-3.0, 1.0)
    assert bad and r < -30.0


# ---------------------------------------------------------------------------- RBF basis
def test_rbf_centres_follow_the_spec_formulas():
    """Spec §5.2: stage 1 centres -4..4 step 1; other stages -2..2 step 0.5 (9 nodes)."""
    assert rbf_centres(9, 1.0) == tuple(float(c) for c in range(-4, 5))
    assert rbf_centres(9, 0.5) == pytest.approx(np.arange(-2.0, 2.01, 0.5))
    assert rbf_centres(4, 1.0) == (-1.5, -0.5, 0.5, 1.5)


@pytest.mark.parametrize("z", [[0.5, 0.1], [0.3, -1.2, 0.1], [1.4, 3.0, -0.2, 7.5, 1.1]])
def test_rbf_energy_equals_the_sum_of_squared_gaussians(z):
    centres = rbf_centres(9, 0.5)
    for sigma in (1.0, 0.7):
        direct = sum(math.exp(-np.sum((np.array(z) - c) ** 2) / sigma**2) ** 2 for c in centres)
        assert rbf_energy(z, centres, sigma) == pytest.approx(direct, rel=1e-12, abs=1e-300)


# ---------------------------------------------------------------------------- controller
def _controller_at_start(block, x, y_d):
    block.set_inputs(**{f"x_{i}": v for i, v in enumerate(x, start=1)}, y_d=y_d)
    return block.output_values()


def test_example2_controller_at_t0():
    """Spec §7.2: validated Example 2 at x = (0.5, 0, 0), psi = 0.1, y_d = 1: e = (-0.500, -1.140,
    -3.111), u = 9.156, each +-1e-3."""
    out = _controller_at_start(PpfNnController3(), (0.5, 0.0, 0.0), 1.0)
    assert [out["e_1"], out["e_2"], out["e_3"]] == pytest.approx([-0.500, -1.140, -3.111], abs=1e-3)
    assert out["u"] == pytest.approx(9.156, abs=1e-3)
    assert out["funnel_violation"] == 0
    assert out["xi_3"] == pytest.approx(out["e_3"] / 10.0)
    assert out["v_2"] == pytest.approx(-out["e_2"]) and out["v_3"] == pytest.approx(-out["e_3"])


def test_example1_controller_at_t0():
    """Spec §7.2: validated Example 1, subsystem 1 at x = (0.5, 0, 0, 0), y_d1(0) = 1:
    e = (-0.500, -0.385, -0.199, -0.703) (+-1e-3) and u = 94.71 (given to 0.01: +-5e-3)."""
    block = PpfNnController4(**parameter_values(ctrl_sets.EXAMPLE1_SUBSYSTEM1))
    out = _controller_at_start(block, (0.5, 0.0, 0.0, 0.0), TwoToneReference(**ref_sets.EXAMPLE1_SUBSYSTEM1)
                               .output_values()["y_d"])
    assert [out[f"e_{i}"] for i in range(1, 5)] == pytest.approx([-0.500, -0.385, -0.199, -0.703], abs=1e-3)
    assert out["u"] == pytest.approx(94.71, abs=5e-3)


def test_paper_literal_example2_violates_its_own_initial_condition():
    """Spec §7.1: with the printed set, e(0) = (-0.500, -0.955, -4.458) but rho_3(0) = 2."""
    block = PpfNnController3(**parameter_values(ctrl_sets.EXAMPLE2_PAPER))
    out = _controller_at_start(block, (0.5, 0.0, 0.0), 1.0)
    assert [out["e_1"], out["e_2"], out["e_3"]] == pytest.approx([-0.500, -0.955, -4.458], abs=1e-3)
    assert out["xi_3"] < -1.0 and out["funnel_violation"] == 1
    assert math.isfinite(out["u"])  # clamped barrier: finite even outside the funnel


def _expected_euler_step(block, out, h):
    """theta_hat and psi after one explicit Euler step, from the spec §5.1 formulas written out."""
    n = block.n_stages
    x = [getattr(block, f"x_{i}") for i in range(1, n + 1)]
    theta = []
    for i in range(1, n + 1):
        p, k = getattr(block, f"p_{i}"), getattr(block, f"k_{i}")
        rho, e = out[f"rho_{i}"], out[f"e_{i}"]
        xi = e / rho
        r = math.log((1 + xi) / (1 - xi))
        mu = 2.0 / (rho * (1 - xi * xi))
        z = x[:i] + [out["psi"]]
        centres = [getattr(block, f"centre_step_{i}") * (j - 5) for j in range(1, 10)]
        phi = sum(math.exp(-2.0 * sum((zk - c) ** 2 for zk in z)) for c in centres)
        th = out[f"theta_hat_{i}"]
        rate = getattr(block, f"eta_{i}") * mu * (getattr(block, f"g_low_{i}") * k**p / 2 ** (p - 1) * phi * r ** (p + 1)
                                                 - getattr(block, f"lambda_{i}") * th)
        theta.append(th + h * rate)
    psi = out["psi"] + h * (-out["psi"] + block.psi_a * abs(x[0]) ** block.psi_q + block.psi_d)
    return theta, psi


@pytest.mark.parametrize("block_class, x, y_d", [(PpfNnController3, (0.7, -0.4, 1.3), 0.9),
                                                  (PpfNnController4, (0.45, 0.3, -0.2, 1.1), 0.8)])
def test_adaptive_laws_and_dynamic_signal_advance_by_explicit_euler(block_class, x, y_d):
    block = block_class()
    out = _controller_at_start(block, x, y_d)
    h = 1e-3
    theta, psi = _expected_euler_step(block, out, h)
    block.step(0.0, h)
    after = block.output_values()
    assert [after[f"theta_hat_{i}"] for i in range(1, block.n_stages + 1)] == pytest.approx(theta, rel=1e-12)
    assert after["psi"] == pytest.approx(psi, rel=1e-14)
    assert after["rho_1"] == pytest.approx(ppf_value(h, block.rho0_1, block.rhoinf_1, block.l_1,
                                                     ppf_settling_time(block.rho0_1, block.rhoinf_1, block.l_1)))
    # the command reads the inputs at once (direct feedthrough), the estimates do not
    block.set_input("x_1", x[0] + 0.1)
    changed = block.output_values()
    assert changed["u"] != after["u"] and changed["e_1"] == pytest.approx(after["e_1"] + 0.1)
    assert changed["theta_hat_1"] == after["theta_hat_1"]


def test_negative_estimate_is_clamped_inside_the_root_only():
    block = PpfNnController3(eps_gain=0.05)
    block.theta_hat[2] = -1e-3
    out = _controller_at_start(block, (0.5, 0.0, 0.0), 1.0)
    assert out["theta_hat_3"] == -1e-3
    r3 = math.log((1 + out["xi_3"]) / (1 - out["xi_3"]))
    assert out["u"] == pytest.approx(-18.0 * 0.05 ** (1.0 / 3.0) * r3, rel=1e-12)


def test_funnel_violation_counts_communication_points_and_latches():
    block = PpfNnController3(rho0_1=0.6)
    block.set_inputs(x_1=0.5, y_d=0.4)  # e_1 = 0.1 inside rho_1(0) = 0.6 ...
    assert block.output_values()["funnel_violation"] == 0
    block.set_input("x_1", 1.1)  # ... now outside: counted at this point
    out = block.output_values()
    assert out["xi_1"] > 1.0 and out["funnel_violation"] == 1
    block.step(0.0, 1e-3)
    block.set_input("x_1", 0.4)  # back inside: the count stays
    assert block.output_values()["funnel_violation"] == 1
    block.step(1e-3, 1e-3)
    assert block.output_values()["funnel_violation"] == 1


def test_controller_state_save_restore_reproduces_the_run():
    block = PpfNnController4()
    def run(k0, n):
        trace = []
        for k in range(k0, k0 + n):
            block.set_inputs(x_1=0.5 + 0.1 * math.sin(0.01 * k), x_2=0.2, x_3=-0.1, x_4=0.3, y_d=0.5)
            out = block.output_values()
            trace.append((out["u"], out["theta_hat_4"], out["psi"]))
            block.step(k * 1e-4, 1e-4)
        return trace
    run(0, 50)
    state = block.get_state()
    first = run(50, 50)
    block.set_state(state)
    assert run(50, 50) == first


def test_parameter_errors_name_the_parameter_and_the_allowed_values():
    with pytest.raises(ParameterError, match=r"rho0_2 = 0.2 must exceed rhoinf_2 = 0.3"):
        PpfNnController3(rho0_2=0.2)
    with pytest.raises(ParameterError, match=r"PpfNnController3.p_1 = 2 is not allowed: expected one of 1, 3, 5, 7, 9"):
        PpfNnController3(p_1=2)
    with pytest.raises(ParameterError, match=r"PpfNnController4.k_4 = -1.0 is not allowed"):
        PpfNnController4(k_4=-1.0)
    with pytest.raises(ParameterError, match=r"CoupledPendulumCartPlant.theta_1_0 = 2.0 rad is not allowed"):
        CoupledPendulumCartPlant(theta_1_0=2.0)


def test_other_stage_counts_come_from_the_same_core():
    Controller2 = ppf_nn_controller_class(
        2, {key: (value[:2] if isinstance(value, tuple) else value) for key, value in ctrl_sets.EXAMPLE2.items()},
        ("1", "1"), "1", (0.0, 0.0), "PpfNnController2", Experiment(0.0, 1.0, 1e-3))
    block = Controller2()
    assert [o.name for o in block.outputs][:2] == ["u", "e_1"] and not hasattr(block, "e_3")
    out = _controller_at_start(block, (0.5, 0.0), 1.0)
    assert out["u"] == pytest.approx(-15.0 * (0.3 * rbf_energy([0.5, 0.0, 0.1], rbf_centres(9, 0.5), 1.0) + 0.05)
                                     ** (1 / 3) * math.log((1 + out["xi_2"]) / (1 - out["xi_2"])))


# ---------------------------------------------------------------------------- plants
def test_plant3_right_hand_side_is_the_spec_formula():
    plant = HighOrderPlant3()
    plant.set_input("f", 0.7)
    s = [0.3, -0.4, 1.2, 0.25]
    t = 1.7
    x1, x2, x3, vs = s
    expected = [math.sin(x1) + (0.8 + 0.5 * x1**2) * x2**3 + 0.1 * vs * x1 * math.sin(x2 * t),
                x3 * math.cos(x2) + (1 + 0.4 * math.sin(x3)) * x3**3 + 0.1 * vs * math.cos(0.5 * x2 * t),
                x3 * math.sin(x2) ** 2 + 0.7**3 + 0.1 * vs * math.sin(x3),
                -vs + 0.5 * x1**4 * math.sin(x3 * t)]
    assert plant._rhs(t, s) == pytest.approx(expected, rel=1e-14)
    out = plant.output_values()
    assert (out["x_1"], out["x_2"], out["x_3"], out["varsigma"], out["y"]) == (0.5, 0.0, 0.0, 0.1, 0.5)


def test_pendulum_plant_matches_the_strict_feedback_decomposition():
    """Spec §2.1: theta'' = f_2 + g_2 z^3 + h_2 (the paper's expansion of (z - l sin theta)^3) and
    z'' = f_4 + g_4 F; both subsystems, unmodeled dynamics law, zero unmodeled gain."""
    plant = CoupledPendulumCartPlant()
    plant.set_inputs(f_1=12.0, f_2=-7.0)
    s = [0.4, 0.3, 0.25, -1.1, 0.05, -0.6, 1.2, -0.35, 0.8, 0.02]
    t = 2.3
    d = plant._rhs(t, s)
    ks, kw, ki, l, a, g, m1, m2 = 100.0, 50.0, 50.0, 1.0, 0.2, 9.8, 2.0, 1.0
    for i, (base, force) in enumerate(((0, 12.0), (5, -7.0))):
        th, w, z, v, vs = s[base:base + 5]
        th_j = s[5 - base]
        sn, cs = math.sin(th), math.cos(th)
        f2 = g / l * sn + ks / (m2 * l) * (-3 * z**2 * l * sn + 3 * z * l**2 * sn**2 - l**3 * sn**3) * cs
        g2 = ks / (m2 * l) * cs
        h2 = ki * a**2 / (m2 * l**2) * (math.sin(th_j) * math.cos(th_j) - sn * cs)
        f4 = -kw / m1 * z - ks / m1 * (z - l * sn) ** 3
        expected = [w, f2 + g2 * z**3 + h2, v, f4 + force / m1, -vs + th**2 * math.sin(z * t)]
        assert d[base:base + 5] == pytest.approx(expected, rel=1e-12, abs=1e-12), f"subsystem {i + 1}"
    plant.set_parameter("unmodeled_gain", 3.0)
    assert plant._rhs(t, s)[1] == pytest.approx(d[1] + 3.0 * 0.05)


def test_plants_integrate_with_the_core_rk4_scheme():
    """Both plants' RK4 (float lists; unrolled in HighOrderPlant3) equal the core's numpy RK4 up
    to rounding (1e-13 relative: a few ulps per step over 10 sub-steps)."""
    plant = HighOrderPlant3(x_1_0=0.5, x_2_0=0.1, x_3_0=-0.2)
    plant.set_input("f", 0.9)
    s = list(plant.state)
    mine = rk4_floats(plant._rhs, 0.3, s, 1e-3, 10)
    core = rk4_step(lambda t, x: np.array(plant._rhs(t, list(x))), 0.3, np.array(s), 1e-3, 10)
    assert mine == pytest.approx(core.tolist(), rel=1e-13, abs=1e-15)
    plant.step(0.3, 1e-3)
    assert plant.state == mine  # same operations in the same order: bit for bit
    pendulum = CoupledPendulumCartPlant(omega_1_0=0.4, z_2_0=0.1)
    pendulum.set_inputs(f_1=3.0, f_2=-2.0)
    s = list(pendulum.state)
    core = rk4_step(lambda t, x: np.array(pendulum._rhs(t, list(x))), 0.2, np.array(s), 1e-4, 3)
    pendulum.step(0.2, 1e-4)
    assert pendulum.state == pytest.approx(core.tolist(), rel=1e-13, abs=1e-15)


def test_pendulum_leaving_the_domain_latches_out_of_domain():
    plant = CoupledPendulumCartPlant(theta_2_0=1.5, omega_2_0=5.0)
    assert not plant.output_values()["out_of_domain"]
    for k in range(200):
        plant.step(k * 1e-3, 1e-3)
        if plant.output_values()["theta_2"] >= math.pi / 2:
            break
    assert plant.output_values()["out_of_domain"]
    plant.step(1.0, 1e-3)
    assert plant.output_values()["out_of_domain"]  # latched


# ---------------------------------------------------------------------------- references
def test_references_are_the_spec_signals():
    """Spec §3: y_d1(0) = 1, y_d2(0) = 0.7071, y_d(0) = 1, formulas, derivative."""
    r1, r2, r3 = (TwoToneReference(**p) for p in (ref_sets.EXAMPLE1_SUBSYSTEM1, ref_sets.EXAMPLE1_SUBSYSTEM2,
                                                  ref_sets.EXAMPLE2))
    assert r1.output_values()["y_d"] == pytest.approx(1.0, abs=1e-12)
    assert r2.output_values()["y_d"] == pytest.approx(math.sqrt(2) / 2, abs=1e-12)
    assert r3.output_values()["y_d"] == 1.0
    t = np.linspace(0, 30, 3001)
    assert np.max(np.abs([r1.value_at(s) for s in t])) <= 1.5
    for s in (0.0, 3.3, 17.0):
        assert r1.value_at(s) == pytest.approx(math.sin(1.5 * s + math.pi / 6) + 0.5 * math.cos(0.8 * s))
        assert r2.value_at(s) == pytest.approx(0.45 * math.sin(0.7 * s) + math.cos(1.8 * s + math.pi / 4))
        assert r3.value_at(s) == pytest.approx(math.cos(0.5 * s))
        numeric = (r1.value_at(s + 1e-6) - r1.value_at(s - 1e-6)) / 2e-6
        assert r1.derivative_at(s) == pytest.approx(numeric, rel=1e-6)
    r1.step(0.0, 0.25)
    assert r1.output_values()["y_d"] == r1.value_at(0.25)


@pytest.mark.parametrize("plant, inputs", [(HighOrderPlant3(), {"f": 1e120}),
                                           (CoupledPendulumCartPlant(), {"f_1": 1e300, "f_2": 0.0})])
def test_an_escaping_state_raises_a_clear_error(plant, inputs):
    """An escaped loop overflows the plant state; the error names the block, the interval and the
    state (in an FMU it becomes the logged reason of the discarded doStep)."""
    plant.set_inputs(**inputs)
    with pytest.raises(StateEscapeError, match=rf"{plant.name}: the state left the floating-point range during "
                                               r"\[0.5, 0.501\] s.*The closed loop has escaped"):
        for k in range(50):
            plant.step(0.5 + k * 1e-3, 1e-3)


# ---------------------------------------------------------------------------- the dead zone (fault library)
def _dead_zone_block(n, *channels):
    from ftc_fmu.faults import actuator_fault_block

    parameters = {}
    for i, values in enumerate(channels, start=1):
        parameters.update({f"effect_{i}": "dead_zone", f"activation_{i}": "always"})
        parameters.update({f"{name}_{i}": value for name, value in values.items()})
    return actuator_fault_block(n)(**parameters)


def _through(block, channel, u):
    block.set_input(f"u_{channel}", u)
    return block.output_values()[f"y_{channel}"]


def test_example_dead_zones_through_the_fault_library():
    """Spec §7.2: D(b_r) = D(b_l) = D(0) = 0; Example 1 subsystem 1: D(1.3) = 0.8, D(-1.2) = -0.7,
    D(0.29) = 0; Example 2's u-dependent slopes h_r(u) = 0.75 + 0.2 cos u, h_l(u) = 0.8 + 0.2 sin u."""
    from ftc_fmu.plants.hosys_coupled_pendulum import ACTUATOR_DEAD_ZONE as EX1
    from ftc_fmu.plants.hosys_plant3 import ACTUATOR_DEAD_ZONE as EX2

    ex1 = _dead_zone_block(2, EX1[1], EX1[2])
    for channel, values in ((1, EX1[1]), (2, EX1[2])):
        for u in (values["b_l"], 0.0, values["b_r"]):
            assert _through(ex1, channel, u) == 0.0
    assert _through(ex1, 1, 1.3) == pytest.approx(0.8, abs=1e-12)
    assert _through(ex1, 1, -1.2) == pytest.approx(-0.7, abs=1e-12)
    assert _through(ex1, 1, 0.29) == 0.0
    assert _through(ex1, 2, 1.1) == pytest.approx(0.9, abs=1e-12)
    ex2 = _dead_zone_block(1, EX2)
    for u in (-0.7, -0.3, 0.0, 0.5):
        assert _through(ex2, 1, u) == 0.0
    for u in (0.6, 2.0, 7.5):
        assert _through(ex2, 1, u) == pytest.approx((0.75 + 0.2 * math.cos(u)) * (u - 0.5), rel=1e-14)
    for u in (-0.8, -3.0):
        assert _through(ex2, 1, u) == pytest.approx((0.8 + 0.2 * math.sin(u)) * (u + 0.7), rel=1e-14)
    # spec §4: continuous, but not monotone for large |u| (dD/du < 0 near u = 7-8)
    assert _through(ex2, 1, 7.9) < _through(ex2, 1, 7.3)
