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

Integrated with classical RK4 (``n_substeps`` per communication step) in plain floats, the inputs
held over the step.
"""

from __future__ import annotations

import math
from typing import Tuple

from ..core import Block, Experiment, Input, Output, Parameter, State

_State = Tuple[float, float, float, float, float, float]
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


class AgvVehicle(Block):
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

    def check_parameters(self) -> None:
        if self.vx0 < 0.0:
            raise self.parameter_error(f"vx0 = {self.vx0:g} m/s must be >= 0")

    def initialize(self) -> None:
        self.state: _State = (float(self.x0), float(self.y0), float(self.psi0), float(self.vx0), 0.0, 0.0)
        wheelbase = self.lf + self.lr
        self._fz_front = self.m * self.g * self.lr / wheelbase
        self._fz_rear = self.m * self.g * self.lf / wheelbase
        self._peak_front = self.mu * self._fz_front
        self._peak_rear = self.mu * self._fz_rear
        self._rolling = self.m * self.g * self.f_roll

    # ------------------------------------------------------------------ model
    def _steer(self, u: float) -> float:
        delta = self.steering_ratio * u
        limit = self.delta_max
        return limit if delta > limit else (-limit if delta < -limit else delta)

    def _lateral_forces(self, delta: float, vx: float, vy: float, gamma: float) -> Tuple[float, float, float, float]:
        """Slip angles (rad) and axle lateral forces (N): alpha_f, alpha_r, F_yf, F_yr."""
        vxs = vx if vx > 1.0 else 1.0
        alpha_f = delta - math.atan2(vy + self.lf * gamma, vxs)
        alpha_r = -math.atan2(vy - self.lr * gamma, vxs)
        if self.tyre_model == 1:
            peak_f = self._peak_front
            peak_r = self._peak_rear
            fy_f = peak_f * math.tanh(self.cf * alpha_f / peak_f)
            fy_r = peak_r * math.tanh(self.cr * alpha_r / peak_r)
        else:
            fy_f = self.cf * alpha_f
            fy_r = self.cr * alpha_r
        return alpha_f, alpha_r, fy_f, fy_r

    def _derivatives(self, s: _State, delta: float, torque: float) -> _State:
        """d(state)/dt at state ``s`` with road-wheel angle ``delta`` (rad) and wheel torque ``torque`` (N m)."""
        fx = torque / self.wheel_radius
        fx_f = self.front_drive_share * fx
        return self._rhs(s, delta, math.cos(delta), math.sin(delta), fx_f, fx - fx_f)

    def _rhs(self, s: _State, delta: float, cos_d: float, sin_d: float, fx_f: float, fx_r: float) -> _State:
        x, y, psi, vx, vy, gamma = s
        _, _, fy_f, fy_r = self._lateral_forces(delta, vx, vy, gamma)
        front_lateral = fx_f * sin_d + fy_f * cos_d
        resistance = self._rolling + self.c_aero * vx * abs(vx)
        m = self.m
        vx_dot = (fx_f * cos_d - fy_f * sin_d + fx_r - resistance) / m + vy * gamma
        vy_dot = (front_lateral + fy_r) / m - vx * gamma
        gamma_dot = (self.lf * front_lateral - self.lr * fy_r) / self.iz
        return (vx * math.cos(psi) - vy * math.sin(psi), vx * math.sin(psi) + vy * math.cos(psi), gamma,
                vx_dot, vy_dot, gamma_dot)

    # ------------------------------------------------------------------ block interface
    def update_outputs(self) -> None:
        x, y, psi, vx, vy, gamma = self.state
        delta = self._steer(self.steer_column_angle)
        alpha_f, alpha_r, fy_f, fy_r = self._lateral_forces(delta, vx, vy, gamma)
        fx = self.wheel_torque_total / self.wheel_radius
        fx_f = self.front_drive_share * fx
        cos_d = math.cos(delta)
        sin_d = math.sin(delta)
        m = self.m
        resistance = self._rolling + self.c_aero * vx * abs(vx)
        self.x = x
        self.y = y
        self.psi = psi
        self.vx = vx
        self.vy = vy
        self.yaw_rate = gamma
        self.beta = math.atan2(vy, vx)
        self.ax = (fx_f * cos_d - fy_f * sin_d + (fx - fx_f) - resistance) / m + vy * gamma
        self.ay = (fx_f * sin_d + fy_f * cos_d + fy_r) / m
        self.delta_f = delta
        self.alpha_f = alpha_f
        self.alpha_r = alpha_r
        self.fy_front = fy_f
        self.fy_rear = fy_r

    def advance(self, t: float, h: float) -> None:
        delta = self._steer(self.steer_column_angle)
        fx = self.wheel_torque_total / self.wheel_radius
        fx_f = self.front_drive_share * fx
        fx_r = fx - fx_f
        cos_d = math.cos(delta)
        sin_d = math.sin(delta)
        f = self._rhs
        s = self.state
        n = self.n_substeps
        dt = h / n
        half = 0.5 * dt
        sixth = dt / 6.0
        for _ in range(n):
            x, y, p, u, v, r = s
            a1, b1, c1, d1, e1, f1 = f(s, delta, cos_d, sin_d, fx_f, fx_r)
            a2, b2, c2, d2, e2, f2 = f((x + half * a1, y + half * b1, p + half * c1,
                                        u + half * d1, v + half * e1, r + half * f1), delta, cos_d, sin_d, fx_f, fx_r)
            a3, b3, c3, d3, e3, f3 = f((x + half * a2, y + half * b2, p + half * c2,
                                        u + half * d2, v + half * e2, r + half * f2), delta, cos_d, sin_d, fx_f, fx_r)
            a4, b4, c4, d4, e4, f4 = f((x + dt * a3, y + dt * b3, p + dt * c3,
                                        u + dt * d3, v + dt * e3, r + dt * f3), delta, cos_d, sin_d, fx_f, fx_r)
            s = (x + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4), y + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
                 p + sixth * (c1 + 2.0 * c2 + 2.0 * c3 + c4), u + sixth * (d1 + 2.0 * d2 + 2.0 * d3 + d4),
                 v + sixth * (e1 + 2.0 * e2 + 2.0 * e3 + e4), r + sixth * (f1 + 2.0 * f2 + 2.0 * f3 + f4))
        self.state = s
