"""One-link robot arm with an unmodeled first-order dynamics state (spec ``pure_feedback_arm.md`` §2.2).

    x1' = x2                                          (x1 = q, the link angle)
    x2' = (u_f - N x2 - R sin x1 + Delta(z, x)) / M   (x2 = q', R = m g L)
    z'  = -a_z z + b_z x1^2 + c_z                     (unmodeled dynamics, not measured)
    Delta(z, x) = d1 z^2 sin x1 + d2 z x2

with ``a_z`` = ``unmod_decay``, ``b_z`` = ``unmod_gain``, ``c_z`` = ``unmod_offset``, ``d1`` =
``delta_c1`` and ``d2`` = ``delta_c2``. The torque ``u_f`` (after the actuator fault) is held over
each communication step, and the three states are integrated with classical RK4 in sub-steps of at
most ``h_internal``.
"""

from __future__ import annotations

import math
from typing import Any, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.errors import FtcFmuError
from ..core.integrators import rk4_ops, substep_count
from ..core.kernels import ContinuousState, KernelBlock
from ..core.ops import FLOAT_OPS, KernelRequirementError


class ArmDivergedError(FtcFmuError, ArithmeticError):
    """The arm's state became non-finite (it ran away); the state before the step is kept."""


class OneLinkArm(KernelBlock):
    """One rigid link under gravity and viscous friction, with an unmodeled state ``z``.

    Outputs are state outputs (no direct feedthrough): ``q``, ``q_dot``, ``y`` (= ``q``), the
    unmodeled-dynamics state ``z_unmod`` and the torque disturbance ``delta_torque`` it causes.
    A step whose result is not finite raises :class:`ArmDivergedError` (the FMU reports it as an
    error instead of producing NaN) and leaves the state at the start of the step.
    """

    description = ("One-link robot arm M q'' + N q' + m g L sin q = u_f + Delta(z, q, q') with an "
                   "unmeasured first-order unmodeled-dynamics state z' = -a z + b q^2 + c feeding the "
                   "torque disturbance Delta = d1 z^2 sin q + d2 z q'. Outputs q, q', z and Delta are "
                   "state outputs (no direct feedthrough of the torque u_f).")
    parameters = (
        Parameter("inertia", 1.0, "kg.m2", "link inertia M", min=1e-9, max=1e9),
        Parameter("viscous_friction", 1.0, "N.m.s/rad", "viscous friction coefficient N", min=0.0, max=1e9),
        Parameter("mass", 1.0, "kg", "link mass m", min=0.0, max=1e9),
        Parameter("gravity", 10.0, "m/s2", "gravitational acceleration g", min=0.0, max=1e3),
        Parameter("link_length", 1.0, "m", "distance L used in the gravity torque m g L sin q", min=0.0, max=1e6),
        Parameter("unmod_decay", 1.0, "1/s", "decay rate a of the unmodeled state (z' = -a z + b q^2 + c)",
                  min=0.0, max=1e6),
        Parameter("unmod_gain", 1.0, "1/(rad2.s)", "gain b on q^2 in the unmodeled dynamics", min=-1e6, max=1e6),
        Parameter("unmod_offset", 0.5, "1/s", "constant input c of the unmodeled dynamics", min=-1e6, max=1e6),
        Parameter("delta_c1", 0.2, "N.m", "gain d1 of the disturbance term z^2 sin q", min=-1e6, max=1e6),
        Parameter("delta_c2", 0.1, "N.m.s/rad", "gain d2 of the disturbance term z q'", min=-1e6, max=1e6),
        Parameter("q0", 0.5, "rad", "initial link angle", min=-1e3, max=1e3),
        Parameter("q_dot0", 0.0, "rad/s", "initial angular velocity", min=-1e6, max=1e6),
        Parameter("z0", 0.5, "1", "initial unmodeled-dynamics state", min=-1e6, max=1e6),
        Parameter("h_internal", 1e-4, "s", "largest RK4 sub-step (a communication step h is split into "
                  "ceil(h / h_internal) equal sub-steps)", min=1e-9, max=10.0),
    )
    inputs = (Input("u_f", 0.0, "N.m", "torque applied by the (possibly faulty) actuator"),)
    outputs = (
        Output("q", "rad", "link angle"),
        Output("q_dot", "rad/s", "angular velocity"),
        Output("y", "rad", "measured output y = q"),
        Output("z_unmod", "1", "unmodeled-dynamics state z (diagnostic, not available to a controller)"),
        Output("delta_torque", "N.m", "torque disturbance Delta(z, q, q') of the unmodeled dynamics (diagnostic)"),
    )
    states = (State("q", "rad", "link angle"), State("q_dot", "rad/s", "angular velocity"),
              State("z", "1", "unmodeled-dynamics state"))
    default_experiment = Experiment(0.0, 30.0, 1e-3)
    kernel_states = ("angle", "rate", "unmod")
    continuous_states = (ContinuousState("angle", "rad", "rad/s", "link angle q"),
                         ContinuousState("rate", "rad/s", "rad/s2", "angular velocity q'"),
                         ContinuousState("unmod", "1", "1/s", "unmodeled-dynamics state z"))

    @property
    def state(self) -> Tuple[float, float, float]:
        """``(q, q', z)`` (rad, rad/s, 1)."""
        return self.angle, self.rate, self.unmod

    @property
    def gravity_torque_gain(self) -> float:
        """R = m g L (N m)."""
        return self.mass * self.gravity * self.link_length

    def disturbance(self, ops: Any, q: float, q_dot: float, z: float) -> float:
        """Delta(z, q, q') (N m)."""
        return self.delta_c1 * z * z * ops.sin(q) + self.delta_c2 * z * q_dot

    def derivatives(self, ops: Any, q: float, q_dot: float, z: float, u_f: float) -> Tuple[float, float, float]:
        """(q', q'', z') at the state (q, q', z) under the torque ``u_f`` (N m)."""
        sin_q = ops.sin(q)
        delta = self.delta_c1 * z * z * sin_q + self.delta_c2 * z * q_dot
        q_ddot = (u_f - self.viscous_friction * q_dot - self.mass * self.gravity * self.link_length * sin_q
                  + delta) / self.inertia
        z_dot = -self.unmod_decay * z + self.unmod_gain * q * q + self.unmod_offset
        return q_dot, q_ddot, z_dot

    def kernel_init(self, ops) -> None:
        self.angle = self.q0
        self.rate = self.q_dot0
        self.unmod = self.z0

    def kernel_outputs(self, ops) -> None:
        q, q_dot, z = self.angle, self.rate, self.unmod
        self.q = q
        self.q_dot = q_dot
        self.y = q
        self.z_unmod = z
        self.delta_torque = self.disturbance(ops, q, q_dot, z)

    def kernel_derivatives(self, ops: Any, t: Any, x: Any) -> Tuple[Any, Any, Any]:
        """(q', q'', z') at the state ``x = (q, q', z)``, the torque ``u_f`` at its present value."""
        return self.derivatives(ops, x[0], x[1], x[2], self.u_f)

    def kernel_substeps(self, ops: Any, h: Any) -> Any:
        return substep_count(ops, h / self.h_internal, self.name, h)

    def integrate(self, ops: Any, h: float) -> Tuple[float, float, float]:
        """The state at ``t + h``: classical RK4 in ``ceil(h / h_internal)`` equal sub-steps, ``u_f`` held."""
        n = self.kernel_substeps(ops, h)
        u_f = self.u_f
        f = self.derivatives
        # autonomous: the sub-step times (from 0.0) are not used
        return tuple(rk4_ops(lambda ti, s: f(ops, s[0], s[1], s[2], u_f), 0.0, (self.angle, self.rate, self.unmod),
                             h, n, ops))

    def accept(self, ops: Any, t: float, h: float, q: float, v: float, z: float) -> None:
        """Keep the state ``(q, v, z)`` reached at ``t + h``, or refuse it (and keep the old) if not finite."""
        finite = ops.logical_and(ops.logical_and(ops.isfinite(q), ops.isfinite(v)), ops.isfinite(z))
        ops.require(finite, self.name + ": the state became non-finite during the step [{:.9g}, {:.9g}] s "
                    "from q = {:.6g} rad, q_dot = {:.6g} rad/s, z = {:.6g} with u_f = {:.6g} N m "
                    "(the arm ran away: with large |q| the unmodeled state z grows like q^2 and the term "
                    "delta_c2 z q' out-weighs the friction); the state is kept at the start of the step",
                    t, t + h, self.angle, self.rate, self.unmod, self.u_f, error=ArmDivergedError)
        self.angle = q
        self.rate = v
        self.unmod = z

    def kernel_advance(self, ops, t: float, h: float) -> None:
        self.accept(ops, t, h, *self.integrate(ops, h))

    def advance(self, t: float, h: float) -> None:
        try:
            self.compiled_advance(t, h)  # the kernel's generated Python (1.6x faster than interpreting it)
        except KernelRequirementError:
            raise  # a refusal of the kernel's own (a step needing too many sub-steps): as the native FMU
        except ValueError:
            # math.sin(inf) raises where C's sin returns NaN (before any state is written); the NaN
            # reaches the state through q'' and the update of q, so the native FMU refuses the step
            # in accept() as well.
            self.accept(FLOAT_OPS, t, h, math.nan, math.nan, math.nan)
