"""Third-order odd-power plant with unmodeled dynamics (Example 2 of spec ``high_order_deadzone.md``).

Spec §2.2 (terms, powers and signs taken as printed; ``-varsigma`` reconstructed)::

    x_1' = sin(x_1) + (0.8 + 0.5 x_1^2) x_2^3 + 0.1 varsigma x_1 sin(x_2 t)
    x_2' = x_3 cos(x_2) + (1 + 0.4 sin x_3) x_3^3 + 0.1 varsigma cos(0.5 x_2 t)
    x_3' = x_3 sin^2(x_2) + f^3 + 0.1 varsigma sin(x_3)
    varsigma' = -varsigma + 0.5 x_1^4 sin(x_3 t)
    y = x_1

``f`` is the actuator output (the dead zone's ``D(u)``), held over each communication step; the
state is integrated by fixed-step RK4 with ``n_substeps`` sub-steps. Every output is a state
output (no direct feedthrough).
"""

from __future__ import annotations

import math
from typing import List, Sequence, Tuple

from ..core import Block, Experiment, Input, Output, Parameter, State
from .hosys_rk4 import check_escape

#: The paper's actuator dead zone (spec §4, Example 2: u-dependent slopes
#: ``h_l(u) = 0.8 + 0.2 sin u``, ``h_r(u) = 0.75 + 0.2 cos u``), as the per-channel parameters of
#: the fault library's ``dead_zone`` effect (``ftc_fmu.faults``; add the channel suffix ``_<i>``).
ACTUATOR_DEAD_ZONE = dict(h_l0=0.8, h_l_sin=0.2, h_r0=0.75, h_r_cos=0.2, b_l=-0.7, b_r=0.5)


class HighOrderPlant3(Block):
    """Example 2's plant ``x_i' = f_i + g_i x_{i+1}^3 + delta_i(varsigma)`` with ``x_4 = f``."""

    description = ("Third-order strict-feedback plant with cubic powers p = (3, 3, 3) and an unmodeled dynamic "
                   "state varsigma (Mei et al. 2022, Example 2); input f is the actuator output, integrated with "
                   "fixed-step RK4, f held over the step. All outputs are state outputs.")
    parameters = (
        Parameter("x_1_0", 0.5, "1", "initial x_1", min=-1e6, max=1e6),
        Parameter("x_2_0", 0.0, "1", "initial x_2", min=-1e6, max=1e6),
        Parameter("x_3_0", 0.0, "1", "initial x_3", min=-1e6, max=1e6),
        Parameter("varsigma_0", 0.1, "1", "initial unmodeled dynamic state varsigma", min=-1e6, max=1e6),
        Parameter("n_substeps", 10, "", "RK4 sub-steps per communication step", kind=int, min=1, max=100000),
    )
    inputs = (Input("f", 0.0, "1", "actuator output D(u) entering x_3' as f^3"),)
    outputs = (
        Output("x_1", "1", "state x_1"),
        Output("x_2", "1", "state x_2"),
        Output("x_3", "1", "state x_3"),
        Output("varsigma", "1", "unmodeled dynamic state varsigma"),
        Output("y", "1", "plant output y = x_1"),
    )
    states = (State("state", "1", "[x_1, x_2, x_3, varsigma], RK4"),)
    default_experiment = Experiment(0.0, 40.0, 1e-3)

    def initialize(self) -> None:
        self.state = [float(self.x_1_0), float(self.x_2_0), float(self.x_3_0), float(self.varsigma_0)]

    def _rhs(self, t: float, s: Sequence[float]) -> List[float]:
        """``d[x_1, x_2, x_3, varsigma]/dt`` at time ``t`` (s) with the held input ``f``."""
        return list(self._derivatives(t, *s))

    def _derivatives(self, t: float, x1: float, x2: float, x3: float, vs: float) -> Tuple[float, float, float, float]:
        sin_x2 = math.sin(x2)
        f = self.f
        x1_sq = x1 * x1
        return (
            math.sin(x1) + (0.8 + 0.5 * x1_sq) * x2 * x2 * x2 + 0.1 * vs * x1 * math.sin(x2 * t),
            x3 * math.cos(x2) + (1.0 + 0.4 * math.sin(x3)) * x3 * x3 * x3 + 0.1 * vs * math.cos(0.5 * x2 * t),
            x3 * sin_x2 * sin_x2 + f * f * f + 0.1 * vs * math.sin(x3),
            -vs + 0.5 * x1_sq * x1_sq * math.sin(x3 * t),
        )

    def update_outputs(self) -> None:
        x1, x2, x3, vs = self.state
        self.x_1 = x1
        self.x_2 = x2
        self.x_3 = x3
        self.varsigma = vs
        self.y = x1

    def advance(self, t: float, h: float) -> None:
        try:
            state = self._integrate(t, h)
        except (OverflowError, ValueError) as exc:
            check_escape(self.name, t, h, self.state, cause=exc)
        check_escape(self.name, t, h, self.state, state)
        self.state = state

    def _integrate(self, t: float, h: float) -> List[float]:
        """The state at ``t + h`` (RK4, ``n_substeps`` sub-steps, ``f`` held)."""
        # The scheme of ftc_fmu.plants.hosys_rk4.rk4_floats, written out for the four states
        # (the plant's RK4 is most of the cost of a 1e-3 s communication step).
        n = self.n_substeps
        dt = h / n
        half = 0.5 * dt
        sixth = dt / 6.0
        rhs = self._derivatives
        a, b, c, d = self.state
        for i in range(n):
            ti = t + i * dt
            a1, b1, c1, d1 = rhs(ti, a, b, c, d)
            a2, b2, c2, d2 = rhs(ti + half, a + half * a1, b + half * b1, c + half * c1, d + half * d1)
            a3, b3, c3, d3 = rhs(ti + half, a + half * a2, b + half * b2, c + half * c2, d + half * d2)
            a4, b4, c4, d4 = rhs(ti + dt, a + dt * a3, b + dt * b3, c + dt * c3, d + dt * d3)
            a = a + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            b = b + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            c = c + sixth * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
            d = d + sixth * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
        return [a, b, c, d]
