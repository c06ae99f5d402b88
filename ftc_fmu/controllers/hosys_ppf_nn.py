"""Finite-time prescribed-performance adaptive RBF-NN controller for odd-power strict-feedback chains.

Spec ``high_order_deadzone.md`` §5 (Mei et al., Electronics 2022, eqs. (11)-(16), with the gain
floor ``eps_gain`` of the validated sets). For a chain ``x_i' = f_i + g_i x_{i+1}^{p_i} + delta_i``
(``x_{n+1}`` being the dead-zone output) and a reference ``y_d``, with ``v_1 = y_d``, for
i = 1..n::

    e_i     = x_i - v_i
    rho_i   = PPF(t; rho0_i, rhoinf_i, l_i)                  (ftc_fmu.controllers.hosys_ppf)
    xi_i    = e_i / rho_i,  r_i = ln((1 + xi_i) / (1 - xi_i)),  mu_i = 2 / (rho_i (1 - xi_i^2))
    z_i     = [x_1, ..., x_i, psi]
    Phi_i   = sum_j exp(-2 ||z_i - c_ij 1||^2 / sigma^2)      (ftc_fmu.controllers.rbf)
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

from collections.abc import Sequence
from typing import Any, Dict, List, NamedTuple, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import KernelBlock
from .hosys_ppf import barrier, ppf_scale, ppf_settling_time, ppf_value_scaled
from .rbf import rbf_energy_grid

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


class StageValues(NamedTuple):
    """One stage of the law at the current time, inputs and states (see the module docstring)."""

    e: Any  #: error e_i = x_i - v_i (state units)
    rho: Any  #: funnel half-width rho_i(t) (state units)
    xi: Any  #: normalised error e_i / rho_i
    r: Any  #: log barrier r_i (clamped xi)
    mu: Any  #: barrier gain mu_i (1/state units)
    phi: Any  #: squared RBF basis norm Phi_i
    v_next: Any  #: v_{i+1}, the next stage's reference (the command u at the last stage)


class EstimateView(Sequence):
    """``theta_hat_1..n`` as a list-like view of a controller's kernel states (item assignment writes through).

    For tests and scripts (``block.theta_hat[2] = -1e-3``); the kernels read the states themselves.
    """

    def __init__(self, block: "PpfNnControllerCore") -> None:
        self._block = block

    def __len__(self) -> int:
        return self._block.n_stages

    def __getitem__(self, index: Any) -> Any:
        names = self._block._state_names["estimate"]
        if isinstance(index, slice):
            return [getattr(self._block, name) for name in names[index]]
        return getattr(self._block, names[index])

    def __setitem__(self, index: int, value: float) -> None:
        setattr(self._block, self._block._state_names["estimate"][index], float(value))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    def __repr__(self) -> str:
        return repr(list(self))


class PpfNnControllerCore(KernelBlock):
    """The n-stage finite-time PPF adaptive RBF-NN controller (see the module docstring).

    Subclasses fix :attr:`n_stages` and declare the ports and kernel states with
    :func:`_declarations` and :func:`_kernel_state_names` (see :func:`ppf_nn_controller_class`).
    Per stage ``i`` the kernel states are the estimate ``estimate_i`` (``theta_hat_i``) and
    constants computed once from the parameters in :meth:`kernel_init`: the settling time
    ``settling_i`` (s), the PPF scale ``ppf_scale_i = (rho0_i - rhoinf_i)^l_i``, the root exponent
    ``root_exponent_i = 1/p_i`` and the adaptation gain ``adaptation_gain_i = g_low_i k_i^p_i /
    2^(p_i - 1)``; then the dynamic signal ``dynamic_signal`` (``psi``) and the violation count
    ``violations``.
    """

    description = ("n-stage finite-time prescribed-performance adaptive RBF-NN controller for odd-power "
                   "strict-feedback plants (Mei et al. 2022): log-barrier errors in shrinking funnels rho_i(t), "
                   "one adaptive scalar per stage, a dynamic signal for the unmodeled dynamics. u, e_i, xi_i, "
                   "v_i read the measured state and y_d directly; theta_hat_i and psi advance by explicit Euler.")
    n_stages = 0
    #: Kernel state names by kind, one per stage (``{"estimate": ("estimate_1", ...), ...}``).
    _state_names: Dict[str, Tuple[str, ...]] = {}

    @property
    def theta_hat(self) -> EstimateView:
        """The adaptive estimates ``theta_hat_1..n`` (a list-like view; assigning an item sets the estimate)."""
        return EstimateView(self)

    def kernel_check(self, ops: Any) -> None:
        for i in range(1, self.n_stages + 1):
            rho0, rhoinf = getattr(self, f"rho0_{i}"), getattr(self, f"rhoinf_{i}")
            ops.require(rho0 > rhoinf,
                        f"rho0_{i} = {{:g}} must exceed rhoinf_{i} = {{:g}} (the funnel shrinks from rho0 to rhoinf)",
                        rho0, rhoinf)

    def kernel_init(self, ops: Any) -> None:
        for i in range(1, self.n_stages + 1):
            p, k = getattr(self, f"p_{i}"), getattr(self, f"k_{i}")
            rho0, rhoinf, l = getattr(self, f"rho0_{i}"), getattr(self, f"rhoinf_{i}"), getattr(self, f"l_{i}")
            setattr(self, f"settling_{i}", ppf_settling_time(rho0, rhoinf, l, ops))
            setattr(self, f"ppf_scale_{i}", ppf_scale(rho0, rhoinf, l, ops))
            setattr(self, f"root_exponent_{i}", 1.0 / p)
            # theta_hat_i' = eta_i mu_i (adaptation_gain_i Phi_i r_i^(p_i+1) - lambda_i theta_hat_i)
            setattr(self, f"adaptation_gain_{i}", getattr(self, f"g_low_{i}") * ops.pow(k, p) / ops.pow(2.0, p - 1))
            setattr(self, f"estimate_{i}", getattr(self, f"theta0_{i}"))
        self.dynamic_signal = self.psi0
        self.violations = 0

    # ------------------------------------------------------------------ the law
    def stage_values(self, ops: Any) -> Tuple[List[StageValues], Any]:
        """Every stage at :attr:`time` with the current inputs and states, and whether some ``|xi_i| >= 1``.

        Both kernels evaluate the law at the block's time (in :meth:`kernel_advance` it equals the
        communication point ``t``).
        """
        t = self.time
        psi = self.dynamic_signal
        reference = self.y_d  # v_1
        states: List[Any] = []  # x_1..x_i
        stages: List[StageValues] = []
        violated: Any = False
        for i in range(1, self.n_stages + 1):
            x = getattr(self, f"x_{i}")
            states.append(x)
            rho = ppf_value_scaled(t, getattr(self, f"rhoinf_{i}"), getattr(self, f"l_{i}"),
                                   getattr(self, f"settling_{i}"), getattr(self, f"ppf_scale_{i}"), ops)
            e = x - reference
            xi, r, mu, outside = barrier(e, rho, ops)
            violated = ops.logical_or(violated, outside)
            phi = rbf_energy_grid([*states, psi], self.n_nodes, getattr(self, f"centre_step_{i}"), self.sigma, ops)
            theta = getattr(self, f"estimate_{i}")
            gain = ops.pow(ops.max(theta, 0.0) * phi + self.eps_gain, getattr(self, f"root_exponent_{i}"))
            reference = -getattr(self, f"k_{i}") * gain * r
            stages.append(StageValues(e, rho, xi, r, mu, phi, reference))
        return stages, violated

    def kernel_outputs(self, ops: Any) -> None:
        stages, violated = self.stage_values(ops)
        t = self.time
        n = self.n_stages
        for i, stage in enumerate(stages, start=1):
            settling = getattr(self, f"settling_{i}")
            setattr(self, f"e_{i}", stage.e)
            setattr(self, f"rho_{i}", stage.rho)
            setattr(self, f"neg_rho_{i}", -stage.rho)
            setattr(self, f"xi_{i}", stage.xi)
            setattr(self, f"theta_hat_{i}", getattr(self, f"estimate_{i}"))
            setattr(self, f"settling_time_{i}", settling)
            setattr(self, f"ppf_settled_{i}", ops.where(t >= settling, 1.0, 0.0))
            if i < n:
                setattr(self, f"v_{i + 1}", stage.v_next)
        self.u = stages[-1].v_next
        self.psi = self.dynamic_signal
        self.funnel_violation = self.violations + ops.where(violated, 1, 0)

    def kernel_advance(self, ops: Any, t: float, h: float) -> None:
        """Explicit Euler over ``[t, t + h]`` of the estimates and the dynamic signal, inputs held."""
        stages, violated = self.stage_values(ops)
        self.violations = self.violations + ops.where(violated, 1, 0)
        for i, stage in enumerate(stages, start=1):
            theta = getattr(self, f"estimate_{i}")
            rate = getattr(self, f"eta_{i}") * stage.mu * (
                getattr(self, f"adaptation_gain_{i}") * stage.phi * ops.pow(stage.r, getattr(self, f"p_{i}") + 1)
                - getattr(self, f"lambda_{i}") * theta)
            setattr(self, f"estimate_{i}", theta + h * rate)
        psi = self.dynamic_signal
        self.dynamic_signal = psi + h * (-psi + self.psi_a * ops.pow(ops.abs(self.x_1), self.psi_q) + self.psi_d)


def _kernel_state_names(n: int) -> Dict[str, Tuple[str, ...]]:
    """The per-stage kernel state names of an ``n``-stage controller, by kind."""
    return {kind: tuple(f"{kind}_{i}" for i in range(1, n + 1))
            for kind in ("estimate", "settling", "ppf_scale", "root_exponent", "adaptation_gain")}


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
    state_names = _kernel_state_names(n)
    namespace = {"n_stages": n, "_state_names": state_names,
                 "kernel_states": (*(name for names in state_names.values() for name in names),
                                   "dynamic_signal", "violations"),
                 "parameters": parameters, "inputs": inputs, "outputs": outputs, "states": states,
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
