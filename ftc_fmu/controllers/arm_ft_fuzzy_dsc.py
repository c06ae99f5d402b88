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
:meth:`~FtFuzzyDscController.kernel_advance` by classical RK4 with the inputs held over the step, in
``max(n_substeps, ceil(5 h / tau))`` sub-steps (spec §6: the sub-step is at most ``tau / 5``).
"""

from __future__ import annotations

from typing import Any, ClassVar, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.errors import FtcFmuError
from ..core.integrators import substep_count
from ..core.kernels import KernelBlock
from ..core.ops import FLOAT_OPS
from .arm_fuzzy_basis import DEFAULT_CENTERS, fuzzy_basis_sts, sum_left_to_right


class EstimatorEscapeError(FtcFmuError, ArithmeticError):
    """The controller's states became non-finite (finite escape of the adaptive laws)."""


#: Generic defaults of the per-step parameters (used for steps the defaults mapping leaves out).
_STEP_DEFAULTS = {"k": 1.0, "l": 1.0, "a": 1.0, "nu": 0.05}


def _sig(ops: Any, v: Any, p: Any) -> Any:
    """``|v|^p sign(v)``, 0 at 0 (``sign(v) |v|^p``: the same value as ``v ** p`` or ``-((-v) ** p)``)."""
    return ops.sign(v) * ops.pow(ops.abs(v), p)


class _Gains(NamedTuple):
    """Per-step constants of the law from the parameters: ``k_i + 1/2``, ``l_i``, ``1 / (2 a_i^2)``,
    ``1 / nu_i`` (lists over the steps) and the power ``2 beta - 1``."""

    kk: List[Any]
    ll: List[Any]
    fuzzy_gain: List[Any]
    inv_nu: List[Any]
    power: Any


class _Names(NamedTuple):
    """Attribute names of an order-``n`` controller, per step (i = 1..n) or per filter (i = 1..n-1)."""

    k: Tuple[str, ...]
    l: Tuple[str, ...]
    a: Tuple[str, ...]
    nu: Tuple[str, ...]
    s: Tuple[str, ...]
    sts: Tuple[str, ...]
    alpha: Tuple[str, ...]
    alpha_f: Tuple[str, ...]
    filters: Tuple[str, ...]

    @classmethod
    def of_order(cls, n: int) -> "_Names":
        steps, filters = range(1, n + 1), range(1, n)
        return cls(k=tuple(f"k{i}" for i in steps), l=tuple(f"l{i}" for i in steps),
                   a=tuple(f"a{i}" for i in steps), nu=tuple(f"nu{i}" for i in steps),
                   s=tuple(f"s{i}" for i in steps), sts=tuple(f"sts{i}" for i in steps),
                   alpha=tuple(f"alpha{i}" for i in filters), alpha_f=tuple(f"alpha{i}_f" for i in filters),
                   filters=tuple(f"_filter{i}" for i in filters))


class _Law(NamedTuple):
    """The law at one point: ``ubar_n``; per step ``s_i``, ``S_i^T S_i``, ``tanh(s_i / nu_i)``; per
    filter (i < n) the virtual control ``alpha_i``, the filter value used and its rate."""

    ubar: Any
    s: List[Any]
    sts: List[Any]
    tanh_terms: List[Any]
    alpha: List[Any]
    used: List[Any]
    rates: List[Any]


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


class FtFuzzyDscController(KernelBlock):
    """Order-``n`` finite-time adaptive fuzzy DSC fault-tolerant controller (see the module docstring).

    Subclasses set :attr:`order`, :attr:`state_input_names` and the declarations returned by
    :func:`ft_fuzzy_dsc_declarations`; the kernel states follow from the order: the filter states
    ``_filter1.._filter{n-1}`` (alpha_{i,f}), ``_theta``, ``_phi``, ``_r`` and ``_filters_pending``
    (true until the first step: the filters then start at the virtual controls of the first inputs).
    """

    order: ClassVar[int] = 0
    state_input_names: ClassVar[Tuple[str, ...]] = ()
    #: attribute names of the order's ports and filter states (built once per class)
    _names: ClassVar[_Names] = _Names.of_order(0)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._names = _Names.of_order(cls.order)
        cls.kernel_states = (*cls._names.filters, "_theta", "_phi", "_r", "_filters_pending")

    # ------------------------------------------------------------------ states
    @property
    def _filters(self) -> List[float]:
        """The filter states ``alpha_{i,f}``, i = 1..n-1 (a Python convenience over ``_filter<i>``)."""
        return list(self._filter_states())

    @_filters.setter
    def _filters(self, values: Sequence[float]) -> None:
        for name, value in zip(self._names.filters, values):
            setattr(self, name, value)

    def _filter_states(self) -> Tuple[Any, ...]:
        return tuple(getattr(self, name) for name in self._names.filters)

    def kernel_init(self, ops) -> None:
        for name in self._names.filters:
            setattr(self, name, 0.0)  # set from alpha_i at the first evaluation
        self._theta = self.theta_hat0
        self._phi = self.phi_hat0
        self._r = self.r0
        self._filters_pending = True

    # ------------------------------------------------------------------ the control law
    def _measured(self) -> List[Any]:
        return [getattr(self, name) for name in self.state_input_names]

    def _gains(self) -> _Gains:
        """The per-step constants from the (tunable) parameters, at every kernel call."""
        names = self._names
        return _Gains([getattr(self, name) + 0.5 for name in names.k],
                      [getattr(self, name) for name in names.l],
                      [0.5 / getattr(self, name) ** 2 for name in names.a],
                      [1.0 / getattr(self, name) for name in names.nu],
                      2.0 * self.beta - 1.0)

    def _law(self, ops: Any, gains: _Gains, x: Sequence[Any], y_d: Any, y_d_dot: Any, filters: Sequence[Any],
             theta: Any, phi: Any, r: Any, start_filters: Any) -> _Law:
        """Evaluate the law at the given inputs and states.

        With ``start_filters`` (a flag, possibly traced) the filters are taken equal to the virtual
        controls (their values at the start).
        """
        n = self.order
        width = self.fuzzy_width
        tau = self.tau
        s: List[Any] = []
        sts: List[Any] = []
        tanh_terms: List[Any] = []
        alpha: List[Any] = []
        used: List[Any] = []
        rates: List[Any] = []
        ubar = 0.0
        for i in range(n):
            if i == 0:
                si = x[0] - y_d
                z = (x[0], y_d, y_d_dot, r)
            else:
                si = x[i] - used[i - 1]
                z = (*x[:i + 1], used[i - 1], rates[i - 1], r)
            stsi = fuzzy_basis_sts(ops, z, DEFAULT_CENTERS, width)
            tanh_i = ops.tanh(si * gains.inv_nu[i])
            ubar = (gains.kk[i] * si + gains.ll[i] * _sig(ops, si, gains.power)
                    + theta * gains.fuzzy_gain[i] * si * stsi + phi * tanh_i)
            s.append(si)
            sts.append(stsi)
            tanh_terms.append(tanh_i)
            if i < n - 1:
                alpha_i = -ubar
                used_i = ops.where(start_filters, alpha_i, filters[i])
                alpha.append(alpha_i)
                used.append(used_i)
                rates.append((alpha_i - used_i) / tau)
        return _Law(ubar, s, sts, tanh_terms, alpha, used, rates)

    def _command(self, ops: Any, ubar: Any) -> Any:
        """``u = -ubar / rho_min``, clipped to ``[-u_limit, u_limit]`` when ``u_limit > 0``; refused if not finite."""
        u = -ubar / self.rho_min
        limit = self.u_limit
        u = ops.where(limit > 0.0, ops.min(ops.max(u, -limit), limit), u)
        ops.require(ops.isfinite(u),
                    self.name + ": the command u is not finite at t = {:.9g} s (theta_hat = {:.6g}, "
                    "phi_hat = {:.6g}: finite escape of the adaptive laws, e.g. under an actuator fault "
                    "outside the LOE + bias model; set the safeguards theta_hat_max, phi_hat_max and u_limit)",
                    self.time, self._theta, self._phi, error=EstimatorEscapeError)
        return u

    def _derivatives(self, ops: Any, gains: _Gains, x: Sequence[Any], y_d: Any, y_d_dot: Any,
                     filters: Sequence[Any], theta: Any, phi: Any, r: Any,
                     start_filters: Any = False) -> Tuple[Tuple[Any, ...], Any, Any, Any]:
        """``(filter_rates, theta_hat', phi_hat', r')`` at the given inputs and states."""
        law = self._law(ops, gains, x, y_d, y_d_dot, filters, theta, phi, r, start_filters)
        theta_rate = self.gamma_theta * sum_left_to_right(
            [si * si * stsi * gi for si, stsi, gi in zip(law.s, law.sts, gains.fuzzy_gain)]) \
            - self.sigma_theta * theta
        phi_rate = self.gamma_phi * sum_left_to_right([si * ti for si, ti in zip(law.s, law.tanh_terms)]) \
            - self.sigma_phi * phi
        theta_max, phi_max = self.theta_hat_max, self.phi_hat_max
        theta_rate = ops.where(ops.logical_and(ops.logical_and(theta_max > 0.0, theta >= theta_max), theta_rate > 0.0),
                               0.0, theta_rate)
        phi_rate = ops.where(ops.logical_and(ops.logical_and(phi_max > 0.0, phi >= phi_max), phi_rate > 0.0),
                             0.0, phi_rate)
        x1 = x[0]
        x1_sq = x1 * x1
        r_rate = -self.c_r * r + self.r_gain * x1_sq * x1_sq + self.r_offset
        return tuple(law.rates), theta_rate, phi_rate, r_rate

    def state_derivatives(self) -> Dict[str, float]:
        """The states' time derivatives at the current inputs and states, by state name.

        Keys: ``alpha<i>_f`` (i < n), ``theta_hat``, ``phi_hat``, ``r_dyn``. Before the first step
        the filters are taken at their start value ``alpha_i``, so their rates are 0.
        """
        rates, theta_rate, phi_rate, r_rate = self._derivatives(
            FLOAT_OPS, self._gains(), self._measured(), self.y_d, self.y_d_dot, self._filter_states(),
            self._theta, self._phi, self._r, self._filters_pending)
        result = {f"alpha{i + 1}_f": rate for i, rate in enumerate(rates)}
        result.update(theta_hat=theta_rate, phi_hat=phi_rate, r_dyn=r_rate)
        return result

    # ------------------------------------------------------------------ kernels
    def kernel_outputs(self, ops) -> None:
        law = self._law(ops, self._gains(), self._measured(), self.y_d, self.y_d_dot, self._filter_states(),
                        self._theta, self._phi, self._r, self._filters_pending)
        self.u = self._command(ops, law.ubar)
        names = self._names
        for i in range(self.order):
            setattr(self, names.s[i], law.s[i])
            setattr(self, names.sts[i], law.sts[i])
        for i in range(self.order - 1):
            setattr(self, names.alpha[i], law.alpha[i])
            setattr(self, names.alpha_f[i], law.used[i])
        self.theta_hat = self._theta
        self.phi_hat = self._phi
        self.r_dyn = self._r
        self.band_upper = self.e_band
        self.band_lower = -self.e_band

    def kernel_advance(self, ops, t: float, h: float) -> None:
        """Classical RK4 of the states in ``max(n_substeps, ceil(5 h / tau))`` sub-steps, inputs held."""
        gains = self._gains()
        x = self._measured()
        y_d, y_d_dot = self.y_d, self.y_d_dot
        stored = self._filter_states()
        theta, phi, r = self._theta, self._phi, self._r

        def started_filters() -> Tuple[Any, ...]:  # the filters start at the virtual controls of the first inputs
            return tuple(self._law(ops, gains, x, y_d, y_d_dot, stored, theta, phi, r, True).used)

        filters = ops.cond(self._filters_pending, started_filters, lambda: stored)
        n_sub = ops.max(self.n_substeps, substep_count(ops, 5.0 * h / self.tau, self.name, h))
        dt = h / n_sub
        half = 0.5 * dt
        sixth = dt / 6.0
        n_filters = self.order - 1
        theta_max, phi_max = self.theta_hat_max, self.phi_hat_max

        def f(af, th, ph, rr):
            return self._derivatives(ops, gains, x, y_d, y_d_dot, af, th, ph, rr)

        def substep(j, *state):
            af, th, ph, rr = state[:n_filters], state[n_filters], state[n_filters + 1], state[n_filters + 2]
            a1, t1, p1, r1 = f(af, th, ph, rr)
            a2, t2, p2, r2 = f([v + half * d for v, d in zip(af, a1)], th + half * t1, ph + half * p1, rr + half * r1)
            a3, t3, p3, r3 = f([v + half * d for v, d in zip(af, a2)], th + half * t2, ph + half * p2, rr + half * r2)
            a4, t4, p4, r4 = f([v + dt * d for v, d in zip(af, a3)], th + dt * t3, ph + dt * p3, rr + dt * r3)
            af = [v + sixth * (d1 + 2.0 * d2 + 2.0 * d3 + d4) for v, d1, d2, d3, d4 in zip(af, a1, a2, a3, a4)]
            th = th + sixth * (t1 + 2.0 * t2 + 2.0 * t3 + t4)
            ph = ph + sixth * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
            rr = rr + sixth * (r1 + 2.0 * r2 + 2.0 * r3 + r4)
            th = ops.where(ops.logical_and(theta_max > 0.0, th > theta_max), theta_max, th)
            ph = ops.where(ops.logical_and(phi_max > 0.0, ph > phi_max), phi_max, ph)
            return (*af, th, ph, rr)

        *filters, theta, phi, r = ops.fold(n_sub, substep, (*filters, theta, phi, r))
        new_states = (*filters, theta, phi, r)
        finite = ops.isfinite(new_states[0])
        for value in new_states[1:]:
            finite = ops.logical_and(finite, ops.isfinite(value))
        ops.require(finite, self.name + ": the controller states became non-finite during the step "
                    "[{:.9g}, {:.9g}] s from theta_hat = {:.6g}, phi_hat = {:.6g}, r = {:.6g} (finite escape "
                    "of the adaptive laws, e.g. under an actuator fault outside the LOE + bias model; set the "
                    "safeguards theta_hat_max, phi_hat_max and u_limit); the states are kept at the start of "
                    "the step", t, t + h, self._theta, self._phi, self._r, error=EstimatorEscapeError)
        for name, value in zip(self._names.filters, filters):
            setattr(self, name, value)
        self._theta = theta
        self._phi = phi
        self._r = r
        self._filters_pending = False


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
