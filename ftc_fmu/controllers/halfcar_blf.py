"""Asymmetric log-type barrier Lyapunov function and smooth finite-time terms (spec 5.1).

With ``gam`` in (0, 1] the finite-time exponent and ``beta = (gam - 1)/2 <= 0``::

    sg(z)  = z (z^2 + eps^2)^beta                      smooth sign(z)|z|^gam (bounded derivative)
    mu(z)  = 1/(k_b^2 - z^2) if z > 0 else 1/(k_a^2 - z^2)     asymmetric BLF weight, -k_a < z < k_b
    g(z)   = mu(z)^beta sg(z)                          BLF-scaled finite-time term
    g'(z)  = mu^beta (z^2 + eps^2)^beta [1 + 2 beta z^2 mu + 2 beta z^2/(z^2 + eps^2)]

The BLF ``V = (kappa/2) ln(k^2/(k^2 - z^2))`` (``k = k_b`` for ``z > 0``, ``k_a`` otherwise) has
``dV/dt = kappa mu(z) z dz/dt``.
"""

from __future__ import annotations

import math


def smooth_power(z: float, beta: float, eps: float) -> float:
    """``sg(z) = z (z^2 + eps^2)^beta``, a smooth version of ``sign(z)|z|^(2 beta + 1)``."""
    return z * (z * z + eps * eps) ** beta


def blf_weight(z: float, k_a: float, k_b: float) -> float:
    """``mu(z)``: ``1/(k_b^2 - z^2)`` for ``z > 0``, else ``1/(k_a^2 - z^2)``; requires ``-k_a < z < k_b``."""
    bound = k_b if z > 0.0 else k_a
    return 1.0 / (bound * bound - z * z)


def blf_value(z: float, k_a: float, k_b: float, kappa: float) -> float:
    """The asymmetric log BLF ``(kappa/2) ln(k^2/(k^2 - z^2))`` (``k = k_b`` for ``z > 0``, else ``k_a``)."""
    bound = k_b if z > 0.0 else k_a
    return 0.5 * kappa * math.log(bound * bound / (bound * bound - z * z))


def clamp_into_bounds(z: float, k_a: float, k_b: float, margin: float = 0.999) -> tuple[float, bool]:
    """``z`` clamped to ``[-margin k_a, margin k_b]`` if it is on or outside ``(-k_a, k_b)``.

    Returns the value to evaluate the BLF law with and whether the bound was violated.
    """
    if z >= k_b:
        return margin * k_b, True
    if z <= -k_a:
        return -margin * k_a, True
    return z, False


def blf_finite_time(z: float, k_a: float, k_b: float, beta: float, eps: float) -> tuple[float, float, float]:
    """``(mu(z), g(z), g'(z))`` for ``-k_a < z < k_b``.

    Parameters
    ----------
    z : float
        The constrained error.
    k_a, k_b : float
        Lower and upper bound magnitudes (``-k_a < z < k_b``), in the units of ``z``.
    beta : float
        ``(gam - 1)/2``.
    eps : float
        Smoothing constant of ``sg``, in the units of ``z``.
    """
    mu = blf_weight(z, k_a, k_b)
    z2 = z * z
    soft = z2 + eps * eps
    mu_beta = mu ** beta
    soft_beta = soft ** beta
    g = mu_beta * z * soft_beta
    dg = mu_beta * soft_beta * (1.0 + 2.0 * beta * z2 * mu + 2.0 * beta * z2 / soft)
    return mu, g, dg
