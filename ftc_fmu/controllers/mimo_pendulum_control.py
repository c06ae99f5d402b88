"""The inverted-pendulum controllers (spec ``sensor_fault_mimo.md`` §5, §6.5): AB-AFTC and BSMC.

Both use the pendulum's eq. (50) f(y), g(y) on the measured angle and rate as nominal model and
have identical inputs and outputs, so one replaces the other by swapping the FMU.
"""

from __future__ import annotations

from typing import Any, Sequence, Tuple

from ..core import Experiment, Parameter
from ..plants.mimo_pendulum import G_AS_PRINTED, G_TEXTBOOK, pendulum_drift_and_gain
from .mimo_backstepping import (G_MIN_PARAMETER, AbAftcController, BsmcController, aftc_kernel_states,
                                aftc_parameters, bsmc_parameters, channel_inputs, channel_names, channel_outputs,
                                estimator_state_names)

#: Nominal-model parameters, with the plant's names and values.
PENDULUM_MODEL_PARAMETERS = (
    Parameter("m_cart", 1.0, "kg", "nominal cart mass m_c", min=1e-6, max=1e6),
    Parameter("m_pole", 0.1, "kg", "nominal pole mass m", min=1e-6, max=1e6),
    Parameter("l_pole", 0.5, "m", "nominal pole half-length l", min=1e-6, max=1e3),
    Parameter("g_acc", 9.8, "m/s2", "nominal gravitational acceleration", min=0.0, max=100.0),
    Parameter("g_convention", G_AS_PRINTED, "", "sign of the input gain g(x): 0 as printed (g < 0 near "
              "upright), 1 textbook (g > 0); must equal the plant's", kind=int,
              choices=(G_AS_PRINTED, G_TEXTBOOK)),
    G_MIN_PARAMETER,
)

_CHANNEL = channel_names("")
_INPUTS = channel_inputs("")
_ESTIMATOR_STATES = (estimator_state_names(""),)


class _PendulumModel:
    """Nominal model f(y), g(y) of eq. (50) on the measurements."""

    def nominal_model(self, ops: Any, y1: Sequence[float], y2: Sequence[float]
                      ) -> Tuple[Sequence[float], Sequence[float]]:
        f, g = pendulum_drift_and_gain(ops, y1[0], y2[0], self.m_cart, self.m_pole, self.l_pole, self.g_acc,
                                       self.g_convention)
        return (f,), (g,)


class MimoPendulumAbAftc(_PendulumModel, AbAftcController):
    """AB-AFTC for the pendulum: sensor-fault and lumped-uncertainty estimates in integrated form."""

    description = ("Adaptive backstepping sensor-fault-tolerant controller (AB-AFTC, Khebbache et al., "
                   "2015) for the inverted pendulum: estimates the equivalent velocity-sensor fault "
                   "and the lumped uncertainty on line (integrated form of eq (49)) and compensates both; "
                   "u reads the measurements and the reference directly.")
    channels = (_CHANNEL,)
    estimator_states = _ESTIMATOR_STATES
    kernel_states = aftc_kernel_states(_ESTIMATOR_STATES)
    parameters = aftc_parameters("", 5.0, 6.0, 1.0, 8.0, 1.0, 6.0, -0.3, -0.2, "N") + PENDULUM_MODEL_PARAMETERS
    inputs = _INPUTS
    outputs = channel_outputs("", "N", (), adaptive=True)
    default_experiment = Experiment(0.0, 20.0, 1e-3)


class MimoPendulumBsmc(_PendulumModel, BsmcController):
    """Baseline backstepping sliding-mode controller for the pendulum (no fault compensation)."""

    description = ("Baseline backstepping sliding-mode controller (BSMC, Khebbache et al., 2015) for the "
                   "inverted pendulum, designed as if the velocity sensor were healthy; same ports as "
                   "the AB-AFTC (its fs_hat and delta_hat are 0); u reads the inputs directly.")
    channels = (_CHANNEL,)
    parameters = bsmc_parameters("", 5.0, 6.0, 0.11, 0.01, "N") + PENDULUM_MODEL_PARAMETERS
    inputs = _INPUTS
    outputs = channel_outputs("", "N", (), adaptive=False)
    default_experiment = Experiment(0.0, 20.0, 1e-3)
