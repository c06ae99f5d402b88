"""Fixed-step integration of a block's continuous state over one communication step.

``RK4`` takes a fixed number of classical Runge-Kutta sub-steps per communication step (global
error O(h^4)). ``AdaptiveIVP`` hands the interval to :func:`scipy.integrate.solve_ivp` for stiff
plants. Both advance exactly ``h`` seconds with the inputs held, as the conventions require.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .errors import ParameterError

#: Right-hand side ``f(t, x) -> dx/dt`` with ``x`` a 1-D float array.
RightHandSide = Callable[[float, np.ndarray], np.ndarray]


def rk4_step(f: RightHandSide, t: float, x: np.ndarray, h: float, substeps: int = 1) -> np.ndarray:
    """Integrate ``dx/dt = f(t, x)`` from ``t`` to ``t + h`` with ``substeps`` RK4 steps.

    Parameters
    ----------
    f : callable
        Right-hand side, ``f(t, x)`` returning an array shaped like ``x``.
    t : float
        Start time (s).
    x : ndarray
        State at ``t``.
    h : float
        Interval length (s).
    substeps : int
        Number of equal RK4 steps covering ``[t, t + h]``.

    Returns
    -------
    ndarray
        State at ``t + h`` (a new array).
    """
    dt = h / substeps
    half = 0.5 * dt
    for i in range(substeps):
        ti = t + i * dt
        k1 = f(ti, x)
        k2 = f(ti + half, x + half * k1)
        k3 = f(ti + half, x + half * k2)
        k4 = f(ti + dt, x + dt * k3)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


class RK4:
    """Classical Runge-Kutta with a fixed number of sub-steps per communication step.

    The right-hand side is passed at each call, so the integrator holds only plain data and a
    block that owns one stays copyable and picklable (FMU state save/restore).

    Parameters
    ----------
    substeps : int
        Sub-steps per call of :meth:`integrate` (>= 1).
    """

    def __init__(self, substeps: int = 1) -> None:
        if int(substeps) != substeps or substeps < 1:
            raise ParameterError(f"RK4 substeps = {substeps!r} is not allowed: expected an integer >= 1")
        self.substeps = int(substeps)

    def integrate(self, rhs: RightHandSide, t: float, x: np.ndarray, h: float) -> np.ndarray:
        """State at ``t + h`` of ``dx/dt = rhs(t, x)`` starting from ``x`` at ``t``."""
        return rk4_step(rhs, t, x, h, self.substeps)


class AdaptiveIVP:
    """Adaptive integration of each communication step with :func:`scipy.integrate.solve_ivp`.

    Parameters
    ----------
    method : str
        Any ``solve_ivp`` method; ``"LSODA"``, ``"Radau"`` or ``"BDF"`` for stiff plants.
    rtol, atol : float
        Relative and absolute tolerances.
    """

    def __init__(self, method: str = "LSODA", rtol: float = 1e-8, atol: float = 1e-10) -> None:
        self.method = method
        self.rtol = rtol
        self.atol = atol

    def integrate(self, rhs: RightHandSide, t: float, x: np.ndarray, h: float) -> np.ndarray:
        """State at ``t + h`` starting from ``x`` at ``t``; raises RuntimeError if the solver fails."""
        from scipy.integrate import solve_ivp

        solution = solve_ivp(rhs, (t, t + h), x, method=self.method, rtol=self.rtol, atol=self.atol)
        if not solution.success:
            raise RuntimeError(f"solve_ivp ({self.method}) failed on [{t}, {t + h}]: {solution.message}")
        return solution.y[:, -1].copy()


def make_integrator(method: str = "rk4", substeps: int = 1, **options: float):
    """Build the integrator named by ``method``: ``"rk4"`` or a ``solve_ivp`` method name."""
    if method.lower() == "rk4":
        return RK4(substeps)
    return AdaptiveIVP(method=method, **options)
