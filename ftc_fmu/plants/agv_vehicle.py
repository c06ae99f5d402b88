"""Planar single-track (bicycle) vehicle in world coordinates (AGV spec §2.3).

States ``x, y, psi`` (world pose of the CG), ``vx, vy`` (body-frame velocity) and ``gamma`` (yaw
rate). Inputs: the steering-column angle ``u`` and the total wheel torque ``T`` (both after their
actuator faults)::

    delta_f = clip(cs u, -delta_max, delta_max)
    alpha_f = delta_f - atan2(vy + lf gamma, max(vx, 1))     alpha_r = -atan2(vy - lr gamma, max(vx, 1))
    F_yf = mu F_zf tanh(C_f alpha_f / (mu F_zf))             (tyre_model 1; tyre_model 0: F_yf = C_f alpha_f)
    F_x  = T / R,   F_xf = k_f F_x,   F_xr = (1 - k_f) F_x
    m (vx' - vy gamma) = F_xf cos delta_f - F_yf sin delta_f + F_xr - F_res
    m (vy' + vx gamma) = F_xf sin delta_f + F_yf cos delta_f + F_yr
    I_z gamma'         = l_f (F_xf sin delta_f + F_yf cos delta_f) - l_r F_yr
    x' = vx cos psi - vy sin psi,   y' = vx sin psi + vy cos psi,   psi' = gamma

Integrated with classical RK4 (``n_substeps`` per communication step), the inputs held over the
step. The math is written as kernels (:class:`~ftc_fmu.core.kernels.KernelBlock`): the Python block
and the native FMU perform the same operations.
"""

from __future__ import annotations

from typing import Any, Sequence, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.integrators import rk4_ops
from ..core.kernels import ContinuousState, KernelBlock

_State = Tuple[Any, Any, Any, Any, Any, Any]
_STEER = ("steer_column_angle",)
_STEER_AND_TORQUE = ("steer_column_angle", "wheel_torque_total")


def nominal_input_gain(m: float, iz: float, lf: float, cf: float, steering_ratio: float,
                       preview_length: float) -> float:
    """b = (C_f/m + L l_f C_f/I_z) c_s, the nominal gain from column angle to preview acceleration (1/s^2)."""
    return (cf / m + preview_length * lf * cf / iz) * steering_ratio


def nominal_lateral_coefficients(m: float, iz: float, lf: float, lr: float, cf: float, cr: float,
                                 vx: float, preview_length: float) -> Tuple[float, float, float, float]:
    """A = [a11, a21 L, a12, a22 L] of eq. (11) at the speed ``vx`` (m/s), linear tyres (spec §2.2)."""
    a11 = -(cf + cr) / (m * vx)
    a12 = (cr * lr - cf * lf) / (m * vx * vx) - 1.0
    a21 = (lr * cr - lf * cf) / iz
    a22 = -(lf * lf * cf + lr * lr * cr) / (iz * vx)
    return a11, a21 * preview_length, a12, a22 * preview_length


class AgvVehicle(KernelBlock):
    """Four-wheel in-wheel-motor passenger car as a planar 3-DOF single-track model (spec §2.3).

    The vehicle knows nothing of the path: it integrates its world pose and body velocities under
    the steering-column angle and total wheel torque it receives. ``ax``, ``ay``, ``delta_f``,
    ``alpha_f`` and ``fy_front`` read the current inputs (direct feedthrough); the pose, the
    velocities, ``beta``, ``alpha_r`` and ``fy_rear`` are state outputs.
    """

    description = ("Planar single-track vehicle (bicycle model) with tanh-saturated tyres, in world "
                   "coordinates: steering-column angle and total wheel torque in; pose, body velocities, "
                   "accelerations, slip angles and axle lateral forces out (AGV path-following spec §2.3).")
    parameters = (
        Parameter("m", 1412.0, "kg", "vehicle mass", min=1.0, max=1e6),
        Parameter("iz", 1536.7, "kg.m2", "yaw moment of inertia", min=1e-3, max=1e7),
        Parameter("lf", 1.06, "m", "distance from the CG to the front axle", min=1e-3, max=100.0),
        Parameter("lr", 1.85, "m", "distance from the CG to the rear axle", min=1e-3, max=100.0),
        Parameter("half_track", 0.80, "m", "half track d (unused without torque vectoring)", min=0.0, max=10.0),
        Parameter("cf", 128916.0, "N/rad", "front axle cornering stiffness C_f", min=1.0, max=1e8),
        Parameter("cr", 85944.0, "N/rad", "rear axle cornering stiffness C_r", min=1.0, max=1e8),
        Parameter("wheel_radius", 0.325, "m", "effective wheel radius R", min=1e-3, max=10.0),
        Parameter("steering_ratio", 0.0625, "", "c_s: road-wheel angle per steering-column angle", min=1e-4, max=10.0),
        Parameter("mu", 0.85, "", "tyre-road friction coefficient (0.85 dry S-curve, 0.5 wet DLC)", min=1e-3, max=3.0),
        Parameter("g", 9.81, "m/s2", "gravitational acceleration", min=0.0, max=100.0),
        Parameter("delta_max", 0.60, "rad", "road-wheel steering limit", min=1e-3, max=1.5),
        Parameter("f_roll", 0.0, "", "rolling-resistance coefficient (force m g f_roll)", min=0.0, max=1.0),
        Parameter("c_aero", 0.0, "N.s2/m2", "aerodynamic drag coefficient 0.5 rho C_d A (force c_aero vx|vx|)", min=0.0, max=100.0),
        Parameter("front_drive_share", 0.5, "", "share k_f of the wheel torque on the front axle", min=0.0, max=1.0),
        Parameter("tyre_model", 1, "", "lateral tyre model: 0 linear (paper eq. (5)), 1 tanh saturation at mu F_z",
                  kind=int, choices=(0, 1)),
        Parameter("x0", 0.0, "m", "initial world X of the CG", min=-1e7, max=1e7),
        Parameter("y0", 3.0, "m", "initial world Y of the CG", min=-1e7, max=1e7),
        Parameter("psi0", -0.03, "rad", "initial yaw angle", min=-1e3, max=1e3),
        Parameter("vx0", 35.0 / 3.6, "m/s", "initial forward speed", min=0.0, max=100.0),
        Parameter("n_substeps", 2, "", "RK4 sub-steps per communication step", kind=int, min=1, max=10000),
    )
    inputs = (
        Input("steer_column_angle", 0.0, "rad", "steering-column angle u_act (after the steering fault)"),
        Input("wheel_torque_total", 0.0, "N.m", "total wheel torque T_act of the four motors (after the traction fault)"),
    )
    outputs = (
        Output("x", "m", "world X of the CG"),
        Output("y", "m", "world Y of the CG"),
        Output("psi", "rad", "yaw angle, counter-clockwise from X, unwrapped"),
        Output("vx", "m/s", "body-frame forward velocity"),
        Output("vy", "m/s", "body-frame lateral velocity (left positive)"),
        Output("yaw_rate", "rad/s", "yaw rate gamma"),
        Output("beta", "rad", "sideslip angle atan2(vy, vx)"),
        Output("ax", "m/s2", "d vx/dt (body-frame derivative, not an accelerometer signal)", depends_on=_STEER_AND_TORQUE),
        Output("ay", "m/s2", "lateral acceleration d vy/dt + vx gamma", depends_on=_STEER_AND_TORQUE),
        Output("delta_f", "rad", "road-wheel steering angle c_s u after clipping", depends_on=_STEER),
        Output("alpha_f", "rad", "front axle slip angle", depends_on=_STEER),
        Output("alpha_r", "rad", "rear axle slip angle"),
        Output("fy_front", "N", "front axle lateral force", depends_on=_STEER),
        Output("fy_rear", "N", "rear axle lateral force"),
    )
    states = (
        State("x, y, psi", "m, m, rad", "world pose of the CG"),
        State("vx, vy, gamma", "m/s, m/s, rad/s", "body-frame velocities and yaw rate"),
    )
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    kernel_states = ("state_x", "state_y", "state_psi", "state_vx", "state_vy", "state_gamma",
                     "peak_front", "peak_rear", "rolling")
    continuous_states = (
        ContinuousState("state_x", "m", "m/s", "world X of the CG"),
        ContinuousState("state_y", "m", "m/s", "world Y of the CG"),
        ContinuousState("state_psi", "rad", "rad/s", "yaw angle"),
        ContinuousState("state_vx", "m/s", "m/s2", "body-frame forward velocity"),
        ContinuousState("state_vy", "m/s", "m/s2", "body-frame lateral velocity"),
        ContinuousState("state_gamma", "rad/s", "rad/s2", "yaw rate"),
    )
    event_indicators = ("vx - 1 m/s: the slip angles use max(vx, 1 m/s) below it",)

    @property
    def state(self) -> _State:
        """``(x, y, psi, vx, vy, gamma)`` (m, m, rad, m/s, m/s, rad/s)."""
        return (self.state_x, self.state_y, self.state_psi, self.state_vx, self.state_vy, self.state_gamma)

    @state.setter
    def state(self, values: Sequence[float]) -> None:
        (self.state_x, self.state_y, self.state_psi, self.state_vx, self.state_vy,
         self.state_gamma) = (float(v) for v in values)

    def kernel_init(self, ops: Any) -> None:
        self.state_x = self.x0
        self.state_y = self.y0
        self.state_psi = self.psi0
        self.state_vx = self.vx0
        self.state_vy = 0.0
        self.state_gamma = 0.0
        wheelbase = self.lf + self.lr
        fz_front = self.m * self.g * self.lr / wheelbase
        fz_rear = self.m * self.g * self.lf / wheelbase
        self.peak_front = self.mu * fz_front
        self.peak_rear = self.mu * fz_rear
        self.rolling = self.m * self.g * self.f_roll

    # ------------------------------------------------------------------ model
    def _steer(self, ops: Any, u: Any) -> Any:
        """The road-wheel angle delta_f (rad) of the column angle ``u`` (rad), clipped at delta_max."""
        delta = self.steering_ratio * u
        limit = self.delta_max
        return ops.where(delta > limit, limit, ops.where(delta < -limit, -limit, delta))

    def _lateral_forces(self, ops: Any, delta: Any, vx: Any, vy: Any, gamma: Any) -> Tuple[Any, Any, Any, Any]:
        """Slip angles (rad) and axle lateral forces (N): alpha_f, alpha_r, F_yf, F_yr."""
        vxs = ops.where(vx > 1.0, vx, 1.0)
        alpha_f = delta - ops.atan2(vy + self.lf * gamma, vxs)
        alpha_r = -ops.atan2(vy - self.lr * gamma, vxs)

        def saturated() -> Tuple[Any, Any]:
            peak_f = self.peak_front
            peak_r = self.peak_rear
            return (peak_f * ops.tanh(self.cf * alpha_f / peak_f), peak_r * ops.tanh(self.cr * alpha_r / peak_r))

        # a branch: the linear model must not divide by a zero peak force (g = 0)
        fy_f, fy_r = ops.cond(self.tyre_model == 1, saturated, lambda: (self.cf * alpha_f, self.cr * alpha_r))
        return alpha_f, alpha_r, fy_f, fy_r

    def _derivatives(self, ops: Any, s: _State, delta: Any, torque: Any) -> _State:
        """d(state)/dt at state ``s`` with road-wheel angle ``delta`` (rad) and wheel torque ``torque`` (N m)."""
        fx = torque / self.wheel_radius
        fx_f = self.front_drive_share * fx
        return self._rhs(ops, s, delta, ops.cos(delta), ops.sin(delta), fx_f, fx - fx_f)

    def _rhs(self, ops: Any, s: _State, delta: Any, cos_d: Any, sin_d: Any, fx_f: Any, fx_r: Any) -> _State:
        x, y, psi, vx, vy, gamma = s
        _, _, fy_f, fy_r = self._lateral_forces(ops, delta, vx, vy, gamma)
        front_lateral = fx_f * sin_d + fy_f * cos_d
        resistance = self.rolling + self.c_aero * vx * ops.abs(vx)
        m = self.m
        vx_dot = (fx_f * cos_d - fy_f * sin_d + fx_r - resistance) / m + vy * gamma
        vy_dot = (front_lateral + fy_r) / m - vx * gamma
        gamma_dot = (self.lf * front_lateral - self.lr * fy_r) / self.iz
        cos_psi = ops.cos(psi)
        sin_psi = ops.sin(psi)
        return (vx * cos_psi - vy * sin_psi, vx * sin_psi + vy * cos_psi, gamma, vx_dot, vy_dot, gamma_dot)

    # ------------------------------------------------------------------ kernels
    def kernel_outputs(self, ops: Any) -> None:
        x, y, psi, vx, vy, gamma = self.state
        delta = self._steer(ops, self.steer_column_angle)
        alpha_f, alpha_r, fy_f, fy_r = self._lateral_forces(ops, delta, vx, vy, gamma)
        fx = self.wheel_torque_total / self.wheel_radius
        fx_f = self.front_drive_share * fx
        cos_d = ops.cos(delta)
        sin_d = ops.sin(delta)
        m = self.m
        resistance = self.rolling + self.c_aero * vx * ops.abs(vx)
        self.x = x
        self.y = y
        self.psi = psi
        self.vx = vx
        self.vy = vy
        self.yaw_rate = gamma
        self.beta = ops.atan2(vy, vx)
        self.ax = (fx_f * cos_d - fy_f * sin_d + (fx - fx_f) - resistance) / m + vy * gamma
        self.ay = (fx_f * sin_d + fy_f * cos_d + fy_r) / m
        self.delta_f = delta
        self.alpha_f = alpha_f
        self.alpha_r = alpha_r
        self.fy_front = fy_f
        self.fy_rear = fy_r

    def kernel_derivatives(self, ops: Any, t: Any, x: Any) -> _State:
        """d(state)/dt with the present steering-column angle and wheel torque."""
        return self._derivatives(ops, tuple(x), self._steer(ops, self.steer_column_angle), self.wheel_torque_total)

    def kernel_event_indicators(self, ops: Any, t: Any, x: Any) -> Tuple[Any]:
        return (x[3] - 1.0,)

    def kernel_advance(self, ops: Any, t: Any, h: Any) -> None:
        """Classical RK4 (:func:`~ftc_fmu.core.integrators.rk4_ops`), ``n_substeps`` sub-steps, the inputs held."""
        delta = self._steer(ops, self.steer_column_angle)
        fx = self.wheel_torque_total / self.wheel_radius
        fx_f = self.front_drive_share * fx
        fx_r = fx - fx_f
        cos_d = ops.cos(delta)
        sin_d = ops.sin(delta)

        def f(ti: Any, s: Any) -> _State:
            return self._rhs(ops, tuple(s), delta, cos_d, sin_d, fx_f, fx_r)

        (self.state_x, self.state_y, self.state_psi, self.state_vx, self.state_vy,
         self.state_gamma) = rk4_ops(f, t, self.state, h, self.kernel_substeps(ops, h), ops)

    def kernel_substeps(self, ops: Any, h: Any) -> Any:
        return self.n_substeps
