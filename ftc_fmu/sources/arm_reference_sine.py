"""Sine reference with its first two time derivatives (spec ``pure_feedback_arm.md`` §3, §6.1).

    y_d(t)      = A sin(w t + phase) + offset
    y_d'(t)     = A w cos(w t + phase)
    y_d''(t)    = -A w^2 sin(w t + phase)
"""

from __future__ import annotations

from ..core import Experiment, Output, Parameter
from ..core.kernels import KernelBlock


class SineReference(KernelBlock):
    """A sine reference trajectory and its analytic derivatives, evaluated at the block's time.

    All outputs are state outputs (functions of time only); the block has no internal state.
    """

    description = ("Sine reference y_d = A sin(w t + phase) + offset with its analytic derivatives y_d' and "
                   "y_d'' (state outputs, functions of time only).")
    parameters = (
        Parameter("amplitude", 1.0, "rad", "amplitude A", min=-1e6, max=1e6),
        Parameter("omega", 1.0, "rad/s", "angular frequency w", min=0.0, max=1e6),
        Parameter("phase", 0.0, "rad", "phase at t = 0", min=-1e3, max=1e3),
        Parameter("offset", 0.0, "rad", "constant offset", min=-1e6, max=1e6),
    )
    outputs = (
        Output("y_d", "rad", "reference y_d(t)"),
        Output("y_d_dot", "rad/s", "first derivative of the reference"),
        Output("y_d_ddot", "rad/s2", "second derivative of the reference"),
    )
    default_experiment = Experiment(0.0, 30.0, 1e-3)

    def kernel_outputs(self, ops) -> None:
        angle = self.omega * self.time + self.phase
        sine = ops.sin(angle)
        self.y_d = self.amplitude * sine + self.offset
        self.y_d_dot = self.amplitude * self.omega * ops.cos(angle)
        self.y_d_ddot = -self.amplitude * self.omega * self.omega * sine
