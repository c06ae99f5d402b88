"""Two coupled inverted-pendulum/cart subsystems with cubic springs (Example 1 of spec ``high_order_deadzone.md``).

Spec §2.1: subsystem i in {1, 2} (j = 3 - i the other one), pendulum angle ``theta_i`` from the
vertical, sliding mass displacement ``z_i``::

    theta_i'' = (g/l) sin theta_i + k_s/(m_pend_i l) (z_i - l sin theta_i)^3 cos theta_i
                + k_i a^2/(m_pend_i l^2) (sin theta_j cos theta_j - sin theta_i cos theta_i)
                + unmodeled_gain varsigma_i
    z_i''     = -(k_w/m_cart_i) z_i - (k_s/m_cart_i) (z_i - l sin theta_i)^3 + f_i/m_cart_i
    varsigma_i' = -varsigma_i + theta_i^2 sin(z_i t)

In strict-feedback form ``x_i = (theta_i, theta_i', z_i, z_i')`` with powers ``(1, 3, 1, 1)``.
``f_i`` (N) is the actuator output (the dead zone's ``D(u_i)``), held over each communication
step; fixed-step RK4 with ``n_substeps`` sub-steps. ``out_of_domain`` latches true once some
``|theta_i| >= pi/2`` at a communication point (the model's control gain ``cos theta_i`` then
changes sign). Every output is a state output.
"""

from __future__ import annotations

import math
from typing import Any, List, Sequence, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import ContinuousState, KernelBlock
from ..core.ops import FLOAT_OPS
from .hosys_rk4 import check_escape, require_finite, rk4_floats

HALF_PI = 0.5 * math.pi

#: The paper's actuator dead zones (spec §4, Example 1: constant slopes, b_l < 0 < b_r, in N), per
#: subsystem, as the per-channel parameters of the fault library's ``dead_zone`` effect
#: (``ftc_fmu.faults``; add the channel suffix ``_<i>``).
ACTUATOR_DEAD_ZONE = {1: dict(h_l0=0.7, h_l_sin=0.0, h_r0=0.8, h_r_cos=0.0, b_l=-0.2, b_r=0.3),
                      2: dict(h_l0=0.8, h_l_sin=0.0, h_r0=0.9, h_r_cos=0.0, b_l=-0.1, b_r=0.1)}


def _outside(ops: Any, theta_1: float, theta_2: float) -> Any:
    """Some ``|theta_i| >= pi/2`` (rad): the model's control gain ``cos theta_i`` is no longer positive."""
    return ops.logical_or(ops.abs(theta_1) >= HALF_PI, ops.abs(theta_2) >= HALF_PI)


class CoupledPendulumCartPlant(KernelBlock):
    """Example 1's plant: two pendulum/cart chains coupled by a spring between the pendulums."""

    description = ("Two inverted pendulums, each tied by a cubic spring to a sliding mass on a linear ground "
                   "spring and joined to each other by a linear spring (Mei et al. 2022, Example 1); inputs f_1, f_2 "
                   "are the forces on the sliding masses. Fixed-step RK4, forces held over the step; state outputs.")
    parameters = (
        Parameter("m_cart_1", 2.0, "kg", "sliding mass of subsystem 1", min=1e-6, max=1e6),
        Parameter("m_cart_2", 2.0, "kg", "sliding mass of subsystem 2", min=1e-6, max=1e6),
        Parameter("m_pend_1", 1.0, "kg", "pendulum mass of subsystem 1", min=1e-6, max=1e6),
        Parameter("m_pend_2", 1.0, "kg", "pendulum mass of subsystem 2", min=1e-6, max=1e6),
        Parameter("k_s", 100.0, "N/m3", "cubic spring constant (pendulum to sliding mass)", min=0.0, max=1e9),
        Parameter("k_w", 50.0, "N/m", "ground spring constant of the sliding masses", min=0.0, max=1e9),
        Parameter("k_i", 50.0, "N/m", "coupling spring constant between the pendulums", min=0.0, max=1e9),
        Parameter("l", 1.0, "m", "pendulum height", min=1e-6, max=1e3),
        Parameter("a", 0.2, "m", "height of the coupling spring", min=0.0, max=1e3),
        Parameter("g", 9.8, "m/s2", "gravitational acceleration", min=0.0, max=100.0),
        Parameter("theta_1_0", 0.5, "rad", "initial pendulum angle theta_1", min=-HALF_PI, max=HALF_PI),
        Parameter("theta_2_0", 0.5, "rad", "initial pendulum angle theta_2", min=-HALF_PI, max=HALF_PI),
        Parameter("omega_1_0", 0.0, "rad/s", "initial pendulum rate theta_1'", min=-1e6, max=1e6),
        Parameter("omega_2_0", 0.0, "rad/s", "initial pendulum rate theta_2'", min=-1e6, max=1e6),
        Parameter("z_1_0", 0.0, "m", "initial displacement z_1 of sliding mass 1", min=-1e6, max=1e6),
        Parameter("z_2_0", 0.0, "m", "initial displacement z_2 of sliding mass 2", min=-1e6, max=1e6),
        Parameter("zdot_1_0", 0.0, "m/s", "initial velocity z_1' of sliding mass 1", min=-1e6, max=1e6),
        Parameter("zdot_2_0", 0.0, "m/s", "initial velocity z_2' of sliding mass 2", min=-1e6, max=1e6),
        Parameter("varsigma_0", 0.02, "1", "initial unmodeled dynamic state varsigma_1 = varsigma_2", min=-1e6, max=1e6),
        Parameter("unmodeled_gain", 0.0, "1/s2", "gain of varsigma_i added to theta_i'' (0: unmodeled dynamics decoupled)",
                  min=-1e6, max=1e6),
        Parameter("n_substeps", 3, "", "RK4 sub-steps per communication step", kind=int, min=1, max=100000),
    )
    inputs = (Input("f_1", 0.0, "N", "actuator force on sliding mass 1"),
              Input("f_2", 0.0, "N", "actuator force on sliding mass 2"))
    outputs = (
        Output("theta_1", "rad", "pendulum angle theta_1 (x_1,1)"),
        Output("theta_2", "rad", "pendulum angle theta_2 (x_2,1)"),
        Output("omega_1", "rad/s", "pendulum rate theta_1' (x_1,2)"),
        Output("omega_2", "rad/s", "pendulum rate theta_2' (x_2,2)"),
        Output("z_1", "m", "sliding mass displacement z_1 (x_1,3)"),
        Output("z_2", "m", "sliding mass displacement z_2 (x_2,3)"),
        Output("zdot_1", "m/s", "sliding mass velocity z_1' (x_1,4)"),
        Output("zdot_2", "m/s", "sliding mass velocity z_2' (x_2,4)"),
        Output("varsigma_1", "1", "unmodeled dynamic state of subsystem 1"),
        Output("varsigma_2", "1", "unmodeled dynamic state of subsystem 2"),
        Output("out_of_domain", "", "true once some |theta_i| >= pi/2 at a communication point (latched)", kind=bool),
    )
    states = (State("state", "rad, rad/s, m, m/s, 1",
                    "[theta_1, omega_1, z_1, zdot_1, varsigma_1, theta_2, omega_2, z_2, zdot_2, varsigma_2], RK4"),
              State("left_domain", "", "latched |theta_i| >= pi/2 flag"))
    default_experiment = Experiment(0.0, 30.0, 1e-4)

    kernel_states = ("state_theta_1", "state_omega_1", "state_z_1", "state_zdot_1", "state_varsigma_1",
                     "state_theta_2", "state_omega_2", "state_z_2", "state_zdot_2", "state_varsigma_2",
                     "left_domain")
    #: The kernel states holding ``state``, in its order.
    _state_names = kernel_states[:10]
    continuous_states = tuple(ContinuousState(name, unit, derivative_unit, name[len("state_"):].replace("_", " "))
                              for name, unit, derivative_unit in zip(
                                  _state_names, ("rad", "rad/s", "m", "m/s", "1") * 2,
                                  ("rad/s", "rad/s2", "m/s", "m/s2", "1/s") * 2))
    event_indicators = ("pi/2 - |theta_1|: out_of_domain latches where it reaches 0",
                        "pi/2 - |theta_2|: out_of_domain latches where it reaches 0")

    @property
    def state(self) -> List[float]:
        """``[theta_1, omega_1, z_1, zdot_1, varsigma_1, theta_2, omega_2, z_2, zdot_2, varsigma_2]``."""
        return [getattr(self, name) for name in self._state_names]

    def kernel_init(self, ops: Any) -> None:
        (self.state_theta_1, self.state_omega_1, self.state_z_1, self.state_zdot_1, self.state_varsigma_1,
         self.state_theta_2, self.state_omega_2, self.state_z_2, self.state_zdot_2, self.state_varsigma_2) = (
            self.theta_1_0, self.omega_1_0, self.z_1_0, self.zdot_1_0, self.varsigma_0,
            self.theta_2_0, self.omega_2_0, self.z_2_0, self.zdot_2_0, self.varsigma_0)
        self.left_domain = _outside(ops, self.theta_1_0, self.theta_2_0)

    def derivatives(self, ops: Any, t: float, s: Sequence[float]) -> Tuple[float, ...]:
        """The time derivative of ``s`` (the order of :attr:`state`) at time ``t`` (s), forces held."""
        th1, w1, z1, v1, vs1, th2, w2, z2, v2, vs2 = s
        l = self.l
        s1, c1 = ops.sin(th1), ops.cos(th1)
        s2, c2 = ops.sin(th2), ops.cos(th2)
        ext1 = z1 - l * s1
        ext2 = z2 - l * s2
        cub1 = self.k_s * ext1 * ext1 * ext1
        cub2 = self.k_s * ext2 * ext2 * ext2
        coupling = self.k_i * self.a * self.a / (l * l) * (s2 * c2 - s1 * c1)  # on pendulum 1; minus on 2
        g_l = self.g / l
        gain = self.unmodeled_gain
        m_p1, m_p2, m_c1, m_c2 = self.m_pend_1, self.m_pend_2, self.m_cart_1, self.m_cart_2
        return (
            w1,
            g_l * s1 + cub1 * c1 / (m_p1 * l) + coupling / m_p1 + gain * vs1,
            v1,
            (-self.k_w * z1 - cub1 + self.f_1) / m_c1,
            -vs1 + th1 * th1 * ops.sin(z1 * t),
            w2,
            g_l * s2 + cub2 * c2 / (m_p2 * l) - coupling / m_p2 + gain * vs2,
            v2,
            (-self.k_w * z2 - cub2 + self.f_2) / m_c2,
            -vs2 + th2 * th2 * ops.sin(z2 * t),
        )

    def kernel_substeps(self, ops: Any, h: Any) -> Any:
        return self.n_substeps

    def kernel_derivatives(self, ops: Any, t: Any, x: Sequence[Any]) -> Tuple[Any, ...]:
        """:meth:`derivatives`: the right-hand side of the co-simulation step and of Model Exchange."""
        return self.derivatives(ops, t, x)

    def kernel_event_indicators(self, ops: Any, t: Any, x: Sequence[Any]) -> Tuple[Any, Any]:
        return (HALF_PI - ops.abs(x[0]), HALF_PI - ops.abs(x[5]))

    def kernel_event_update(self, ops: Any, t: Any) -> None:
        # Model Exchange: latch at the event where some |theta_i| reached pi/2
        self.left_domain = ops.logical_or(self.left_domain, _outside(ops, self.state_theta_1, self.state_theta_2))

    def _rhs(self, t: float, s: Sequence[float]) -> List[float]:
        """:meth:`derivatives` on floats, as a list (tests, :func:`~ftc_fmu.plants.hosys_rk4.rk4_floats`)."""
        return list(self.derivatives(FLOAT_OPS, t, s))

    def kernel_outputs(self, ops: Any) -> None:
        (self.theta_1, self.omega_1, self.z_1, self.zdot_1, self.varsigma_1,
         self.theta_2, self.omega_2, self.z_2, self.zdot_2, self.varsigma_2) = self.state
        self.out_of_domain = self.left_domain

    def kernel_advance(self, ops: Any, t: float, h: float) -> None:
        """RK4 over ``[t, t + h]``, ``n_substeps`` sub-steps, forces held; latch ``left_domain``."""
        before = self.state
        after = rk4_floats(lambda ti, s: self.kernel_derivatives(ops, ti, s), t, before, h,
                           self.kernel_substeps(ops, h), ops)
        require_finite(ops, self.name, t, h, before, after)
        (self.state_theta_1, self.state_omega_1, self.state_z_1, self.state_zdot_1, self.state_varsigma_1,
         self.state_theta_2, self.state_omega_2, self.state_z_2, self.state_zdot_2, self.state_varsigma_2) = after
        self.left_domain = ops.logical_or(self.left_domain, _outside(ops, after[0], after[5]))

    def advance(self, t: float, h: float) -> None:
        before = self.state
        try:
            self.compiled_advance(t, h)
        except (OverflowError, ValueError) as exc:  # math.sin(inf) in Python; a NaN in C, refused at the end
            check_escape(self.name, t, h, before, cause=exc)
