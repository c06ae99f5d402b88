"""Unit tests of the half-car blocks (spec ``halfcar_suspension.md``): plant, road, BLF/RBF math, controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftc_fmu.controllers.halfcar_blf import (blf_finite_time, blf_value, blf_weight, clamp_into_bounds,
                                             smooth_power)
from ftc_fmu.controllers.halfcar_ftc import HalfCarFtcController
from ftc_fmu.controllers.rbf import (diagonal_centres, diagonal_spacing, diagonal_squared_norm,
                                             inverse_width_squared)
from ftc_fmu.core import rk4_step
from ftc_fmu.core.errors import ParameterError
from ftc_fmu.core.ops import FLOAT_OPS as OPS
from ftc_fmu.plants.halfcar import HalfCarPlant, halfcar_derivatives
from ftc_fmu.sources.halfcar_road import HalfCarRoad

H = 1e-3


# ---------------------------------------------------------------------------------------------- plant
def spec_derivatives(x, u_f, u_r, z0_f, dz0_f, z0_r, dz0_r, M=690.0, I=1222.0, m_f=40.0, m_r=45.0, a=1.3,
                     b=1.5, k_fl=18000.0, k_rl=22000.0, k_fn=1800.0, k_rn=2200.0, b_fe=1200.0, b_re=1200.0,
                     b_fc=1000.0, b_rc=1000.0, k_tf=2e5, k_tr=2e5, b_tf=0.0, b_tr=0.0):
    """Spec 2.2, written out independently of the block."""
    z_c, dz_c, phi, dphi, z_f, dz_f, z_r, dz_r = x
    dy_f, dy_r = z_c + a * phi - z_f, z_c - b * phi - z_r
    vy_f, vy_r = dz_c + a * dphi - dz_f, dz_c - b * dphi - dz_r
    F_sf, F_sr = k_fl * dy_f + k_fn * dy_f**3, k_rl * dy_r + k_rn * dy_r**3
    F_df = b_fe * vy_f if vy_f > 0 else b_fc * vy_f
    F_dr = b_re * vy_r if vy_r > 0 else b_rc * vy_r
    F_tf = k_tf * (z_f - z0_f) + b_tf * (dz_f - dz0_f)
    F_tr = k_tr * (z_r - z0_r) + b_tr * (dz_r - dz0_r)
    return np.array([dz_c, (-(F_sf + F_df) - (F_sr + F_dr) + u_f + u_r) / M,
                     dphi, (a * (u_f - F_sf - F_df) - b * (u_r - F_sr - F_dr)) / I,
                     dz_f, (F_sf + F_df - F_tf - u_f) / m_f,
                     dz_r, (F_sr + F_dr - F_tr - u_r) / m_r])


@pytest.mark.parametrize("signs", [(1, 1), (1, -1), (-1, 1), (-1, -1)])
def test_plant_equations_are_the_spec_equations_in_both_damper_regimes(signs):
    """Both two-slope dampers in extension and compression (the sign of the deflection rates)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.normal(0.0, [0.03, 0.3, 0.02, 0.3, 0.01, 0.5, 0.01, 0.5])
        vy_f = x[1] + 1.3 * x[3] - x[5]
        vy_r = x[1] - 1.5 * x[3] - x[7]
        if np.sign(vy_f) != signs[0] or np.sign(vy_r) != signs[1]:
            continue
        inputs = rng.normal(0.0, [500.0, 500.0, 0.02, 0.3, 0.02, 0.3])
        plant = HalfCarPlant(b_tf=50.0, b_tr=70.0)
        expected = spec_derivatives(x, *inputs, b_tf=50.0, b_tr=70.0)
        got = halfcar_derivatives(OPS, plant._params, tuple(x), *inputs)
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-12)


def test_plant_outputs_at_t0_static_loads_and_limits():
    """t0 outputs come from the initial state: deflections, tyre loads over the static loads (spec 2.3)."""
    plant = HalfCarPlant(z_f0=-0.01, z_r0=0.004)
    out = plant.output_values()
    assert out["z_c"] == 0.01 and out["phi"] == 0.01
    assert out["defl_f"] == pytest.approx(0.01 + 1.3 * 0.01 + 0.01)
    assert out["defl_r"] == pytest.approx(0.01 - 1.5 * 0.01 - 0.004)
    assert out["tire_force_f"] == pytest.approx(-2000.0)
    assert out["tire_load_ratio_f"] == pytest.approx(2000.0 / 4018.6, rel=2e-5)   # F_stat_f = 4018.6 N
    assert out["tire_load_ratio_r"] == pytest.approx(800.0 / 3584.2, rel=2e-5)    # F_stat_r = 3584.2 N
    assert (out["defl_upper"], out["defl_lower"]) == (0.1, -0.1)
    expected = spec_derivatives((0.01, 0, 0.01, 0, -0.01, 0, 0.004, 0), 0, 0, 0, 0, 0, 0)
    assert out["ddz_c"] == pytest.approx(expected[1], rel=1e-13)
    assert out["ddphi"] == pytest.approx(expected[3], rel=1e-13)


def test_plant_rests_at_equilibrium_and_its_zero_dynamics_decay():
    plant = HalfCarPlant(z_c0=0.0, phi0=0.0)
    for k in range(1000):
        plant.step(k * H, H)
    out = plant.output_values()
    assert all(out[n] == 0.0 for n in ("z_c", "dz_c", "phi", "dphi", "z_f", "dz_f", "z_r", "dz_r", "ddz_c",
                                       "ddphi", "defl_f", "defl_r", "tire_force_f", "tire_load_ratio_r"))
    plant = HalfCarPlant(z_f0=0.02, z_r0=-0.02)  # wheels and body displaced, passive: everything decays
    for k in range(8000):
        plant.step(k * H, H)
    out = plant.output_values()
    assert max(abs(out[n]) for n in ("z_c", "phi", "z_f", "z_r")) < 2e-3


def test_fast_rk4_equals_the_core_rk4_with_held_forces_and_extrapolated_road():
    """The plant's float RK4 is the classical RK4 of ``ftc_fmu.core.rk4_step`` (10 sub-steps)."""
    inputs = dict(u_f=300.0, u_r=-200.0, z0_f=0.01, dz0_f=0.3, z0_r=-0.004, dz0_r=-0.2)
    plant = HalfCarPlant()
    plant.set_inputs(**inputs)
    x0 = np.array(plant.state)
    t0 = 0.37

    def rhs(s, x):
        return np.array(halfcar_derivatives(OPS, plant._params, x, inputs["u_f"], inputs["u_r"],
                                            inputs["z0_f"] + inputs["dz0_f"] * (s - t0), inputs["dz0_f"],
                                            inputs["z0_r"] + inputs["dz0_r"] * (s - t0), inputs["dz0_r"]))

    expected = rk4_step(rhs, t0, x0, H, 10)
    plant.step(t0, H)
    np.testing.assert_allclose(plant.state, expected, rtol=1e-14, atol=1e-17)
    out = plant.output_values()  # end-of-step outputs use the held forces and the extrapolated road
    d = spec_derivatives(expected, 300.0, -200.0, 0.01 + 0.3 * H, 0.3, -0.004 - 0.2 * H, -0.2)
    assert out["ddz_c"] == pytest.approx(d[1], rel=1e-12) and out["ddphi"] == pytest.approx(d[3], rel=1e-12)
    assert out["tire_force_f"] == pytest.approx(2e5 * (expected[4] - (0.01 + 0.3 * H)), rel=1e-12)


def test_plant_refuses_bad_parameters_by_name():
    with pytest.raises(ParameterError, match=r"HalfCarPlant\.m_body = -5.0 kg is not allowed: expected a finite "
                                             r"float in \[1, 100000\] kg"):
        HalfCarPlant(m_body=-5.0)
    with pytest.raises(ParameterError, match="n_substeps"):
        HalfCarPlant(n_substeps=0)
    with pytest.raises(ParameterError, match="solver"):
        HalfCarPlant(solver="euler")


# ---------------------------------------------------------------------------------------------- road
def road_trace(road, times):
    out = []
    for k, t in enumerate(times):
        road.time = t
        out.append([road.output_values()[n] for n in ("z0_f", "z0_r", "dz0_f", "dz0_r")])
    return np.array(out)


def test_bump_road_s1_shape_duration_and_rear_delay():
    """S1: h = 0.1 m, L = 5 m, V = 12.5 m/s: the bump lasts 0.4 s, the rear sees it 0.224 s later."""
    road = HalfCarRoad(road_case=1)
    t = np.arange(0, 1001) * H
    trace = road_trace(road, t)
    z0_f, z0_r, dz0_f, dz0_r = trace.T
    assert z0_f[200] == pytest.approx(0.1, abs=1e-15) and z0_f.max() == z0_f[200]
    assert np.all(z0_f[t > 0.4 + 1e-9] == 0.0) and np.all(z0_f >= 0.0)
    assert np.all(z0_r[t < 0.224 - 1e-9] == 0.0)
    np.testing.assert_allclose(z0_r[224:], z0_f[:-224], atol=1e-12)
    np.testing.assert_allclose(dz0_r[224:], dz0_f[:-224], atol=1e-9)
    expected = 0.05 * (1.0 - np.cos(2.0 * np.pi * 12.5 * t / 5.0)) * (t <= 0.4)
    np.testing.assert_allclose(z0_f, expected, atol=1e-15)
    # the rate is the derivative of the height: central differences err by at most max|z'''| h^2 / 6,
    # with max|z'''| = (h_bump / 2) omega^3, omega = 2 pi V / L (1 % margin for the next Taylor term)
    central = (z0_f[2:400] - z0_f[:398]) / (2 * H)
    omega = 2 * np.pi * 12.5 / 5.0
    np.testing.assert_allclose(dz0_f[1:399], central, rtol=0, atol=1.01 * 0.05 * omega**3 * H**2 / 6)


def test_three_tone_road_s2_formula_and_delay():
    road = HalfCarRoad(road_case=2)
    t = np.array([0.0, 0.1, 0.223, 0.224, 0.5, 1.2345, 4.9])
    trace = road_trace(road, t)
    w = (2 * np.pi, 10.5 * np.pi, 21.5 * np.pi)
    amp = (0.0254, 0.005, 0.001)
    front = sum(a * np.sin(wi * t) for a, wi in zip(amp, w))
    rate = sum(a * wi * np.cos(wi * t) for a, wi in zip(amp, w))
    np.testing.assert_allclose(trace[:, 0], front, atol=1e-6 * 1e-3)  # omega2, omega3 rounded in spec 6.2 only
    np.testing.assert_allclose(trace[:, 2], rate, rtol=1e-12)
    assert trace[2, 1] == 0.0 and trace[2, 3] == 0.0
    tau = 2.8 / 12.5
    rear_t = t[4:] - tau
    np.testing.assert_allclose(trace[4:, 1], sum(a * np.sin(wi * rear_t) for a, wi in zip(amp, w)), rtol=1e-12)


def test_random_road_is_seeded_stationary_and_delayed():
    """AR(1) sampling of dz0 = -alpha z0 + sigma w: stationary variance sigma^2/(2 alpha).

    alpha = 2 pi n_c V = 0.864 /s, so samples decorrelate in ~1.2 s; over 600 s there are about
    600 alpha / 2 = 260 independent samples of z0^2, and the variance estimate has a relative
    standard error of about sqrt(2/260) = 0.09: the test allows 0.3 (over 3 sigma).
    """
    def run(seed, steps):
        road = HalfCarRoad(road_case=3, seed=seed)
        out = []
        for k in range(steps):
            out.append([road.output_values()[n] for n in ("z0_f", "z0_r")])
            road.step(k * 0.01, 0.01)
        return np.array(out)

    a, b, c = run(1, 600), run(1, 600), run(2, 600)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    long = run(5, 60000)
    alpha = 2 * np.pi * 0.011 * 12.5
    sigma = 2 * np.pi * 0.1 * np.sqrt(256e-6 * 12.5)
    assert np.var(long[:, 0]) == pytest.approx(sigma**2 / (2 * alpha), rel=0.3)
    # the rear reads the front 22.4 samples back: 0.4 z[k-23] + 0.6 z[k-22], and 0 before t = 0.224 s
    # (the block's time is accumulated, t + h per step: at t ~ 600 s its rounding, ~1e-13 s, moves the
    # interpolation weights by ~1e-11, times sample differences of ~0.01 m)
    front, rear = long[:, 0], long[:, 1]
    k = np.arange(23, len(front))
    np.testing.assert_allclose(rear[23:], 0.4 * front[k - 23] + 0.6 * front[k - 22], rtol=0, atol=1e-12)
    assert np.all(rear[:23] == 0.0) and np.ptp(rear) > 0.01


# ---------------------------------------------------------------------------------------------- BLF and RBF
def test_blf_terms_and_their_derivative():
    """g' is the derivative of g away from z = 0 (where mu jumps from 1/k_a^2 to 1/k_b^2, so g has a kink)."""
    beta, eps, k_a, k_b = (0.6 - 1.0) / 2.0, 1e-3, 0.05, 0.06
    for z in (-0.049, -0.02, -1e-4, 3e-4, 0.01, 0.0599):
        mu, g, dg = blf_finite_time(OPS, z, k_a, k_b, beta, eps)
        assert mu == pytest.approx(1.0 / ((k_b if z > 0 else k_a) ** 2 - z * z))
        assert g == pytest.approx(mu**beta * smooth_power(OPS, z, beta, eps))
        step = 1e-9
        numeric = (blf_finite_time(OPS, z + step, k_a, k_b, beta, eps)[1]
                   - blf_finite_time(OPS, z - step, k_a, k_b, beta, eps)[1]) / (2 * step)
        assert dg == pytest.approx(numeric, rel=1e-5)
        # dV/dz = kappa mu z (spec 5.2)
        numeric_v = (blf_value(OPS, z + step, k_a, k_b, 0.01) - blf_value(OPS, z - step, k_a, k_b, 0.01)) / (2 * step)
        assert 0.01 * mu * z == pytest.approx(numeric_v, rel=1e-5, abs=1e-12)
    assert blf_weight(OPS, 0.04, k_a, k_b) < blf_weight(OPS, -0.04, k_a, k_b)  # the lower bound is the closer one
    # sg(z) -> sign(z)|z|^gam for |z| >> eps
    assert smooth_power(OPS, 0.5, beta, eps) == pytest.approx(0.5**0.6, rel=1e-5)
    assert smooth_power(OPS, -0.5, beta, eps) == pytest.approx(-(0.5**0.6), rel=1e-5)
    assert clamp_into_bounds(OPS, 0.07, k_a, k_b) == (pytest.approx(0.999 * k_b), True)
    assert clamp_into_bounds(OPS, -0.05, k_a, k_b) == (pytest.approx(-0.999 * k_a), True)
    assert clamp_into_bounds(OPS, 0.03, k_a, k_b) == (0.03, False)


def test_rbf_basis_of_spec_5_5():
    basis_centres = diagonal_centres(11, 4, -1.0, 1.0)
    np.testing.assert_allclose([c[0] for c in basis_centres], -1.0 + 0.2 * np.arange(11), atol=1e-15)
    assert all(len(set(c)) == 1 for c in basis_centres)
    z = (0.01, -0.2, 0.03, 0.4)
    centres = np.outer(-1.0 + 0.2 * np.arange(11), np.ones(4))
    s = np.exp(-np.sum((np.array(z) - centres) ** 2, axis=1))
    squared_norm = diagonal_squared_norm(OPS, z, 11, -1.0, diagonal_spacing(OPS, 11, -1.0, 1.0),
                                         inverse_width_squared(OPS, 1.0))
    assert squared_norm == pytest.approx(float(s @ s), rel=1e-14)
    with pytest.raises(ValueError, match="width"):
        inverse_width_squared(OPS, 0.0)


# ---------------------------------------------------------------------------------------------- controller
def test_controller_law_allocation_and_first_step_of_the_reference():
    """At t0 (z_c = phi = 0.01, rates 0) the reference applied v_f = -265.476523 N, v_r = 56.794028 N and its
    estimates became M = 600.004532 kg, I = 1100.00731 kg m2 after one Euler step (reference CSV row 1)."""
    ctrl = HalfCarFtcController()
    ctrl.set_inputs(z_c=0.01, dz_c=0.0, phi=0.01, dphi=0.0)
    out = ctrl.output_values()
    assert out["v_f"] == pytest.approx(-265.476523, abs=1e-6)
    assert out["v_r"] == pytest.approx(56.794028, abs=1e-6)
    assert out["v_f"] + out["v_r"] == pytest.approx(out["u_heave"], rel=1e-13)
    assert 1.3 * out["v_f"] - 1.5 * out["v_r"] == pytest.approx(out["u_pitch"], rel=1e-13)
    assert (out["m_hat"], out["i_hat"], out["nn_norm_heave"]) == (600.0, 1100.0, 0.0)
    assert (out["z_c_upper"], out["z_c_lower"], out["phi_upper"], out["phi_lower"]) == (0.06, -0.05, 0.035, -0.03)
    assert ctrl.output_values() == out  # evaluating twice changes nothing
    ctrl.step(0.0, H)
    out = ctrl.output_values()
    assert out["m_hat"] == pytest.approx(600.004532, abs=1e-6)
    assert out["i_hat"] == pytest.approx(1100.00731, abs=1e-5)
    assert out["nn_norm_heave"] == pytest.approx(2.84964147e-05, rel=1e-8)


def test_passive_controller_commands_nothing_and_freezes_the_estimates():
    ctrl = HalfCarFtcController(enabled=False)
    for k in range(100):
        ctrl.set_inputs(z_c=0.02 * np.sin(k * 0.1), dz_c=0.1, phi=-0.01, dphi=0.2)
        out = ctrl.output_values()
        assert out["v_f"] == out["v_r"] == out["u_heave"] == out["u_pitch"] == 0.0
        ctrl.step(k * H, H)
    assert ctrl.output_values()["m_hat"] == 600.0 and ctrl.output_values()["nn_norm_pitch"] == 0.0


def test_projection_keeps_the_estimates_in_their_bounds():
    """Persistent errors make z2 U1 < 0 (U1 ~ -c2 z2 / theta1_hat): theta1_hat falls, M_hat rises until the
    projection stops it at m_max (same for I_hat at i_max), and never leaves the bounds."""
    ctrl = HalfCarFtcController(gm1=1e-5, gm2=1e-6)
    ctrl.set_inputs(z_c=0.03, dz_c=0.2, phi=-0.02, dphi=-0.3)
    history = []
    for k in range(3000):
        ctrl.step(k * H, H)
        out = ctrl.output_values()
        history.append((out["m_hat"], out["i_hat"]))
    history = np.array(history)
    assert np.all((history[:, 0] >= 500.0 - 1e-9) & (history[:, 0] <= 900.0 + 1e-9))
    assert np.all((history[:, 1] >= 900.0 - 1e-9) & (history[:, 1] <= 1600.0 + 1e-9))
    assert history[-1, 0] == 900.0 and history[-1, 1] == 1600.0
    assert history[0, 0] < 900.0 and history[0, 1] < 1600.0


def test_bound_violation_is_counted_and_the_law_stays_finite():
    ctrl = HalfCarFtcController()
    ctrl.set_inputs(z_c=0.07, dz_c=0.0, phi=0.0, dphi=0.0)
    out = ctrl.output_values()
    assert math.isfinite(out["v_f"]) and math.isfinite(out["v_r"]) and out["blf_violation_count"] == 0
    ctrl.step(0.0, H)
    ctrl.set_inputs(z_c=0.0, phi=-0.031)
    ctrl.step(H, H)
    ctrl.set_inputs(phi=0.0)
    ctrl.step(2 * H, H)
    assert ctrl.output_values()["blf_violation_count"] == 2


def test_saturation_clips_commands_and_is_counted():
    ctrl = HalfCarFtcController(u_max=100.0)
    ctrl.set_inputs(z_c=0.05, dz_c=0.5, phi=0.0, dphi=0.0)
    out = ctrl.output_values()
    assert out["saturated"] and abs(out["v_f"]) == 100.0 and abs(out["u_heave"]) > 100.0
    ctrl.step(0.0, H)
    assert ctrl.output_values()["saturation_count"] == 1


def test_controller_refuses_inconsistent_parameters():
    with pytest.raises(ParameterError, match=r"m_hat0 = 950 kg must lie in \[m_min, m_max\] = \[500, 900\] kg"):
        HalfCarFtcController(m_hat0=950.0)
    with pytest.raises(ParameterError, match="i_min = 1700 kg.m2 must be below i_max"):
        HalfCarFtcController(i_min=1700.0, i_hat0=1700.0)
    with pytest.raises(ParameterError, match=r"HalfCarFtcController\.gam = 1.5 is not allowed"):
        HalfCarFtcController(gam=1.5)
