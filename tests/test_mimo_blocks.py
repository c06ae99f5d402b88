"""Unit tests of the mimo blocks (spec ``sensor_fault_mimo.md``): plants, sources, controllers.

Every expected number is either printed in the spec (§2, §7.3 unit checks, Appendix A initial-step
values) or recomputed here from the spec's equations written out independently of the blocks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftc_fmu.controllers.mimo_backstepping import saturation
from ftc_fmu.controllers.mimo_pendulum_control import MimoPendulumAbAftc, MimoPendulumBsmc
from ftc_fmu.controllers.mimo_quadrotor_control import MimoQuadrotorAbAftc, MimoQuadrotorBsmc
from ftc_fmu.core import ParameterError
from ftc_fmu.core.ops import FLOAT_OPS
from ftc_fmu.plants.mimo_pendulum import MimoPendulumPlant, pendulum_drift_and_gain
from ftc_fmu.plants.mimo_quadrotor import (MimoQuadrotorAttitudePlant, quadrotor_coefficients,
                                           rotor_speed_disturbance)
from ftc_fmu.sources.mimo_sine_reference import MimoSineReference
from ftc_fmu.sources.mimo_square_wave import MimoSquareWaveSource

from .conftest import REFERENCE_DIR

AXES = ("phi", "theta", "psi")
PEND = dict(m_cart=1.0, m_pole=0.1, l_pole=0.5, g_acc=9.8)


def _textbook_pendulum(x1, x2, u, d, m_cart=1.0, m_pole=0.1, l_pole=0.5, g_acc=9.8, g_convention=0):
    """Spec §2.2 remarks: f in the textbook form; g as printed is minus the textbook gain."""
    mt = m_cart + m_pole
    c, s = math.cos(x1), math.sin(x1)
    denominator = l_pole * (4.0 / 3.0 - m_pole * c * c / mt)
    f = (g_acc * s - m_pole * l_pole * x2 * x2 * c * s / mt) / denominator
    g_textbook = (c / mt) / denominator
    g = -g_textbook if g_convention == 0 else g_textbook
    return x2, f + g * u + d


# ---------------------------------------------------------------------- pendulum plant
def test_pendulum_derivative_matches_the_spec_equations_at_random_states():
    rng = np.random.default_rng(1)
    for convention in (0, 1):
        plant = MimoPendulumPlant(g_convention=convention)
        for _ in range(200):
            x1, x2, u, d = rng.uniform(-1.4, 1.4), rng.uniform(-5, 5), rng.uniform(-80, 80), rng.uniform(-1, 1)
            got = plant.derivative(FLOAT_OPS, x1, x2, u, d)
            want = _textbook_pendulum(x1, x2, u, d, g_convention=convention)
            assert got[0] == want[0]
            assert abs(got[1] - want[1]) <= 1e-12 * max(1.0, abs(want[1]))


def test_pendulum_useful_numbers_of_the_spec():
    """den(0) = -0.683333 kg m, g(0) = -1.463415 rad/(N s^2), df/dx1(0) = 15.7756 1/s^2."""
    f0, g0 = pendulum_drift_and_gain(FLOAT_OPS, 0.0, 0.0, **PEND, g_convention=0)
    assert f0 == 0.0
    assert g0 == pytest.approx(-1.463415, abs=5e-7)
    assert g0 == pytest.approx(1.0 / (0.1 * 0.5 - 4.0 / 3.0 * 1.1 * 0.5), rel=1e-14)  # 1 / den(0)
    assert pendulum_drift_and_gain(FLOAT_OPS, 0.0, 0.0, **PEND, g_convention=1)[1] == -g0
    eps = 1e-6
    slope = (pendulum_drift_and_gain(FLOAT_OPS, eps, 0.0, **PEND, g_convention=0)[0]
             - pendulum_drift_and_gain(FLOAT_OPS, -eps, 0.0, **PEND, g_convention=0)[0]) / (2 * eps)
    assert slope == pytest.approx(15.7756, abs=5e-5)
    assert pendulum_drift_and_gain(FLOAT_OPS, math.pi / 2, 0.0, **PEND, g_convention=0)[1] == pytest.approx(0.0, abs=1e-15)


def test_pendulum_falls_with_the_linearised_growth_rate():
    """u = 0, d = 0, theta_0 = 0.1 rad: theta(t) ~ 0.1 cosh(lambda t), lambda = sqrt(15.78) = 3.97 1/s.

    Over 0.2 s the angle stays below 0.14 rad, where sin(theta)/theta > 0.997, so the growth rate
    recovered from arccosh(theta/theta_0)/t is within 1 % of the linearised one.
    """
    plant = MimoPendulumPlant(theta_0=0.1)
    h, angles = 1e-3, []
    for k in range(200):
        plant.update_outputs()
        angles.append(plant.theta)
        plant.step(k * h, h)
    plant.update_outputs()
    angles.append(plant.theta)
    assert np.all(np.diff(angles) > 0.0)
    rate = math.acosh(angles[-1] / 0.1) / 0.2
    assert rate == pytest.approx(math.sqrt(15.7756), rel=0.01)


def test_pendulum_rk4_step_and_substeps():
    """One RK4 step from (-0.5, 0) with u, d held equals the classic formula; sub-steps refine it."""
    plant = MimoPendulumPlant()
    plant.set_inputs(u=-37.48, d=0.1)
    h = 1e-3
    f = lambda x: np.array(_textbook_pendulum(x[0], x[1], -37.48, 0.1))
    x = np.array([-0.5, 0.0])
    k1 = f(x); k2 = f(x + h / 2 * k1); k3 = f(x + h / 2 * k2); k4 = f(x + h * k3)
    expected = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    plant.step(0.0, h)
    plant.update_outputs()
    assert plant.theta == pytest.approx(expected[0], abs=1e-15)
    assert plant.theta_dot == pytest.approx(expected[1], abs=1e-12)
    fine = MimoPendulumPlant(max_substep=2.5e-4)
    fine.set_inputs(u=-37.48, d=0.1)
    fine.step(0.0, h)
    fine.update_outputs()
    assert fine.theta_dot != plant.theta_dot
    assert fine.theta_dot == pytest.approx(plant.theta_dot, abs=1e-9)


def test_pendulum_refuses_bad_parameters():
    with pytest.raises(ParameterError, match="g_convention"):
        MimoPendulumPlant(g_convention=2)
    with pytest.raises(ParameterError, match="m_pole"):
        MimoPendulumPlant(m_pole=-0.1)
    with pytest.raises(ParameterError, match="max_substep"):
        MimoPendulumPlant(max_substep=0.0)


# ---------------------------------------------------------------------- quadrotor plant
def test_quadrotor_coefficients_are_the_derived_values_of_the_spec():
    plant = MimoQuadrotorAttitudePlant()
    a1, a2, a3, a4, a5, a6, a7, a8, b1, b2, b3 = plant.coefficients
    assert a1 == pytest.approx(-0.866492, abs=5e-7) and a4 == pytest.approx(0.866492, abs=5e-7)
    assert a2 == pytest.approx(7.32984e-3, rel=1e-5) and a5 == a2
    assert a3 == pytest.approx(1.455497, abs=5e-7) and a6 == a3
    assert a7 == 0.0
    assert a8 == pytest.approx(0.890603, abs=5e-7)
    assert b1 == pytest.approx(53.6649, abs=5e-5) and b2 == b1
    assert b3 == pytest.approx(140.2525, abs=5e-5)


def test_quadrotor_derivative_matches_eq_52_at_random_states():
    rng = np.random.default_rng(2)
    ix, iy, iz, jr, d = 3.82e-3, 3.82e-3, 7.13e-3, 2.8e-5, 0.205
    kp, kt, ks = 5.56e-3, 5.56e-3, 6.35e-3
    plant = MimoQuadrotorAttitudePlant()
    for _ in range(200):
        x = list(rng.uniform(-1.0, 1.0, 6))
        u = rng.uniform(-0.2, 0.2, 3)
        wind = rng.uniform(-1.0, 1.0, 3)
        om = rng.uniform(-500, 500)
        p, q, r = x[1], x[3], x[5]
        want = (p, (iy - iz) / ix * q * r - jr / ix * om * q - kp / ix * p + d / ix * u[0] + kp / ix * wind[0],
                q, (iz - ix) / iy * p * r - jr / iy * om * p - kt / iy * q + d / iy * u[1] + kt / iy * wind[1],
                r, (ix - iy) / iz * p * q - ks / iz * r + u[2] / iz + ks / iz * wind[2])
        got = plant.derivative(x, *u, *wind, om)
        for g, w in zip(got, want):
            assert abs(g - w) <= 1e-12 * max(1.0, abs(w))


def test_rotor_speed_disturbance_inverts_the_mixer():
    """Hover speed 181.4 rad/s; u_psi = 0.04 N m gives Omega_r ~ 420 rad/s (spec §2.3)."""
    b, kd, m, grav = 2.98e-5, 3.23e-7, 0.4, 9.81
    assert rotor_speed_disturbance(FLOAT_OPS, 0.0, 0.0, 0.0, b, kd, m, grav) == 0.0
    assert math.sqrt(m * grav / b / 4.0) == pytest.approx(181.4, abs=0.05)
    assert rotor_speed_disturbance(FLOAT_OPS, 0.0, 0.0, 0.04, b, kd, m, grav) == pytest.approx(420.0, rel=0.01)
    # forward mixer on the inverted speeds gives the commands back
    u_phi, u_theta, u_psi = 0.03, -0.05, 0.01
    s, p, q, r = m * grav / b, u_phi / b, u_theta / b, u_psi / kd
    big_a, big_b = (s + r) / 2, (s - r) / 2
    w = [math.sqrt((big_a - q) / 2), math.sqrt((big_b - p) / 2), math.sqrt((big_a + q) / 2), math.sqrt((big_b + p) / 2)]
    assert b * (w[3] ** 2 - w[1] ** 2) == pytest.approx(u_phi, rel=1e-9)
    assert b * (w[2] ** 2 - w[0] ** 2) == pytest.approx(u_theta, rel=1e-9)
    assert kd * (w[0] ** 2 - w[1] ** 2 + w[2] ** 2 - w[3] ** 2) == pytest.approx(u_psi, rel=1e-9)
    assert rotor_speed_disturbance(FLOAT_OPS, u_phi, u_theta, u_psi, b, kd, m, grav) == pytest.approx(w[0] - w[1] + w[2] - w[3], rel=1e-12)
    # beyond the yaw authority kappa_d m g / b = 0.0425 N m two squared speeds clip at zero
    assert math.isfinite(rotor_speed_disturbance(FLOAT_OPS, 0.0, 0.0, 0.06, b, kd, m, grav))


def test_quadrotor_omega_r_output_is_the_value_applied_over_the_last_step():
    plant = MimoQuadrotorAttitudePlant()
    plant.update_outputs()
    assert plant.omega_r == 0.0
    plant.set_inputs(u_psi=0.04)
    plant.update_outputs()
    now = plant.omega_r_now
    assert plant.omega_r == 0.0 and now == pytest.approx(420.0, rel=0.01)
    plant.step(0.0, 1e-3)
    plant.set_inputs(u_psi=0.0)
    plant.update_outputs()
    assert plant.omega_r == now and plant.omega_r_now == 0.0
    zero = MimoQuadrotorAttitudePlant(omega_r_mode=1)
    zero.set_inputs(u_psi=0.04)
    zero.update_outputs()
    assert zero.omega_r_now == 0.0


def test_quadrotor_initial_conditions_are_the_spec_ones():
    plant = MimoQuadrotorAttitudePlant()
    plant.update_outputs()
    assert (plant.phi, plant.theta, plant.psi) == pytest.approx(np.radians([-5.0, -10.0, -15.0]), abs=1e-15)
    assert (plant.phi_dot, plant.theta_dot, plant.psi_dot) == (0.0, 0.0, 0.0)


# ---------------------------------------------------------------------- sources
def test_sine_reference_and_its_derivatives():
    ref = MimoSineReference(amplitude=math.pi / 9, omega=0.2, phase=0.3)
    for t in (0.0, 1.234, 17.0):
        ref.time = t
        ref.update_outputs()
        angle = 0.2 * t + 0.3
        assert ref.y_ref == pytest.approx(math.pi / 9 * math.sin(angle), abs=1e-15)
        assert ref.y_ref_dot == pytest.approx(math.pi / 9 * 0.2 * math.cos(angle), abs=1e-15)
        assert ref.y_ref_ddot == pytest.approx(-math.pi / 9 * 0.04 * math.sin(angle), abs=1e-15)


def test_square_wave_starts_positive_and_switches_every_half_period():
    wave = MimoSquareWaveSource(amplitude=0.1, frequency=0.2)
    values = {}
    for k in (0, 2499, 2500, 4999, 5000, 7500):
        wave.time = k * 1e-3
        wave.update_outputs()
        values[k] = wave.value
    assert values == {0: 0.1, 2499: 0.1, 2500: -0.1, 4999: -0.1, 5000: 0.1, 7500: -0.1}
    late = MimoSquareWaveSource(amplitude=2.0, frequency=0.1, initial_sign=-1, t_start=3.0)
    for t, want in ((2.999, 0.0), (3.0, -2.0), (7.999, -2.0), (8.0, 2.0)):
        late.time = t
        late.update_outputs()
        assert late.value == want, t
    with pytest.raises(ParameterError, match="initial_sign"):
        MimoSquareWaveSource(initial_sign=0)


# ---------------------------------------------------------------------- controllers
def _pendulum_controller(cls, **parameters):
    controller = cls(**parameters)
    controller.set_inputs(y1_meas=-0.5, y2_meas=0.0, y_ref=0.0, y_ref_dot=1.0, y_ref_ddot=0.0)
    controller.update_outputs()
    return controller


def test_pendulum_controllers_initial_step_values_of_the_spec():
    """§7.3: AFTC u = -37.48 N (+37.48 textbook), e2 = -3.2 rad/s; BSMC u = -26.96 N, e2 = -3.5."""
    aftc = _pendulum_controller(MimoPendulumAbAftc)
    assert aftc.u == pytest.approx(-37.48, abs=5e-3) and aftc.e2 == pytest.approx(-3.2, abs=1e-12)
    assert aftc.e1 == -0.5 and aftc.fs_hat == -0.3 and aftc.delta_hat == -0.2
    assert _pendulum_controller(MimoPendulumAbAftc, g_convention=1).u == -aftc.u
    bsmc = _pendulum_controller(MimoPendulumBsmc)
    assert bsmc.u == pytest.approx(-26.96, abs=5e-3) and bsmc.e2 == pytest.approx(-3.5, abs=1e-12)
    assert bsmc.fs_hat == 0.0 and bsmc.delta_hat == 0.0
    assert _pendulum_controller(MimoPendulumBsmc, g_convention=1).u == -bsmc.u
    # the gain study's initial forces (Appendix A: max|u| at t = 0)
    assert abs(_pendulum_controller(MimoPendulumAbAftc, alpha1=0.1, beta1=80.0).u) == pytest.approx(25.72, abs=5e-3)
    assert abs(_pendulum_controller(MimoPendulumAbAftc, alpha1=0.5, beta1=16.0).u) == pytest.approx(30.95, abs=5e-3)


def test_pendulum_aftc_law_and_estimators_follow_eqs_31_and_49():
    """Two steps of the AFTC against the equations of spec §5.2 written out here."""
    c1, c2, a1, b1, a2, b2, fs0, d0 = 5.0, 6.0, 1.0, 8.0, 1.0, 6.0, -0.3, -0.2
    ctrl = MimoPendulumAbAftc()
    h = 1e-3
    samples = [(-0.5, 0.01, 0.0, 1.0, 0.0), (-0.49, 0.4, 0.001, 0.9999995, -0.001), (-0.48, 0.7, 0.002, 0.999998, -0.002)]
    i1 = i2 = 0.0
    y1_0, y2_0 = samples[0][0], samples[0][1]
    for k, (y1, y2, yd, yd1, yd2) in enumerate(samples):
        ctrl.set_inputs(y1_meas=y1, y2_meas=y2, y_ref=yd, y_ref_dot=yd1, y_ref_ddot=yd2)
        ctrl.update_outputs()
        fs_hat = fs0 - a1 * b1 * (y1 - y1_0) + i1
        d_hat = d0 + a2 * b2 * (y2 - y2_0) + i2
        f_drift = _textbook_pendulum(y1, y2, 0.0, 0.0)[1]
        g = _textbook_pendulum(y1, y2, 1.0, 0.0)[1] - f_drift
        e1 = y1 - yd
        e2 = y2 - (yd1 + fs_hat - c1 * e1)
        u = (yd2 - e1 - c2 * e2 - c1 * (-c1 * e1 + e2) - a1 * (e1 + c1 * e2) - f_drift - d_hat) / g
        assert ctrl.fs_hat == pytest.approx(fs_hat, abs=1e-12)
        assert ctrl.delta_hat == pytest.approx(d_hat, abs=1e-12)
        assert ctrl.e2 == pytest.approx(e2, abs=1e-12)
        assert ctrl.u == pytest.approx(u, rel=1e-10)
        assert ctrl.y2_des == pytest.approx(yd1 + fs_hat - c1 * e1, abs=1e-12)
        i1 += h * (a1 * b1 * (y2 - fs_hat) - a1 * (e1 + c1 * e2))
        i2 += h * (-a2 * b2 * (f_drift + g * u + d_hat) + a2 * e2)
        ctrl.step(k * h, h)
    assert ctrl.integral_1[0] == pytest.approx(i1, abs=1e-14)
    assert ctrl.integral_2[0] == pytest.approx(i2, abs=1e-12)


def test_bsmc_boundary_layer_and_saturation():
    assert saturation(FLOAT_OPS, 0.5) == 0.5 and saturation(FLOAT_OPS, -3.0) == -1.0 and saturation(FLOAT_OPS, 2.0) == 1.0
    inside = MimoPendulumBsmc()
    inside.set_inputs(y1_meas=0.0, y2_meas=0.004, y_ref=0.0, y_ref_dot=0.0, y_ref_ddot=0.0)
    inside.update_outputs()
    f, g = pendulum_drift_and_gain(FLOAT_OPS, 0.0, 0.004, **PEND, g_convention=0)
    e2 = 0.004
    assert inside.u == pytest.approx((-6 * e2 - 5 * e2 - f - 0.11 * e2 / 0.01) / g, rel=1e-12)
    inside.set_inputs(y2_meas=0.5)
    inside.update_outputs()
    f, g = pendulum_drift_and_gain(FLOAT_OPS, 0.0, 0.5, **PEND, g_convention=0)
    assert inside.u == pytest.approx((-6 * 0.5 - 5 * 0.5 - f - 0.11) / g, rel=1e-12)


def test_division_guard_and_command_limit():
    """At theta = pi/2, g = 0 (loss of controllability): u uses sign(g) g_min and stays finite."""
    ctrl = MimoPendulumAbAftc(g_min=1e-3, u_limit=100.0)
    ctrl.set_inputs(y1_meas=math.pi / 2, y2_meas=0.0, y_ref=0.0, y_ref_dot=0.0, y_ref_ddot=0.0)
    ctrl.update_outputs()
    assert abs(ctrl.u) == 100.0
    unlimited = MimoPendulumBsmc(g_min=1e-3)
    unlimited.set_inputs(y1_meas=math.pi / 2, y2_meas=0.0, y_ref=0.0, y_ref_dot=0.0, y_ref_ddot=0.0)
    unlimited.update_outputs()
    assert math.isfinite(unlimited.u) and abs(unlimited.u) > 1e3
    with pytest.raises(ParameterError, match="phi_bl"):
        MimoPendulumBsmc(phi_bl=0.0)
    with pytest.raises(ParameterError, match="alpha1"):
        MimoPendulumAbAftc(alpha1=-1.0)


def test_controllers_of_a_family_have_identical_ports():
    for aftc, bsmc in ((MimoPendulumAbAftc, MimoPendulumBsmc), (MimoQuadrotorAbAftc, MimoQuadrotorBsmc)):
        assert [(i.name, i.unit) for i in aftc.inputs] == [(i.name, i.unit) for i in bsmc.inputs]
        assert [(o.name, o.unit) for o in aftc.outputs] == [(o.name, o.unit) for o in bsmc.outputs]


def test_quadrotor_controllers_reproduce_the_reference_first_row():
    """t = 0 row of the reference traces (noisy gyros, Omega_r = 0): u, e2, estimates to CSV precision."""
    for cls, name in ((MimoQuadrotorAbAftc, "quad_fig8_AFTC_a1_1_b1_4.csv"), (MimoQuadrotorBsmc, "quad_fig8_BSMC.csv")):
        path = REFERENCE_DIR / "sensor_fault_mimo" / name
        row = np.genfromtxt(path, delimiter=",", names=True, max_rows=1)
        ctrl = cls()
        amplitudes = (math.pi / 18, math.pi / 9, math.pi / 6)
        for i, axis in enumerate(AXES):
            ctrl.set_inputs(**{f"y1_meas_{axis}": float(row[f"x1_{i + 1}"]), f"y2_meas_{axis}": float(row[f"y2_{i + 1}"]),
                               f"y_ref_{axis}": 0.0, f"y_ref_dot_{axis}": amplitudes[i] * 0.2, f"y_ref_ddot_{axis}": 0.0})
        ctrl.update_outputs()
        for i, axis in enumerate(AXES):
            for column, output in (("u", "u"), ("e1", "e1"), ("e2", "e2"), ("fs_hat", "fs_hat"), ("D_hat", "delta_hat")):
                want = float(row[f"{column}_{i + 1}"])
                assert getattr(ctrl, f"{output}_{axis}") == pytest.approx(want, rel=1e-8, abs=1e-10), (name, column, axis)


def test_quadrotor_nominal_model_uses_the_measured_rates_and_omega_r():
    ctrl = MimoQuadrotorAbAftc()
    a = quadrotor_coefficients(3.82e-3, 3.82e-3, 7.13e-3, 2.8e-5, 0.205, 5.56e-3, 5.56e-3, 6.35e-3)
    f, g = ctrl.nominal_model(FLOAT_OPS, [0.0] * 3, [0.1, -0.2, 0.3])
    ctrl.omega_r = 300.0
    f2, _ = ctrl.nominal_model(FLOAT_OPS, [0.0] * 3, [0.1, -0.2, 0.3])
    assert f[0] == pytest.approx(a[0] * -0.2 * 0.3 - a[2] * 0.1, abs=1e-15)
    assert f2[0] - f[0] == pytest.approx(-a[1] * 300.0 * -0.2, rel=1e-12)
    assert f2[1] - f[1] == pytest.approx(-a[4] * 300.0 * 0.1, rel=1e-12)
    assert f2[2] == f[2]
    assert tuple(g) == a[8:11]


def test_aftc_state_save_and_restore_reproduces_the_run():
    ctrl = MimoQuadrotorAbAftc()
    h = 1e-3

    def run(k0, n):
        trace = []
        for k in range(k0, k0 + n):
            ctrl.set_inputs(**{f"y2_meas_{a}": 0.1 * math.sin(0.01 * k + i) for i, a in enumerate(AXES)})
            trace.append(tuple(ctrl.output_values().values()))
            ctrl.step(k * h, h)
        return trace

    run(0, 100)
    state = ctrl.get_state()
    first = run(100, 100)
    ctrl.set_state(state)
    assert run(100, 100) == first
