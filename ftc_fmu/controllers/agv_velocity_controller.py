"""Fixed-time prescribed-performance fault-tolerant speed controller (AGV spec §5.4, Theorem 2).

The speed error ``e_v = vx - v_d (1 - e_d kappa)`` (eq. (12)) has relative degree one in the total
wheel torque ``T_a``. With the funnel map of :mod:`ftc_fmu.controllers.agv_funnel` (``z_v``, ``xi_v``)::

    T1 = kv1 z_v^3 / xi_v + kv2 sig^(1/3)(z_v) / xi_v - e_v rho_v' / rho_v            (51)
    sigma_v = sat(z_v xi_v / k_sat_v),  lambda_v1 = |T1 + d_vm_hat sigma_v| + lambda_v2
    eta_v = max(lambda_v3_hat - 1, 0) lambda_v1,   T2 = (d_vm_hat + eta_v) sigma_v
    T_a = clip(-bv_hat (T1 + T2), -torque_max, torque_max)                             (50)

Adaptive laws (52), explicit Euler over the communication step, then projected
(bv_hat in [bv_hat_min, bv_hat_max], d_vm_hat in [0, d_vm_max], lambda_v3_hat in [0, lambda_v3_max])::

    bv_hat'        = p_vb bv_hat^3 z_v xi_v (T1 + T2) + p_vbb / bv_hat
    d_vm_hat'      = p_vm |z_v xi_v| - p_vmm d_vm_hat^3
    lambda_v3_hat' = p_vl lambda_v1 |z_v xi_v| - p_vll lambda_v3_hat^3

``bv_hat`` estimates 1/b_v = m R. The funnel time is the time since the start of the experiment.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import KernelBlock
from ..core.ops import FLOAT_OPS
from .agv_funnel import funnel, map_error, sat, sig

#: m R of the default vehicle (spec §2.5): the nominal inverse gain from torque to acceleration (kg m).
MR_NOMINAL = 1412.0 * 0.325

_ALL = ("vx", "v_d", "e_d", "kappa")


class SpeedTerms(NamedTuple):
    """The intermediate quantities of the speed law at one instant (units in the module docstring)."""

    e_v: float
    rho: float
    rho_dot: float
    z: float
    xi: float
    t1: float
    t2: float
    lambda1: float
    eta: float
    torque_raw: float
    outside: bool


class AgvVelocityController(KernelBlock):
    """Speed controller with a prescribed-performance funnel on e_v and fault-tolerant adaptation (spec §5.4)."""

    description = ("AGV speed controller: fixed-time prescribed-performance fault-tolerant law on the speed "
                   "error e_v = vx - v_d (1 - e_d kappa) (Theorem 2 of Liang et al. 2023) with adaptive "
                   "estimates of m R, the disturbance bound and the traction-fault bound. The torque "
                   "command reads vx, v_d, e_d and kappa directly.")
    parameters = (
        Parameter("alpha_lo_v", 10.0, "", "lower funnel gain: e_v > -alpha_lo_v rho_v", min=1e-6, max=1e6),
        Parameter("alpha_up_v", 20.0, "", "upper funnel gain: e_v < alpha_up_v rho_v", min=1e-6, max=1e6),
        Parameter("r1_v", 0.1, "1/s", "funnel rate r1 of rho_v = coth(r1 t + r2) - 1 + rho_inf", min=0.0, max=1e3),
        Parameter("r2_v", 0.4, "", "funnel offset r2 (> 0 keeps rho_v(0) finite)", min=1e-6, max=1e3),
        Parameter("rho_inf_v", 0.05, "m/s", "final funnel width rho_inf", min=1e-9, max=1e3),
        Parameter("kv1", 0.5, "1/s", "gain of the z_v^3 / xi_v term", min=0.0, max=1e6),
        Parameter("kv2", 0.5, "1/s", "gain of the sig^(1/3)(z_v) / xi_v term", min=0.0, max=1e6),
        Parameter("p_vb", 2e-6, "", "adaptation rate of bv_hat", min=0.0, max=1e6),
        Parameter("p_vbb", 1e-3, "", "leakage of bv_hat (+p_vbb / bv_hat)", min=0.0, max=1e9),
        Parameter("p_vm", 0.5, "", "adaptation rate of d_vm_hat", min=0.0, max=1e6),
        Parameter("p_vmm", 1e-2, "", "cubic leakage of d_vm_hat", min=0.0, max=1e6),
        Parameter("p_vl", 0.2, "", "adaptation rate of lambda_v3_hat", min=0.0, max=1e6),
        Parameter("p_vll", 1e-3, "", "cubic leakage of lambda_v3_hat", min=0.0, max=1e6),
        Parameter("lambda_v2", 0.05, "m/s2", "lambda_v2 in lambda_v1 = |T1 + d_vm_hat sigma_v| + lambda_v2",
                  min=0.0, max=1e6),
        Parameter("k_sat_v", 0.05, "s/m", "boundary layer of sat(z_v xi_v / k_sat_v)", min=1e-9, max=1e6),
        Parameter("bv_hat0", MR_NOMINAL, "kg.m", "initial bv_hat, the estimate of m R", min=1e-9, max=1e9),
        Parameter("d_vm0", 0.1, "m/s2", "initial disturbance-bound estimate d_vm_hat", min=0.0, max=1e6),
        Parameter("lambda_v3_0", 1.2, "", "initial traction-fault-bound estimate lambda_v3_hat", min=0.0, max=1e6),
        Parameter("bv_hat_min", 0.2 * MR_NOMINAL, "kg.m", "lower projection bound of bv_hat", min=1e-12, max=1e9),
        Parameter("bv_hat_max", 5.0 * MR_NOMINAL, "kg.m", "upper projection bound of bv_hat", min=1e-12, max=1e9),
        Parameter("d_vm_max", 50.0, "m/s2", "upper projection bound of d_vm_hat", min=0.0, max=1e6),
        Parameter("lambda_v3_max", 20.0, "", "upper projection bound of lambda_v3_hat", min=0.0, max=1e6),
        Parameter("torque_max", 2000.0, "N.m", "total wheel-torque limit", min=0.0, max=1e6),
        Parameter("eta_clamp", True, "", "clamp eta_v = max(lambda_v3_hat - 1, 0) lambda_v1 at zero from below",
                  kind=bool),
    )
    inputs = (
        Input("vx", 0.0, "m/s", "vehicle forward speed"),
        Input("v_d", 0.0, "m/s", "desired speed"),
        Input("e_d", 0.0, "m", "lateral offset from the path"),
        Input("kappa", 0.0, "1/m", "path curvature"),
    )
    outputs = (
        Output("wheel_torque_cmd", "N.m", "total wheel-torque command T_a", depends_on=_ALL),
        Output("e_v", "m/s", "speed error vx - v_d (1 - e_d kappa)", depends_on=_ALL),
        Output("z_v", "", "transformed speed error", depends_on=_ALL),
        Output("rho_v", "m/s", "funnel width rho_v(t)"),
        Output("bound_lo_v", "m/s", "lower funnel bound -alpha_lo_v rho_v"),
        Output("bound_up_v", "m/s", "upper funnel bound alpha_up_v rho_v"),
        Output("bv_hat", "kg.m", "estimate of 1/b_v = m R"),
        Output("d_vm_hat", "m/s2", "estimate of the disturbance bound d_vm"),
        Output("lambda_v3_hat", "", "estimate of the traction-fault bound lambda_v3"),
        Output("ppc_violation_v", "", "true once e_v has left the funnel (latched)", depends_on=_ALL, kind=bool),
        Output("torque_saturated", "", "true while the command is clipped at torque_max", depends_on=_ALL, kind=bool),
    )
    states = (
        State("bv_hat", "kg.m", "estimate of m R"),
        State("d_vm_hat", "m/s2", "disturbance-bound estimate"),
        State("lambda_v3_hat", "", "traction-fault-bound estimate"),
        State("violated", "", "latch of funnel violations before the current time"),
    )
    default_experiment = Experiment(0.0, 60.0, 1e-3)

    kernel_states = ("start_time", "bv_state", "d_vm_state", "lambda_v3_state", "violated")

    def kernel_check(self, ops: Any) -> None:
        ops.require(ops.logical_and(self.bv_hat_min <= self.bv_hat0, self.bv_hat0 <= self.bv_hat_max),
                    "bv_hat0 = {:g} must lie in [bv_hat_min, bv_hat_max] = [{:g}, {:g}]",
                    self.bv_hat0, self.bv_hat_min, self.bv_hat_max)
        ops.require(ops.logical_not(self.d_vm0 > self.d_vm_max),
                    "d_vm0 = {:g} must not exceed d_vm_max = {:g}", self.d_vm0, self.d_vm_max)
        ops.require(ops.logical_not(self.lambda_v3_0 > self.lambda_v3_max),
                    "lambda_v3_0 = {:g} must not exceed lambda_v3_max = {:g}", self.lambda_v3_0, self.lambda_v3_max)

    def kernel_init(self, ops: Any) -> None:
        self.start_time = self.time
        self.bv_state = self.bv_hat0
        self.d_vm_state = self.d_vm0
        self.lambda_v3_state = self.lambda_v3_0
        self.violated = False

    def terms(self, ops: Any = FLOAT_OPS) -> SpeedTerms:
        """Everything the outputs and the adaptive laws need, from the current inputs, state and time."""
        rho, rho_dot, _ = funnel(ops, self.time - self.start_time, self.r1_v, self.r2_v, self.rho_inf_v)
        e_v = self.vx - self.v_d * (1.0 - self.e_d * self.kappa)
        mapped = map_error(ops, e_v, rho, self.alpha_lo_v, self.alpha_up_v)
        z = mapped.z
        xi = mapped.xi
        t1 = self.kv1 * z * z * z / xi + self.kv2 * sig(ops, z, 1.0 / 3.0) / xi - e_v * rho_dot / rho
        zxi = z * xi
        sigma = sat(ops, zxi / self.k_sat_v)
        d = self.d_vm_state
        lambda1 = ops.abs(t1 + d * sigma) + self.lambda_v2
        excess = self.lambda_v3_state - 1.0
        excess = ops.where(ops.logical_and(self.eta_clamp, excess < 0.0), 0.0, excess)
        eta = excess * lambda1
        t2 = (d + eta) * sigma
        return SpeedTerms(e_v, rho, rho_dot, z, xi, t1, t2, lambda1, eta, -self.bv_state * (t1 + t2), mapped.outside)

    def kernel_outputs(self, ops: Any) -> None:
        e_v, rho, _, z, _, _, _, _, _, torque, outside = self.terms(ops)
        limit = self.torque_max
        self.wheel_torque_cmd = ops.where(torque > limit, limit, ops.where(torque < -limit, -limit, torque))
        self.torque_saturated = ops.abs(torque) > limit
        self.e_v = e_v
        self.z_v = z
        self.rho_v = rho
        self.bound_lo_v = -self.alpha_lo_v * rho
        self.bound_up_v = self.alpha_up_v * rho
        self.bv_hat = self.bv_state
        self.d_vm_hat = self.d_vm_state
        self.lambda_v3_hat = self.lambda_v3_state
        self.ppc_violation_v = ops.logical_or(self.violated, outside)

    def kernel_advance(self, ops: Any, t: Any, h: Any) -> None:
        terms = self.terms(ops)
        zxi = terms.z * terms.xi
        t12 = terms.t1 + terms.t2
        lambda1 = terms.lambda1
        b = self.bv_state
        b = b + h * (self.p_vb * b * b * b * zxi * t12 + self.p_vbb / b)
        self.bv_state = _clip(ops, b, self.bv_hat_min, self.bv_hat_max)
        d = self.d_vm_state
        d = d + h * (self.p_vm * ops.abs(zxi) - self.p_vmm * d * d * d)
        self.d_vm_state = _clip(ops, d, 0.0, self.d_vm_max)
        lam = self.lambda_v3_state
        lam = lam + h * (self.p_vl * lambda1 * ops.abs(zxi) - self.p_vll * lam * lam * lam)
        self.lambda_v3_state = _clip(ops, lam, 0.0, self.lambda_v3_max)
        self.violated = ops.logical_or(self.violated, terms.outside)


def _clip(ops: Any, value: Any, lower: Any, upper: Any) -> Any:
    """``value`` projected on ``[lower, upper]`` (the lower bound tested first)."""
    return ops.where(value < lower, lower, ops.where(value > upper, upper, value))
