"""Backstepping control laws for q second-order channels with faulty velocity sensors.

Spec ``sensor_fault_mimo.md`` §5 (Khebbache et al. 2015). Every channel i has measurements
y_i1 (position, exact) and y_i2 (velocity, possibly faulty), a reference y_id with derivatives
y_id', y_id'', and a nominal model x_i2' = f_i(y) + g_i(y) u_i evaluated on the measurements.

Baseline BSMC (eqs. (10)-(22))::

    e1 = y1 - y_d,   x2d = y_d' - c1 e1,   e2 = y2 - x2d
    u  = [y_d'' - e1 - c2 e2 - c1 (-c1 e1 + e2) - f - k sat(e2 / Phi)] / g

AB-AFTC (eqs. (23)-(31)) with the estimators in the integrated form (49)::

    fs_hat    = fs_hat_0    - alpha1 beta1 (y1 - y1(0)) + I1
    Delta_hat = Delta_hat_0 + alpha2 beta2 (y2 - y2(0)) + I2
    e1 = y1 - y_d,   y2d = y_d' + fs_hat - c1 e1,   e2 = y2 - y2d
    u  = [y_d'' - e1 - c2 e2 - c1 (-c1 e1 + e2) - alpha1 (e1 + c1 e2) - f - Delta_hat] / g
    L1 = alpha1 beta1 (y2 - fs_hat) - alpha1 (e1 + c1 e2)
    L2 = -alpha2 beta2 (f + g u + Delta_hat) + alpha2 e2
    I1 += h L1,  I2 += h L2           (forward Euler in doStep, from the values at t_k)

y1(0), y2(0) are latched at the first communication point. The division guard replaces g by
sign(g) g_min when |g| < g_min; u is clipped to [-u_limit, u_limit] (off by default).

This module holds the per-channel laws and two generic multi-channel blocks
(:class:`BsmcController`, :class:`AbAftcController`); a plant family adds its nominal model
(:meth:`BacksteppingController.nominal_model`) and declares its ports with the helpers below.
"""

from __future__ import annotations

from typing import Any, ClassVar, List, NamedTuple, Sequence, Tuple

from ..core import Input, Output, Parameter, State
from ..core.kernels import KernelBlock


class ChannelNames(NamedTuple):
    """The port and parameter names of one channel (``suffix`` "" for a single-channel plant)."""

    y1: str
    y2: str
    ref: str
    ref_dot: str
    ref_ddot: str
    u: str
    e1: str
    e2: str
    y2_des: str
    fs_hat: str
    delta_hat: str
    c1: str
    c2: str
    alpha1: str
    beta1: str
    alpha2: str
    beta2: str
    fs_hat_0: str
    delta_hat_0: str
    k_smc: str
    phi_bl: str
    u_limit: str


def channel_names(suffix: str) -> ChannelNames:
    """Names of channel ``suffix`` (e.g. ``"_phi"``): ``y1_meas_phi``, ``u_phi``, ``c1_phi``, ..."""
    return ChannelNames(*(f"{base}{suffix}" for base in (
        "y1_meas", "y2_meas", "y_ref", "y_ref_dot", "y_ref_ddot", "u", "e1", "e2", "y2_des", "fs_hat",
        "delta_hat", "c1", "c2", "alpha1", "beta1", "alpha2", "beta2", "fs_hat_0", "delta_hat_0",
        "k_smc", "phi_bl", "u_limit")))


def saturation(ops: Any, value: float) -> float:
    """sat(v) = v for |v| <= 1, sign(v) otherwise (``ops``: the kernels' math backend)."""
    return ops.where(ops.logical_and(-1.0 <= value, value <= 1.0), value, ops.copysign(1.0, value))


def guarded_gain(ops: Any, g: float, g_min: float) -> float:
    """g, or sign(g) g_min when |g| < g_min (division guard of spec §5.2 step 4)."""
    return ops.where(ops.abs(g) >= g_min, g, ops.copysign(g_min, g))


def bsmc_channel(ops: Any, y1: float, y2: float, y_d: float, y_d_dot: float, y_d_ddot: float, f: float,
                 g: float, c1: float, c2: float, k_smc: float, phi_bl: float, u_limit: float
                 ) -> Tuple[float, float, float, float]:
    """BSMC of one channel: (u, e1, e2, x2d); ``g`` already guarded."""
    e1 = y1 - y_d
    x2d = y_d_dot - c1 * e1
    e2 = y2 - x2d
    v = y_d_ddot - e1 - c2 * e2 - c1 * (-c1 * e1 + e2) - f - k_smc * saturation(ops, e2 / phi_bl)
    u = ops.min(ops.max(v / g, -u_limit), u_limit)
    return u, e1, e2, x2d


def aftc_channel(ops: Any, y1: float, y2: float, y_d: float, y_d_dot: float, y_d_ddot: float, f: float,
                 g: float, fs_hat: float, delta_hat: float, c1: float, c2: float, alpha1: float, u_limit: float
                 ) -> Tuple[float, float, float, float]:
    """AB-AFTC law (31) of one channel from the current estimates: (u, e1, e2, y2d)."""
    e1 = y1 - y_d
    y2d = y_d_dot + fs_hat - c1 * e1
    e2 = y2 - y2d
    v = (y_d_ddot - e1 - c2 * e2 - c1 * (-c1 * e1 + e2) - alpha1 * (e1 + c1 * e2) - f - delta_hat)
    u = ops.min(ops.max(v / g, -u_limit), u_limit)
    return u, e1, e2, y2d


def aftc_estimator_rates(y2: float, e1: float, e2: float, u: float, f: float, g: float, fs_hat: float,
                         delta_hat: float, c1: float, alpha1: float, beta1: float, alpha2: float,
                         beta2: float) -> Tuple[float, float]:
    """The integrands (L1, L2) of the integrated estimators (49) (plain arithmetic, traceable)."""
    l1 = alpha1 * beta1 * (y2 - fs_hat) - alpha1 * (e1 + c1 * e2)
    l2 = -alpha2 * beta2 * (f + g * u + delta_hat) + alpha2 * e2
    return l1, l2


# ---------------------------------------------------------------------- port declarations
def channel_inputs(suffix: str, axis_text: str = "") -> Tuple[Input, ...]:
    """Measurement and reference inputs of one channel."""
    n = channel_names(suffix)
    of = f" ({axis_text})" if axis_text else ""
    return (Input(n.y1, 0.0, "rad", f"measured position y1{of} (from the sensor)"),
            Input(n.y2, 0.0, "rad/s", f"measured velocity y2{of} (from the velocity sensor, possibly faulty)"),
            Input(n.ref, 0.0, "rad", f"reference y_d{of}"),
            Input(n.ref_dot, 0.0, "rad/s", f"reference rate y_d'{of}"),
            Input(n.ref_ddot, 0.0, "rad/s2", f"reference acceleration y_d''{of}"))


def channel_outputs(suffix: str, u_unit: str, model_inputs: Sequence[str], adaptive: bool,
                    axis_text: str = "") -> Tuple[Output, ...]:
    """Outputs of one channel with truthful dependencies.

    ``model_inputs`` are the inputs the nominal model f_i, g_i of this channel reads (beyond the
    channel's own measurements); ``adaptive`` is False for the BSMC, whose estimates are 0.
    """
    n = channel_names(suffix)
    of = f" ({axis_text})" if axis_text else ""
    own = (n.y1, n.y2, n.ref, n.ref_dot, n.ref_ddot)
    u_reads = own + tuple(i for i in model_inputs if i not in own)
    e1_reads = (n.y1, n.ref)
    y2d_reads = (n.y1, n.ref, n.ref_dot)
    return (Output(n.u, u_unit, f"control command u{of}", depends_on=u_reads),
            Output(n.e1, "rad", f"tracking error e1 = y1 - y_d{of}", depends_on=e1_reads),
            Output(n.e2, "rad/s", f"second backstepping error e2 = y2 - y2_des{of}",
                   depends_on=(n.y2,) + y2d_reads),
            Output(n.y2_des, "rad/s", f"virtual control (y2d of the AFTC, x2d of the BSMC){of}",
                   depends_on=y2d_reads),
            Output(n.fs_hat, "rad/s", f"estimate of the equivalent sensor fault f_s{of} (0 for the BSMC)",
                   depends_on=(n.y1,) if adaptive else ()),
            Output(n.delta_hat, "rad/s2", f"estimate of the lumped uncertainty Delta{of} (0 for the BSMC)",
                   depends_on=(n.y2,) if adaptive else ()))


def bsmc_parameters(suffix: str, c1: float, c2: float, k_smc: float, phi_bl: float, u_unit: str,
                    axis_text: str = "") -> Tuple[Parameter, ...]:
    """Gains of one BSMC channel."""
    n = channel_names(suffix)
    of = f" ({axis_text})" if axis_text else ""
    return (Parameter(n.c1, c1, "1/s", f"backstepping gain c1{of}", min=1e-9, max=1e6, tunable=True),
            Parameter(n.c2, c2, "1/s", f"backstepping gain c2{of}", min=1e-9, max=1e6, tunable=True),
            Parameter(n.k_smc, k_smc, "rad/s2", f"sliding gain k (> sup|d|){of}", min=0.0, max=1e6,
                      tunable=True),
            Parameter(n.phi_bl, phi_bl, "rad/s", f"boundary-layer width Phi{of}", min=1e-12, max=1e6,
                      tunable=True),
            Parameter(n.u_limit, 1e9, u_unit, f"command saturation |u| <= u_limit{of} (off by default)",
                      min=1e-12, max=1e300))


def aftc_parameters(suffix: str, c1: float, c2: float, alpha1: float, beta1: float, alpha2: float,
                    beta2: float, fs_hat_0: float, delta_hat_0: float, u_unit: str,
                    axis_text: str = "") -> Tuple[Parameter, ...]:
    """Gains and initial estimates of one AB-AFTC channel."""
    n = channel_names(suffix)
    of = f" ({axis_text})" if axis_text else ""
    return (Parameter(n.c1, c1, "1/s", f"backstepping gain c1{of}", min=1e-9, max=1e6, tunable=True),
            Parameter(n.c2, c2, "1/s", f"backstepping gain c2{of}", min=1e-9, max=1e6, tunable=True),
            Parameter(n.alpha1, alpha1, "", f"sensor-fault adaptation gain alpha1{of}", min=0.0, max=1e6,
                      tunable=True),
            Parameter(n.beta1, beta1, "", f"sensor-fault leakage gain beta1{of}", min=0.0, max=1e6,
                      tunable=True),
            Parameter(n.alpha2, alpha2, "", f"uncertainty adaptation gain alpha2{of}", min=0.0, max=1e6,
                      tunable=True),
            Parameter(n.beta2, beta2, "", f"uncertainty leakage gain beta2{of}", min=0.0, max=1e6,
                      tunable=True),
            Parameter(n.fs_hat_0, fs_hat_0, "rad/s", f"initial sensor-fault estimate{of}", min=-1e6, max=1e6),
            Parameter(n.delta_hat_0, delta_hat_0, "rad/s2", f"initial lumped-uncertainty estimate{of}",
                      min=-1e9, max=1e9),
            Parameter(n.u_limit, 1e9, u_unit, f"command saturation |u| <= u_limit{of} (off by default)",
                      min=1e-12, max=1e300))


G_MIN_PARAMETER = Parameter("g_min", 1e-6, "", "division guard: |g| below g_min is replaced by "
                            "sign(g) g_min", min=1e-300, max=1e6)


# ---------------------------------------------------------------------- generic blocks
class EstimatorStateNames(NamedTuple):
    """The kernel-state names of one AB-AFTC channel (``suffix`` "" for a single-channel plant)."""

    integral_1: str
    integral_2: str
    y1_start: str
    y2_start: str


def estimator_state_names(suffix: str) -> EstimatorStateNames:
    """Kernel states of channel ``suffix``: ``estimator_integral_1_phi``, ..., ``estimator_y2_start_phi``."""
    return EstimatorStateNames(*(f"estimator_{base}{suffix}" for base in ("integral_1", "integral_2", "y1_start",
                                                                           "y2_start")))


def aftc_kernel_states(estimator_states: Sequence[EstimatorStateNames]) -> Tuple[str, ...]:
    """Every estimator kernel state of an AB-AFTC with these channels (for its ``kernel_states``)."""
    return tuple(name for names in estimator_states for name in names) + ("estimates_started",)


class BacksteppingController(KernelBlock):
    """Base of the q-channel controllers: channel names and the nominal-model hooks.

    Channels are a class constant: the loops over them below are unrolled when the kernels are
    traced.
    """

    #: The channels' names, in channel order (set by the concrete class).
    channels: ClassVar[Tuple[ChannelNames, ...]] = ()

    def model_init(self, ops: Any) -> None:
        """Set the nominal model's constant kernel states from the parameters (at reset)."""

    def nominal_model(self, ops: Any, y1: Sequence[float], y2: Sequence[float]
                      ) -> Tuple[Sequence[float], Sequence[float]]:
        """(f_i(y), g_i(y)) of every channel at the measurements (rad/s^2, rad/(s^2 unit of u))."""
        raise NotImplementedError

    def _measurements(self) -> Tuple[List[float], List[float]]:
        return [getattr(self, n.y1) for n in self.channels], [getattr(self, n.y2) for n in self.channels]


class BsmcController(BacksteppingController):
    """Baseline backstepping sliding-mode controller (static: no internal state)."""

    def kernel_init(self, ops) -> None:
        self.model_init(ops)

    def kernel_outputs(self, ops) -> None:
        y1s, y2s = self._measurements()
        fs, gs = self.nominal_model(ops, y1s, y2s)
        g_min = self.g_min
        for n, y1, y2, f, g in zip(self.channels, y1s, y2s, fs, gs):
            u, e1, e2, x2d = bsmc_channel(ops, y1, y2, getattr(self, n.ref), getattr(self, n.ref_dot),
                                          getattr(self, n.ref_ddot), f, guarded_gain(ops, g, g_min),
                                          getattr(self, n.c1), getattr(self, n.c2), getattr(self, n.k_smc),
                                          getattr(self, n.phi_bl), getattr(self, n.u_limit))
            setattr(self, n.u, u)
            setattr(self, n.e1, e1)
            setattr(self, n.e2, e2)
            setattr(self, n.y2_des, x2d)
            setattr(self, n.fs_hat, 0.0)
            setattr(self, n.delta_hat, 0.0)


class AbAftcController(BacksteppingController):
    """Adaptive backstepping AFTC with integrated sensor-fault and lumped-uncertainty estimators.

    Per channel the kernel states are the integrals I1, I2 and y1(0), y2(0) (names from
    :func:`estimator_state_names`); ``estimates_started`` is False until the first step latches
    y1(0), y2(0) (before it the measurements themselves stand for them).
    """

    states = (State("integral_1", "rad/s", "I1 per channel: integral of L1"),
              State("integral_2", "rad/s2", "I2 per channel: integral of L2"),
              State("y1_start", "rad", "y1 latched at the first communication point"),
              State("y2_start", "rad/s", "y2 latched at the first communication point"))

    #: The estimator states of each channel, in channel order (set by the concrete class).
    estimator_states: ClassVar[Tuple[EstimatorStateNames, ...]] = ()

    # Python views of the per-channel states (tests, plots): lists in channel order.
    @property
    def integral_1(self) -> List[float]:
        """I1 per channel (rad/s)."""
        return [getattr(self, s.integral_1) for s in self.estimator_states]

    @property
    def integral_2(self) -> List[float]:
        """I2 per channel (rad/s^2)."""
        return [getattr(self, s.integral_2) for s in self.estimator_states]

    @property
    def y1_start(self) -> List[float]:
        """y1 latched at the first communication point per channel (rad); empty before it."""
        return [getattr(self, s.y1_start) for s in self.estimator_states] if self.estimates_started else []

    @property
    def y2_start(self) -> List[float]:
        """y2 latched at the first communication point per channel (rad/s); empty before it."""
        return [getattr(self, s.y2_start) for s in self.estimator_states] if self.estimates_started else []

    def kernel_init(self, ops) -> None:
        self.model_init(ops)
        for s in self.estimator_states:
            setattr(self, s.integral_1, 0.0)
            setattr(self, s.integral_2, 0.0)
            setattr(self, s.y1_start, 0.0)
            setattr(self, s.y2_start, 0.0)
        self.estimates_started = False

    def _evaluate(self, ops) -> List[Tuple[float, ...]]:
        """Per channel: (u, e1, e2, y2d, fs_hat, delta_hat, f, g, y2) at the current inputs."""
        y1s, y2s = self._measurements()
        fs, gs = self.nominal_model(ops, y1s, y2s)
        started = self.estimates_started
        g_min = self.g_min
        rows = []
        for i, (n, s) in enumerate(zip(self.channels, self.estimator_states)):
            y1, y2, f = y1s[i], y2s[i], fs[i]
            g = guarded_gain(ops, gs[i], g_min)
            y1_start = ops.where(started, getattr(self, s.y1_start), y1)
            y2_start = ops.where(started, getattr(self, s.y2_start), y2)
            fs_hat = (getattr(self, n.fs_hat_0) - getattr(self, n.alpha1) * getattr(self, n.beta1) * (y1 - y1_start)
                      + getattr(self, s.integral_1))
            delta_hat = (getattr(self, n.delta_hat_0) + getattr(self, n.alpha2) * getattr(self, n.beta2)
                         * (y2 - y2_start) + getattr(self, s.integral_2))
            u, e1, e2, y2d = aftc_channel(ops, y1, y2, getattr(self, n.ref), getattr(self, n.ref_dot),
                                          getattr(self, n.ref_ddot), f, g, fs_hat, delta_hat, getattr(self, n.c1),
                                          getattr(self, n.c2), getattr(self, n.alpha1), getattr(self, n.u_limit))
            rows.append((u, e1, e2, y2d, fs_hat, delta_hat, f, g, y2))
        return rows

    def kernel_outputs(self, ops) -> None:
        for n, (u, e1, e2, y2d, fs_hat, delta_hat, _f, _g, _y2) in zip(self.channels, self._evaluate(ops)):
            setattr(self, n.u, u)
            setattr(self, n.e1, e1)
            setattr(self, n.e2, e2)
            setattr(self, n.y2_des, y2d)
            setattr(self, n.fs_hat, fs_hat)
            setattr(self, n.delta_hat, delta_hat)

    def kernel_advance(self, ops, t: float, h: float) -> None:
        rows = self._evaluate(ops)
        y1s, y2s = self._measurements()
        started = self.estimates_started
        for n, s, y1, y2_now, (u, e1, e2, _y2d, fs_hat, delta_hat, f, g, y2) in zip(
                self.channels, self.estimator_states, y1s, y2s, rows):
            l1, l2 = aftc_estimator_rates(y2, e1, e2, u, f, g, fs_hat, delta_hat, getattr(self, n.c1),
                                          getattr(self, n.alpha1), getattr(self, n.beta1), getattr(self, n.alpha2),
                                          getattr(self, n.beta2))
            setattr(self, s.y1_start, ops.where(started, getattr(self, s.y1_start), y1))
            setattr(self, s.y2_start, ops.where(started, getattr(self, s.y2_start), y2_now))
            setattr(self, s.integral_1, getattr(self, s.integral_1) + h * l1)
            setattr(self, s.integral_2, getattr(self, s.integral_2) + h * l2)
        self.estimates_started = True
