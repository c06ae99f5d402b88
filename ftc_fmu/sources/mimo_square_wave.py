"""Square wave of given amplitude and frequency (spec ``sensor_fault_mimo.md`` §3, §6.6).

    value(t) = 0                                    for t < t_start
    value(t) = initial_sign A (-1)^floor(2 f (t - t_start))   for t >= t_start

i.e. +A (for initial_sign = +1) over the first half period, -A over the second. The switching
instants t_start + n / (2 f) are detected with a tolerance of 1e-9 half periods, so a
communication point that lands on a switch (t = 2.5 s computed as 2500 * 1e-3) takes the new value.
"""

from __future__ import annotations

from typing import Any

from ..core import Experiment, Output, Parameter
from ..core.kernels import KernelBlock

#: Relative tolerance (in half periods) of the switching-instant comparison.
SWITCH_TOLERANCE = 1e-9


def square_wave(ops: Any, t: float, amplitude: float, frequency: float, initial_sign: int = 1,
                t_start: float = 0.0) -> float:
    """The square wave value at ``t`` (s): +-amplitude from ``t_start`` on, 0 before it.

    ``ops`` is the kernels' math backend (``FLOAT_OPS`` in Python).
    """
    half_periods = ops.floor(2.0 * frequency * (t - t_start) + SWITCH_TOLERANCE)
    sign = ops.where(half_periods % 2 == 0, initial_sign, -initial_sign)
    return ops.where(t < t_start - SWITCH_TOLERANCE / ops.max(frequency, 1e-300), 0.0, sign * amplitude)


class MimoSquareWaveSource(KernelBlock):
    """A square wave (disturbance d(t) of the pendulum, wind rates of the quadrotor)."""

    description = ("Square wave source: initial_sign * amplitude over the first half period after "
                   "t_start, the opposite over the second, 0 before t_start (state output).")
    parameters = (
        Parameter("amplitude", 0.1, "", "amplitude A, in the unit of the driven input (rad/s2 for "
                  "the pendulum disturbance, rad/s for a wind rate)", min=-1e9, max=1e9, tunable=True),
        Parameter("frequency", 0.2, "Hz", "frequency f (switches every 1/(2 f) s)", min=1e-9, max=1e6,
                  tunable=True),
        Parameter("initial_sign", 1, "", "sign of the first half period", kind=int, choices=(-1, 1)),
        Parameter("t_start", 0.0, "s", "time the wave starts (0 before)", min=-1e9, max=1e9),
    )
    outputs = (Output("value", "", "square wave value (unit of the amplitude)"),)
    default_experiment = Experiment(0.0, 20.0, 1e-3)

    def kernel_outputs(self, ops) -> None:
        self.value = square_wave(ops, self.time, self.amplitude, self.frequency, self.initial_sign,
                                 self.t_start)
