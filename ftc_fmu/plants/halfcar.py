"""Half-car (4-DOF) suspension plant with nonlinear springs, two-slope dampers and linear tyres.

Spec: ``shared/specs/halfcar_suspension.md`` sections 2 and 6.5. About static equilibrium (gravity
cancels against the spring preload), small-angle kinematics::

    z_bf = z_c + a phi,  z_br = z_c - b phi                       body points above the axles
    dy_f = z_bf - z_f,   dy_r = z_br - z_r                        suspension deflection (> 0: extension)
    F_s  = k_l dy + k_n dy^3                                      springs
    F_d  = b_e vy if vy > 0 else b_c vy                           two-slope dampers
    F_t  = k_t (z_w - z0) + b_t (dz_w - dz0)                      tyres (dynamic tyre loads)

    M   ddz_c = -(F_sf + F_df) - (F_sr + F_dr) + u_f + u_r
    I   ddphi =  a (u_f - F_sf - F_df) - b (u_r - F_sr - F_dr)
    m_f ddz_f =  F_sf + F_df - F_tf - u_f
    m_r ddz_r =  F_sr + F_dr - F_tr - u_r

Over a communication step ``[t, t + h]`` the actuator forces are held and the road heights are
extrapolated linearly from the step start, ``z0(s) = z0(t) + dz0(t) (s - t)`` (spec 6.1).
"""

from __future__ import annotations

from typing import Any, Sequence, Tuple

import numpy as np

from ..core import Experiment, Input, Output, Parameter, State, make_integrator
from ..core.integrators import rk4_ops
from ..core.kernels import ContinuousState, KernelBlock
from ..core.ops import FLOAT_OPS

#: Order of the state vector.
STATE_NAMES = ("z_c", "dz_c", "phi", "dphi", "z_f", "dz_f", "z_r", "dz_r")
#: Order of the held inputs (forces held, road extrapolated to the step end).
HELD_INPUT_NAMES = ("u_f", "u_r", "z0_f", "dz0_f", "z0_r", "dz0_r")

Vector8 = Tuple[float, float, float, float, float, float, float, float]


def suspension_forces(ops: Any, p: Sequence[float], x: Sequence[float]) -> Tuple[float, float, float, float]:
    """Spring plus damper force of the front and rear suspensions and the two deflections.

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernel backend (``FLOAT_OPS`` on plain floats).
    p : sequence of float
        Packed plant parameters (see :meth:`HalfCarPlant._pack`).
    x : sequence of float
        State ``[z_c, dz_c, phi, dphi, z_f, dz_f, z_r, dz_r]`` (m, m/s, rad, rad/s, ...).

    Returns
    -------
    tuple
        ``(F_front, F_rear, dy_f, dy_r)``: suspension forces (N, positive when the suspension
        pulls body and wheel together) and deflections (m, positive in extension).
    """
    a, b = p[4], p[5]
    z_c, dz_c, phi, dphi, z_f, dz_f, z_r, dz_r = x
    dy_f = z_c + a * phi - z_f
    dy_r = z_c - b * phi - z_r
    vy_f = dz_c + a * dphi - dz_f
    vy_r = dz_c - b * dphi - dz_r
    force_f = p[6] * dy_f + p[7] * dy_f * dy_f * dy_f + ops.where(vy_f > 0.0, p[10], p[11]) * vy_f
    force_r = p[8] * dy_r + p[9] * dy_r * dy_r * dy_r + ops.where(vy_r > 0.0, p[12], p[13]) * vy_r
    return force_f, force_r, dy_f, dy_r


def damper_velocities(p: Sequence[float], x: Sequence[float]) -> Tuple[float, float]:
    """The front and rear damper velocities (m/s, positive in extension): the half-car's event indicators."""
    a, b = p[4], p[5]
    return x[1] + a * x[3] - x[5], x[1] - b * x[3] - x[7]


def tyre_forces(p: Sequence[float], x: Sequence[float], z0_f: float, dz0_f: float, z0_r: float,
                dz0_r: float) -> Tuple[float, float]:
    """The front and rear dynamic tyre loads ``F_t = k_t (z_w - z0) + b_t (dz_w - dz0)`` (N).

    Parameters
    ----------
    p : sequence of float
        Packed plant parameters (see :meth:`HalfCarPlant._pack`).
    x : sequence of float
        State (SI units, order :data:`STATE_NAMES`).
    z0_f, dz0_f, z0_r, dz0_r : float
        Road heights (m) and their rates (m/s) under the front and rear tyres.
    """
    k_tf, b_tf, k_tr, b_tr = p[14], p[15], p[16], p[17]
    return k_tf * (x[4] - z0_f) + b_tf * (x[5] - dz0_f), k_tr * (x[6] - z0_r) + b_tr * (x[7] - dz0_r)


def halfcar_derivatives(ops: Any, p: Sequence[float], x: Sequence[float], u_f: float, u_r: float,
                        z0_f: float, dz0_f: float, z0_r: float, dz0_r: float) -> Vector8:
    """Time derivative of the half-car state.

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernel backend (``FLOAT_OPS`` on plain floats).
    p : sequence of float
        Packed plant parameters (see :meth:`HalfCarPlant._pack`).
    x : sequence of float
        State (SI units, order :data:`STATE_NAMES`).
    u_f, u_r : float
        Actuator forces applied between body and wheel (N, positive pushes the body up).
    z0_f, dz0_f, z0_r, dz0_r : float
        Road heights (m) and their rates (m/s) under the front and rear tyres.
    """
    mass, inertia, m_f, m_r, a, b = p[0], p[1], p[2], p[3], p[4], p[5]
    force_f, force_r, _, _ = suspension_forces(ops, p, x)
    tire_f, tire_r = tyre_forces(p, x, z0_f, dz0_f, z0_r, dz0_r)
    return (x[1], (u_f + u_r - force_f - force_r) / mass,
            x[3], (a * (u_f - force_f) - b * (u_r - force_r)) / inertia,
            x[5], (force_f - tire_f - u_f) / m_f,
            x[7], (force_r - tire_r - u_r) / m_r)


class HalfCarPlant(KernelBlock):
    """4-DOF nonlinear half-car with front and rear force actuators (spec section 2).

    State outputs: the eight states, the suspension deflections, and the performance outputs of
    spec 2.5. The body accelerations ``ddz_c``, ``ddphi`` and the tyre forces are evaluated at the
    end of each step with the inputs held (forces) or extrapolated (road) over that step, so they
    do not depend on the inputs being set at the current communication point: they are state
    outputs (``dependencies=""``), for monitoring only. At the start time they use the inputs'
    values at initialization (the start values).
    """

    description = ("Half-car active suspension: 4-DOF nonlinear half vehicle (body heave and pitch, front and "
                   "rear unsprung masses) with cubic springs, two-slope dampers, linear tyres and front/rear "
                   "force actuators. Outputs the states, body accelerations, suspension deflections and tyre-load "
                   "ratios. RK4 with n_substeps per communication step, forces held, road extrapolated linearly.")
    parameters = (
        Parameter("m_body", 690.0, "kg", "body (sprung) mass M", min=1.0, max=1e5),
        Parameter("i_pitch", 1222.0, "kg.m2", "body pitch moment of inertia I", min=1.0, max=1e6),
        Parameter("m_f", 40.0, "kg", "front unsprung mass", min=0.1, max=1e4),
        Parameter("m_r", 45.0, "kg", "rear unsprung mass", min=0.1, max=1e4),
        Parameter("a", 1.3, "m", "distance from the centre of gravity to the front axle", min=0.01, max=20.0),
        Parameter("b", 1.5, "m", "distance from the centre of gravity to the rear axle", min=0.01, max=20.0),
        Parameter("k_fl", 18000.0, "N/m", "front suspension linear stiffness", min=0.0, max=1e8),
        Parameter("k_rl", 22000.0, "N/m", "rear suspension linear stiffness", min=0.0, max=1e8),
        Parameter("k_fn", 1800.0, "N/m3", "front suspension cubic stiffness", min=-1e10, max=1e10),
        Parameter("k_rn", 2200.0, "N/m3", "rear suspension cubic stiffness", min=-1e10, max=1e10),
        Parameter("b_fe", 1200.0, "N.s/m", "front damper coefficient in extension", min=0.0, max=1e7),
        Parameter("b_re", 1200.0, "N.s/m", "rear damper coefficient in extension", min=0.0, max=1e7),
        Parameter("b_fc", 1000.0, "N.s/m", "front damper coefficient in compression", min=0.0, max=1e7),
        Parameter("b_rc", 1000.0, "N.s/m", "rear damper coefficient in compression", min=0.0, max=1e7),
        Parameter("k_tf", 200000.0, "N/m", "front tyre stiffness", min=0.0, max=1e9),
        Parameter("k_tr", 200000.0, "N/m", "rear tyre stiffness", min=0.0, max=1e9),
        Parameter("b_tf", 0.0, "N.s/m", "front tyre damping", min=0.0, max=1e7),
        Parameter("b_tr", 0.0, "N.s/m", "rear tyre damping", min=0.0, max=1e7),
        Parameter("g", 9.81, "m/s2", "gravitational acceleration (static tyre loads)", min=0.1, max=100.0),
        Parameter("defl_max", 0.1, "m", "suspension deflection limit |defl| <= defl_max", min=1e-6, max=10.0),
        Parameter("n_substeps", 10, "", "RK4 sub-steps per communication step", min=1, max=100000, kind=int),
        Parameter("solver", "rk4", "", "integration method: rk4 (fixed n_substeps) or a scipy solve_ivp method "
                  "(rtol 1e-8, atol 1e-10)", choices=("rk4", "RK45", "LSODA", "Radau", "BDF")),
        Parameter("z_c0", 0.01, "m", "initial body heave", min=-10.0, max=10.0),
        Parameter("dz_c0", 0.0, "m/s", "initial heave velocity", min=-100.0, max=100.0),
        Parameter("phi0", 0.01, "rad", "initial pitch angle", min=-1.0, max=1.0),
        Parameter("dphi0", 0.0, "rad/s", "initial pitch rate", min=-100.0, max=100.0),
        Parameter("z_f0", 0.0, "m", "initial front unsprung-mass displacement", min=-10.0, max=10.0),
        Parameter("dz_f0", 0.0, "m/s", "initial front unsprung-mass velocity", min=-100.0, max=100.0),
        Parameter("z_r0", 0.0, "m", "initial rear unsprung-mass displacement", min=-10.0, max=10.0),
        Parameter("dz_r0", 0.0, "m/s", "initial rear unsprung-mass velocity", min=-100.0, max=100.0),
    )
    inputs = (
        Input("u_f", 0.0, "N", "front actuator force actually applied (positive pushes the body up, the wheel down)"),
        Input("u_r", 0.0, "N", "rear actuator force actually applied"),
        Input("z0_f", 0.0, "m", "road height under the front tyre"),
        Input("z0_r", 0.0, "m", "road height under the rear tyre"),
        Input("dz0_f", 0.0, "m/s", "rate of the road height under the front tyre"),
        Input("dz0_r", 0.0, "m/s", "rate of the road height under the rear tyre"),
    )
    outputs = (
        Output("z_c", "m", "body heave at the centre of gravity, positive up"),
        Output("dz_c", "m/s", "body heave velocity"),
        Output("phi", "rad", "body pitch angle, positive nose up"),
        Output("dphi", "rad/s", "body pitch rate"),
        Output("z_f", "m", "front unsprung-mass displacement"),
        Output("dz_f", "m/s", "front unsprung-mass velocity"),
        Output("z_r", "m", "rear unsprung-mass displacement"),
        Output("dz_r", "m/s", "rear unsprung-mass velocity"),
        Output("ddz_c", "m/s2", "body heave acceleration with the forces held over the last step"),
        Output("ddphi", "rad/s2", "body pitch acceleration with the forces held over the last step"),
        Output("defl_f", "m", "front suspension deflection z_c + a phi - z_f (positive in extension)"),
        Output("defl_r", "m", "rear suspension deflection z_c - b phi - z_r"),
        Output("tire_force_f", "N", "front dynamic tyre load k_tf (z_f - z0_f) + b_tf (dz_f - dz0_f)"),
        Output("tire_force_r", "N", "rear dynamic tyre load"),
        Output("tire_load_ratio_f", "", "|tire_force_f| / static front tyre load (must stay < 1)"),
        Output("tire_load_ratio_r", "", "|tire_force_r| / static rear tyre load (must stay < 1)"),
        Output("defl_upper", "m", "deflection limit +defl_max (constant, for plots)"),
        Output("defl_lower", "m", "deflection limit -defl_max (constant, for plots)"),
        Output("tire_load_ratio_limit", "", "tyre-load ratio limit 1 (lift-off; constant, for plots)"),
    )
    states = (
        State("state", "m, m/s, rad, rad/s", "[z_c, dz_c, phi, dphi, z_f, dz_f, z_r, dz_r] (kernel states "
              "state_z_c ... state_dz_r)"),
        State("held_inputs", "N, m, m/s", "actuator forces and road values used over the last step "
                                           "(for the end-of-step accelerations and tyre loads; kernel states "
                                           "held_u_f ... held_dz0_r)"),
        State("static_load_f", "N", "static front tyre load (constant)"),
        State("static_load_r", "N", "static rear tyre load (constant)"),
    )
    kernel_states = (*(f"state_{name}" for name in STATE_NAMES), *(f"held_{name}" for name in HELD_INPUT_NAMES),
                     "static_load_f", "static_load_r")
    native_options = {"solver": (("rk4",), "scipy's solve_ivp runs in the Python FMU only")}
    default_experiment = Experiment(0.0, 5.0, 1e-3)
    continuous_states = tuple(ContinuousState(f"state_{name}", unit, unit + "/s" if "/" not in unit else unit + "2",
                                              what)
                              for name, unit, what in (("z_c", "m", "body heave"), ("dz_c", "m/s", "heave velocity"),
                                                       ("phi", "rad", "pitch angle"), ("dphi", "rad/s", "pitch rate"),
                                                       ("z_f", "m", "front unsprung displacement"),
                                                       ("dz_f", "m/s", "front unsprung velocity"),
                                                       ("z_r", "m", "rear unsprung displacement"),
                                                       ("dz_r", "m/s", "rear unsprung velocity")))
    event_indicators = ("front damper velocity dz_c + a dphi - dz_f: the damper switches between b_fc and b_fe at 0",
                        "rear damper velocity dz_c - b dphi - dz_r: the damper switches between b_rc and b_re at 0")

    # ------------------------------------------------------------------ Python-side views of the kernel states
    @property
    def state(self) -> Vector8:
        """``(z_c, dz_c, phi, dphi, z_f, dz_f, z_r, dz_r)`` (m, m/s, rad, rad/s, ...)."""
        return (self.state_z_c, self.state_dz_c, self.state_phi, self.state_dphi,
                self.state_z_f, self.state_dz_f, self.state_z_r, self.state_dz_r)

    @property
    def held_inputs(self) -> Tuple[float, float, float, float, float, float]:
        """``(u_f, u_r, z0_f, dz0_f, z0_r, dz0_r)`` held (forces) or extrapolated (road) to the step end."""
        return (self.held_u_f, self.held_u_r, self.held_z0_f, self.held_dz0_f, self.held_z0_r, self.held_dz0_r)

    @property
    def _params(self) -> Tuple[float, ...]:
        """The packed parameters of :func:`halfcar_derivatives` (see :meth:`_pack`)."""
        return self._pack()

    def _set_state(self, x: Sequence[float]) -> None:
        (self.state_z_c, self.state_dz_c, self.state_phi, self.state_dphi,
         self.state_z_f, self.state_dz_f, self.state_z_r, self.state_dz_r) = x

    def _hold_inputs(self, ops, h: float) -> None:
        """Forces held and the road extrapolated to the end of a step of ``h`` seconds."""
        self.held_u_f, self.held_u_r = self.u_f, self.u_r
        self.held_z0_f, self.held_dz0_f = self.z0_f + self.dz0_f * h, self.dz0_f
        self.held_z0_r, self.held_dz0_r = self.z0_r + self.dz0_r * h, self.dz0_r

    def _pack(self) -> Tuple[float, ...]:
        """Parameters in the order :func:`halfcar_derivatives` reads them."""
        return (self.m_body, self.i_pitch, self.m_f, self.m_r, self.a, self.b,
                self.k_fl, self.k_fn, self.k_rl, self.k_rn,
                self.b_fe, self.b_fc, self.b_re, self.b_rc,
                self.k_tf, self.b_tf, self.k_tr, self.b_tr)

    # ------------------------------------------------------------------ kernels
    def kernel_init(self, ops) -> None:
        self.static_load_f = (self.m_body * self.b / (self.a + self.b) + self.m_f) * self.g
        self.static_load_r = (self.m_body * self.a / (self.a + self.b) + self.m_r) * self.g
        self._set_state((self.z_c0, self.dz_c0, self.phi0, self.dphi0, self.z_f0, self.dz_f0, self.z_r0, self.dz_r0))
        # Inputs at initialization; after each step: forces held and road extrapolated to t + h.
        (self.held_u_f, self.held_u_r, self.held_z0_f, self.held_dz0_f, self.held_z0_r,
         self.held_dz0_r) = (self.u_f, self.u_r, self.z0_f, self.dz0_f, self.z0_r, self.dz0_r)

    def kernel_outputs(self, ops) -> None:
        x = self.state
        p = self._pack()
        (self.z_c, self.dz_c, self.phi, self.dphi, self.z_f, self.dz_f, self.z_r, self.dz_r) = x
        u_f, u_r, z0_f, dz0_f, z0_r, dz0_r = self.held_inputs
        derivative = halfcar_derivatives(ops, p, x, u_f, u_r, z0_f, dz0_f, z0_r, dz0_r)
        self.ddz_c = derivative[1]
        self.ddphi = derivative[3]
        _, _, self.defl_f, self.defl_r = suspension_forces(ops, p, x)
        tire_force_f, tire_force_r = tyre_forces(p, x, z0_f, dz0_f, z0_r, dz0_r)
        self.tire_force_f, self.tire_force_r = tire_force_f, tire_force_r
        self.tire_load_ratio_f = ops.abs(tire_force_f) / self.static_load_f
        self.tire_load_ratio_r = ops.abs(tire_force_r) / self.static_load_r
        self.defl_upper = self.defl_max
        self.defl_lower = -self.defl_max
        self.tire_load_ratio_limit = 1.0

    def kernel_advance(self, ops, t: float, h: float) -> None:
        """RK4 with ``n_substeps`` sub-steps, forces held and road extrapolated from ``t``."""
        self._set_state(_rk4(ops, self._pack(), self.state, h, self.kernel_substeps(ops, h), self.u_f, self.u_r,
                             self.z0_f, self.dz0_f, self.z0_r, self.dz0_r))
        self._hold_inputs(ops, h)

    def kernel_substeps(self, ops, h):
        return self.n_substeps

    def kernel_derivatives(self, ops, t, x):
        """:func:`halfcar_derivatives` with the present inputs (forces and road heights and rates)."""
        return halfcar_derivatives(ops, self._pack(), x, self.u_f, self.u_r, self.z0_f, self.dz0_f, self.z0_r,
                                   self.dz0_r)

    def kernel_event_indicators(self, ops, t, x):
        """The two damper velocities (m/s): each damper's slope switches where its velocity crosses 0."""
        return damper_velocities(self._pack(), x)

    def kernel_me_inputs(self, ops) -> None:
        # Model Exchange: the accelerations and tyre loads are those of the present inputs
        (self.held_u_f, self.held_u_r, self.held_z0_f, self.held_dz0_f, self.held_z0_r,
         self.held_dz0_r) = (self.u_f, self.u_r, self.z0_f, self.dz0_f, self.z0_r, self.dz0_r)

    # ------------------------------------------------------------------ the Python-only solvers
    def initialize(self) -> None:
        super().initialize()
        self._integrator = None if self.solver == "rk4" else make_integrator(self.solver, rtol=1e-8, atol=1e-10)

    def advance(self, t: float, h: float) -> None:
        if self._integrator is None:
            self.compiled_advance(t, h)
            return
        p = self._pack()
        u_f, u_r = self.u_f, self.u_r
        z0_f, dz0_f, z0_r, dz0_r = self.z0_f, self.dz0_f, self.z0_r, self.dz0_r

        def rhs(s: float, x: np.ndarray) -> np.ndarray:
            return np.array(halfcar_derivatives(FLOAT_OPS, p, x, u_f, u_r, z0_f + dz0_f * (s - t), dz0_f,
                                                z0_r + dz0_r * (s - t), dz0_r))
        x = self._integrator.integrate(rhs, t, np.array(self.state), h)
        self._set_state(tuple(float(v) for v in x))
        self._hold_inputs(FLOAT_OPS, h)


def _rk4(ops: Any, p: Sequence[float], x: Vector8, h: float, substeps: int, u_f: float, u_r: float,
         z0_f: float, dz0_f: float, z0_r: float, dz0_r: float) -> Vector8:
    """Classical RK4 over ``[t, t + h]`` in ``substeps`` equal steps (an ``ops.fold``).

    The road is extrapolated linearly from the step start: ``t`` enters only through ``s - t``.
    """
    def f(s, x):  # s: the time since the step start
        return halfcar_derivatives(ops, p, x, u_f, u_r, z0_f + dz0_f * s, dz0_f, z0_r + dz0_r * s, dz0_r)

    return tuple(rk4_ops(f, 0.0, x, h, substeps, ops))
