"""Adaptive finite-time fault-tolerant controller of the half car with asymmetric BLFs (spec section 5).

Backstepping on two channels, heave (``z1 = z_c``) and pitch (``z3 = phi``), with ``y_d = 0``.
Per channel (heave shown; pitch is the same with ``z3, z4, k_a3, k_b3, c3, s3, c4, s4, kappa3``,
``vartheta2_hat``, ``theta2_hat = 1/I_hat``)::

    alpha1  = -c1 z1 - s1 g(z1)                         virtual control, g of halfcar_blf
    dalpha1 = (-c1 - s1 g'(z1)) dz_c                    exact (measured signals only)
    z2      = dz_c - alpha1
    nu1     = -c2 z2 - s2 sg(z2) - kappa1 mu1 z1 - z2/2 - z2 vartheta1_hat SS/(2 a_nn1^2) + dalpha1
    U1      = nu1 / theta1_hat                          heave force (N); theta1_hat estimates 1/M

``SS = S(Z)^T S(Z)`` of an RBF basis on ``Z = [z_c, dz_c, phi, dphi]``. Allocation:
``v_f = (b U1 + U2)/(a + b)``, ``v_r = (a U1 - U2)/(a + b)``, each clipped to ``+-u_max``.

Adaptive laws, explicit Euler over the step with the step-start values (spec 5.6)::

    vartheta1_hat' = lam1 z2^2 SS/(2 a_nn1^2) - sig1 vartheta1_hat
    theta1_hat'    = gm1 z2 U1,  then clipped to [1/m_max, 1/m_min]   (projection)

If a measured output is on or outside its bound the law is evaluated with it clamped to 0.999 of
the bound and ``blf_violation_count`` is incremented at that step. With ``enabled = false`` the
commands are 0 (passive suspension) and the estimates are frozen; violations are still counted.
"""

from __future__ import annotations

from typing import Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import KernelBlock
from .halfcar_blf import blf_finite_time, clamp_into_bounds, smooth_power
from .rbf import diagonal_spacing, diagonal_squared_norm, inverse_width_squared

_FEEDTHROUGH = ("z_c", "dz_c", "phi", "dphi")


def _gain(name: str, default: float, unit: str, description: str, low: float = 0.0, high: float = 1e6,
          tunable: bool = True) -> Parameter:
    return Parameter(name, default, unit, description, min=low, max=high, tunable=tunable)


class HalfCarFtcController(KernelBlock):
    """Adaptive finite-time FTC of heave and pitch with asymmetric BLFs, RBF-NN and projection.

    Inputs are the measured body states; outputs are the actuator commands (direct feedthrough),
    the channel forces, the virtual controls and errors, the adapted estimates, the output bounds
    and the violation/saturation counters.
    """

    description = ("Half-car adaptive finite-time fault-tolerant controller: backstepping on heave and pitch with "
                   "asymmetric barrier Lyapunov functions, fractional-power terms, RBF neural networks with one "
                   "adapted norm per channel and projected estimates of 1/M and 1/I; allocates the heave force "
                   "and pitch moment to the front and rear actuators. enabled = false gives the passive suspension.")
    parameters = (
        Parameter("enabled", True, "", "true: active control; false: commands 0 (passive suspension)"),
        Parameter("a", 1.3, "m", "distance from the centre of gravity to the front axle", min=0.01, max=20.0),
        Parameter("b", 1.5, "m", "distance from the centre of gravity to the rear axle", min=0.01, max=20.0),
        Parameter("k_a1", 0.05, "m", "heave lower bound magnitude: z_c > -k_a1", min=1e-6, max=10.0),
        Parameter("k_b1", 0.06, "m", "heave upper bound: z_c < k_b1", min=1e-6, max=10.0),
        Parameter("k_a3", 0.03, "rad", "pitch lower bound magnitude: phi > -k_a3", min=1e-6, max=1.5),
        Parameter("k_b3", 0.035, "rad", "pitch upper bound: phi < k_b3", min=1e-6, max=1.5),
        _gain("kappa1", 0.01, "", "heave BLF weight"),
        _gain("kappa3", 0.01, "", "pitch BLF weight"),
        _gain("c1", 2.0, "1/s", "heave virtual-control linear gain"),
        _gain("c3", 2.0, "1/s", "pitch virtual-control linear gain"),
        _gain("s1", 0.5, "", "heave virtual-control finite-time gain"),
        _gain("s3", 0.5, "", "pitch virtual-control finite-time gain"),
        _gain("c2", 4.0, "1/s", "heave actual-control linear gain"),
        _gain("c4", 4.0, "1/s", "pitch actual-control linear gain"),
        _gain("s2", 1.5, "", "heave actual-control finite-time gain"),
        _gain("s4", 1.5, "", "pitch actual-control finite-time gain"),
        Parameter("gam", 0.6, "", "finite-time exponent gamma in (0, 1]", min=1e-3, max=1.0),
        Parameter("eps", 1e-3, "", "smoothing of sg() (in the units of the error: m, m/s, rad, rad/s)",
                  min=1e-12, max=1.0),
        Parameter("a_nn1", 1.0, "", "heave NN Young constant", min=1e-6, max=1e6),
        Parameter("a_nn2", 1.0, "", "pitch NN Young constant", min=1e-6, max=1e6),
        Parameter("lam1", 20.0, "", "heave NN-norm adaptation gain", min=0.0, max=1e9),
        Parameter("lam2", 20.0, "", "pitch NN-norm adaptation gain", min=0.0, max=1e9),
        Parameter("sig1", 0.5, "1/s", "heave sigma-modification", min=0.0, max=1e6),
        Parameter("sig2", 0.5, "1/s", "pitch sigma-modification", min=0.0, max=1e6),
        Parameter("gm1", 2e-6, "", "adaptation gain of theta1_hat = 1/M_hat", min=0.0, max=1.0),
        Parameter("gm2", 5e-7, "", "adaptation gain of theta2_hat = 1/I_hat", min=0.0, max=1.0),
        Parameter("m_min", 500.0, "kg", "lower projection bound of M_hat", min=1e-3, max=1e6),
        Parameter("m_max", 900.0, "kg", "upper projection bound of M_hat", min=1e-3, max=1e6),
        Parameter("i_min", 900.0, "kg.m2", "lower projection bound of I_hat", min=1e-3, max=1e7),
        Parameter("i_max", 1600.0, "kg.m2", "upper projection bound of I_hat", min=1e-3, max=1e7),
        Parameter("m_hat0", 600.0, "kg", "initial body-mass estimate", min=1e-3, max=1e6),
        Parameter("i_hat0", 1100.0, "kg.m2", "initial pitch-inertia estimate", min=1e-3, max=1e7),
        Parameter("vartheta1_hat0", 0.0, "", "initial heave NN norm", min=0.0, max=1e6),
        Parameter("vartheta2_hat0", 0.0, "", "initial pitch NN norm", min=0.0, max=1e6),
        Parameter("u_max", 5000.0, "N", "command saturation |v_f|, |v_r| <= u_max", min=1e-6, max=1e9),
        Parameter("rbf_nodes", 11, "", "RBF nodes per channel (shared basis)", min=1, max=1000, kind=int),
        Parameter("rbf_centre_low", -1.0, "", "first RBF centre c_1 = rbf_centre_low [1, 1, 1, 1] (SI units)",
                  min=-1e3, max=1e3),
        Parameter("rbf_centre_high", 1.0, "", "last RBF centre (centres evenly spaced on the diagonal)",
                  min=-1e3, max=1e3),
        Parameter("rbf_width", 1.0, "", "RBF width eta (SI units of the inputs)", min=1e-6, max=1e6),
    )
    inputs = (
        Input("z_c", 0.0, "m", "measured body heave"),
        Input("dz_c", 0.0, "m/s", "measured body heave velocity"),
        Input("phi", 0.0, "rad", "measured body pitch angle"),
        Input("dphi", 0.0, "rad/s", "measured body pitch rate"),
    )
    outputs = (
        Output("v_f", "N", "front actuator command (b U1 + U2)/(a + b), clipped to +-u_max", depends_on=_FEEDTHROUGH),
        Output("v_r", "N", "rear actuator command (a U1 - U2)/(a + b), clipped to +-u_max", depends_on=_FEEDTHROUGH),
        Output("u_heave", "N", "heave force U1 = nu1 / theta1_hat (before allocation and saturation)",
               depends_on=_FEEDTHROUGH),
        Output("u_pitch", "N.m", "pitch moment U2 = nu2 / theta2_hat", depends_on=_FEEDTHROUGH),
        Output("alpha1", "m/s", "heave virtual control", depends_on=("z_c",)),
        Output("alpha3", "rad/s", "pitch virtual control", depends_on=("phi",)),
        Output("z2", "m/s", "heave velocity error dz_c - alpha1", depends_on=("z_c", "dz_c")),
        Output("z4", "rad/s", "pitch rate error dphi - alpha3", depends_on=("phi", "dphi")),
        Output("saturated", "", "true while a command is clipped at +-u_max", depends_on=_FEEDTHROUGH, kind=bool),
        Output("m_hat", "kg", "body-mass estimate 1/theta1_hat"),
        Output("i_hat", "kg.m2", "pitch-inertia estimate 1/theta2_hat"),
        Output("nn_norm_heave", "", "adapted heave NN norm vartheta1_hat"),
        Output("nn_norm_pitch", "", "adapted pitch NN norm vartheta2_hat"),
        Output("blf_violation_count", "", "steps so far at which z_c or phi was on or outside its bound", kind=int),
        Output("saturation_count", "", "steps so far at which a command was clipped at +-u_max", kind=int),
        Output("z_c_upper", "m", "heave upper bound k_b1 (constant, for plots)"),
        Output("z_c_lower", "m", "heave lower bound -k_a1 (constant, for plots)"),
        Output("phi_upper", "rad", "pitch upper bound k_b3 (constant, for plots)"),
        Output("phi_lower", "rad", "pitch lower bound -k_a3 (constant, for plots)"),
    )
    states = (
        State("theta1_hat", "1/kg", "estimate of 1/M (projected onto [1/m_max, 1/m_min])"),
        State("theta2_hat", "1/(kg.m2)", "estimate of 1/I (projected onto [1/i_max, 1/i_min])"),
        State("vartheta1_hat", "", "heave NN norm"),
        State("vartheta2_hat", "", "pitch NN norm"),
        State("violations", "", "BLF violation counter"),
        State("saturations", "", "saturation counter"),
        State("rbf_spacing", "", "distance between neighbouring RBF centres on the diagonal (constant)"),
        State("rbf_inverse_width_sq", "", "1 / rbf_width^2 (constant)"),
    )
    default_experiment = Experiment(0.0, 5.0, 1e-3)

    kernel_states = ("theta1_hat", "theta2_hat", "vartheta1_hat", "vartheta2_hat", "violations", "saturations",
                     "rbf_spacing", "rbf_inverse_width_sq")

    def kernel_check(self, ops) -> None:
        ops.require(self.m_min < self.m_max, "m_min = {:g} kg must be below m_max = {:g} kg", self.m_min, self.m_max)
        ops.require(self.i_min < self.i_max, "i_min = {:g} kg.m2 must be below i_max = {:g} kg.m2",
                    self.i_min, self.i_max)
        ops.require(ops.logical_and(self.m_min <= self.m_hat0, self.m_hat0 <= self.m_max),
                    "m_hat0 = {:g} kg must lie in [m_min, m_max] = [{:g}, {:g}] kg", self.m_hat0, self.m_min, self.m_max)
        ops.require(ops.logical_and(self.i_min <= self.i_hat0, self.i_hat0 <= self.i_max),
                    "i_hat0 = {:g} kg.m2 must lie in [i_min, i_max] = [{:g}, {:g}] kg.m2",
                    self.i_hat0, self.i_min, self.i_max)
        ops.require(ops.logical_or(ops.logical_not(self.rbf_nodes > 1), self.rbf_centre_low < self.rbf_centre_high),
                    "rbf_centre_low = {:g} must be below rbf_centre_high = {:g}",
                    self.rbf_centre_low, self.rbf_centre_high)

    def kernel_init(self, ops) -> None:
        self.theta1_hat = 1.0 / self.m_hat0
        self.theta2_hat = 1.0 / self.i_hat0
        self.vartheta1_hat = self.vartheta1_hat0
        self.vartheta2_hat = self.vartheta2_hat0
        self.violations = 0
        self.saturations = 0
        self.rbf_spacing = diagonal_spacing(ops, self.rbf_nodes, self.rbf_centre_low, self.rbf_centre_high)
        self.rbf_inverse_width_sq = inverse_width_squared(ops, self.rbf_width)

    # ------------------------------------------------------------------ the control law
    def _channel(self, ops, x: float, dx: float, k_a: float, k_b: float, kappa: float, c_v: float, s_v: float,
                 c_u: float, s_u: float, vartheta: float, a_nn: float, ss: float
                 ) -> Tuple[float, float, float, bool]:
        """One backstepping channel: ``(alpha, z_next, nu, violated)`` for the output ``x`` and its rate ``dx``."""
        beta = 0.5 * (self.gam - 1.0)
        eps = self.eps
        x_law, violated = clamp_into_bounds(ops, x, k_a, k_b)
        mu, g, dg = blf_finite_time(ops, x_law, k_a, k_b, beta, eps)
        alpha = -c_v * x_law - s_v * g
        dalpha = (-c_v - s_v * dg) * dx
        error = dx - alpha
        nu = (-c_u * error - s_u * smooth_power(ops, error, beta, eps) - kappa * mu * x_law - 0.5 * error
              - error * vartheta * ss / (2.0 * a_nn * a_nn) + dalpha)
        return alpha, error, nu, violated

    def _law(self, ops) -> Tuple[float, ...]:
        """Everything the outputs and the adaptation need, from the inputs and the step-start state."""
        z_c, dz_c, phi, dphi = self.z_c, self.dz_c, self.phi, self.dphi
        ss = diagonal_squared_norm(ops, (z_c, dz_c, phi, dphi), self.rbf_nodes, self.rbf_centre_low,
                                   self.rbf_spacing, self.rbf_inverse_width_sq)
        alpha1, z2, nu1, bad1 = self._channel(ops, z_c, dz_c, self.k_a1, self.k_b1, self.kappa1, self.c1, self.s1,
                                              self.c2, self.s2, self.vartheta1_hat, self.a_nn1, ss)
        alpha3, z4, nu2, bad3 = self._channel(ops, phi, dphi, self.k_a3, self.k_b3, self.kappa3, self.c3, self.s3,
                                              self.c4, self.s4, self.vartheta2_hat, self.a_nn2, ss)
        u_heave = ops.where(self.enabled, nu1 / self.theta1_hat, 0.0)
        u_pitch = ops.where(self.enabled, nu2 / self.theta2_hat, 0.0)
        a, b = self.a, self.b
        v_f = (b * u_heave + u_pitch) / (a + b)
        v_r = (a * u_heave - u_pitch) / (a + b)
        return alpha1, z2, alpha3, z4, u_heave, u_pitch, v_f, v_r, ss, ops.logical_or(bad1, bad3)

    def kernel_outputs(self, ops) -> None:
        alpha1, z2, alpha3, z4, u_heave, u_pitch, v_f, v_r, _, _ = self._law(ops)
        limit = self.u_max
        self.alpha1, self.z2, self.alpha3, self.z4 = alpha1, z2, alpha3, z4
        self.u_heave, self.u_pitch = u_heave, u_pitch
        self.saturated = ops.logical_or(ops.abs(v_f) > limit, ops.abs(v_r) > limit)
        self.v_f = ops.min(ops.max(v_f, -limit), limit)
        self.v_r = ops.min(ops.max(v_r, -limit), limit)
        self.m_hat = 1.0 / self.theta1_hat
        self.i_hat = 1.0 / self.theta2_hat
        self.nn_norm_heave = self.vartheta1_hat
        self.nn_norm_pitch = self.vartheta2_hat
        self.blf_violation_count = self.violations
        self.saturation_count = self.saturations
        self.z_c_upper, self.z_c_lower = self.k_b1, -self.k_a1
        self.phi_upper, self.phi_lower = self.k_b3, -self.k_a3

    def kernel_advance(self, ops, t: float, h: float) -> None:
        _, z2, _, z4, u_heave, u_pitch, v_f, v_r, ss, violated = self._law(ops)
        self.violations = ops.where(violated, self.violations + 1, self.violations)
        saturated = ops.logical_or(ops.abs(v_f) > self.u_max, ops.abs(v_r) > self.u_max)
        self.saturations = ops.where(saturated, self.saturations + 1, self.saturations)
        # Passive (enabled = false): the estimates stay frozen.
        d_vartheta1 = self.lam1 * z2 * z2 * ss / (2.0 * self.a_nn1 * self.a_nn1) - self.sig1 * self.vartheta1_hat
        d_vartheta2 = self.lam2 * z4 * z4 * ss / (2.0 * self.a_nn2 * self.a_nn2) - self.sig2 * self.vartheta2_hat
        theta1 = self.theta1_hat + h * self.gm1 * z2 * u_heave
        theta2 = self.theta2_hat + h * self.gm2 * z4 * u_pitch
        enabled = self.enabled
        self.vartheta1_hat = ops.where(enabled, self.vartheta1_hat + h * d_vartheta1, self.vartheta1_hat)
        self.vartheta2_hat = ops.where(enabled, self.vartheta2_hat + h * d_vartheta2, self.vartheta2_hat)
        self.theta1_hat = ops.where(enabled, ops.min(ops.max(theta1, 1.0 / self.m_max), 1.0 / self.m_min),
                                    self.theta1_hat)
        self.theta2_hat = ops.where(enabled, ops.min(ops.max(theta2, 1.0 / self.i_max), 1.0 / self.i_min),
                                    self.theta2_hat)
