"""One-link arm (spec ``pure_feedback_arm.md``): unit tests of the blocks, without FMI.

U1 (plant open loop), U3 (reference), U4 (controller at t = 0 and the fuzzy basis of §5.2), the
log-space basis, the safeguards of §5.8, the order-``n`` generality of the controller and the
block mechanics the FMU layer relies on (state save/restore, tunable gains, range errors).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftc_fmu.controllers.arm_ft_fuzzy_dsc import (ARM_CASE1_DEFAULTS, ArmFtFuzzyController, EstimatorEscapeError,
                                                  FtFuzzyDscController, make_ft_fuzzy_dsc_controller)
from ftc_fmu.controllers.arm_fuzzy_basis import DEFAULT_CENTERS, fuzzy_basis, fuzzy_basis_sts
from ftc_fmu.core import Block, BlockDiagram, Input, Output, rk4_step
from ftc_fmu.core.ops import FLOAT_OPS
from ftc_fmu.core.errors import ParameterError
from ftc_fmu.plants.arm_one_link import ArmDivergedError, OneLinkArm
from ftc_fmu.sources.arm_reference_sine import SineReference

#: Spec §5.7 case-2 controller values (case 1 is the block's default).
CASE2_CONTROLLER = dict(k1=3.0, k2=10.0, l1=0.8, l2=0.8, beta=0.8, a1=1.0, a2=0.5, tau=0.015, gamma_theta=8.0,
                        sigma_theta=0.08, gamma_phi=0.8, sigma_phi=0.08, nu1=0.05, nu2=0.05, c_r=0.5,
                        rho_min=0.5, theta_hat0=0.2, phi_hat0=0.0, r0=0.5)
#: Spec §2.2 initial conditions (q, q', z)(0).
CASE_IC = {1: dict(q0=0.5, q_dot0=0.0, z0=0.5), 2: dict(q0=-0.4, q_dot0=0.3, z0=1.0)}


def run_plant(plant: OneLinkArm, u_f: float, stop: float, h: float = 1e-3):
    """Step the plant alone with a constant torque; return (time, q, q_dot, z) at every step."""
    plant.set_input("u_f", u_f)
    n = int(round(stop / h))
    out = plant.output_values()
    rows = [(0.0, out["q"], out["q_dot"], out["z_unmod"])]
    for k in range(n):
        plant.step(k * h, h)
        out = plant.output_values()
        rows.append(((k + 1) * h, out["q"], out["q_dot"], out["z_unmod"]))
    return np.array(rows)


# ---------------------------------------------------------------------------------------------- U1
def test_u1_plant_open_loop_matches_the_spec_values():
    """Spec §2.2 open-loop values (scipy rtol 1e-10), |dq| <= 1e-5 rad at H = 1 ms, h_internal = 1e-4 s."""
    trace = run_plant(OneLinkArm(q0=0.5, q_dot0=0.0, z0=0.5, h_internal=1e-4), 0.0, 10.0)
    at = {round(t, 6): row for t, *row in trace}
    for t, q_expected in ((1.0, -0.307055), (2.0, 0.189396), (5.0, -0.044559), (10.0, 0.003953)):
        assert abs(at[t][0] - q_expected) <= 1e-5, (t, at[t][0])
    assert abs(at[10.0][2] - 0.500075) <= 1e-5

    trace = run_plant(OneLinkArm(q0=0.0, q_dot0=0.0, z0=0.5), 5.0, 60.0)
    q, q_dot, z = trace[-1, 1:]
    assert abs(q - 0.530757) <= 1e-5 and abs(q_dot) <= 1e-5 and abs(z - 0.781703) <= 1e-5


def test_plant_rk4_agrees_with_a_tight_scipy_solution():
    """RK4 at 0.1 ms has a global error ~1e-13 here; against solve_ivp (rtol 1e-11) we allow 1e-8."""
    plant = OneLinkArm(**CASE_IC[2])
    trace = run_plant(plant, 3.0, 5.0)

    def rhs(t, s):
        q, v, z = s
        delta = 0.2 * z * z * math.sin(q) + 0.1 * z * v
        return [v, 3.0 - v - 10.0 * math.sin(q) + delta, -z + q * q + 0.5]

    exact = solve_ivp(rhs, (0.0, 5.0), [-0.4, 0.3, 1.0], method="DOP853", rtol=1e-12, atol=1e-13,
                      t_eval=trace[:, 0])
    assert np.max(np.abs(exact.y.T - trace[:, 1:])) <= 1e-8
    # the derivative and disturbance match the equations of §2.2
    assert plant.disturbance(FLOAT_OPS, 0.3, -1.0, 2.0) == pytest.approx(0.2 * 4.0 * math.sin(0.3) - 0.2)
    assert plant.gravity_torque_gain == 10.0


def test_plant_outputs_are_state_outputs_and_start_at_the_initial_condition():
    plant = OneLinkArm(**CASE_IC[2])
    assert all(not o.depends_on for o in OneLinkArm.outputs)
    out = plant.output_values()
    assert (out["q"], out["q_dot"], out["y"], out["z_unmod"]) == (-0.4, 0.3, -0.4, 1.0)
    assert out["delta_torque"] == pytest.approx(0.2 * math.sin(-0.4) + 0.1 * 0.3)
    plant.set_input("u_f", 100.0)  # no feedthrough: the torque does not move the outputs at once
    assert plant.output_values() == out


def test_plant_refuses_a_non_finite_step_and_keeps_its_state():
    plant = OneLinkArm()
    plant.set_input("u_f", 1e200)
    with pytest.raises(ArmDivergedError, match=r"non-finite during the step \[0, 0.001\] s"):
        plant.step(0.0, 1e-3)
    out = plant.output_values()
    assert (out["q"], out["q_dot"], out["z_unmod"]) == (0.5, 0.0, 0.5)


def test_plant_splits_the_step_into_substeps_of_at_most_h_internal():
    coarse = run_plant(OneLinkArm(h_internal=1e-3), 2.0, 1.0)
    fine = run_plant(OneLinkArm(h_internal=1e-4), 2.0, 1.0)
    finer = run_plant(OneLinkArm(h_internal=0.5e-4), 2.0, 1.0)
    assert 0 < np.max(np.abs(fine - finer)) < np.max(np.abs(coarse - finer))
    # h / h_internal = 10 up to rounding gives 10 sub-steps; 10.5 gives 11
    assert np.array_equal(run_plant(OneLinkArm(h_internal=1.0000000001e-4), 2.0, 1.0), fine)
    assert not np.array_equal(run_plant(OneLinkArm(h_internal=0.95e-4), 2.0, 1.0), fine)


def test_plant_parameter_out_of_range_is_refused_with_its_range():
    with pytest.raises(ParameterError, match=r"OneLinkArm.inertia = 0.0 kg.m2 is not allowed: expected a finite "
                                             r"float in \[1e-09, 1e\+09\]"):
        OneLinkArm(inertia=0.0)


# ---------------------------------------------------------------------------------------------- U3
def test_u3_reference_values():
    ref = SineReference()
    out = ref.output_values()
    assert (out["y_d"], out["y_d_dot"], out["y_d_ddot"]) == (0.0, 1.0, 0.0)
    ref.step(0.0, math.pi / 2)
    out = ref.output_values()
    assert out["y_d"] == pytest.approx(1.0, abs=1e-15) and out["y_d_dot"] == pytest.approx(0.0, abs=1e-15)
    assert out["y_d_ddot"] == pytest.approx(-1.0, abs=1e-15)
    shifted = SineReference(amplitude=0.5, omega=2.0, phase=0.3, offset=0.1)
    shifted.step(0.0, 0.7)
    out = shifted.output_values()
    assert out["y_d"] == pytest.approx(0.5 * math.sin(1.7) + 0.1, abs=1e-15)
    assert out["y_d_dot"] == pytest.approx(1.0 * math.cos(1.7), abs=1e-15)
    assert out["y_d_ddot"] == pytest.approx(-2.0 * math.sin(1.7), abs=1e-15)


# ---------------------------------------------------------------------------------------------- U4
@pytest.mark.parametrize("z, expected", [((0.0, 0.0, 0.0, 0.0), 0.641357), ((0.5, 0.0, 1.0, 0.5), 0.482334),
                                         ((10.0, 10.0, 10.0, 10.0), 1.0), ((0.0,) * 5, 0.747675)])
def test_u4_fuzzy_basis_check_values(z, expected):
    """Spec §5.2 check values (given to 6 decimals)."""
    assert fuzzy_basis_sts(FLOAT_OPS, z) == pytest.approx(expected, abs=5e-7)
    basis = fuzzy_basis(FLOAT_OPS, z)
    assert sum(basis) == pytest.approx(1.0, abs=1e-15)
    assert sum(b * b for b in basis) == pytest.approx(fuzzy_basis_sts(FLOAT_OPS, z), rel=1e-14)


def test_fuzzy_basis_equals_the_naive_product_form_and_never_underflows():
    rng = np.random.default_rng(3)
    for _ in range(50):
        z = rng.uniform(-3.0, 3.0, size=5)
        strengths = np.array([np.prod(np.exp(-(z - c) ** 2 / 2.0)) for c in DEFAULT_CENTERS])
        naive = strengths / strengths.sum()
        assert np.allclose(fuzzy_basis(FLOAT_OPS, list(z)), naive, rtol=1e-12, atol=1e-15)
    # alpha1_f_dot of a few hundred rad/s^2: the naive product is 0/0, the log-space form is finite
    z = (0.5, 1.0, -3.0, 400.0, 2.0)
    with np.errstate(invalid="ignore"):
        strengths = np.array([np.prod(np.exp(-(np.array(z) - c) ** 2 / 2.0)) for c in DEFAULT_CENTERS])
        assert np.isnan(strengths / strengths.sum()).all()
    value = fuzzy_basis_sts(FLOAT_OPS, z)
    assert 0.2 <= value <= 1.0 and value == pytest.approx(1.0, abs=1e-12)
    assert fuzzy_basis_sts(FLOAT_OPS, (1e200, -1e200, 3e200, 0.0)) == 1.0


def case_controller(case: int) -> ArmFtFuzzyController:
    return ArmFtFuzzyController(**(CASE2_CONTROLLER if case == 2 else {}))


@pytest.mark.parametrize("case, expected", [
    (1, dict(alpha1=-3.070046, s2=3.070046, u=-84.028613, sts1=0.482334, sts2=0.514193,
             theta_hat=97.505125, phi_hat=3.565046, r_dyn=0.225)),
    (2, dict(alpha1=1.883730, s2=-1.583730, u=35.998536, theta_hat=20.353156, phi_hat=1.586984, r_dyn=0.3012)),
])
def test_u4_controller_outputs_and_rates_at_t0(case, expected):
    """Spec §5.7 check values; they are printed with 6 decimals, so rel. 1e-9 is met where the
    value has enough digits and the comparison is to the printed precision (half a unit of the
    last decimal) otherwise. The full-precision agreement is checked against the reference trace's
    first row (10 significant digits) in ``test_arm_closed_loop.py``."""
    ctrl = case_controller(case)
    ic = CASE_IC[case]
    ctrl.set_inputs(y_d=0.0, y_d_dot=1.0, q_meas=ic["q0"], q_dot_meas=ic["q_dot0"])
    out = ctrl.output_values()
    rates = ctrl.state_derivatives()
    for name, value in expected.items():
        actual = rates[name] if name in ("theta_hat", "phi_hat", "r_dyn") else out[name]
        assert abs(actual - value) <= 5e-7 * max(1.0, abs(value)) + 1e-15, (name, actual, value)
    assert out["s1"] == ic["q0"] and out["alpha1_f"] == out["alpha1"] and rates["alpha1_f"] == 0.0
    assert out["theta_hat"] == ctrl.theta_hat0 and out["phi_hat"] == ctrl.phi_hat0 and out["r_dyn"] == 0.5
    assert (out["band_upper"], out["band_lower"]) == (0.05, -0.05)


def test_controller_law_by_hand_at_an_arbitrary_state():
    """The §5.1–5.6 formulas written out independently, after a few steps (rel. 1e-12)."""
    ctrl = case_controller(1)
    for k in range(7):  # move the states away from their start
        ctrl.set_inputs(y_d=math.sin(k * 1e-3), y_d_dot=math.cos(k * 1e-3), q_meas=0.5 - 0.01 * k, q_dot_meas=-0.2 * k)
        ctrl.step(k * 1e-3, 1e-3)
    x1, x2, yd, ydd = 0.41, -1.3, 0.2, 0.97
    ctrl.set_inputs(y_d=yd, y_d_dot=ydd, q_meas=x1, q_dot_meas=x2)
    out = ctrl.output_values()
    af, th, ph, r = out["alpha1_f"], out["theta_hat"], out["phi_hat"], out["r_dyn"]
    sig = lambda v: abs(v) ** 0.6 * math.copysign(1.0, v)
    s1 = x1 - yd
    sts1 = fuzzy_basis_sts(FLOAT_OPS, (x1, yd, ydd, r))
    alpha1 = -(4.5 * s1 + sig(s1) + th / 2.0 * s1 * sts1 + ph * math.tanh(s1 / 0.05))
    s2 = x2 - af
    af_dot = (alpha1 - af) / 0.01
    sts2 = fuzzy_basis_sts(FLOAT_OPS, (x1, x2, af, af_dot, r))
    ubar = 12.5 * s2 + sig(s2) + th / (2 * 0.25) * s2 * sts2 + ph * math.tanh(s2 / 0.05)
    for name, value in dict(s1=s1, s2=s2, alpha1=alpha1, sts1=sts1, sts2=sts2, u=-ubar / 0.5).items():
        assert out[name] == pytest.approx(value, rel=1e-12, abs=1e-15), name
    rates = ctrl.state_derivatives()
    assert rates["alpha1_f"] == pytest.approx(af_dot, rel=1e-12)
    assert rates["theta_hat"] == pytest.approx(10.0 * (s1 ** 2 * sts1 / 2.0 + s2 ** 2 * sts2 / 0.5) - 0.05 * th, rel=1e-12)
    assert rates["phi_hat"] == pytest.approx(1.0 * (s1 * math.tanh(s1 / 0.05) + s2 * math.tanh(s2 / 0.05)) - 0.05 * ph,
                                             rel=1e-12)
    assert rates["r_dyn"] == pytest.approx(-0.8 * r + 2.0 * x1 ** 4 + 0.5, rel=1e-12)


def test_controller_states_advance_by_rk4_with_held_inputs():
    """One step of the state ODE with the inputs frozen, against scipy (DOP853, rtol 1e-13).

    The first step of case 1 is the hardest (theta_hat' = 97.5, filter rate 1/tau = 100 1/s):
    one RK4 step of 1 ms is off by 1.6e-4 in theta_hat, which the reference implementation shares
    (its second row is matched to 10 digits below). The error must fall as (h/n)^4 with the number
    n of sub-steps: a ratio near 16 per halving (accepted: 10 to 22).
    """
    inputs = dict(y_d=0.0, y_d_dot=1.0, q_meas=0.5, q_dot_meas=0.0)
    ctrl = case_controller(1)
    ctrl.set_inputs(**inputs)
    start = ctrl.output_values()

    def rhs(t, s):
        probe = case_controller(1)
        probe.set_inputs(**inputs)
        probe._filters, probe._theta, probe._phi, probe._r = [s[0]], s[1], s[2], s[3]
        probe._filters_pending = False
        d = probe.state_derivatives()
        return [d["alpha1_f"], d["theta_hat"], d["phi_hat"], d["r_dyn"]]

    x0 = [start["alpha1_f"], start["theta_hat"], start["phi_hat"], start["r_dyn"]]
    exact = solve_ivp(rhs, (0.0, 1e-3), x0, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    errors = []
    for n in (1, 2, 4):
        ctrl = ArmFtFuzzyController(n_substeps=n)
        ctrl.set_inputs(**inputs)
        ctrl.step(0.0, 1e-3)
        out = ctrl.output_values()
        got = np.array([out["alpha1_f"], out["theta_hat"], out["phi_hat"], out["r_dyn"]])
        if n == 1:  # the reference trace's second row (10 significant digits)
            assert got[0] == pytest.approx(-3.070779913, abs=1e-9)
            assert got[1] == pytest.approx(0.5987327649, abs=1e-10)
            assert got[2] == pytest.approx(0.1035652041, abs=1e-10)
            assert got[3] == pytest.approx(0.50022491, abs=1e-10)
        errors.append(np.max(np.abs(got - exact)))
    assert 1e-4 < errors[0] < 3e-4
    assert 10.0 < errors[0] / errors[1] < 22.0 and 10.0 < errors[1] / errors[2] < 22.0


def test_controller_substeps_are_at_most_tau_over_5():
    """At H = 5 ms and tau = 10 ms the controller takes 3 sub-steps even with n_substeps = 1."""
    def run(**parameters):
        ctrl = ArmFtFuzzyController(**parameters)
        trace = []
        for k in range(20):
            ctrl.set_inputs(y_d=math.sin(k * 5e-3), y_d_dot=math.cos(k * 5e-3), q_meas=0.5 - 0.02 * k, q_dot_meas=-0.4)
            trace.append(ctrl.output_values()["u"])
            ctrl.step(k * 5e-3, 5e-3)
        return trace

    assert run(n_substeps=1) == run(n_substeps=3)
    assert run(n_substeps=1) != run(n_substeps=4)


def test_safeguards_bound_the_estimates_and_clip_the_command():
    """A constant large error (as under a stuck actuator): the bare laws escape in finite time
    (spec §4.2), which the block reports as an error instead of NaN; with the safeguards of §5.8
    the estimates stop at their bounds and the command is clipped."""
    ctrl = ArmFtFuzzyController(theta_hat_max=2.0, phi_hat_max=0.3, u_limit=20.0)
    free = ArmFtFuzzyController()
    inputs = dict(y_d=0.0, y_d_dot=0.0, q_meas=1.5, q_dot_meas=2.0)
    escaped_at = None
    for k in range(2000):
        ctrl.set_inputs(**inputs)
        out = ctrl.output_values()
        assert out["theta_hat"] <= 2.0 and out["phi_hat"] <= 0.3 and abs(out["u"]) <= 20.0
        ctrl.step(k * 1e-3, 1e-3)
        if escaped_at is None:
            free.set_inputs(**inputs)
            before = free.get_state()
            try:
                free.step(k * 1e-3, 1e-3)
            except EstimatorEscapeError as error:
                escaped_at = k * 1e-3
                assert "theta_hat_max" in str(error) and "non-finite" in str(error)
                assert free.get_state()["_theta"] == before["_theta"]  # the state is kept
    out = ctrl.output_values()
    assert out["theta_hat"] == 2.0 and out["phi_hat"] == 0.3 and out["u"] == -20.0
    assert all(math.isfinite(v) for v in out.values())
    assert escaped_at is not None and escaped_at < 1.0
    assert free.output_values()["theta_hat"] > 1e6


def test_tunable_gain_change_takes_effect_at_once_and_state_restore_is_exact():
    ctrl = case_controller(1)
    ctrl.set_inputs(y_d=0.1, y_d_dot=1.0, q_meas=0.3, q_dot_meas=0.2)
    for k in range(10):
        ctrl.step(k * 1e-3, 1e-3)
    saved = ctrl.get_state()
    before = ctrl.output_values()["u"]
    ctrl.set_parameter("k2", 20.0)
    after = ctrl.output_values()["u"]
    s2 = ctrl.output_values()["s2"]
    assert after - before == pytest.approx(-(20.0 - 12.0) * s2 / 0.5, rel=1e-9)
    ctrl.set_state(saved)
    assert ctrl.output_values()["u"] == before and ctrl.k2 == 12.0
    runs = []
    for _ in range(2):
        ctrl.set_state(saved)
        runs.append([(ctrl.step(k * 1e-3, 1e-3), ctrl.output_values()["u"])[1] for k in range(10, 40)])
    assert runs[0] == runs[1]


def test_controller_parameter_ranges_are_enforced():
    with pytest.raises(ParameterError, match=r"ArmFtFuzzyController.beta = 0.3 is not allowed: expected a finite "
                                             r"float in \[0.5, 1\]"):
        ArmFtFuzzyController(beta=0.3)
    with pytest.raises(ParameterError, match=r"rho_min = 0.0 is not allowed"):
        ArmFtFuzzyController(rho_min=0.0)
    with pytest.raises(ParameterError, match=r"tau = -0.01 s is not allowed"):
        ArmFtFuzzyController(tau=-0.01)


# ---------------------------------------------------------------------------------- order n generality
def test_generic_order_2_controller_equals_the_arm_controller():
    Generic = make_ft_fuzzy_dsc_controller(2, (("x1", "rad", "x1", 0.5), ("x2", "rad/s", "x2", 0.0)),
                                           "GenericOrder2", "N.m", ARM_CASE1_DEFAULTS)
    generic, arm = Generic(), ArmFtFuzzyController()
    assert [p.name for p in Generic.parameters] == [p.name for p in ArmFtFuzzyController.parameters]
    for k in range(200):
        x1, x2 = 0.5 * math.cos(k * 1e-3), -0.3 + k * 1e-3
        generic.set_inputs(y_d=math.sin(k * 1e-3), y_d_dot=math.cos(k * 1e-3), x1=x1, x2=x2)
        arm.set_inputs(y_d=math.sin(k * 1e-3), y_d_dot=math.cos(k * 1e-3), q_meas=x1, q_dot_meas=x2)
        a, g = arm.output_values(), generic.output_values()
        assert all(a[name] == g[name] for name in a)
        arm.step(k * 1e-3, 1e-3)
        generic.step(k * 1e-3, 1e-3)


class PureFeedback3(Block):
    """A third-order pure-feedback test plant (spec §2.1 class, non-affine in x3 and in u):
    x1' = x2 + 0.2 sin x1,  x2' = x3 + 0.1 x3^3 / (1 + x3^2) - 0.3 sin(x1) x2,
    x3' = u + 0.2 sin u - x3 + 0.5 cos(x1 x2).
    d f1/d x2 = 1, d f2/d x3 in [1, 1.12], d f3/d u in [0.8, 1.2]: known sign, bounded away from 0."""

    inputs = (Input("u", 0.0),)
    outputs = (Output("x1"), Output("x2"), Output("x3"))

    def initialize(self):
        self.x = np.array([0.3, 0.0, 0.0])

    def _rhs(self, t, x):
        x1, x2, x3 = x
        return np.array([x2 + 0.2 * math.sin(x1), x3 + 0.1 * x3 ** 3 / (1 + x3 ** 2) - 0.3 * math.sin(x1) * x2,
                         self.u + 0.2 * math.sin(self.u) - x3 + 0.5 * math.cos(x1 * x2)])

    def update_outputs(self):
        self.x1, self.x2, self.x3 = (float(v) for v in self.x)

    def advance(self, t, h):
        self.x = rk4_step(self._rhs, t, self.x, h, 4)


def test_order_3_controller_tracks_a_third_order_pure_feedback_plant():
    """The structural order n = 3 (two DSC filters) on a non-affine plant, bare laws (no safeguards).

    An empirical check of the generality, with gains picked by a small scan (gamma_theta = 0.1:
    with gamma_theta >= 1 the shared theta_hat escapes through the two filter derivatives, the
    windup of spec §4.2). Measured: max|e| after 10 s = 0.073 for y_d = 0.5 sin t; bound 0.1.
    """
    Controller3 = make_ft_fuzzy_dsc_controller(
        3, (("x1", "", "x1", 0.3), ("x2", "", "x2", 0.0), ("x3", "", "x3", 0.0)), "Order3Controller",
        defaults=dict(k1=3.0, k2=10.0, k3=30.0, tau=0.01, gamma_theta=0.1, gamma_phi=0.01, rho_min=0.8))
    assert [o.name for o in Controller3.outputs if o.name.startswith("alpha")] == \
        ["alpha1", "alpha1_f", "alpha2", "alpha2_f"]
    assert issubclass(Controller3, FtFuzzyDscController)
    diagram = BlockDiagram()
    diagram.add("ref", SineReference(amplitude=0.5))
    diagram.add("ctrl", Controller3())
    diagram.add("plant", PureFeedback3())
    for a, b in (("ref.y_d", "ctrl.y_d"), ("ref.y_d_dot", "ctrl.y_d_dot"), ("plant.x1", "ctrl.x1"),
                 ("plant.x2", "ctrl.x2"), ("plant.x3", "ctrl.x3"), ("ctrl.u", "plant.u")):
        diagram.connect(a, b)
    result = diagram.run(0.0, 20.0, 1e-3, record=["plant.x1", "ref.y_d", "ctrl.u", "ctrl.theta_hat", "ctrl.phi_hat"])
    t = result["time"]
    e = result["plant.x1"] - result["ref.y_d"]
    assert all(np.all(np.isfinite(v)) for v in result.values())
    assert np.max(np.abs(e[t >= 10.0])) <= 0.1
    assert np.max(np.abs(result["ctrl.u"][t >= 1.0])) <= 10.0
    assert 0.0 <= result["ctrl.theta_hat"].min() and result["ctrl.theta_hat"].max() <= 2.0
