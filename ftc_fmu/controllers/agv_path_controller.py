"""Fixed-time, prescribed-performance, fault-tolerant steering controller and its three comparison variants.

AGV spec §5.2-§5.3 (Theorem 1 and Propositions 1-3 of Liang et al., IEEE TSMC 2023). The preview
error ``e_p = e_d + L e_psi`` has relative degree two in the steering-column angle ``u``::

    e_p' = vx sin e_psi + vy cos e_psi + L (gamma - kappa v_s)
    e_p'' = g_e + A^T X + b u + (uncertainty),   X = [vx beta, beta, vx gamma, gamma]

``mode`` selects the law (all four share one code path):

==== ========= ===================================================== =============
mode name      first stage (z, xi, h)                                robust term
==== ========= ===================================================== =============
0    PPC-FTC   funnel map z(e_p/rho), h = e_p' - e_p rho'/rho + k1 z^3/xi   d_m + eta
1    PPC       same                                                  d_m (eta = 0)
2    CBC-FTC   z = e_p, xi = 1, h = e_p' + k1_cbc e_p^3              d_m + eta
3    CBC       same                                                  d_m (eta = 0)
==== ========= ===================================================== =============

Command (34)-(35)::

    u1 = z xi + g_e + xi2 + A_hat^T X + k2 h^3 + k3 sig^(1/3)(h)
    sigma = sat(h / k_sat),  lambda1 = |u1 + d_m_hat sigma| + lambda2,  eta = max(lambda3_hat - 1, 0) lambda1
    u2 = (d_m_hat + eta) sigma,   u = clip(-b_hat (u1 + u2), -u_max, u_max)

Adaptive laws (36), explicit Euler over the communication step with the values at its start, then
projected (b_hat in [b_hat_min, b_hat_max], d_m_hat in [0, d_m_max], lambda3_hat in [0, lambda3_max])::

    b_hat'       = p_b b_hat^3 h (u1 + u2) + p_bb / b_hat
    A_hat'       = p_a X h - p_aa A_hat^3            (element-wise cube)
    d_m_hat'     = p_m |h| - p_mm d_m_hat^3
    lambda3_hat' = p_l lambda1 |h| - p_ll lambda3_hat^3      (FTC modes; held at 1 otherwise)

The longitudinal acceleration ``ax`` enters g_e held from the previous communication point (spec
§5.2): the command does not read the ``ax`` input directly, which keeps the loop through the
plant's feedthrough ``ax`` free of algebraic cycles. The funnel time is the time since the start
of the experiment.
"""

from __future__ import annotations

from typing import Any, List, NamedTuple, Sequence, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import KernelBlock
from ..core.ops import FLOAT_OPS
from ..plants.agv_vehicle import nominal_input_gain, nominal_lateral_coefficients
from .agv_funnel import funnel, map_error, sat, sig, xi_rate

MODES = {0: "PPC-FTC", 1: "PPC", 2: "CBC-FTC", 3: "CBC"}

#: Nominal model values at the default vehicle (spec §2.5) and v_x(0) = 35 km/h, L = 1.6 m.
B_NOMINAL = nominal_input_gain(1412.0, 1536.7, 1.06, 128916.0, 0.0625, 1.6)
A_NOMINAL_SCURVE = nominal_lateral_coefficients(1412.0, 1536.7, 1.06, 1.85, 128916.0, 85944.0, 35.0 / 3.6, 1.6)

_ERRORS = ("e_d", "e_psi")
_RATE = ("e_psi", "kappa", "v_s", "vx", "vy", "yaw_rate")
_COMMAND = ("e_d", "e_psi", "kappa", "dkappa_ds", "v_s", "vx", "vy", "yaw_rate")


class SteeringTerms(NamedTuple):
    """The intermediate quantities of the steering law at one instant (units in the module docstring)."""

    e_p: float
    e_p_dot: float
    rho: float
    rho_dot: float
    rho_ddot: float
    z: float
    xi: float
    h: float
    xi2: float
    g_e: float
    u1: float
    u2: float
    lambda1: float
    eta: float
    u_raw: float
    outside: bool
    beta: float


class AgvPathController(KernelBlock):
    """Steering (preview-error) controller: PPC-FTC, PPC, CBC-FTC or CBC selected by ``mode`` (spec §5.2-5.3)."""

    description = ("AGV steering controller on the preview error e_p = e_d + L e_psi: fixed-time "
                   "prescribed-performance fault-tolerant law (mode 0, Theorem 1 of Liang et al. 2023) and "
                   "the comparison laws PPC (1), CBC-FTC (2) and CBC (3), with adaptive estimates of the "
                   "inverse input gain, the lateral-dynamics coefficients, the disturbance bound and the "
                   "fault-ratio bound. The command reads the path errors and vehicle states directly; "
                   "the acceleration ax is used one communication step late.")
    parameters = (
        Parameter("mode", 0, "", "control law: 0 PPC-FTC, 1 PPC, 2 CBC-FTC, 3 CBC", kind=int, choices=(0, 1, 2, 3)),
        Parameter("preview_length", 1.6, "m", "preview length L of e_p = e_d + L e_psi", min=0.0, max=100.0),
        Parameter("alpha_lo_p", 3.0, "", "lower funnel gain: e_p > -alpha_lo_p rho_p", min=1e-6, max=1e6),
        Parameter("alpha_up_p", 4.0, "", "upper funnel gain: e_p < alpha_up_p rho_p", min=1e-6, max=1e6),
        Parameter("r1_p", 0.05, "1/s", "funnel rate r1 of rho_p = coth(r1 t + r2) - 1 + rho_inf", min=0.0, max=1e3),
        Parameter("r2_p", 0.6, "", "funnel offset r2 (> 0 keeps rho_p(0) finite)", min=1e-6, max=1e3),
        Parameter("rho_inf_p", 0.01, "m", "final funnel width rho_inf", min=1e-9, max=1e3),
        Parameter("k1", 0.5, "1/s", "first-stage cubic gain (funnel modes)", min=0.0, max=1e6),
        Parameter("k1_cbc", 0.1, "1/(m2.s)", "first-stage cubic gain on e_p (CBC modes)", min=0.0, max=1e6),
        Parameter("k2", 2.0, "s/m2", "gain of the h^3 term", min=0.0, max=1e6),
        Parameter("k3", 2.0, "m^(2/3)/s^(5/3)", "gain of the sig^(1/3)(h) term", min=0.0, max=1e6),
        Parameter("p_a", 2.0, "", "adaptation rate of A_hat", min=0.0, max=1e6),
        Parameter("p_aa", 1e-4, "", "cubic leakage of A_hat", min=0.0, max=1e6),
        Parameter("p_b", 1.0, "", "adaptation rate of b_hat", min=0.0, max=1e6),
        Parameter("p_bb", 1e-7, "", "leakage of b_hat (+p_bb / b_hat)", min=0.0, max=1e6),
        Parameter("p_m", 1.0, "", "adaptation rate of d_m_hat", min=0.0, max=1e6),
        Parameter("p_mm", 1e-2, "", "cubic leakage of d_m_hat", min=0.0, max=1e6),
        Parameter("p_l", 0.5, "", "adaptation rate of lambda3_hat", min=0.0, max=1e6),
        Parameter("p_ll", 1e-3, "", "cubic leakage of lambda3_hat", min=0.0, max=1e6),
        Parameter("lambda2", 0.1, "m/s2", "lambda2 in lambda1 = |u1 + d_m_hat sigma| + lambda2", min=0.0, max=1e6),
        Parameter("k_sat", 0.05, "m/s", "boundary layer of sat(h / k_sat), replacing sgn(h)", min=1e-9, max=1e6),
        Parameter("a_hat0_1", A_NOMINAL_SCURVE[0], "", "initial A_hat[1] (a11 at v_x(0))", min=-1e6, max=1e6),
        Parameter("a_hat0_2", A_NOMINAL_SCURVE[1], "", "initial A_hat[2] (a21 L)", min=-1e6, max=1e6),
        Parameter("a_hat0_3", A_NOMINAL_SCURVE[2], "", "initial A_hat[3] (a12 at v_x(0))", min=-1e6, max=1e6),
        Parameter("a_hat0_4", A_NOMINAL_SCURVE[3], "", "initial A_hat[4] (a22 L at v_x(0))", min=-1e6, max=1e6),
        Parameter("b_hat0", 1.0 / B_NOMINAL, "s2", "initial b_hat, the estimate of 1/b", min=1e-9, max=1e6),
        Parameter("d_m0", 0.2, "m/s2", "initial disturbance-bound estimate d_m_hat", min=0.0, max=1e6),
        Parameter("lambda3_0", 1.5, "", "initial fault-ratio-bound estimate lambda3_hat (FTC modes)", min=0.0, max=1e6),
        Parameter("b_hat_min", 0.2 / B_NOMINAL, "s2", "lower projection bound of b_hat", min=1e-12, max=1e6),
        Parameter("b_hat_max", 5.0 / B_NOMINAL, "s2", "upper projection bound of b_hat", min=1e-12, max=1e6),
        Parameter("lambda3_max", 20.0, "", "upper projection bound of lambda3_hat", min=0.0, max=1e6),
        Parameter("d_m_max", 50.0, "m/s2", "upper projection bound of d_m_hat", min=0.0, max=1e6),
        Parameter("u_max", 9.6, "rad", "steering-column command limit (delta_max / c_s)", min=1e-6, max=1e3),
        Parameter("ge_form", 0, "", "g_e: 0 full derivative of e_p' (default), 1 as printed in the paper",
                  kind=int, choices=(0, 1)),
        Parameter("eta_clamp", True, "", "clamp eta = max(lambda3_hat - 1, 0) lambda1 at zero from below", kind=bool),
    )
    inputs = (
        Input("e_d", 0.0, "m", "lateral offset from the path, left positive"),
        Input("e_psi", 0.0, "rad", "heading error"),
        Input("kappa", 0.0, "1/m", "path curvature"),
        Input("dkappa_ds", 0.0, "1/m2", "arc-length derivative of the path curvature"),
        Input("v_s", 0.0, "m/s", "path speed ds/dt"),
        Input("vx", 1.0, "m/s", "vehicle forward speed"),
        Input("vy", 0.0, "m/s", "vehicle lateral speed"),
        Input("yaw_rate", 0.0, "rad/s", "vehicle yaw rate"),
        Input("ax", 0.0, "m/s2", "vehicle d vx/dt (used one communication step late)"),
    )
    outputs = (
        Output("steer_column_cmd", "rad", "steering-column angle command u", depends_on=_COMMAND),
        Output("e_p", "m", "preview error e_d + L e_psi", depends_on=_ERRORS),
        Output("e_p_dot", "m/s", "preview-error rate", depends_on=_RATE),
        Output("rho_p", "m", "funnel width rho_p(t)"),
        Output("bound_lo_p", "m", "lower funnel bound -alpha_lo_p rho_p"),
        Output("bound_up_p", "m", "upper funnel bound alpha_up_p rho_p"),
        Output("z_p", "", "transformed error z_p (e_p in m in the CBC modes)", depends_on=_ERRORS),
        Output("h", "m/s", "virtual error h of the second stage", depends_on=_COMMAND),
        Output("b_hat", "s2", "estimate of the inverse input gain 1/b"),
        Output("lambda3_hat", "", "estimate of the fault-ratio bound lambda3"),
        Output("d_m_hat", "m/s2", "estimate of the disturbance bound d_m"),
        Output("a_hat_1", "", "estimate of a11"),
        Output("a_hat_2", "", "estimate of a21 L"),
        Output("a_hat_3", "", "estimate of a12"),
        Output("a_hat_4", "", "estimate of a22 L"),
        Output("ppc_violation", "", "true once e_p has left the funnel (latched)", depends_on=_ERRORS, kind=bool),
        Output("u_saturated", "", "true while the command is clipped at u_max", depends_on=_COMMAND, kind=bool),
    )
    states = (
        State("b_hat", "s2", "estimate of 1/b"),
        State("a_hat", "", "estimates of [a11, a21 L, a12, a22 L]"),
        State("d_m_hat", "m/s2", "disturbance-bound estimate"),
        State("lambda3_hat", "", "fault-ratio-bound estimate"),
        State("ax_held", "m/s2", "the ax input of the previous communication point"),
        State("violated", "", "latch of funnel violations before the current time"),
    )
    default_experiment = Experiment(0.0, 60.0, 1e-3)

    kernel_states = ("start_time", "b_hat_state", "a_hat_state_1", "a_hat_state_2", "a_hat_state_3", "a_hat_state_4",
                     "d_m_state", "lambda3_state", "ax_held", "violated")

    @property
    def a_hat(self) -> List[float]:
        """The four entries of A_hat, ``[a11, a21 L, a12, a22 L]`` (-)."""
        return [self.a_hat_state_1, self.a_hat_state_2, self.a_hat_state_3, self.a_hat_state_4]

    @a_hat.setter
    def a_hat(self, values: Sequence[float]) -> None:
        self.a_hat_state_1, self.a_hat_state_2, self.a_hat_state_3, self.a_hat_state_4 = (float(v) for v in values)

    def kernel_check(self, ops: Any) -> None:
        ops.require(ops.logical_and(self.b_hat_min <= self.b_hat0, self.b_hat0 <= self.b_hat_max),
                    "b_hat0 = {:g} must lie in [b_hat_min, b_hat_max] = [{:g}, {:g}]",
                    self.b_hat0, self.b_hat_min, self.b_hat_max)
        ops.require(ops.logical_not(self.d_m0 > self.d_m_max),
                    "d_m0 = {:g} must not exceed d_m_max = {:g}", self.d_m0, self.d_m_max)
        ops.require(ops.logical_not(self.lambda3_0 > self.lambda3_max),
                    "lambda3_0 = {:g} must not exceed lambda3_max = {:g}", self.lambda3_0, self.lambda3_max)

    def _ftc(self, ops: Any) -> Any:
        """True in the fault-tolerant modes (PPC-FTC, CBC-FTC)."""
        return ops.logical_or(self.mode == 0, self.mode == 2)

    def kernel_init(self, ops: Any) -> None:
        self.start_time = self.time
        self.b_hat_state = self.b_hat0
        self.a_hat_state_1 = self.a_hat0_1
        self.a_hat_state_2 = self.a_hat0_2
        self.a_hat_state_3 = self.a_hat0_3
        self.a_hat_state_4 = self.a_hat0_4
        self.d_m_state = self.d_m0
        self.lambda3_state = ops.where(self._ftc(ops), self.lambda3_0, 1.0)
        self.ax_held = 0.0
        self.violated = False

    # ------------------------------------------------------------------ the law
    def terms(self, ops: Any = FLOAT_OPS) -> SteeringTerms:
        """Everything the outputs and the adaptive laws need, from the current inputs, state and time."""
        L = self.preview_length
        vx = self.vx
        vy = self.vy
        gamma = self.yaw_rate
        e_psi = self.e_psi
        kappa = self.kappa
        v_s = self.v_s
        rho, rho_dot, rho_ddot = funnel(ops, self.time - self.start_time, self.r1_p, self.r2_p, self.rho_inf_p)
        beta = ops.atan2(vy, vx)
        e_p = self.e_d + L * e_psi
        e_p_dot = vx * ops.sin(e_psi) + vy * ops.cos(e_psi) + L * (gamma - kappa * v_s)
        x1 = vx * beta
        x3 = vx * gamma
        g_e_full = (self.ax_held * (e_psi + beta - L * kappa) + x3 - kappa * vx * v_s
                    - L * self.dkappa_ds * v_s * vx)
        g_e_printed = self.ax_held * e_psi - L * v_s * vx * self.dkappa_ds - kappa * vx * vx
        g_e = ops.where(self.ge_form == 0, g_e_full, g_e_printed)
        alpha_lo = self.alpha_lo_p
        alpha_up = self.alpha_up_p
        mapped = map_error(ops, e_p, rho, alpha_lo, alpha_up)

        def funnel_stage() -> Tuple[Any, ...]:
            z = mapped.z
            xi = mapped.xi
            z_dot, xi_dot = xi_rate(ops, mapped.y, e_p_dot, e_p, rho, rho_dot, alpha_lo, alpha_up)
            k1 = self.k1
            z2 = z * z
            h = e_p_dot - e_p * rho_dot / rho + k1 * z2 * z / xi
            xi2 = (-(e_p_dot * rho_dot * rho + e_p * rho_ddot * rho - e_p * rho_dot * rho_dot) / (rho * rho)
                   + k1 * (3.0 * z2 * z_dot / xi - z2 * z * xi_dot / (xi * xi)))
            return z, xi, h, xi2, z * xi

        def cubic_stage() -> Tuple[Any, ...]:
            k1 = self.k1_cbc
            h = e_p_dot + k1 * e_p * e_p * e_p
            xi2 = 3.0 * k1 * e_p * e_p * e_p_dot
            return e_p, 1.0, h, xi2, e_p

        z, xi, h, xi2, first = ops.cond(ops.logical_or(self.mode == 0, self.mode == 1), funnel_stage, cubic_stage)
        u1 = (first + g_e + xi2 + self.a_hat_state_1 * x1 + self.a_hat_state_2 * beta + self.a_hat_state_3 * x3
              + self.a_hat_state_4 * gamma + self.k2 * h * h * h + self.k3 * sig(ops, h, 1.0 / 3.0))
        sigma = sat(ops, h / self.k_sat)
        d_m = self.d_m_state
        lambda1 = ops.abs(u1 + d_m * sigma) + self.lambda2
        excess = self.lambda3_state - 1.0
        excess = ops.where(ops.logical_and(self.eta_clamp, excess < 0.0), 0.0, excess)
        eta = ops.where(self._ftc(ops), excess * lambda1, 0.0)
        u2 = (d_m + eta) * sigma
        u_raw = -self.b_hat_state * (u1 + u2)
        return SteeringTerms(e_p, e_p_dot, rho, rho_dot, rho_ddot, z, xi, h, xi2, g_e, u1, u2, lambda1, eta, u_raw,
                             mapped.outside, beta)

    # ------------------------------------------------------------------ kernels
    def kernel_outputs(self, ops: Any) -> None:
        e_p, e_p_dot, rho, _, _, z, _, h, _, _, _, _, _, _, u_raw, outside, _ = self.terms(ops)
        u_max = self.u_max
        self.steer_column_cmd = ops.where(u_raw > u_max, u_max, ops.where(u_raw < -u_max, -u_max, u_raw))
        self.u_saturated = ops.abs(u_raw) > u_max
        self.e_p = e_p
        self.e_p_dot = e_p_dot
        self.rho_p = rho
        self.bound_lo_p = -self.alpha_lo_p * rho
        self.bound_up_p = self.alpha_up_p * rho
        self.z_p = z
        self.h = h
        self.b_hat = self.b_hat_state
        self.lambda3_hat = self.lambda3_state
        self.d_m_hat = self.d_m_state
        self.a_hat_1 = self.a_hat_state_1
        self.a_hat_2 = self.a_hat_state_2
        self.a_hat_3 = self.a_hat_state_3
        self.a_hat_4 = self.a_hat_state_4
        self.ppc_violation = ops.logical_or(self.violated, outside)

    def kernel_advance(self, ops: Any, t: Any, h_step: Any) -> None:
        terms = self.terms(ops)
        h = terms.h
        u12 = terms.u1 + terms.u2
        beta = terms.beta
        vx = self.vx
        gamma = self.yaw_rate
        x1 = vx * beta
        x3 = vx * gamma
        b = self.b_hat_state
        b = b + h_step * (self.p_b * b * b * b * h * u12 + self.p_bb / b)
        self.b_hat_state = _project(ops, b, self.b_hat_min, self.b_hat_max)
        p_a = self.p_a
        p_aa = self.p_aa
        a1, a2, a3, a4 = self.a_hat_state_1, self.a_hat_state_2, self.a_hat_state_3, self.a_hat_state_4
        self.a_hat_state_1 = a1 + h_step * (p_a * x1 * h - p_aa * a1 * a1 * a1)
        self.a_hat_state_2 = a2 + h_step * (p_a * beta * h - p_aa * a2 * a2 * a2)
        self.a_hat_state_3 = a3 + h_step * (p_a * x3 * h - p_aa * a3 * a3 * a3)
        self.a_hat_state_4 = a4 + h_step * (p_a * gamma * h - p_aa * a4 * a4 * a4)
        d = self.d_m_state
        d = d + h_step * (self.p_m * ops.abs(h) - self.p_mm * d * d * d)
        self.d_m_state = _project(ops, d, 0.0, self.d_m_max)
        lam = self.lambda3_state
        lam = lam + h_step * (self.p_l * terms.lambda1 * ops.abs(h) - self.p_ll * lam * lam * lam)
        self.lambda3_state = ops.where(self._ftc(ops), _project(ops, lam, 0.0, self.lambda3_max), self.lambda3_state)
        self.ax_held = self.ax
        self.violated = ops.logical_or(self.violated, terms.outside)


def _project(ops: Any, value: Any, lower: Any, upper: Any) -> Any:
    """``value`` projected on ``[lower, upper]`` (the lower bound tested first)."""
    return ops.where(value < lower, lower, ops.where(value > upper, upper, value))
