"""The quadrotor attitude controllers (spec ``sensor_fault_mimo.md`` §5, §6.5): AB-AFTC and BSMC.

Three channels (roll ``_phi``, pitch ``_theta``, yaw ``_psi``). The nominal model is eq. (52)
without disturbance, on the measured rates and the plant's rotor-speed disturbance Omega_r
(input ``omega_r``): f_1 = a1 y22 y32 - a2 Omega_r y22 - a3 y12, ..., g_i = b_i. Both controllers
have identical inputs and outputs.
"""

from __future__ import annotations

import math
from typing import Any, Sequence, Tuple

from ..core import Experiment, Input
from ..plants.mimo_quadrotor import (AXES, COEFFICIENT_NAMES, QUADROTOR_MODEL_PARAMETERS, quadrotor_coefficients,
                                     quadrotor_drift)
from .mimo_backstepping import (G_MIN_PARAMETER, AbAftcController, BsmcController, aftc_kernel_states,
                                aftc_parameters, bsmc_parameters, channel_inputs, channel_names, channel_outputs,
                                estimator_state_names)

SUFFIXES = tuple(f"_{axis}" for axis in AXES)
_AXIS_TEXT = {"_phi": "roll", "_theta": "pitch", "_psi": "yaw"}
_U_UNIT = {"_phi": "N", "_theta": "N", "_psi": "N.m"}
_CHANNELS = tuple(channel_names(s) for s in SUFFIXES)
_ESTIMATOR_STATES = tuple(estimator_state_names(s) for s in SUFFIXES)

#: Inputs the nominal model f_i of each channel reads besides the channel's own measurements.
_MODEL_INPUTS = {"_phi": ("y2_meas_theta", "y2_meas_psi", "omega_r"),
                 "_theta": ("y2_meas_phi", "y2_meas_psi", "omega_r"),
                 "_psi": ("y2_meas_phi", "y2_meas_theta")}

_INPUTS = sum((channel_inputs(s, _AXIS_TEXT[s]) for s in SUFFIXES), ()) + (
    Input("omega_r", 0.0, "rad/s", "rotor-speed disturbance Omega_r (from the plant)"),)


def _outputs(adaptive: bool):
    return sum((channel_outputs(s, _U_UNIT[s], _MODEL_INPUTS[s], adaptive, _AXIS_TEXT[s]) for s in SUFFIXES), ())


#: Initial estimates of spec §5.2: fs_hat(0) = (-6, -9, -12) deg/s, Delta_hat(0) = (-2.15, -3.25, -2.5) rad/s^2.
FS_HAT_0 = {"_phi": math.radians(-6.0), "_theta": math.radians(-9.0), "_psi": math.radians(-12.0)}
DELTA_HAT_0 = {"_phi": -2.15, "_theta": -3.25, "_psi": -2.5}
#: Sliding gains k_i of the BSMC (spec §5.1).
K_SMC = {"_phi": 4.5, "_theta": 6.6, "_psi": 5.0}


class _QuadrotorModel:
    """Nominal model of eq. (52) on the measured rates and Omega_r; coefficients computed at reset."""

    @property
    def coefficients(self) -> Tuple[float, ...]:
        """(a1, ..., a8, b1, b2, b3) of eq. (52) (see :func:`quadrotor_coefficients`)."""
        return tuple(getattr(self, name) for name in COEFFICIENT_NAMES)

    def model_init(self, ops: Any) -> None:
        coefficients = quadrotor_coefficients(self.inertia_x, self.inertia_y, self.inertia_z,
                                              self.rotor_inertia, self.arm_length, self.k_phi,
                                              self.k_theta, self.k_psi)
        for name, value in zip(COEFFICIENT_NAMES, coefficients):
            setattr(self, name, value)

    def nominal_model(self, ops: Any, y1: Sequence[float], y2: Sequence[float]
                      ) -> Tuple[Sequence[float], Sequence[float]]:
        coefficients = self.coefficients
        return quadrotor_drift(coefficients, y2[0], y2[1], y2[2], self.omega_r), coefficients[8:11]


class MimoQuadrotorAbAftc(_QuadrotorModel, AbAftcController):
    """AB-AFTC for the quadrotor attitude, one channel per axis."""

    description = ("Adaptive backstepping sensor-fault-tolerant controller (AB-AFTC, Khebbache et al., "
                   "2015) for the quadrotor attitude: per axis, estimates the equivalent rate-gyro fault "
                   "and the lumped uncertainty on line (integrated form of eq (49)) and compensates both; "
                   "the commands read the measurements, the references and Omega_r directly.")
    channels = _CHANNELS
    estimator_states = _ESTIMATOR_STATES
    kernel_states = COEFFICIENT_NAMES + aftc_kernel_states(_ESTIMATOR_STATES)
    parameters = sum((aftc_parameters(s, 2.0, 3.0, 1.0, 4.0, 1.0, 3.0, FS_HAT_0[s], DELTA_HAT_0[s],
                                      _U_UNIT[s], _AXIS_TEXT[s]) for s in SUFFIXES), ()) + \
        QUADROTOR_MODEL_PARAMETERS + (G_MIN_PARAMETER,)
    inputs = _INPUTS
    outputs = _outputs(adaptive=True)
    default_experiment = Experiment(0.0, 50.0, 1e-3)


class MimoQuadrotorBsmc(_QuadrotorModel, BsmcController):
    """Baseline backstepping sliding-mode controller for the quadrotor attitude."""

    description = ("Baseline backstepping sliding-mode controller (BSMC, Khebbache et al., 2015) for the "
                   "quadrotor attitude, designed as if the rate gyros were healthy; same ports as the "
                   "AB-AFTC (its fs_hat and delta_hat are 0).")
    channels = _CHANNELS
    kernel_states = COEFFICIENT_NAMES
    parameters = sum((bsmc_parameters(s, 2.0, 3.0, K_SMC[s], 0.01, _U_UNIT[s], _AXIS_TEXT[s])
                      for s in SUFFIXES), ()) + QUADROTOR_MODEL_PARAMETERS + (G_MIN_PARAMETER,)
    inputs = _INPUTS
    outputs = _outputs(adaptive=False)
    default_experiment = Experiment(0.0, 50.0, 1e-3)
