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

from typing import Any, List, Sequence, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import ContinuousState, KernelBlock
from ..core.ops import FLOAT_OPS
from .hosys_rk4 import check_escape, require_finite, rk4_floats

#: The paper's actuator dead zone (spec §4, Example 2: u-dependent slopes
#: ``h_l(u) = 0.8 + 0.2 sin u``, ``h_r(u) = 0.75 + 0.2 cos u``), as the per-channel parameters of
#: the fault library's ``dead_zone`` effect (``ftc_fmu.faults``; add the channel suffix ``_<i>``).
ACTUATOR_DEAD_ZONE = dict(h_l0=0.8, h_l_sin=0.2, h_r0=0.75, h_r_cos=0.2, b_l=-0.7, b_r=0.5)


class HighOrderPlant3(KernelBlock):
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

    kernel_states = ("state_x_1", "state_x_2", "state_x_3", "state_varsigma")
    continuous_states = tuple(ContinuousState(name, "1", "1/s", name[len("state_"):]) for name in kernel_states)

    @property
    def state(self) -> List[float]:
        """``[x_1, x_2, x_3, varsigma]`` (the kernel states)."""
        return [self.state_x_1, self.state_x_2, self.state_x_3, self.state_varsigma]

    def kernel_init(self, ops: Any) -> None:
        self.state_x_1 = self.x_1_0
        self.state_x_2 = self.x_2_0
        self.state_x_3 = self.x_3_0
        self.state_varsigma = self.varsigma_0

    def derivatives(self, ops: Any, t: float, s: Sequence[float]) -> Tuple[float, float, float, float]:
        """``d[x_1, x_2, x_3, varsigma]/dt`` at time ``t`` (s) and state ``s`` with the held input ``f``."""
        x1, x2, x3, vs = s
        sin_x2 = ops.sin(x2)
        f = self.f
        x1_sq = x1 * x1
        return (
            ops.sin(x1) + (0.8 + 0.5 * x1_sq) * x2 * x2 * x2 + 0.1 * vs * x1 * ops.sin(x2 * t),
            x3 * ops.cos(x2) + (1.0 + 0.4 * ops.sin(x3)) * x3 * x3 * x3 + 0.1 * vs * ops.cos(0.5 * x2 * t),
            x3 * sin_x2 * sin_x2 + f * f * f + 0.1 * vs * ops.sin(x3),
            -vs + 0.5 * x1_sq * x1_sq * ops.sin(x3 * t),
        )

    def kernel_substeps(self, ops: Any, h: Any) -> Any:
        return self.n_substeps

    def kernel_derivatives(self, ops: Any, t: Any, x: Sequence[Any]) -> Tuple[Any, Any, Any, Any]:
        """:meth:`derivatives`: the right-hand side of the co-simulation step and of Model Exchange."""
        return self.derivatives(ops, t, x)

    def _rhs(self, t: float, s: Sequence[float]) -> List[float]:
        """:meth:`derivatives` on floats, as a list (tests, :func:`~ftc_fmu.plants.hosys_rk4.rk4_floats`)."""
        return list(self.derivatives(FLOAT_OPS, t, s))

    def kernel_outputs(self, ops: Any) -> None:
        x1 = self.state_x_1
        self.x_1 = x1
        self.x_2 = self.state_x_2
        self.x_3 = self.state_x_3
        self.varsigma = self.state_varsigma
        self.y = x1

    def kernel_advance(self, ops: Any, t: float, h: float) -> None:
        """RK4 over ``[t, t + h]``, ``n_substeps`` sub-steps, ``f`` held; a non-finite result is refused."""
        before = self.state
        after = rk4_floats(lambda ti, s: self.kernel_derivatives(ops, ti, s), t, before, h,
                           self.kernel_substeps(ops, h), ops)
        require_finite(ops, self.name, t, h, before, after)
        self.state_x_1, self.state_x_2, self.state_x_3, self.state_varsigma = after

    def advance(self, t: float, h: float) -> None:
        before = self.state
        try:
            self.compiled_advance(t, h)
        except (OverflowError, ValueError) as exc:  # math.sin(inf) in Python; a NaN in C, refused at the end
            check_escape(self.name, t, h, before, cause=exc)
