"""Cart-pole inverted pendulum, angle subsystem only (spec ``sensor_fault_mimo.md`` §2.2, eq. (50)).

    den(x1) = m l cos^2(x1) - (4/3)(m_c + m) l                       (always < 0)
    f(x)    = (m l x2^2 cos(x1) sin(x1) - (m_c + m) g sin(x1)) / den(x1)
    g(x)    = s cos(x1) / den(x1),   s = +1 as printed (g_convention 0), -1 textbook (1)
    x1' = x2
    x2' = f(x) + g(x) u + d

x1 = theta (rad, pole angle from the upright vertical), x2 = theta_dot (rad/s), u the cart force
(N), d an additive disturbance on theta_ddot (rad/s^2). The same ``f``/``g`` are the nominal model
of the pendulum controllers (evaluated there on the measured state).
"""

from __future__ import annotations

import math
from typing import Any, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.integrators import rk4_ops, substep_count
from ..core.kernels import ContinuousState, KernelBlock

#: Integer codes of the sign convention of the input gain g(x).
G_AS_PRINTED, G_TEXTBOOK = 0, 1


def pendulum_drift_and_gain(ops: Any, x1: float, x2: float, m_cart: float, m_pole: float, l_pole: float,
                            g_acc: float, g_convention: int) -> Tuple[float, float]:
    """The drift f(x) (rad/s^2) and input gain g(x) (rad/(N s^2)) of eq. (50).

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernels' math backend (``FLOAT_OPS`` in Python).
    x1, x2 : float
        Pole angle (rad) and angular rate (rad/s).
    m_cart, m_pole : float
        Cart and pole masses (kg).
    l_pole : float
        Pole half-length (m).
    g_acc : float
        Gravitational acceleration (m/s^2).
    g_convention : int
        0: g as printed in the paper (g < 0 near upright); 1: textbook sign (g > 0).
    """
    c = ops.cos(x1)
    s = ops.sin(x1)
    m_total = m_cart + m_pole
    den = m_pole * l_pole * c * c - (4.0 / 3.0) * m_total * l_pole
    f = (m_pole * l_pole * x2 * x2 * c * s - m_total * g_acc * s) / den
    g = c / den
    return f, ops.where(g_convention == G_AS_PRINTED, g, -g)


class MimoPendulumPlant(KernelBlock):
    """Cart-pole pendulum angle dynamics, eq. (50) of the paper, integrated by classic RK4.

    The force ``u`` and the disturbance ``d`` are held over each communication step; the step is
    split into ``ceil(h / max_substep)`` equal RK4 sub-steps. Outputs are the true states.
    """

    description = ("Inverted pendulum on a cart (angle subsystem, Khebbache et al., 2015, eq (50)): "
                   "theta'' = f(theta, theta') + g(theta) u + d, RK4 with the inputs held over the "
                   "step. Outputs the true pole angle and rate (state outputs).")
    parameters = (
        Parameter("m_cart", 1.0, "kg", "cart mass m_c", min=1e-6, max=1e6),
        Parameter("m_pole", 0.1, "kg", "pole mass m", min=1e-6, max=1e6),
        Parameter("l_pole", 0.5, "m", "pole half-length l", min=1e-6, max=1e3),
        Parameter("g_acc", 9.8, "m/s2", "gravitational acceleration", min=0.0, max=100.0),
        Parameter("g_convention", G_AS_PRINTED, "", "sign of the input gain g(x): 0 as printed "
                  "(g < 0 near upright), 1 textbook (g > 0); must equal the controller's",
                  kind=int, choices=(G_AS_PRINTED, G_TEXTBOOK)),
        Parameter("theta_0", -0.5, "rad", "initial pole angle", min=-math.pi, max=math.pi),
        Parameter("theta_dot_0", 0.0, "rad/s", "initial pole angular rate", min=-1e3, max=1e3),
        Parameter("max_substep", 1e-3, "s", "longest RK4 sub-step; n_sub = ceil(h / max_substep)",
                  min=1e-7, max=1.0),
    )
    inputs = (
        Input("u", 0.0, "N", "force on the cart (held over the step)"),
        Input("d", 0.0, "rad/s2", "additive disturbance on theta_ddot (held over the step)"),
    )
    outputs = (
        Output("theta", "rad", "pole angle x1 from the upright vertical"),
        Output("theta_dot", "rad/s", "pole angular rate x2"),
    )
    states = (State("x1", "rad", "pole angle"), State("x2", "rad/s", "pole angular rate"))
    default_experiment = Experiment(0.0, 20.0, 1e-3)

    kernel_states = ("x1", "x2")
    continuous_states = (ContinuousState("x1", "rad", "rad/s", "pole angle"),
                         ContinuousState("x2", "rad/s", "rad/s2", "pole angular rate"))

    def kernel_init(self, ops) -> None:
        self.x1 = self.theta_0
        self.x2 = self.theta_dot_0

    def derivative(self, ops, x1: float, x2: float, u: float, d: float) -> Tuple[float, float]:
        """(x1', x2') at state (x1, x2) (rad, rad/s) with force ``u`` (N) and disturbance ``d``."""
        f, g = pendulum_drift_and_gain(ops, x1, x2, self.m_cart, self.m_pole, self.l_pole, self.g_acc,
                                       self.g_convention)
        return x2, f + g * u + d

    def kernel_outputs(self, ops) -> None:
        self.theta = self.x1
        self.theta_dot = self.x2

    def kernel_derivatives(self, ops, t, x):
        """(x1', x2') with the force ``u`` and the disturbance ``d`` at their present values."""
        return self.derivative(ops, x[0], x[1], self.u, self.d)

    def kernel_substeps(self, ops, h):
        return substep_count(ops, h / self.max_substep, self.name, h)

    def kernel_advance(self, ops, t: float, h: float) -> None:
        n_sub = self.kernel_substeps(ops, h)
        u, d = self.u, self.d
        self.x1, self.x2 = rk4_ops(lambda ti, x: self.derivative(ops, x[0], x[1], u, d), t, (self.x1, self.x2), h,
                                   n_sub, ops)
