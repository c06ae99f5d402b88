"""Sinusoidal reference with its first two derivatives (spec ``sensor_fault_mimo.md`` §3, §6.6).

    y_ref = A sin(omega t + phase),  y_ref_dot = A omega cos(omega t + phase),
    y_ref_ddot = -A omega^2 sin(omega t + phase)
"""

from __future__ import annotations

from ..core import Experiment, Output, Parameter
from ..core.kernels import KernelBlock


class MimoSineReference(KernelBlock):
    """A sine reference y_ref(t) and its analytic derivatives, evaluated at the communication point."""

    description = ("Sine reference y_ref = A sin(omega t + phase) with its first and second time "
                   "derivatives, evaluated analytically (state outputs, functions of time only).")
    parameters = (
        Parameter("amplitude", 1.0, "rad", "amplitude A", min=-1e6, max=1e6, tunable=True),
        Parameter("omega", 1.0, "rad/s", "angular frequency omega", min=0.0, max=1e6, tunable=True),
        Parameter("phase", 0.0, "rad", "phase at t = 0", min=-1e3, max=1e3, tunable=True),
    )
    outputs = (
        Output("y_ref", "rad", "reference A sin(omega t + phase)"),
        Output("y_ref_dot", "rad/s", "first derivative A omega cos(omega t + phase)"),
        Output("y_ref_ddot", "rad/s2", "second derivative -A omega^2 sin(omega t + phase)"),
    )
    default_experiment = Experiment(0.0, 20.0, 1e-3)

    def kernel_outputs(self, ops) -> None:
        angle = self.omega * self.time + self.phase
        s = ops.sin(angle)
        self.y_ref = self.amplitude * s
        self.y_ref_dot = self.amplitude * self.omega * ops.cos(angle)
        self.y_ref_ddot = -self.amplitude * self.omega * self.omega * s
