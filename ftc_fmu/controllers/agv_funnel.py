"""Prescribed-performance funnel and its log-ratio homeomorphism (AGV spec §5.1, eqs. (13)-(18), (37)).

The same construction serves the preview error of the steering loop and the speed error of the
traction loop. The functions are kernel helpers: they take the kernels' ``ops`` first
(:data:`ftc_fmu.core.kernels.FLOAT_OPS` for plain floats) and work on floats or traced values.

Funnel::

    -alpha_lo rho(t) < e(t) < alpha_up rho(t)
    rho(t) = coth(r1 t + r2) - 1 + rho_inf

Mapping (``y = e / rho``)::

    z   = 1/2 ln[ alpha_up (y + alpha_lo) / (alpha_lo (alpha_up - y)) ]     (z = 0 <=> e = 0)
    xi  = G / (2 rho),  G = 1/(y + alpha_lo) + 1/(alpha_up - y)             (> 0)
    dz/dt = xi (de/dt - e rho'/rho)
"""

from __future__ import annotations

from typing import Any, NamedTuple, Tuple

#: Relative margin of the numerical guard on y = e/rho before taking the logarithm (spec §5.1).
Y_GUARD = 1e-6
#: Beyond this argument r1 t + r2 the funnel is at rho_inf to machine precision (and sinh overflows near 710).
FUNNEL_SETTLED = 350.0


def funnel(ops: Any, t: Any, r1: Any, r2: Any, rho_inf: Any) -> Tuple[Any, Any, Any]:
    """The funnel width and its first two time derivatives.

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernels' operations.
    t : float
        Time since the start of the experiment (s).
    r1 : float
        Convergence rate (1/s).
    r2 : float
        Offset of the hyperbolic cotangent (-), > 0 so that rho(0) is finite.
    rho_inf : float
        Final width (units of the error).

    Returns
    -------
    rho, rho_dot, rho_ddot : float
        rho(t) (error units), d rho/dt (error units/s) and d2 rho/dt2 (error units/s^2).
    """
    a = r1 * t + r2

    def moving() -> Tuple[Any, Any, Any]:
        sinh_a = ops.sinh(a)
        cosh_a = ops.cosh(a)
        rho = cosh_a / sinh_a - 1.0 + rho_inf
        rho_dot = -r1 / (sinh_a * sinh_a)
        rho_ddot = 2.0 * r1 * r1 * cosh_a / (sinh_a * sinh_a * sinh_a)
        return rho, rho_dot, rho_ddot

    # a branch, not a select: math.sinh raises OverflowError far beyond the threshold
    return ops.cond(a > FUNNEL_SETTLED, lambda: (rho_inf, 0.0, 0.0), moving)


def funnel_width(ops: Any, t: Any, r1: Any, r2: Any, rho_inf: Any) -> Any:
    """rho(t) alone (see :func:`funnel`)."""
    return funnel(ops, t, r1, r2, rho_inf)[0]


class Mapped(NamedTuple):
    """The transformed error of one loop at one instant."""

    #: y = e / rho after the guard (-)
    y: Any
    #: transformed error z (-)
    z: Any
    #: xi = dz/de along the funnel (1 / error units), > 0
    xi: Any
    #: True if the unguarded y was outside the open interval (-alpha_lo, alpha_up)
    outside: Any


def map_error(ops: Any, e: Any, rho: Any, alpha_lo: Any, alpha_up: Any) -> Mapped:
    """Map a funnel-constrained error ``e`` to the unconstrained ``z`` (eq. (15)) and ``xi`` (eq. (37)).

    ``y = e/rho`` is clipped into ``(-alpha_lo (1 - 1e-6), alpha_up (1 - 1e-6))`` before the logarithm;
    ``outside`` reports whether the unclipped ``y`` was outside the open funnel.
    """
    y = e / rho
    outside = ops.logical_not(ops.logical_and(-alpha_lo < y, y < alpha_up))
    lo = -alpha_lo * (1.0 - Y_GUARD)
    hi = alpha_up * (1.0 - Y_GUARD)
    y = ops.where(y < lo, lo, ops.where(y > hi, hi, y))
    below = y + alpha_lo
    above = alpha_up - y
    z = 0.5 * ops.log(alpha_up * below / (alpha_lo * above))
    xi = (1.0 / below + 1.0 / above) / (2.0 * rho)
    return Mapped(y, z, xi, outside)


def xi_rate(ops: Any, y: Any, e_dot: Any, e: Any, rho: Any, rho_dot: Any,
            alpha_lo: Any, alpha_up: Any) -> Tuple[Any, Any]:
    """d z/dt and d xi/dt of the mapping (eq. (37) and the line below it).

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernels' operations (arithmetic only here).
    y : float
        e / rho (guarded, from :func:`map_error`).
    e_dot : float
        de/dt (error units/s).
    e, rho, rho_dot : float
        The error, the funnel width and its rate.
    alpha_lo, alpha_up : float
        Funnel gains.

    Returns
    -------
    z_dot, xi_dot : float
        dz/dt (1/s) and d xi/dt (1/(error units s)).
    """
    below = y + alpha_lo
    above = alpha_up - y
    g = 1.0 / below + 1.0 / above
    g_prime = -1.0 / (below * below) + 1.0 / (above * above)
    relative_rate = e_dot - e * rho_dot / rho
    xi = g / (2.0 * rho)
    y_dot = relative_rate / rho
    z_dot = xi * relative_rate
    xi_dot = -rho_dot / (2.0 * rho * rho) * g + g_prime * y_dot / (2.0 * rho)
    return z_dot, xi_dot


def unmap_error(ops: Any, z: Any, rho: Any, alpha_lo: Any, alpha_up: Any) -> Any:
    """The inverse mapping e = rho f(z) (eqs. (17)-(18)); ``unmap_error(map_error(e).z) == e``."""
    eps = 0.5 * ops.log(alpha_lo / alpha_up)
    a = ops.exp(z + eps)
    b = ops.exp(-(z + eps))
    return rho * (alpha_up * a - alpha_lo * b) / (a + b)


def sig(ops: Any, x: Any, power: Any) -> Any:
    """sig^power(x) = sign(x) |x|^power (0 at x = 0)."""
    magnitude = ops.pow(ops.abs(x), power)
    return ops.where(x > 0.0, magnitude, ops.where(x < 0.0, -magnitude, 0.0))


def sat(ops: Any, x: Any) -> Any:
    """clip(x, -1, 1): the boundary-layer replacement of sgn (Remark 4)."""
    return ops.where(x > 1.0, 1.0, ops.where(x < -1.0, -1.0, x))
