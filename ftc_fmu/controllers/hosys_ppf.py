"""Finite-time prescribed performance function (PPF) and its log barrier.

Spec ``high_order_deadzone.md`` §5.1 (eq. (11) of Mei et al., Electronics 2022, as reconstructed
there)::

    T      = (rho_0 - rho_inf)^(1 + l)
    rho(t) = (T - t) exp(-l t) / (rho_0 - rho_inf)^l + rho_inf     for 0 <= t <= T
    rho(t) = rho_inf                                               for t > T

``rho(0) = rho_0``, ``rho(T) = rho_inf`` and ``rho`` is strictly decreasing on ``[0, T]``
(``rho' = -(1 + l (T - t)) exp(-l t) / (rho_0 - rho_inf)^l < 0``).

The barrier of a normalised error ``xi = e / rho`` is ``r = ln((1 + xi) / (1 - xi))``, with the
gain ``mu = dr/de = 2 / (rho (1 - xi^2))`` that multiplies the adaptive laws.

Every function takes an optional ``ops`` (``ftc_fmu.core.kernels``): with the default
:data:`~ftc_fmu.core.kernels.FLOAT_OPS` it computes on floats, and the controller's kernels pass
their own ``ops`` so that the same code is traced into the native FMU.
"""

from __future__ import annotations

from typing import Any, Tuple

from ..core.ops import FLOAT_OPS

#: ``|xi|`` is clamped to ``1 - XI_MARGIN`` before the barrier is evaluated (spec §5.1).
XI_MARGIN = 1e-15


def ppf_settling_time(rho_0: float, rho_inf: float, l: float, ops: Any = FLOAT_OPS) -> float:
    """The time ``T = (rho_0 - rho_inf)^(1 + l)`` (s) at which the PPF reaches ``rho_inf``.

    Parameters
    ----------
    rho_0, rho_inf : float
        Initial and final funnel half-widths (error units), ``rho_0 > rho_inf > 0``.
    l : float
        Exponential decay rate (1/s), ``l >= 0``.
    ops : kernel ops, optional
        The kernels' math backend (default: floats).

    Raises
    ------
    ValueError
        If ``rho_0 <= rho_inf``.

    Examples
    --------
    >>> round(ppf_settling_time(3.0, 0.05, 2.0), 4)
    25.6724
    """
    ops.require(rho_0 > rho_inf, "rho_0 = {} must exceed rho_inf = {}", rho_0, rho_inf, error=ValueError)
    return ops.pow(rho_0 - rho_inf, 1.0 + l)


def ppf_scale(rho_0: float, rho_inf: float, l: float, ops: Any = FLOAT_OPS) -> float:
    """The constant ``(rho_0 - rho_inf)^l`` (error units to the power ``l``) dividing the PPF's decay term."""
    return ops.pow(rho_0 - rho_inf, l)


def ppf_value(t: float, rho_0: float, rho_inf: float, l: float, settling_time: float, ops: Any = FLOAT_OPS) -> float:
    """The funnel half-width ``rho(t)`` (error units) at time ``t`` (s).

    Parameters
    ----------
    t : float
        Time (s), ``t >= 0`` (for ``t < 0`` the formula is extrapolated).
    rho_0, rho_inf, l : float
        PPF parameters (see :func:`ppf_settling_time`).
    settling_time : float
        ``T = ppf_settling_time(rho_0, rho_inf, l)`` (passed in so callers compute it once).
    ops : kernel ops, optional
        The kernels' math backend (default: floats).
    """
    return ppf_value_scaled(t, rho_inf, l, settling_time, ppf_scale(rho_0, rho_inf, l, ops), ops)


def ppf_value_scaled(t: float, rho_inf: float, l: float, settling_time: float, scale: float,
                     ops: Any = FLOAT_OPS) -> float:
    """:func:`ppf_value` with its constants computed once: ``scale = ppf_scale(rho_0, rho_inf, l)``.

    Parameters
    ----------
    t : float
        Time (s).
    rho_inf, l : float
        Final half-width (error units) and decay rate (1/s).
    settling_time : float
        ``T`` (s), see :func:`ppf_settling_time`.
    scale : float
        ``(rho_0 - rho_inf)^l``, see :func:`ppf_scale`.
    ops : kernel ops, optional
        The kernels' math backend (default: floats).
    """
    return ops.where(t > settling_time, rho_inf, (settling_time - t) * ops.exp(-l * t) / scale + rho_inf)


def barrier(e: float, rho: float, ops: Any = FLOAT_OPS) -> Tuple[float, float, float, bool]:
    """Normalised error, log barrier and barrier gain of an error ``e`` in a funnel ``rho``.

    Parameters
    ----------
    e : float
        Error (error units).
    rho : float
        Funnel half-width (error units, > 0).
    ops : kernel ops, optional
        The kernels' math backend (default: floats).

    Returns
    -------
    xi : float
        ``e / rho`` (not clamped: this is what the funnel test reads).
    r : float
        ``ln((1 + xi_c) / (1 - xi_c))`` with ``xi_c`` clamped to ``(-1 + 1e-15, 1 - 1e-15)``.
    mu : float
        ``2 / (rho (1 - xi_c^2))`` (1/error units).
    violated : bool
        ``|xi| >= 1``: the error has left the funnel.
    """
    xi = e / rho
    violated = ops.logical_not(ops.logical_and(-1.0 < xi, xi < 1.0))
    limit = 1.0 - XI_MARGIN
    xc = ops.where(xi > limit, limit, ops.where(xi < -limit, -limit, xi))
    r = ops.log((1.0 + xc) / (1.0 - xc))
    mu = 2.0 / (rho * (1.0 - xc * xc))
    return xi, r, mu, violated
