"""Finite-time prescribed-performance adaptive RBF-NN controller for odd-power strict-feedback chains.

Spec ``high_order_deadzone.md`` §5 (Mei et al., Electronics 2022, eqs. (11)-(16), with the gain
floor ``eps_gain`` of the validated sets). For a chain ``x_i' = f_i + g_i x_{i+1}^{p_i} + delta_i``
(``x_{n+1}`` being the dead-zone output) and a reference ``y_d``, with ``v_1 = y_d``, for
i = 1..n::

    e_i     = x_i - v_i
    rho_i   = PPF(t; rho0_i, rhoinf_i, l_i)                  (ftc_fmu.controllers.hosys_ppf)
    xi_i    = e_i / rho_i,  r_i = ln((1 + xi_i) / (1 - xi_i)),  mu_i = 2 / (rho_i (1 - xi_i^2))
    z_i     = [x_1, ..., x_i, psi]
    Phi_i   = sum_j exp(-2 ||z_i - c_ij 1||^2 / sigma^2)      (ftc_fmu.controllers.hosys_rbf)
    v_{i+1} = -k_i (max(theta_hat_i, 0) Phi_i + eps_gain)^(1/p_i) r_i       (i < n)
    u       = -k_n (max(theta_hat_n, 0) Phi_n + eps_gain)^(1/p_n) r_n
    theta_hat_i' = eta_i mu_i (g_low_i k_i^p_i / 2^(p_i - 1) Phi_i r_i^(p_i + 1) - lambda_i theta_hat_i)
    psi'    = -psi + psi_a |x_1|^psi_q + psi_d

``xi`` is clamped to ``(-1 + 1e-15, 1 - 1e-15)`` inside ``r`` and ``mu``. The command and the
errors are direct-feedthrough outputs of ``x`` and ``y_d``; ``theta_hat`` and ``psi`` advance by
explicit Euler over each communication step with the inputs held (``CONVENTIONS.md``). No
derivative of ``y_d``, ``v_i`` or ``rho_i`` is used.

The number of stages ``n`` is structural: :class:`PpfNnController4` (Example 1, one instance per
pendulum/cart subsystem) and :class:`PpfNnController3` (Example 2) share the core
:class:`PpfNnControllerCore`; :func:`ppf_nn_controller_class` makes other stage counts.
"""

from __future__ import annotations

from typing import Any, Dict, List, Sequence, Tuple

from ..core import Block, Experiment, Input, Output, Parameter, State
from .hosys_ppf import barrier, ppf_settling_time, ppf_value
from .hosys_rbf import rbf_centres, rbf_energy

#: Odd integer powers the chain may carry (the root of a negative number is then real).
ODD_POWERS = (1, 3, 5, 7, 9)

#: The validated parameter set of Example 1 (both subsystems use the same gains; spec §5.4).
EXAMPLE1_SUBSYSTEM1 = dict(
    p=(1, 3, 1, 1), k=(1.0, 5.0, 75.0, 6250.0), eta=(1.0, 1.0, 2.0, 1.5), lam=(0.4, 1.0, 1.0, 0.7),
    g_low=(1.0, 1.0, 1.0, 0.5), theta0=(0.2, 0.1, 0.2, 0.1), rho0=(3.0, 20.0, 50.0, 100.0),
    rhoinf=(0.05, 1.0, 0.1, 1.0), l=(2.0, 3.0, 3.0, 3.0), centre_step=(1.0, 0.5, 0.5, 0.5),
    eps_gain=1.0, psi0=0.1, psi_a=1.0, psi_q=2.0, psi_d=0.0)
#: Example 1, subsystem 2 (validated set): differs from subsystem 1 in eta, lambda and theta0.
EXAMPLE1_SUBSYSTEM2 = dict(EXAMPLE1_SUBSYSTEM1, eta=(1.0, 1.0, 0.5, 1.0), lam=(1.0, 1.0, 1.0, 10.0),
                           theta0=(0.01, 0.01, 0.01, 0.01))
#: The validated parameter set of Example 2 (spec §5.4).
EXAMPLE2 = dict(
    p=(3, 3, 3), k=(8.0, 15.0, 18.0), eta=(12.0, 10.0, 8.0), lam=(1.0, 1.0, 1.0),
    g_low=(0.8, 0.6, 1.0), theta0=(0.1, 0.3, 0.5), rho0=(3.5, 8.0, 10.0), rhoinf=(0.35, 0.3, 0.5),
    l=(2.0, 3.0, 1.0), centre_step=(1.0, 0.5, 0.5), eps_gain=0.05, psi0=0.1, psi_a=0.5, psi_q=4.0,
    psi_d=0.2)
#: Example 2 as printed in the paper (rho0_3 = 2 < |e_3(0)|, eps_gain = 0): a known-fail set.
EXAMPLE2_PAPER = dict(EXAMPLE2, rho0=(3.5, 4.5, 2.0), eps_gain=0.0)
#: Example 1 as printed (subsystem 1 gains; the missing stage-4 PPF assumed (100, 0.1, 1)).
EXAMPLE1_PAPER_SUBSYSTEM1 = dict(EXAMPLE1_SUBSYSTEM1, k=(6.0, 20.0, 245.0, 430.0),
                                 rho0=(3.0, 2.0, 4.5, 100.0), rhoinf=(0.05, 0.1, 0.02, 0.1),
                                 l=(2.0, 3.0, 1.0, 1.0), eps_gain=0.0)
#: Example 1 as printed, subsystem 2 (gains (2, 2, 180, 395); PPF as subsystem 1).
EXAMPLE1_PAPER_SUBSYSTEM2 = dict(EXAMPLE1_PAPER_SUBSYSTEM1, k=(2.0, 2.0, 180.0, 395.0), eta=EXAMPLE1_SUBSYSTEM2["eta"],
                                 lam=EXAMPLE1_SUBSYSTEM2["lam"], theta0=EXAMPLE1_SUBSYSTEM2["theta0"])


def parameter_values(values: Dict[str, Any]) -> Dict[str, Any]:
    """Flatten a parameter-set dict (``EXAMPLE2``, ...) into the block's parameter names.

    ``{"k": (8, 15, 18), "psi0": 0.1}`` becomes ``{"k_1": 8, "k_2": 15, "k_3": 18, "psi0": 0.1}``
    (``lam`` maps onto ``lambda_i``).
    """
    flat: Dict[str, Any] = {}
    for key, value in values.items():
        name = "lambda" if key == "lam" else key
        if isinstance(value, (tuple, list)):
            for i, item in enumerate(value, start=1):
                flat[f"{name}_{i}"] = item
        else:
            flat[name] = value
    return flat


def _declarations(n: int, defaults: Dict[str, Any], state_units: Sequence[str], command_unit: str,
                  initial_state: Sequence[float]) -> Tuple[tuple, tuple, tuple, tuple]:
    """Parameters, inputs, outputs and states of an ``n``-stage controller."""
    parameters: List[Parameter] = []
    for i in range(1, n + 1):
        unit = state_units[i - 1]
        parameters += [
            Parameter(f"p_{i}", int(defaults["p"][i - 1]), "", f"odd power p_{i} of stage {i} (x_{i}' has x_{i + 1}^p_{i})",
                      kind=int, choices=ODD_POWERS),
            Parameter(f"k_{i}", float(defaults["k"][i - 1]), "1", f"gain k_{i} of the stage-{i} virtual/actual control",
                      min=0.0, max=1e9),
            Parameter(f"eta_{i}", float(defaults["eta"][i - 1]), "1", f"adaptation rate eta_{i}", min=0.0, max=1e9),
            Parameter(f"lambda_{i}", float(defaults["lam"][i - 1]), "1", f"leakage (sigma-modification) gain lambda_{i}",
                      min=0.0, max=1e9),
            Parameter(f"g_low_{i}", float(defaults["g_low"][i - 1]), "1", f"known lower bound g_low_{i} of the control gain g_{i}",
                      min=1e-12, max=1e9),
            Parameter(f"theta0_{i}", float(defaults["theta0"][i - 1]), "1", f"initial adaptive estimate theta_hat_{i}(0)",
                      min=0.0, max=1e9),
            Parameter(f"rho0_{i}", float(defaults["rho0"][i - 1]), unit, f"initial funnel half-width rho_{i}(0)",
                      min=1e-12, max=1e9),
            Parameter(f"rhoinf_{i}", float(defaults["rhoinf"][i - 1]), unit, f"final funnel half-width rho_{i},inf (reached at T_{i})",
                      min=1e-12, max=1e9),
            Parameter(f"l_{i}", float(defaults["l"][i - 1]), "1/s", f"decay rate l_{i} of the performance function",
                      min=0.0, max=1e3),
            Parameter(f"centre_step_{i}", float(defaults["centre_step"][i - 1]), "1",
                      f"RBF centre spacing of stage {i}: c_{i},j = centre_step_{i} (j - (n_nodes + 1)/2)",
                      min=0.0, max=1e6),
        ]
    parameters += [
        Parameter("n_nodes", 9, "", "number of RBF nodes per stage", kind=int, min=1, max=101),
        Parameter("sigma", 1.0, "1", "RBF node width", min=1e-6, max=1e6),
        Parameter("eps_gain", float(defaults["eps_gain"]), "1",
                  "gain floor eps added to theta_hat Phi inside the p-th root (0 reproduces the paper's law)",
                  min=0.0, max=1e9),
        Parameter("psi0", float(defaults["psi0"]), "1", "initial value of the dynamic signal psi", min=0.0, max=1e9),
        Parameter("psi_a", float(defaults["psi_a"]), "1", "dynamic signal gain psi_a in psi' = -psi + psi_a |x_1|^psi_q + psi_d",
                  min=0.0, max=1e9),
        Parameter("psi_q", float(defaults["psi_q"]), "1", "dynamic signal exponent psi_q", min=0.0, max=20.0),
        Parameter("psi_d", float(defaults["psi_d"]), "1", "dynamic signal offset psi_d", min=0.0, max=1e9),
    ]
    all_inputs = tuple(f"x_{i}" for i in range(1, n + 1)) + ("y_d",)
    inputs = tuple(Input(f"x_{i}", float(initial_state[i - 1]), state_units[i - 1], f"measured plant state x_{i}")
                   for i in range(1, n + 1)) + (Input("y_d", float(initial_state[0]), state_units[0],
                    "reference y_d for x_1 (start value = x_1's, so that every error is 0 at the start values)"),)
    outputs: List[Output] = [Output("u", command_unit, "control command (before the actuator nonlinearity)",
                                    depends_on=all_inputs)]
    for i in range(1, n + 1):
        reads = all_inputs[:i] + ("y_d",) if i < n else all_inputs
        unit = state_units[i - 1]
        outputs += [
            Output(f"e_{i}", unit, f"stage-{i} error e_{i} = x_{i} - v_{i}", depends_on=reads),
            Output(f"rho_{i}", unit, f"prescribed bound rho_{i}(t) on |e_{i}|"),
            Output(f"neg_rho_{i}", unit, f"lower prescribed bound -rho_{i}(t) (for plots and violation metrics)"),
            Output(f"xi_{i}", "1", f"normalised error xi_{i} = e_{i}/rho_{i} (|xi_{i}| < 1 inside the funnel)",
                   depends_on=reads),
            Output(f"theta_hat_{i}", "1", f"adaptive estimate theta_hat_{i}"),
            Output(f"settling_time_{i}", "s", f"designed settling time T_{i} = (rho0_{i} - rhoinf_{i})^(1 + l_{i})"),
            Output(f"ppf_settled_{i}", "1", f"1 from T_{i} on (rho_{i} = rhoinf_{i}), 0 before: marks T_{i} in plots"),
        ]
    for i in range(2, n + 1):
        outputs.append(Output(f"v_{i}", state_units[i - 1], f"virtual control v_{i} (the stage-{i} reference)",
                              depends_on=all_inputs[:i - 1] + ("y_d",)))
    outputs += [
        Output("psi", "1", "dynamic signal psi bounding the unmodeled dynamics"),
        Output("funnel_violation", "", "number of communication points so far at which some |xi_i| >= 1",
               depends_on=all_inputs, kind=int),
    ]
    states = (State("theta_hat", "1", f"adaptive estimates theta_hat_1..{n} (explicit Euler)"),
              State("psi", "1", "dynamic signal (explicit Euler)"),
              State("violations", "", "communication points with |xi_i| >= 1 before the current one"))
    return tuple(parameters), inputs, tuple(outputs), states


class PpfNnControllerCore(Block):
    """The n-stage finite-time PPF adaptive RBF-NN controller (see the module docstring).

    Subclasses fix :attr:`n_stages` and declare the ports with :func:`_declarations` (see
    :func:`ppf_nn_controller_class`).
    """

    description = ("n-stage finite-time prescribed-performance adaptive RBF-NN controller for odd-power "
                   "strict-feedback plants (Mei et al. 2022): log-barrier errors in shrinking funnels rho_i(t), "
                   "one adaptive scalar per stage, a dynamic signal for the unmodeled dynamics. u, e_i, xi_i, "
                   "v_i read the measured state and y_d directly; theta_hat_i and psi advance by explicit Euler.")
    n_stages = 0
    #: Output attribute names by kind (``{"e": ("e_1", ...), ...}``), set per stage count.
    _output_names: Dict[str, Tuple[str, ...]] = {}
    #: ``("x_1", ..., "x_n", "y_d")``.
    _input_names: Tuple[str, ...] = ()

    def check_parameters(self) -> None:
        for i in range(1, self.n_stages + 1):
            rho0, rhoinf = getattr(self, f"rho0_{i}"), getattr(self, f"rhoinf_{i}")
            if not rho0 > rhoinf:
                raise self.parameter_error(
                    f"rho0_{i} = {rho0:g} must exceed rhoinf_{i} = {rhoinf:g} (the funnel shrinks from rho0 to rhoinf)")

    def set_parameter(self, name: str, value: Any) -> None:
        super().set_parameter(name, value)
        self._memo_key = None

    def initialize(self) -> None:
        n = self.n_stages
        self._p = [getattr(self, f"p_{i}") for i in range(1, n + 1)]
        self._k = [getattr(self, f"k_{i}") for i in range(1, n + 1)]
        self._inv_p = [1.0 / p for p in self._p]
        self._rho0 = [getattr(self, f"rho0_{i}") for i in range(1, n + 1)]
        self._rhoinf = [getattr(self, f"rhoinf_{i}") for i in range(1, n + 1)]
        self._l = [getattr(self, f"l_{i}") for i in range(1, n + 1)]
        self._settling = [ppf_settling_time(r0, ri, l) for r0, ri, l in zip(self._rho0, self._rhoinf, self._l)]
        self._centres = [rbf_centres(self.n_nodes, getattr(self, f"centre_step_{i}")) for i in range(1, n + 1)]
        # theta_hat_i' = eta_i mu_i (adapt_gain_i Phi_i r_i^(p_i+1) - lambda_i theta_hat_i)
        self._eta = [getattr(self, f"eta_{i}") for i in range(1, n + 1)]
        self._lam = [getattr(self, f"lambda_{i}") for i in range(1, n + 1)]
        self._adapt_gain = [getattr(self, f"g_low_{i}") * self._k[i - 1] ** self._p[i - 1] / 2.0 ** (self._p[i - 1] - 1)
                            for i in range(1, n + 1)]
        self.theta_hat = [float(getattr(self, f"theta0_{i}")) for i in range(1, n + 1)]
        self.psi = float(self.psi0)
        self.violations = 0
        self._memo_key = None
        self._memo: Dict[str, Any] = {}

    # ------------------------------------------------------------------ the law
    def evaluate(self) -> Dict[str, Any]:
        """Every stage quantity at the current time, inputs and state (memoised; no side effects on outputs).

        Returns a dict with lists ``e, rho, xi, r, mu, phi, v`` (``v[0] = y_d``), the command
        ``u`` and ``violated`` (some ``|xi_i| >= 1``).
        """
        values = self.__dict__
        key = (self.time, *[values[name] for name in self._input_names], *self.theta_hat, self.psi)
        if key == self._memo_key:
            return self._memo
        n = self.n_stages
        t = self.time
        x = key[1:n + 1]
        sigma = self.sigma
        eps = self.eps_gain
        e, rho, xi, r, mu, phi, v = [], [], [], [], [], [], [key[n + 1]]
        violated = False
        z = [self.psi]
        for i in range(n):
            z.insert(i, x[i])  # z_i = [x_1, ..., x_i, psi]
            rho_i = ppf_value(t, self._rho0[i], self._rhoinf[i], self._l[i], self._settling[i])
            e_i = x[i] - v[i]
            xi_i, r_i, mu_i, bad = barrier(e_i, rho_i)
            violated = violated or bad
            phi_i = rbf_energy(z, self._centres[i], sigma)
            theta = self.theta_hat[i]
            gain = (max(theta, 0.0) * phi_i + eps) ** self._inv_p[i]
            v.append(-self._k[i] * gain * r_i)
            e.append(e_i)
            rho.append(rho_i)
            xi.append(xi_i)
            r.append(r_i)
            mu.append(mu_i)
            phi.append(phi_i)
        self._memo = {"e": e, "rho": rho, "xi": xi, "r": r, "mu": mu, "phi": phi, "v": v, "u": v[n],
                      "violated": violated}
        self._memo_key = key
        return self._memo

    def update_outputs(self) -> None:
        q = self.evaluate()
        names = self._output_names
        values = self.__dict__
        rho = q["rho"]
        t = self.time
        values.update(zip(names["e"], q["e"]))
        values.update(zip(names["rho"], rho))
        values.update(zip(names["neg_rho"], [-r for r in rho]))
        values.update(zip(names["xi"], q["xi"]))
        values.update(zip(names["theta_hat"], self.theta_hat))
        values.update(zip(names["settling_time"], self._settling))
        values.update(zip(names["ppf_settled"], [1.0 if t >= T else 0.0 for T in self._settling]))
        values.update(zip(names["v"], q["v"][1:-1]))
        self.u = q["u"]
        self.funnel_violation = self.violations + (1 if q["violated"] else 0)

    def advance(self, t: float, h: float) -> None:
        q = self.evaluate()
        if q["violated"]:
            self.violations += 1
        theta = self.theta_hat
        phi, r, mu = q["phi"], q["r"], q["mu"]
        for i in range(self.n_stages):
            rate = self._eta[i] * mu[i] * (self._adapt_gain[i] * phi[i] * r[i] ** (self._p[i] + 1)
                                           - self._lam[i] * theta[i])
            theta[i] = theta[i] + h * rate
        self.psi = self.psi + h * (-self.psi + self.psi_a * abs(self.x_1) ** self.psi_q + self.psi_d)
        self._memo_key = None


def ppf_nn_controller_class(n: int, defaults: Dict[str, Any], state_units: Sequence[str], command_unit: str,
                            initial_state: Sequence[float], class_name: str, experiment: Experiment) -> type:
    """A :class:`PpfNnControllerCore` subclass with ``n`` stages.

    Parameters
    ----------
    n : int
        Number of stages (plant order).
    defaults : dict
        Default parameter set in the form of :data:`EXAMPLE2` (tuples of length ``n``).
    state_units : sequence of str
        Units of ``x_1..x_n`` (also of ``e_i``, ``rho_i``, ``rho0_i``, ``rhoinf_i``).
    command_unit : str
        Unit of ``u``.
    initial_state : sequence of float
        Start values of the inputs ``x_1..x_n`` (the plant's initial state).
    class_name : str
        Name of the new class (also the block name used in error messages).
    experiment : Experiment
        Default experiment of the block.
    """
    parameters, inputs, outputs, states = _declarations(n, defaults, state_units, command_unit, initial_state)
    output_names = {kind: tuple(f"{kind}_{i}" for i in range(1, n + 1))
                    for kind in ("e", "rho", "neg_rho", "xi", "theta_hat", "settling_time", "ppf_settled")}
    output_names["v"] = tuple(f"v_{i}" for i in range(2, n + 1))
    namespace = {"n_stages": n, "_output_names": output_names,
                 "_input_names": tuple(f"x_{i}" for i in range(1, n + 1)) + ("y_d",), "parameters": parameters, "inputs": inputs, "outputs": outputs, "states": states,
                 "default_experiment": experiment, "__module__": __name__,
                 "description": PpfNnControllerCore.description.replace("n-stage", f"{n}-stage")}
    return type(class_name, (PpfNnControllerCore,), namespace)


#: Example 1 (coupled pendulum/cart subsystems, p = (1, 3, 1, 1)): one instance per subsystem.
#: Defaults: the validated set of subsystem 1, the spec's horizon and step (30 s, 1e-4 s). The
#: input start values (x = the plant's initial state, y_d = x_1's) make every error zero, so the
#: open-loop default run stays finite; in a closed loop the inputs are set before the first read.
PpfNnController4 = ppf_nn_controller_class(
    4, EXAMPLE1_SUBSYSTEM1, ("rad", "rad/s", "m", "m/s"), "N", (0.5, 0.0, 0.0, 0.0), "PpfNnController4",
    Experiment(0.0, 30.0, 1e-4))
#: Example 2 (third-order plant, p = (3, 3, 3)); defaults: the validated set, 40 s at 1e-3 s.
PpfNnController3 = ppf_nn_controller_class(
    3, EXAMPLE2, ("1", "1", "1"), "1", (0.5, 0.0, 0.0), "PpfNnController3", Experiment(0.0, 40.0, 1e-3))
