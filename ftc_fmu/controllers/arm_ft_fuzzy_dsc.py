"""Finite-time adaptive fuzzy dynamic-surface fault-tolerant controller (spec ``pure_feedback_arm.md`` §5).

For an order-``n`` pure-feedback system with measured states ``x_1..x_n`` tracking ``y_d``
(``sig^p(v) = |v|^p sign(v)``, ``p = 2 beta - 1``):

* error surfaces ``s_1 = x_1 - y_d`` and ``s_i = x_i - alpha_{i-1,f}`` (i = 2..n);
* step i (i = 1..n):
  ``ubar_i = (k_i + 1/2) s_i + l_i sig^p(s_i) + theta_hat / (2 a_i^2) s_i S_i^T S_i + phi_hat tanh(s_i / nu_i)``;
  virtual controls ``alpha_i = -ubar_i`` (i < n) and the command ``u = -ubar_n / rho_min``
  (clipped to ``[-u_limit, u_limit]`` when ``u_limit > 0``);
* first-order DSC filters ``tau alpha_{i,f}' + alpha_{i,f} = alpha_i`` started at ``alpha_{i,f}(0) = alpha_i(0)``,
  and ``alpha_{i,f}_dot = (alpha_i - alpha_{i,f}) / tau`` (no analytic derivative);
* normalised Gaussian fuzzy bases (:mod:`.arm_fuzzy_basis`) on
  ``Z_1 = [x_1, y_d, y_d', r]`` and ``Z_i = [x_1..x_i, alpha_{i-1,f}, alpha_{i-1,f}_dot, r]``;
* two adaptive scalars shared by every step (max-norm method, sigma-modification):
  ``theta_hat' = gamma_theta sum_i s_i^2 S_i^T S_i / (2 a_i^2) - sigma_theta theta_hat``,
  ``phi_hat' = gamma_phi sum_i s_i tanh(s_i / nu_i) - sigma_phi phi_hat``;
* the dynamic signal ``r' = -c_r r + r_gain x_1^4 + r_offset`` (Jiang-Praly; the arm has
  ``r_gain = 2``, ``r_offset = 0.5`` from the ISpS bound of its unmodeled dynamics).

Optional safeguards (off at 0): ``theta_hat_max`` / ``phi_hat_max`` stop an estimate's growth at
the bound (its derivative is set to 0 when it is at the bound and would grow, and the estimate is
clamped to the bound after each step), ``u_limit`` clips the command.

The order ``n`` is structural: :func:`ft_fuzzy_dsc_declarations` builds the ports of an order-``n``
controller and :func:`make_ft_fuzzy_dsc_controller` a block class; :class:`ArmFtFuzzyController` is
the order-2 instance for the one-link arm (``x_1 = q``, ``x_2 = q'``), with the spec's case-1 values
as defaults.

Step semantics: ``u`` and the diagnostics are direct-feedthrough outputs evaluated from the current
inputs and states; the states ``alpha_{i,f}``, ``theta_hat``, ``phi_hat``, ``r`` advance in
:meth:`~FtFuzzyDscController.advance` by classical RK4 with the inputs held over the step, in
``max(n_substeps, ceil(5 h / tau))`` sub-steps (spec §6: the sub-step is at most ``tau / 5``).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Dict, List, Mapping, Optional, Sequence, Tuple

from ..core import Block, Experiment, Input, Output, Parameter, State
from ..core.errors import FtcFmuError
from .arm_fuzzy_basis import DEFAULT_CENTERS, fuzzy_basis_sts

class EstimatorEscapeError(FtcFmuError, ArithmeticError):
    """The controller's states became non-finite (finite escape of the adaptive laws)."""


#: Generic defaults of the per-step parameters (used for steps the defaults mapping leaves out).
_STEP_DEFAULTS = {"k": 1.0, "l": 1.0, "a": 1.0, "nu": 0.05}


def _sig(v: float, p: float) -> float:
    """``|v|^p sign(v)``, 0 at 0."""
    if v > 0.0:
        return v ** p
    if v < 0.0:
        return -((-v) ** p)
    return 0.0


def ft_fuzzy_dsc_declarations(order: int, state_inputs: Sequence[Tuple[str, str, str, float]],
                              control_unit: str = "", defaults: Optional[Mapping[str, Any]] = None,
                              ) -> Tuple[Tuple[Parameter, ...], Tuple[Input, ...], Tuple[Output, ...], Tuple[State, ...]]:
    """Parameters, inputs, outputs and states of an order-``order`` controller.

    Parameters
    ----------
    order : int
        System order ``n`` (>= 1): ``n - 1`` virtual controls and filters, then the command.
    state_inputs : sequence of (name, unit, description, start)
        The measured states ``x_1..x_n`` in order.
    control_unit : str
        Unit of the command ``u``.
    defaults : mapping, optional
        Default values by parameter name (others take generic defaults).
    """
    if int(order) != order or order < 1:
        raise ValueError(f"order = {order!r} is not allowed: expected an integer >= 1")
    if len(state_inputs) != order:
        raise ValueError(f"an order-{order} controller needs {order} state inputs, got {len(state_inputs)}")
    given = dict(defaults or {})

    def default(name: str, fallback: float) -> Any:
        return given.get(name, fallback)

    x_units = [unit for _, unit, _, _ in state_inputs]
    x_names = [name for name, _, _, _ in state_inputs]
    parameters: List[Parameter] = []
    for i in range(1, order + 1):
        parameters.append(Parameter(f"k{i}", default(f"k{i}", _STEP_DEFAULTS["k"]), "",
                                    f"step-{i} linear gain k{i} (multiplies s{i} with k{i} + 1/2)",
                                    min=0.0, max=1e6, tunable=True))
    for i in range(1, order + 1):
        parameters.append(Parameter(f"l{i}", default(f"l{i}", _STEP_DEFAULTS["l"]), "",
                                    f"step-{i} finite-time gain l{i} on sig^(2 beta - 1)(s{i})",
                                    min=0.0, max=1e6, tunable=True))
    parameters.append(Parameter("beta", default("beta", 0.8), "", "finite-time exponent beta (the power is 2 beta - 1)",
                                min=0.5, max=1.0, tunable=True))
    for i in range(1, order + 1):
        parameters.append(Parameter(f"a{i}", default(f"a{i}", _STEP_DEFAULTS["a"]), "",
                                    f"step-{i} fuzzy-term scaling a{i} (gain theta_hat / (2 a{i}^2))",
                                    min=1e-6, max=1e6, tunable=True))
    parameters += [
        Parameter("tau", default("tau", 0.01), "s", "time constant of the first-order DSC filters", min=1e-6, max=1e3,
                  tunable=True),
        Parameter("gamma_theta", default("gamma_theta", 10.0), "", "adaptation gain of theta_hat", min=0.0, max=1e6,
                  tunable=True),
        Parameter("sigma_theta", default("sigma_theta", 0.05), "1/s", "sigma-modification rate of theta_hat",
                  min=0.0, max=1e3, tunable=True),
        Parameter("gamma_phi", default("gamma_phi", 1.0), "", "adaptation gain of phi_hat", min=0.0, max=1e6,
                  tunable=True),
        Parameter("sigma_phi", default("sigma_phi", 0.05), "1/s", "sigma-modification rate of phi_hat",
                  min=0.0, max=1e3, tunable=True),
    ]
    for i in range(1, order + 1):
        parameters.append(Parameter(f"nu{i}", default(f"nu{i}", _STEP_DEFAULTS["nu"]), x_units[i - 1],
                                    f"step-{i} width of the robust term phi_hat tanh(s{i} / nu{i})",
                                    min=1e-9, max=1e6, tunable=True))
    parameters += [
        Parameter("c_r", default("c_r", 0.8), "1/s", "decay rate of the dynamic signal r (0 < c_r < c0 of the "
                  "unmodeled dynamics)", min=1e-9, max=1e3, tunable=True),
        Parameter("r_gain", default("r_gain", 2.0), "", "gain on x1^4 in the dynamic signal "
                  "(r' = -c_r r + r_gain x1^4 + r_offset)", min=0.0, max=1e6, tunable=True),
        Parameter("r_offset", default("r_offset", 0.5), "1/s", "constant input of the dynamic signal", min=0.0,
                  max=1e6, tunable=True),
        Parameter("rho_min", default("rho_min", 0.5), "", "assumed lower bound of the actuator effectiveness "
                  "(the command is divided by it)", min=1e-6, max=1.0, tunable=True),
        Parameter("theta_hat0", default("theta_hat0", 0.5), "", "initial value of theta_hat", min=0.0, max=1e6),
        Parameter("phi_hat0", default("phi_hat0", 0.1), "", "initial value of phi_hat", min=0.0, max=1e6),
        Parameter("r0", default("r0", 0.5), "", "initial value of the dynamic signal r (> 0)", min=1e-9, max=1e6),
        Parameter("fuzzy_width", default("fuzzy_width", 1.0), "", "width w of the Gaussian memberships "
                  "(centers fixed at -2, -1, 0, 1, 2)", min=1e-6, max=1e6),
        Parameter("theta_hat_max", default("theta_hat_max", 0.0), "", "safeguard: upper bound of theta_hat "
                  "(0 = off)", min=0.0, max=1e12),
        Parameter("phi_hat_max", default("phi_hat_max", 0.0), "", "safeguard: upper bound of phi_hat (0 = off)",
                  min=0.0, max=1e12),
        Parameter("u_limit", default("u_limit", 0.0), control_unit, "safeguard: the command is clipped to "
                  "[-u_limit, u_limit] (0 = off)", min=0.0, max=1e12),
        Parameter("n_substeps", default("n_substeps", 1), "", "minimum number of RK4 sub-steps per communication "
                  "step (more are taken if needed so that a sub-step is at most tau / 5)", min=1, max=100000,
                  kind=int),
        Parameter("e_band", default("e_band", 0.05), x_units[0], "half-width of the tracking-error band reported "
                  "by band_upper / band_lower (diagnostic only)", min=0.0, max=1e6),
    ]

    inputs: List[Input] = [
        Input("y_d", 0.0, x_units[0], "reference y_d"),
        Input("y_d_dot", 1.0, f"{x_units[0]}/s" if x_units[0] else "1/s", "time derivative of the reference"),
    ]
    inputs += [Input(name, float(start), unit, description) for name, unit, description, start in state_inputs]

    all_inputs = tuple(i.name for i in inputs)
    outputs: List[Output] = [
        Output("u", control_unit, "control command (direct feedthrough)", depends_on=all_inputs),
    ]
    for i in range(1, order + 1):
        reads = ("y_d", "y_d_dot") + tuple(x_names[:i]) if i > 1 else ("y_d", x_names[0])
        unit = x_units[i - 1]
        what = f"{x_names[0]} - y_d (tracking error)" if i == 1 else f"{x_names[i - 1]} - alpha{i - 1}_f"
        outputs.append(Output(f"s{i}", unit, f"error surface s{i} = {what}", depends_on=reads))
    for i in range(1, order):
        reads = ("y_d", "y_d_dot") + tuple(x_names[:i])
        unit = x_units[i]
        outputs.append(Output(f"alpha{i}", unit, f"virtual control alpha{i}", depends_on=reads))
        outputs.append(Output(f"alpha{i}_f", unit, f"DSC-filtered virtual control alpha{i}_f (a state; at the "
                              f"start it equals alpha{i})", depends_on=reads))
    outputs += [
        Output("theta_hat", "", "adaptive estimate of the largest squared fuzzy weight norm"),
        Output("phi_hat", "", "adaptive estimate of the largest approximation-error bound"),
        Output("r_dyn", "", "dynamic signal r"),
    ]
    for i in range(1, order + 1):
        reads = ("y_d", "y_d_dot") + tuple(x_names[:i])
        outputs.append(Output(f"sts{i}", "", f"S{i}^T S{i} of the step-{i} fuzzy basis", depends_on=reads))
    outputs += [
        Output("band_upper", x_units[0], "upper edge +e_band of the tracking-error band (diagnostic)"),
        Output("band_lower", x_units[0], "lower edge -e_band of the tracking-error band (diagnostic)"),
    ]
    states = tuple(State(f"alpha{i}_f", x_units[i], f"filter state of alpha{i}") for i in range(1, order)) + (
        State("theta_hat", "", "adaptive estimate theta_hat"),
        State("phi_hat", "", "adaptive estimate phi_hat"),
        State("r", "", "dynamic signal"),
        State("filters_pending", "", "True until the first step: the filters then start at alpha_i(t0)"),
    )
    return tuple(parameters), tuple(inputs), tuple(outputs), states


class FtFuzzyDscController(Block):
    """Order-``n`` finite-time adaptive fuzzy DSC fault-tolerant controller (see the module docstring).

    Subclasses set :attr:`order`, :attr:`state_input_names` and the declarations returned by
    :func:`ft_fuzzy_dsc_declarations`.
    """

    order: ClassVar[int] = 0
    state_input_names: ClassVar[Tuple[str, ...]] = ()

    # ------------------------------------------------------------------ parameters
    def set_parameter(self, name: str, value: Any) -> None:
        super().set_parameter(name, value)
        self._cache_gains()

    def _cache_gains(self) -> None:
        """Per-step constants in lists (tunable parameters refresh them when set)."""
        n = self.order
        self._kk = [getattr(self, f"k{i}") + 0.5 for i in range(1, n + 1)]
        self._ll = [getattr(self, f"l{i}") for i in range(1, n + 1)]
        self._fuzzy_gain = [0.5 / getattr(self, f"a{i}") ** 2 for i in range(1, n + 1)]
        self._inv_nu = [1.0 / getattr(self, f"nu{i}") for i in range(1, n + 1)]
        self._power = 2.0 * self.beta - 1.0

    def initialize(self) -> None:
        self._cache_gains()
        n = self.order
        #: filter states alpha_{i,f}, i = 1..n-1 (set from alpha_i at the first evaluation)
        self._filters = [0.0] * (n - 1)
        self._theta = self.theta_hat0
        self._phi = self.phi_hat0
        self._r = self.r0
        self._filters_pending = True

    # ------------------------------------------------------------------ the control law
    def _measured(self) -> List[float]:
        return [getattr(self, name) for name in self.state_input_names]

    def _law(self, x: Sequence[float], y_d: float, y_d_dot: float, filters: Sequence[float], theta: float,
             phi: float, r: float, start_filters: bool):
        """Evaluate the law at the given inputs and states.

        Returns ``(ubar_n, s, alpha, filters_used, filter_rates, sts)``; with ``start_filters`` the
        filters are taken equal to the virtual controls (their values at the start).
        """
        n = self.order
        width = self.fuzzy_width
        kk, ll, gain, inv_nu, power = self._kk, self._ll, self._fuzzy_gain, self._inv_nu, self._power
        s: List[float] = [0.0] * n
        sts: List[float] = [0.0] * n
        alpha: List[float] = [0.0] * (n - 1)
        used: List[float] = [0.0] * (n - 1)
        rates: List[float] = [0.0] * (n - 1)
        ubar = 0.0
        for i in range(n):
            if i == 0:
                si = x[0] - y_d
                z = (x[0], y_d, y_d_dot, r)
            else:
                si = x[i] - used[i - 1]
                z = (*x[:i + 1], used[i - 1], rates[i - 1], r)
            stsi = fuzzy_basis_sts(z, DEFAULT_CENTERS, width)
            ubar = (kk[i] * si + ll[i] * _sig(si, power) + theta * gain[i] * si * stsi
                    + phi * math.tanh(si * inv_nu[i]))
            s[i] = si
            sts[i] = stsi
            if i < n - 1:
                alpha[i] = -ubar
                used[i] = alpha[i] if start_filters else filters[i]
                rates[i] = (alpha[i] - used[i]) / self.tau
        return ubar, s, alpha, used, rates, sts

    def _command(self, ubar: float) -> float:
        u = -ubar / self.rho_min
        limit = self.u_limit
        if limit > 0.0:
            u = min(max(u, -limit), limit)
        if not math.isfinite(u):
            raise EstimatorEscapeError(
                f"{self.name}: the command u is not finite at t = {self.time:.9g} s (theta_hat = {self._theta:.6g}, "
                f"phi_hat = {self._phi:.6g}: finite escape of the adaptive laws, e.g. under an actuator fault "
                f"outside the LOE + bias model; set the safeguards theta_hat_max, phi_hat_max and u_limit)")
        return u

    def _derivatives(self, x: Sequence[float], y_d: float, y_d_dot: float, filters: Sequence[float],
                     theta: float, phi: float, r: float, start_filters: bool = False):
        """``(filter_rates, theta_hat', phi_hat', r')`` at the given inputs and states."""
        _, s, _, _, rates, sts = self._law(x, y_d, y_d_dot, filters, theta, phi, r, start_filters)
        gain, inv_nu = self._fuzzy_gain, self._inv_nu
        theta_rate = self.gamma_theta * sum(si * si * stsi * gi for si, stsi, gi in zip(s, sts, gain)) \
            - self.sigma_theta * theta
        phi_rate = self.gamma_phi * sum(si * math.tanh(si * inv) for si, inv in zip(s, inv_nu)) \
            - self.sigma_phi * phi
        if self.theta_hat_max > 0.0 and theta >= self.theta_hat_max and theta_rate > 0.0:
            theta_rate = 0.0
        if self.phi_hat_max > 0.0 and phi >= self.phi_hat_max and phi_rate > 0.0:
            phi_rate = 0.0
        x1 = x[0]
        x1_sq = x1 * x1
        r_rate = -self.c_r * r + self.r_gain * x1_sq * x1_sq + self.r_offset
        return rates, theta_rate, phi_rate, r_rate

    def state_derivatives(self) -> Dict[str, float]:
        """The states' time derivatives at the current inputs and states, by state name.

        Keys: ``alpha<i>_f`` (i < n), ``theta_hat``, ``phi_hat``, ``r_dyn``. Before the first step
        the filters are taken at their start value ``alpha_i``, so their rates are 0.
        """
        rates, theta_rate, phi_rate, r_rate = self._derivatives(
            self._measured(), self.y_d, self.y_d_dot, self._filters, self._theta, self._phi, self._r,
            self._filters_pending)
        result = {f"alpha{i + 1}_f": rate for i, rate in enumerate(rates)}
        result.update(theta_hat=theta_rate, phi_hat=phi_rate, r_dyn=r_rate)
        return result

    # ------------------------------------------------------------------ block interface
    def update_outputs(self) -> None:
        ubar, s, alpha, used, _, sts = self._law(self._measured(), self.y_d, self.y_d_dot, self._filters,
                                                 self._theta, self._phi, self._r, self._filters_pending)
        self.u = self._command(ubar)
        for i in range(self.order):
            setattr(self, f"s{i + 1}", s[i])
            setattr(self, f"sts{i + 1}", sts[i])
        for i in range(self.order - 1):
            setattr(self, f"alpha{i + 1}", alpha[i])
            setattr(self, f"alpha{i + 1}_f", used[i])
        self.theta_hat = self._theta
        self.phi_hat = self._phi
        self.r_dyn = self._r
        self.band_upper = self.e_band
        self.band_lower = -self.e_band

    def advance(self, t: float, h: float) -> None:
        x = self._measured()
        y_d, y_d_dot = self.y_d, self.y_d_dot
        af = list(self._filters)
        if self._filters_pending:  # the filters start at the virtual controls of the first inputs
            _, _, _, af, _, _ = self._law(x, y_d, y_d_dot, af, self._theta, self._phi, self._r, True)
        n_sub = max(self.n_substeps, math.ceil(5.0 * h / self.tau - 1e-9))
        dt = h / n_sub
        f = self._derivatives
        th, ph, r = self._theta, self._phi, self._r
        try:
            af, th, ph, r = self._rk4(f, x, y_d, y_d_dot, af, th, ph, r, n_sub, dt)
            finite = all(math.isfinite(v) for v in (*af, th, ph, r))
        except (OverflowError, ValueError):
            finite = False
        if not finite:
            raise EstimatorEscapeError(
                f"{self.name}: the controller states became non-finite during the step [{t:.9g}, {t + h:.9g}] s "
                f"from theta_hat = {self._theta:.6g}, phi_hat = {self._phi:.6g}, r = {self._r:.6g} (finite escape "
                f"of the adaptive laws, e.g. under an actuator fault outside the LOE + bias model; set the "
                f"safeguards theta_hat_max, phi_hat_max and u_limit); the states are kept at the start of the step")
        self._filters, self._theta, self._phi, self._r = af, th, ph, r
        self._filters_pending = False

    def _rk4(self, f, x, y_d, y_d_dot, af, th, ph, r, n_sub, dt):
        half = 0.5 * dt
        sixth = dt / 6.0
        for _ in range(n_sub):
            a1, t1, p1, r1 = f(x, y_d, y_d_dot, af, th, ph, r)
            a2, t2, p2, r2 = f(x, y_d, y_d_dot, [v + half * d for v, d in zip(af, a1)],
                               th + half * t1, ph + half * p1, r + half * r1)
            a3, t3, p3, r3 = f(x, y_d, y_d_dot, [v + half * d for v, d in zip(af, a2)],
                               th + half * t2, ph + half * p2, r + half * r2)
            a4, t4, p4, r4 = f(x, y_d, y_d_dot, [v + dt * d for v, d in zip(af, a3)],
                               th + dt * t3, ph + dt * p3, r + dt * r3)
            af = [v + sixth * (d1 + 2.0 * d2 + 2.0 * d3 + d4) for v, d1, d2, d3, d4 in zip(af, a1, a2, a3, a4)]
            th += sixth * (t1 + 2.0 * t2 + 2.0 * t3 + t4)
            ph += sixth * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
            r += sixth * (r1 + 2.0 * r2 + 2.0 * r3 + r4)
            if self.theta_hat_max > 0.0 and th > self.theta_hat_max:
                th = self.theta_hat_max
            if self.phi_hat_max > 0.0 and ph > self.phi_hat_max:
                ph = self.phi_hat_max
        return af, th, ph, r


def make_ft_fuzzy_dsc_controller(order: int, state_inputs: Sequence[Tuple[str, str, str, float]],
                                 class_name: str, control_unit: str = "",
                                 defaults: Optional[Mapping[str, Any]] = None) -> type:
    """A block class of the order-``order`` controller (see :func:`ft_fuzzy_dsc_declarations`)."""
    parameters, inputs, outputs, states = ft_fuzzy_dsc_declarations(order, state_inputs, control_unit, defaults)
    namespace = {
        "__module__": __name__,
        "__doc__": f"Order-{order} finite-time adaptive fuzzy DSC fault-tolerant controller.",
        "description": (f"Finite-time adaptive fuzzy dynamic-surface fault-tolerant controller of order {order} "
                        f"(two shared adaptive scalars, DSC filters, dynamic signal); the command u is a "
                        f"direct-feedthrough output of the reference and the measured states."),
        "order": order,
        "state_input_names": tuple(name for name, _, _, _ in state_inputs),
        "parameters": parameters, "inputs": inputs, "outputs": outputs, "states": states,
        "default_experiment": Experiment(0.0, 30.0, 1e-3),
    }
    return type(class_name, (FtFuzzyDscController,), namespace)


#: Spec §5.7 case-1 values: the defaults of the arm controller.
ARM_CASE1_DEFAULTS = dict(k1=4.0, k2=12.0, l1=1.0, l2=1.0, beta=0.8, a1=1.0, a2=0.5, tau=0.010,
                          gamma_theta=10.0, sigma_theta=0.05, gamma_phi=1.0, sigma_phi=0.05, nu1=0.05, nu2=0.05,
                          c_r=0.8, rho_min=0.5, theta_hat0=0.5, phi_hat0=0.1, r0=0.5)

_ARM_PARAMETERS, _ARM_INPUTS, _ARM_OUTPUTS, _ARM_STATES = ft_fuzzy_dsc_declarations(
    2, (("q_meas", "rad", "measured link angle q", 0.0),
        ("q_dot_meas", "rad/s", "measured angular velocity q'", 0.0)),
    control_unit="N.m", defaults=ARM_CASE1_DEFAULTS)


class ArmFtFuzzyController(FtFuzzyDscController):
    """The order-2 controller of the one-link arm: ``x_1 = q_meas``, ``x_2 = q_dot_meas``, ``u`` in N m.

    Outputs: ``u``; ``s1 = q - y_d``, ``s2 = q' - alpha1_f``; ``alpha1``, ``alpha1_f``; the estimates
    ``theta_hat``, ``phi_hat``; the dynamic signal ``r_dyn``; ``sts1``, ``sts2``; the error band
    ``band_upper``/``band_lower``. The controller does not know the arm's parameters or the fault.
    """

    description = ("Finite-time adaptive fuzzy dynamic-surface fault-tolerant controller for a one-link arm "
                   "(order 2): error surfaces s1 = q - y_d and s2 = q' - alpha1_f, a first-order DSC filter, a "
                   "normalised Gaussian fuzzy basis, two shared adaptive scalars theta_hat and phi_hat with "
                   "sigma-modification, and a dynamic signal r for the unmodeled dynamics. The torque u = "
                   "-ubar / rho_min is a direct-feedthrough output of y_d, y_d', q and q'.")
    order = 2
    state_input_names = ("q_meas", "q_dot_meas")
    parameters = _ARM_PARAMETERS
    inputs = _ARM_INPUTS
    outputs = _ARM_OUTPUTS
    states = _ARM_STATES
    default_experiment = Experiment(0.0, 30.0, 1e-3)
