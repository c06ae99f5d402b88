"""PID controller with a filtered derivative, output limits and conditional-integration anti-windup."""

from __future__ import annotations

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import KernelBlock


class PID(KernelBlock):
    """``u = kp e + ki I + kd D`` with ``e = r - y``, clipped to ``[u_min, u_max]``.

    The integral ``I`` and the derivative filter state ``xd`` advance in :meth:`step` by explicit
    Euler with the error at ``t``: ``I += h e``, ``xd += h (e - xd) / tf`` and ``D = (e - xd) / tf``
    (the derivative of ``e`` through a first-order filter of time constant ``tf``). While the
    command is saturated, the integral is frozen when integrating would push it further out.
    ``u`` is a direct-feedthrough output of ``r`` and ``y``.
    """

    description = "PID controller with filtered derivative and output saturation; u reads r and y directly."
    parameters = (
        Parameter("kp", 1.0, "", "proportional gain", min=-1e9, max=1e9, tunable=True),
        Parameter("ki", 0.0, "1/s", "integral gain", min=-1e9, max=1e9, tunable=True),
        Parameter("kd", 0.0, "s", "derivative gain", min=-1e9, max=1e9, tunable=True),
        Parameter("tf", 0.01, "s", "derivative filter time constant", min=1e-9, max=1e6, tunable=True),
        Parameter("u_min", -1e12, "", "lower command limit", min=-1e300, max=1e300, tunable=True),
        Parameter("u_max", 1e12, "", "upper command limit", min=-1e300, max=1e300, tunable=True),
    )
    inputs = (Input("r", 0.0, "", "reference"), Input("y", 0.0, "", "measurement"))
    outputs = (Output("u", "", "command", depends_on=("r", "y")),
               Output("e", "", "tracking error r - y", depends_on=("r", "y")))
    states = (State("integral", "s", "integral of the error"),
              State("xd", "", "derivative filter state"))
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    kernel_states = ("integral", "xd")

    def kernel_check(self, ops) -> None:
        ops.require(self.u_min < self.u_max, "u_min = {:g} must be below u_max = {:g}", self.u_min, self.u_max)

    def kernel_init(self, ops) -> None:
        self.integral = 0.0
        self.xd = 0.0

    def _unclipped(self, e: float) -> float:
        return self.kp * e + self.ki * self.integral + self.kd * (e - self.xd) / self.tf

    def kernel_outputs(self, ops) -> None:
        e = self.r - self.y
        self.e = e
        self.u = ops.min(ops.max(self._unclipped(e), self.u_min), self.u_max)

    def kernel_advance(self, ops, t: float, h: float) -> None:
        e = self.r - self.y
        u = self._unclipped(e)
        saturated_high = ops.logical_and(u > self.u_max, self.ki * e > 0.0)
        saturated_low = ops.logical_and(u < self.u_min, self.ki * e < 0.0)
        self.integral = ops.where(ops.logical_or(saturated_high, saturated_low), self.integral, self.integral + h * e)
        self.xd += h * (e - self.xd) / self.tf
