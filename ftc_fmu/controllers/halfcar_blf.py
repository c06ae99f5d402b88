"""Asymmetric log-type barrier Lyapunov function and smooth finite-time terms (spec 5.1), as kernels.

With ``gam`` in (0, 1] the finite-time exponent and ``beta = (gam - 1)/2 <= 0``::

    sg(z)  = z (z^2 + eps^2)^beta                      smooth sign(z)|z|^gam (bounded derivative)
    mu(z)  = 1/(k_b^2 - z^2) if z > 0 else 1/(k_a^2 - z^2)     asymmetric BLF weight, -k_a < z < k_b
    g(z)   = mu(z)^beta sg(z)                          BLF-scaled finite-time term
    g'(z)  = mu^beta (z^2 + eps^2)^beta [1 + 2 beta z^2 mu + 2 beta z^2/(z^2 + eps^2)]

The BLF ``V = (kappa/2) ln(k^2/(k^2 - z^2))`` (``k = k_b`` for ``z > 0``, ``k_a`` otherwise) has
``dV/dt = kappa mu(z) z dz/dt``.

Every function takes the kernel backend ``ops`` first (``ftc_fmu.core.kernels.FLOAT_OPS`` on plain
floats), so the controller's kernels can call them and be traced to C.
"""

from __future__ import annotations

from typing import Any, Tuple


def smooth_power(ops: Any, z: float, beta: float, eps: float) -> float:
    """``sg(z) = z (z^2 + eps^2)^beta``, a smooth version of ``sign(z)|z|^(2 beta + 1)``."""
    return z * ops.pow(z * z + eps * eps, beta)


def blf_weight(ops: Any, z: float, k_a: float, k_b: float) -> float:
    """``mu(z)``: ``1/(k_b^2 - z^2)`` for ``z > 0``, else ``1/(k_a^2 - z^2)``; requires ``-k_a < z < k_b``."""
    bound = ops.where(z > 0.0, k_b, k_a)
    return 1.0 / (bound * bound - z * z)


def blf_value(ops: Any, z: float, k_a: float, k_b: float, kappa: float) -> float:
    """The asymmetric log BLF ``(kappa/2) ln(k^2/(k^2 - z^2))`` (``k = k_b`` for ``z > 0``, else ``k_a``)."""
    bound = ops.where(z > 0.0, k_b, k_a)
    return 0.5 * kappa * ops.log(bound * bound / (bound * bound - z * z))


def clamp_into_bounds(ops: Any, z: float, k_a: float, k_b: float, margin: float = 0.999) -> Tuple[float, bool]:
    """``z`` clamped to ``[-margin k_a, margin k_b]`` if it is on or outside ``(-k_a, k_b)``.

    Returns the value to evaluate the BLF law with and whether the bound was violated.
    """
    above = z >= k_b
    below = z <= -k_a
    return ops.where(above, margin * k_b, ops.where(below, -margin * k_a, z)), ops.logical_or(above, below)


def blf_finite_time(ops: Any, z: float, k_a: float, k_b: float, beta: float, eps: float
                    ) -> Tuple[float, float, float]:
    """``(mu(z), g(z), g'(z))`` for ``-k_a < z < k_b``.

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernel backend.
    z : float
        The constrained error.
    k_a, k_b : float
        Lower and upper bound magnitudes (``-k_a < z < k_b``), in the units of ``z``.
    beta : float
        ``(gam - 1)/2``.
    eps : float
        Smoothing constant of ``sg``, in the units of ``z``.
    """
    mu = blf_weight(ops, z, k_a, k_b)
    z2 = z * z
    soft = z2 + eps * eps
    mu_beta = ops.pow(mu, beta)
    soft_beta = ops.pow(soft, beta)
    g = mu_beta * z * soft_beta
    dg = mu_beta * soft_beta * (1.0 + 2.0 * beta * z2 * mu + 2.0 * beta * z2 / soft)
    return mu, g, dg
