"""Two-tone reference ``y_d(t) = a_1 sin(w_1 t + phi_1) + a_2 cos(w_2 t + phi_2)``.

Spec ``high_order_deadzone.md`` §3 and §6.1: every reference of the two examples fits this form,

* Example 1, subsystem 1: ``(a_1, w_1, phi_1, a_2, w_2, phi_2) = (1, 1.5, pi/6, 0.5, 0.8, 0)``
  (``y_d1 = sin(1.5 t + pi/6) + 0.5 cos(0.8 t)``, the defaults);
* Example 1, subsystem 2: ``(0.45, 0.7, 0, 1, 1.8, pi/4)``;
* Example 2: ``(0, 0, 0, 1, 0.5, 0)`` (``y_d = cos(0.5 t)``).
"""

from __future__ import annotations

import math

from typing import Any

from ..core import Experiment, Output, Parameter
from ..core.kernels import KernelBlock
from ..core.ops import FLOAT_OPS

#: Parameter sets of the three references (spec §3).
EXAMPLE1_SUBSYSTEM1 = dict(a_1=1.0, w_1=1.5, phi_1=math.pi / 6.0, a_2=0.5, w_2=0.8, phi_2=0.0)
EXAMPLE1_SUBSYSTEM2 = dict(a_1=0.45, w_1=0.7, phi_1=0.0, a_2=1.0, w_2=1.8, phi_2=math.pi / 4.0)
EXAMPLE2 = dict(a_1=0.0, w_1=0.0, phi_1=0.0, a_2=1.0, w_2=0.5, phi_2=0.0)


class TwoToneReference(KernelBlock):
    """``y_d = a_1 sin(w_1 t + phi_1) + a_2 cos(w_2 t + phi_2)`` and its derivative ``y_d_dot``.

    Both outputs are functions of time only (state outputs). ``y_d_dot`` is for logging: the
    controller of spec §5 does not use it.
    """

    description = ("Two-tone reference y_d = a_1 sin(w_1 t + phi_1) + a_2 cos(w_2 t + phi_2) and its time "
                   "derivative (high-order dead-zone system, spec section 3). Outputs depend on time only.")
    parameters = (
        Parameter("a_1", EXAMPLE1_SUBSYSTEM1["a_1"], "", "amplitude of the sine tone (output units)", min=-1e9, max=1e9),
        Parameter("w_1", EXAMPLE1_SUBSYSTEM1["w_1"], "rad/s", "angular frequency of the sine tone", min=0.0, max=1e6),
        Parameter("phi_1", EXAMPLE1_SUBSYSTEM1["phi_1"], "rad", "phase of the sine tone", min=-1e3, max=1e3),
        Parameter("a_2", EXAMPLE1_SUBSYSTEM1["a_2"], "", "amplitude of the cosine tone (output units)", min=-1e9, max=1e9),
        Parameter("w_2", EXAMPLE1_SUBSYSTEM1["w_2"], "rad/s", "angular frequency of the cosine tone", min=0.0, max=1e6),
        Parameter("phi_2", EXAMPLE1_SUBSYSTEM1["phi_2"], "rad", "phase of the cosine tone", min=-1e3, max=1e3),
    )
    outputs = (
        Output("y_d", "", "reference y_d(t) (rad in Example 1, dimensionless in Example 2)"),
        Output("y_d_dot", "1/s", "time derivative of y_d (output units per second; logging only)"),
    )
    default_experiment = Experiment(0.0, 30.0, 1e-4)

    def value_at(self, t: float, ops: Any = FLOAT_OPS) -> float:
        """``y_d(t)`` (output units) at time ``t`` (s); ``ops``: the kernels' math backend (default: floats)."""
        return self.a_1 * ops.sin(self.w_1 * t + self.phi_1) + self.a_2 * ops.cos(self.w_2 * t + self.phi_2)

    def derivative_at(self, t: float, ops: Any = FLOAT_OPS) -> float:
        """``dy_d/dt`` (output units per second) at time ``t`` (s); ``ops`` as in :meth:`value_at`."""
        return (self.a_1 * self.w_1 * ops.cos(self.w_1 * t + self.phi_1)
                - self.a_2 * self.w_2 * ops.sin(self.w_2 * t + self.phi_2))

    def kernel_outputs(self, ops: Any) -> None:
        self.y_d = self.value_at(self.time, ops)
        self.y_d_dot = self.derivative_at(self.time, ops)
