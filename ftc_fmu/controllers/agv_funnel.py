"""Prescribed-performance funnel and its log-ratio homeomorphism (AGV spec §5.1, eqs. (13)-(18), (37)).

The same construction serves the preview error of the steering loop and the speed error of the
traction loop. Everything here works on plain floats (the controllers call it every communication
step).

Funnel::

    -alpha_lo rho(t) < e(t) < alpha_up rho(t)
    rho(t) = coth(r1 t + r2) - 1 + rho_inf

Mapping (``y = e / rho``)::

    z   = 1/2 ln[ alpha_up (y + alpha_lo) / (alpha_lo (alpha_up - y)) ]     (z = 0 <=> e = 0)
    xi  = G / (2 rho),  G = 1/(y + alpha_lo) + 1/(alpha_up - y)             (> 0)
    dz/dt = xi (de/dt - e rho'/rho)
"""

from __future__ import annotations

import math
from typing import NamedTuple, Tuple

#: Relative margin of the numerical guard on y = e/rho before taking the logarithm (spec §5.1).
Y_GUARD = 1e-6


def funnel(t: float, r1: float, r2: float, rho_inf: float) -> Tuple[float, float, float]:
    """The funnel width and its first two time derivatives.

    Parameters
    ----------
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
    if a > 350.0:  # sinh overflows far beyond this; the funnel is at rho_inf to machine precision
        return rho_inf, 0.0, 0.0
    sinh_a = math.sinh(a)
    cosh_a = math.cosh(a)
    rho = cosh_a / sinh_a - 1.0 + rho_inf
    rho_dot = -r1 / (sinh_a * sinh_a)
    rho_ddot = 2.0 * r1 * r1 * cosh_a / (sinh_a * sinh_a * sinh_a)
    return rho, rho_dot, rho_ddot


def funnel_width(t: float, r1: float, r2: float, rho_inf: float) -> float:
    """rho(t) alone (see :func:`funnel`)."""
    return funnel(t, r1, r2, rho_inf)[0]


class Mapped(NamedTuple):
    """The transformed error of one loop at one instant."""

    #: y = e / rho after the guard (-)
    y: float
    #: transformed error z (-)
    z: float
    #: xi = dz/de along the funnel (1 / error units), > 0
    xi: float
    #: True if the unguarded y was outside the open interval (-alpha_lo, alpha_up)
    outside: bool


def map_error(e: float, rho: float, alpha_lo: float, alpha_up: float) -> Mapped:
    """Map a funnel-constrained error ``e`` to the unconstrained ``z`` (eq. (15)) and ``xi`` (eq. (37)).

    ``y = e/rho`` is clipped into ``(-alpha_lo (1 - 1e-6), alpha_up (1 - 1e-6))`` before the logarithm;
    ``outside`` reports whether the unclipped ``y`` was outside the open funnel.
    """
    y = e / rho
    outside = not (-alpha_lo < y < alpha_up)
    lo = -alpha_lo * (1.0 - Y_GUARD)
    hi = alpha_up * (1.0 - Y_GUARD)
    if y < lo:
        y = lo
    elif y > hi:
        y = hi
    below = y + alpha_lo
    above = alpha_up - y
    z = 0.5 * math.log(alpha_up * below / (alpha_lo * above))
    xi = (1.0 / below + 1.0 / above) / (2.0 * rho)
    return Mapped(y, z, xi, outside)


def xi_rate(y: float, e_dot: float, e: float, rho: float, rho_dot: float,
            alpha_lo: float, alpha_up: float) -> Tuple[float, float]:
    """d z/dt and d xi/dt of the mapping (eq. (37) and the line below it).

    Parameters
    ----------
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


def unmap_error(z: float, rho: float, alpha_lo: float, alpha_up: float) -> float:
    """The inverse mapping e = rho f(z) (eqs. (17)-(18)); ``unmap_error(map_error(e).z) == e``."""
    eps = 0.5 * math.log(alpha_lo / alpha_up)
    a = math.exp(z + eps)
    b = math.exp(-(z + eps))
    return rho * (alpha_up * a - alpha_lo * b) / (a + b)


def sig(x: float, power: float) -> float:
    """sig^power(x) = sign(x) |x|^power."""
    return math.copysign(abs(x) ** power, x) if x != 0.0 else 0.0


def sat(x: float) -> float:
    """clip(x, -1, 1): the boundary-layer replacement of sgn (Remark 4)."""
    return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)
