"""Fixed-step integration of a block's continuous state over one communication step.

``RK4`` takes a fixed number of classical Runge-Kutta sub-steps per communication step (global
error O(h^4)). ``AdaptiveIVP`` hands the interval to :func:`scipy.integrate.solve_ivp` for stiff
plants. Both advance exactly ``h`` seconds with the inputs held, as the conventions require.
"""

from __future__ import annotations

from typing import Any, Callable, List, Sequence

import numpy as np

from .errors import ParameterError
from .ops import FLOAT_OPS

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


#: The most RK4 sub-steps a block takes in one communication step: a million are about a second
#: of computing. A step that needs more is far too long for the block's sub-step (h = 1e20 s would
#: compute for days; near the largest double the count is no integer at all) and is refused.
MAX_SUBSTEPS = 1_000_000


def substep_count(ops: Any, needed: Any, owner: str, h: Any) -> Any:
    """``max(1, ceil(needed - 1e-9))``: the sub-steps of a communication step ``h`` (s) that needs
    ``needed`` sub-steps of the block's largest one (``h / max_substep``), refused with a
    ``KernelRequirementError`` naming ``owner`` if ``needed`` exceeds :data:`MAX_SUBSTEPS` or is
    not a number (the FMU's doStep returns Error with that message, in both backends)."""
    ops.require(needed <= MAX_SUBSTEPS, owner + ": a communication step of h = {:.9g} s needs {:.9g} RK4 "
                f"sub-steps; at most {MAX_SUBSTEPS} are taken in one step: take shorter steps", h, needed)
    return ops.max(1, ops.ceil(needed - 1e-9))


#: Right-hand side ``f(t, x) -> dx/dt`` on sequences of scalars (floats, or traced kernel values).
ScalarRightHandSide = Callable[[Any, Sequence[Any]], Sequence[Any]]


def rk4_ops(f: ScalarRightHandSide, t: Any, x: Sequence[Any], h: Any, substeps: Any, ops: Any = None) -> List[Any]:
    """Classical RK4 over ``[t, t + h]`` in ``substeps`` equal steps, written over the kernels' ``ops``.

    The one RK4 of every plant's co-simulation step (each plant's ``kernel_advance`` calls it with
    the plant's right-hand-side kernel), so that a Model Exchange FMU of the plant integrated by
    an importer with this same function reproduces the co-simulation FMU **bit for bit**. On plain
    floats (``ops`` omitted: :data:`~ftc_fmu.core.kernels.FLOAT_OPS`) it is ordinary Python.

    The exact IEEE operations, in this order (every ``+ - * /`` one double operation, left to
    right; vectors element by element)::

        dt    = h / substeps
        half  = 0.5 * dt
        sixth = dt / 6.0
        for i in 0, 1, ..., substeps - 1:             # ops.fold: i is an integer, i * dt a double product
            ti = t + i * dt
            k1 = f(ti, x)
            k2 = f(ti + half, [x_j + half * k1_j])
            k3 = f(ti + half, [x_j + half * k2_j])
            k4 = f(ti + dt,   [x_j + dt * k3_j])
            x  = [x_j + sixth * (((k1_j + 2.0 * k2_j) + 2.0 * k3_j) + k4_j)]

    The inputs a plant reads in ``f`` are held over the whole interval (their values at ``t``).

    Parameters
    ----------
    f : callable
        Right-hand side ``f(ti, x) -> dx/dt`` on sequences (passed per call, never stored).
    t : float
        Start time (s). A plant whose right-hand side is written in the time since the step start
        (the half-car's road extrapolation) passes 0.0.
    x : sequence
        State at ``t``.
    h : float
        Interval length (s).
    substeps : int
        Number of RK4 steps covering ``[t, t + h]`` (a parameter, or an integer computed in the kernel).
    ops : kernel ops, optional
        The kernels' math backend (default: floats); ``f`` computes with the same one.

    Returns
    -------
    list
        State at ``t + h``.
    """
    if ops is None:
        ops = FLOAT_OPS
    dt = h / substeps
    half = 0.5 * dt
    sixth = dt / 6.0

    def substep(i, *x):
        ti = t + i * dt
        k1 = f(ti, x)
        k2 = f(ti + half, [a + half * b for a, b in zip(x, k1)])
        k3 = f(ti + half, [a + half * b for a, b in zip(x, k2)])
        k4 = f(ti + dt, [a + dt * b for a, b in zip(x, k3)])
        return tuple(a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))

    return list(ops.fold(substeps, substep, tuple(x)))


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
