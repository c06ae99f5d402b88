"""Mass-spring-damper: the reference plant with a closed-form solution.

    m x'' + c x' + k x = f
"""

from __future__ import annotations

import math

import numpy as np

from ..core import Experiment, Input, Output, Parameter, State, make_integrator
from ..core.integrators import rk4_ops
from ..core.kernels import ContinuousState, KernelBlock
from ..core.ops import FLOAT_OPS


class MassSpringDamper(KernelBlock):
    """A mass on a linear spring and viscous damper driven by a force ``f``.

    Integrated with RK4 (``substeps`` per communication step) or an adaptive ``solve_ivp`` method,
    with the force held over the step.
    """

    description = ("Mass-spring-damper m x'' + c x' + k x = f, the reference plant with an analytic "
                   "solution. Outputs position and velocity (state outputs) and acceleration (direct "
                   "feedthrough of the force).")
    parameters = (
        Parameter("m", 1.0, "kg", "mass", min=1e-9, max=1e9),
        Parameter("c", 0.4, "N.s/m", "viscous damping coefficient", min=0.0, max=1e9),
        Parameter("k", 4.0, "N/m", "spring stiffness", min=0.0, max=1e12),
        Parameter("x0", 1.0, "m", "initial position", min=-1e6, max=1e6),
        Parameter("v0", 0.0, "m/s", "initial velocity", min=-1e6, max=1e6),
        Parameter("substeps", 10, "", "RK4 sub-steps per communication step", min=1, max=100000, kind=int),
        Parameter("solver", "rk4", "", "integration method: rk4 or a scipy solve_ivp method",
                  choices=("rk4", "RK45", "LSODA", "Radau", "BDF")),
    )
    inputs = (Input("f", 0.0, "N", "external force on the mass"),)
    outputs = (
        Output("x", "m", "position"),
        Output("v", "m/s", "velocity"),
        Output("a", "m/s2", "acceleration (reads the current force)", depends_on=("f",)),
    )
    states = (State("position", "m", "position x"), State("velocity", "m/s", "velocity v"))
    kernel_states = ("position", "velocity")
    continuous_states = (ContinuousState("position", "m", "m/s", "position x"),
                         ContinuousState("velocity", "m/s", "m/s2", "velocity v"))
    native_options = {"solver": (("rk4",), "scipy's solve_ivp runs in the Python FMU only")}
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    @property
    def state(self) -> np.ndarray:
        """``[x, v]`` (m, m/s)."""
        return np.array([self.position, self.velocity])

    def kernel_init(self, ops) -> None:
        self.position = self.x0
        self.velocity = self.v0

    def kernel_outputs(self, ops) -> None:
        x, v = self.position, self.velocity
        self.x = x
        self.v = v
        self.a = self.acceleration(x, v)

    def acceleration(self, position, velocity):
        """``(f - c v - k x) / m`` (m/s2), the equation of motion: written here once, for the
        output ``a``, the kernels' derivatives and the ``solve_ivp`` right-hand side."""
        return (self.f - self.c * velocity - self.k * position) / self.m

    def kernel_derivatives(self, ops, t, x):
        """``(x', v') = (v, (f - c v - k x) / m)``, the force held."""
        position, velocity = x
        return velocity, self.acceleration(position, velocity)

    def kernel_advance(self, ops, t: float, h: float) -> None:
        """Classical RK4 (:func:`~ftc_fmu.core.integrators.rk4_ops`), ``substeps`` sub-steps, the force held."""
        self.position, self.velocity = rk4_ops(lambda ti, x: self.kernel_derivatives(ops, ti, x), t,
                                               (self.position, self.velocity), h, self.kernel_substeps(ops, h), ops)

    def kernel_substeps(self, ops, h):
        return self.substeps

    def initialize(self) -> None:
        self.compiled_init()
        self._integrator = None if self.solver == "rk4" else make_integrator(self.solver, self.substeps)

    def _rhs(self, t: float, s: np.ndarray) -> np.ndarray:
        """``solve_ivp``'s right-hand side: the kernels' derivatives on floats."""
        return np.array(self.kernel_derivatives(FLOAT_OPS, t, s))

    def advance(self, t: float, h: float) -> None:
        if self._integrator is None:
            self.compiled_advance(t, h)
            return
        self.position, self.velocity = (float(v) for v in self._integrator.integrate(self._rhs, t, self.state, h))


def analytic_response(t: np.ndarray, m: float, c: float, k: float, x0: float, v0: float,
                      force: float = 0.0) -> np.ndarray:
    """Closed-form position x(t) (m) of an underdamped mass-spring-damper under a constant force.

    Parameters
    ----------
    t : ndarray
        Times (s), measured from the start.
    m, c, k : float
        Mass (kg), damping (N s/m), stiffness (N/m); requires ``c**2 < 4 m k``.
    x0, v0 : float
        Initial position (m) and velocity (m/s).
    force : float
        Constant force (N).
    """
    wn = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    if zeta >= 1.0:
        raise ValueError("analytic_response covers the underdamped case (zeta < 1) only")
    wd = wn * math.sqrt(1.0 - zeta**2)
    x_eq = force / k
    a = x0 - x_eq
    b = (v0 + zeta * wn * a) / wd
    return x_eq + np.exp(-zeta * wn * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))
