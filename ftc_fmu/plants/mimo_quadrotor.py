"""Quadrotor attitude dynamics (spec ``sensor_fault_mimo.md`` §2.3, eqs. (52)-(53)).

    phi''   = a1 theta' psi' - a2 Omega_r theta' - a3 phi'   + b1 u_phi   + d_phi
    theta'' = a4 phi' psi'   - a5 Omega_r phi'   - a6 theta' + b2 u_theta + d_theta
    psi''   = a7 phi' theta'                     - a8 psi'   + b3 u_psi   + d_psi

    a1 = (Iy - Iz)/Ix, a2 = Jr/Ix, a3 = k_phi/Ix, a4 = (Iz - Ix)/Iy, a5 = Jr/Iy,
    a6 = k_theta/Iy, a7 = (Ix - Iy)/Iz, a8 = k_psi/Iz, b1 = d/Ix, b2 = d/Iy, b3 = 1/Iz

The wind disturbance is d = diag(a3, a6, a8) eta_air_dot with eta_air_dot the wind rates (rad/s).
The rotor-speed disturbance Omega_r = w1 - w2 + w3 - w4 comes from inverting the mixer (eq. (53))
with the hover thrust b sum(w_i^2) = mass g (see :func:`rotor_speed_disturbance`).
"""

from __future__ import annotations

import math
from typing import Any, List, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.integrators import rk4_ops, substep_count
from ..core.kernels import ContinuousState, KernelBlock

#: omega_r_mode codes: Omega_r from the mixer inversion, or Omega_r = 0.
OMEGA_R_MIXER, OMEGA_R_ZERO = 0, 1

AXES = ("phi", "theta", "psi")

#: Names of the coefficients of eq. (52), in the order :func:`quadrotor_coefficients` returns them.
COEFFICIENT_NAMES = ("a1", "a2", "a3", "a4", "a5", "a6", "a7", "a8", "b1", "b2", "b3")


def quadrotor_coefficients(inertia_x: float, inertia_y: float, inertia_z: float, rotor_inertia: float,
                           arm_length: float, k_phi: float, k_theta: float, k_psi: float
                           ) -> Tuple[float, ...]:
    """(a1, ..., a8, b1, b2, b3) of eq. (52): a_i in 1/s or dimensionless, b_i in rad/(s^2 N[.m]).

    Plain arithmetic: called on floats or, in a kernel, on traced values.
    """
    ix, iy, iz = inertia_x, inertia_y, inertia_z
    return ((iy - iz) / ix, rotor_inertia / ix, k_phi / ix,
            (iz - ix) / iy, rotor_inertia / iy, k_theta / iy,
            (ix - iy) / iz, k_psi / iz,
            arm_length / ix, arm_length / iy, 1.0 / iz)


def rotor_speed_disturbance(ops: Any, u_phi: float, u_theta: float, u_psi: float, thrust_factor: float,
                            drag_factor: float, mass: float, grav: float) -> float:
    """Omega_r = w1 - w2 + w3 - w4 (rad/s) of the rotor speeds that realise (u_phi, u_theta, u_psi).

    Inverts u_phi = b (w4^2 - w2^2), u_theta = b (w3^2 - w1^2), u_psi = kappa_d (w1^2 - w2^2 + w3^2
    - w4^2) with b sum(w_i^2) = mass grav; squared speeds below zero are clipped to zero. ``ops`` is
    the kernels' math backend (``FLOAT_OPS`` in Python); commands in N, N, N m, factors in
    N s^2/rad^2 and N m s^2/rad^2, mass in kg, grav in m/s^2.
    """
    s = mass * grav / thrust_factor
    p = u_phi / thrust_factor
    q = u_theta / thrust_factor
    r = u_psi / drag_factor
    a = 0.5 * (s + r)
    b = 0.5 * (s - r)
    w1 = ops.sqrt(ops.max(0.5 * (a - q), 0.0))
    w3 = ops.sqrt(ops.max(0.5 * (a + q), 0.0))
    w2 = ops.sqrt(ops.max(0.5 * (b - p), 0.0))
    w4 = ops.sqrt(ops.max(0.5 * (b + p), 0.0))
    return w1 - w2 + w3 - w4


def quadrotor_drift(coefficients: Tuple[float, ...], phi_dot: float, theta_dot: float, psi_dot: float,
                    omega_r: float) -> Tuple[float, float, float]:
    """The input-free part f_i of eq. (52) (rad/s^2), without disturbance, at the given rates (rad/s).

    Plain arithmetic: called on floats or, in a kernel, on traced values.
    """
    a1, a2, a3, a4, a5, a6, a7, a8 = coefficients[:8]
    return (a1 * theta_dot * psi_dot - a2 * omega_r * theta_dot - a3 * phi_dot,
            a4 * phi_dot * psi_dot - a5 * omega_r * phi_dot - a6 * theta_dot,
            a7 * phi_dot * theta_dot - a8 * psi_dot)


def attitude_derivative(coefficients: Tuple[float, ...], x, u_phi: float, u_theta: float, u_psi: float,
                        wind_phi: float, wind_theta: float, wind_psi: float, omega_r: float) -> Tuple[float, ...]:
    """dx/dt of eq. (52) for x = (phi, phi_dot, theta, theta_dot, psi, psi_dot) (rad, rad/s).

    ``coefficients`` from :func:`quadrotor_coefficients`; commands (N, N, N m), wind rates (rad/s)
    and Omega_r (rad/s) held. Plain arithmetic: called on floats or, in a kernel, on traced values.
    """
    a1, a2, a3, a4, a5, a6, a7, a8, b1, b2, b3 = coefficients
    p, q, r = x[1], x[3], x[5]
    return (p, a1 * q * r - a2 * omega_r * q - a3 * p + b1 * u_phi + a3 * wind_phi,
            q, a4 * p * r - a5 * omega_r * p - a6 * q + b2 * u_theta + a6 * wind_theta,
            r, a7 * p * q - a8 * r + b3 * u_psi + a8 * wind_psi)


#: Physical parameters shared by the plant and the nominal model of the quadrotor controllers.
QUADROTOR_MODEL_PARAMETERS = (
    Parameter("inertia_x", 3.82e-3, "kg.m2", "roll moment of inertia Ix", min=1e-9, max=1e3),
    Parameter("inertia_y", 3.82e-3, "kg.m2", "pitch moment of inertia Iy", min=1e-9, max=1e3),
    Parameter("inertia_z", 7.13e-3, "kg.m2", "yaw moment of inertia Iz", min=1e-9, max=1e3),
    Parameter("rotor_inertia", 2.8e-5, "kg.m2", "rotor moment of inertia Jr", min=0.0, max=1e3),
    Parameter("arm_length", 0.205, "m", "distance d from the centre to a rotor", min=1e-6, max=100.0),
    Parameter("k_phi", 5.56e-3, "N.m.s/rad", "roll aerodynamic friction coefficient", min=0.0, max=1e3),
    Parameter("k_theta", 5.56e-3, "N.m.s/rad", "pitch aerodynamic friction coefficient", min=0.0, max=1e3),
    Parameter("k_psi", 6.35e-3, "N.m.s/rad", "yaw aerodynamic friction coefficient", min=0.0, max=1e3),
)


class MimoQuadrotorAttitudePlant(KernelBlock):
    """Quadrotor roll/pitch/yaw dynamics of eq. (52) with wind and rotor-speed disturbances.

    Inputs are held over each communication step and integrated by classic RK4 with
    ``ceil(h / max_substep)`` sub-steps. Omega_r is computed once per step from the held command.

    The output ``omega_r`` is the rotor-speed disturbance applied over the last completed step
    (the value for the command held over ``[t_k-1, t_k)``; 0 at the start time). It is a state
    output so that a controller can read it at the same communication point without an algebraic
    loop (its u would otherwise feed back into its own f_i(y) through Omega_r). ``omega_r_now`` is
    the value for the command currently at the inputs (direct feedthrough), for plots.
    """

    description = ("Quadrotor attitude (roll, pitch, yaw) dynamics of Khebbache et al., 2015, eq (52) "
                   "with wind-rate disturbance diag(a3, a6, a8) eta_air_dot and the gyroscopic rotor "
                   "term Omega_r from the mixer inversion; RK4 with inputs held over the step. "
                   "Outputs the true Euler angles and rates (state outputs).")
    parameters = QUADROTOR_MODEL_PARAMETERS + (
        Parameter("thrust_factor", 2.98e-5, "N.s2/rad2", "rotor thrust factor b", min=1e-12, max=1.0),
        Parameter("drag_factor", 3.23e-7, "N.m.s2/rad2", "rotor drag factor kappa_d", min=1e-12, max=1.0),
        Parameter("mass", 0.4, "kg", "vehicle mass (hover thrust for Omega_r only)", min=1e-6, max=1e3),
        Parameter("grav", 9.81, "m/s2", "gravitational acceleration (hover thrust for Omega_r)",
                  min=0.0, max=100.0),
        Parameter("omega_r_mode", OMEGA_R_MIXER, "", "rotor-speed disturbance: 0 from the mixer "
                  "inversion, 1 Omega_r = 0", kind=int, choices=(OMEGA_R_MIXER, OMEGA_R_ZERO)),
        Parameter("phi_0", math.radians(-5.0), "rad", "initial roll angle", min=-math.pi / 2, max=math.pi / 2),
        Parameter("phi_dot_0", 0.0, "rad/s", "initial roll rate", min=-1e3, max=1e3),
        Parameter("theta_0", math.radians(-10.0), "rad", "initial pitch angle", min=-math.pi / 2, max=math.pi / 2),
        Parameter("theta_dot_0", 0.0, "rad/s", "initial pitch rate", min=-1e3, max=1e3),
        Parameter("psi_0", math.radians(-15.0), "rad", "initial yaw angle", min=-math.pi, max=math.pi),
        Parameter("psi_dot_0", 0.0, "rad/s", "initial yaw rate", min=-1e3, max=1e3),
        Parameter("max_substep", 1e-3, "s", "longest RK4 sub-step; n_sub = ceil(h / max_substep)",
                  min=1e-7, max=1.0),
    )
    inputs = (
        Input("u_phi", 0.0, "N", "roll command (rotor thrust difference; times d inside b1)"),
        Input("u_theta", 0.0, "N", "pitch command (rotor thrust difference; times d inside b2)"),
        Input("u_psi", 0.0, "N.m", "yaw command (drag torque combination)"),
        Input("wind_rate_phi", 0.0, "rad/s", "wind roll rate phi_dot_air (disturbance a3 phi_dot_air)"),
        Input("wind_rate_theta", 0.0, "rad/s", "wind pitch rate theta_dot_air (disturbance a6 theta_dot_air)"),
        Input("wind_rate_psi", 0.0, "rad/s", "wind yaw rate psi_dot_air (disturbance a8 psi_dot_air)"),
    )
    outputs = (
        Output("phi", "rad", "roll angle x11"),
        Output("phi_dot", "rad/s", "roll rate x12"),
        Output("theta", "rad", "pitch angle x21"),
        Output("theta_dot", "rad/s", "pitch rate x22"),
        Output("psi", "rad", "yaw angle x31"),
        Output("psi_dot", "rad/s", "yaw rate x32"),
        Output("omega_r", "rad/s", "rotor-speed disturbance Omega_r applied over the last step"),
        Output("omega_r_now", "rad/s", "rotor-speed disturbance Omega_r for the current command",
               depends_on=("u_phi", "u_theta", "u_psi")),
    )
    states = (State("x", "rad, rad/s", "(phi, phi_dot, theta, theta_dot, psi, psi_dot)"),
              State("omega_r_last", "rad/s", "Omega_r applied over the last step"))
    default_experiment = Experiment(0.0, 50.0, 1e-3)

    #: The attitude state x = (phi, phi_dot, theta, theta_dot, psi, psi_dot), one kernel state each.
    attitude_states = tuple(f"x_{name}" for name in ("phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot"))
    kernel_states = COEFFICIENT_NAMES + attitude_states + ("omega_r_last",)
    continuous_states = tuple(ContinuousState(f"x_{axis}{suffix}", unit, derivative_unit, f"{axis} {what}")
                              for axis in AXES
                              for suffix, unit, derivative_unit, what in (("", "rad", "rad/s", "angle"),
                                                                          ("_dot", "rad/s", "rad/s2", "rate")))

    @property
    def coefficients(self) -> Tuple[float, ...]:
        """(a1, ..., a8, b1, b2, b3) of eq. (52), computed at reset (see :func:`quadrotor_coefficients`)."""
        return tuple(getattr(self, name) for name in COEFFICIENT_NAMES)

    @property
    def x(self) -> List[float]:
        """The attitude state (phi, phi_dot, theta, theta_dot, psi, psi_dot) (rad, rad/s)."""
        return [getattr(self, name) for name in self.attitude_states]

    def kernel_init(self, ops) -> None:
        coefficients = quadrotor_coefficients(self.inertia_x, self.inertia_y, self.inertia_z,
                                              self.rotor_inertia, self.arm_length, self.k_phi,
                                              self.k_theta, self.k_psi)
        for name, value in zip(COEFFICIENT_NAMES, coefficients):
            setattr(self, name, value)
        initial = (self.phi_0, self.phi_dot_0, self.theta_0, self.theta_dot_0, self.psi_0, self.psi_dot_0)
        for name, value in zip(self.attitude_states, initial):
            setattr(self, name, value)
        self.omega_r_last = 0.0

    def _omega_r(self, ops, u_phi: float, u_theta: float, u_psi: float) -> float:
        return ops.where(self.omega_r_mode == OMEGA_R_ZERO, 0.0,
                         rotor_speed_disturbance(ops, u_phi, u_theta, u_psi, self.thrust_factor, self.drag_factor,
                                                 self.mass, self.grav))

    def derivative(self, x, u_phi: float, u_theta: float, u_psi: float, wind_phi: float,
                   wind_theta: float, wind_psi: float, omega_r: float) -> Tuple[float, ...]:
        """dx/dt for x = (phi, phi_dot, theta, theta_dot, psi, psi_dot), inputs and Omega_r held."""
        return attitude_derivative(self.coefficients, x, u_phi, u_theta, u_psi, wind_phi, wind_theta, wind_psi,
                                   omega_r)

    def kernel_outputs(self, ops) -> None:
        self.phi, self.phi_dot, self.theta, self.theta_dot, self.psi, self.psi_dot = self.x
        self.omega_r = self.omega_r_last
        self.omega_r_now = self._omega_r(ops, self.u_phi, self.u_theta, self.u_psi)

    def _held(self, ops) -> Tuple[Any, ...]:
        """The commands, wind rates and Omega_r of the present inputs, in the order of :func:`attitude_derivative`."""
        omega_r = self._omega_r(ops, self.u_phi, self.u_theta, self.u_psi)
        return (self.u_phi, self.u_theta, self.u_psi, self.wind_rate_phi, self.wind_rate_theta,
                self.wind_rate_psi, omega_r)

    def kernel_derivatives(self, ops, t, x):
        """dx/dt of eq. (52), Omega_r from the present command."""
        return attitude_derivative(self.coefficients, x, *self._held(ops))

    def kernel_me_inputs(self, ops) -> None:
        # Model Exchange: the output omega_r is that of the present command
        self.omega_r_last = self._omega_r(ops, self.u_phi, self.u_theta, self.u_psi)

    def kernel_substeps(self, ops, h):
        return substep_count(ops, h / self.max_substep, self.name, h)

    def kernel_advance(self, ops, t: float, h: float) -> None:
        n_sub = self.kernel_substeps(ops, h)
        held = self._held(ops)
        omega_r = held[-1]
        coefficients = self.coefficients
        x = rk4_ops(lambda ti, x: attitude_derivative(coefficients, x, *held), t, tuple(self.x), h, n_sub, ops)
        for name, value in zip(self.attitude_states, x):
            setattr(self, name, value)
        self.omega_r_last = omega_r
