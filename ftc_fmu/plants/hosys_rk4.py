"""Classical RK4 on a short list of floats (the hosys plants' states have 4 to 10 components).

Numerically the same scheme as :func:`ftc_fmu.core.rk4_step`; plain Python floats avoid the
~1 us cost of each numpy operation on tiny arrays, which dominates the 1e-4 s communication step
of Example 1 (spec ``high_order_deadzone.md`` §6).
"""

from __future__ import annotations

import math
from typing import Callable, List, Sequence

#: Right-hand side ``f(t, x) -> dx/dt`` on lists of floats.
FloatRightHandSide = Callable[[float, Sequence[float]], List[float]]


def rk4_floats(f: FloatRightHandSide, t: float, x: Sequence[float], h: float, substeps: int) -> List[float]:
    """Integrate ``dx/dt = f(t, x)`` from ``t`` to ``t + h`` (s) with ``substeps`` equal RK4 steps.

    Parameters
    ----------
    f : callable
        Right-hand side on lists of floats (passed per call, never stored).
    t : float
        Start time (s).
    x : sequence of float
        State at ``t``.
    h : float
        Interval length (s).
    substeps : int
        Number of RK4 steps covering ``[t, t + h]``.

    Returns
    -------
    list of float
        State at ``t + h``.
    """
    dt = h / substeps
    half = 0.5 * dt
    sixth = dt / 6.0
    x = list(x)
    for i in range(substeps):
        ti = t + i * dt
        k1 = f(ti, x)
        k2 = f(ti + half, [a + half * b for a, b in zip(x, k1)])
        k3 = f(ti + half, [a + half * b for a, b in zip(x, k2)])
        k4 = f(ti + dt, [a + dt * b for a, b in zip(x, k3)])
        x = [a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
    return x


class StateEscapeError(FloatingPointError):
    """A plant state overflowed during a step: the closed loop around the plant has escaped."""


def check_escape(owner: str, t: float, h: float, before: Sequence[float], after: Sequence[float] = None,
                 cause: BaseException = None) -> None:
    """Raise :class:`StateEscapeError` if ``cause`` is set or ``after`` has a non-finite entry.

    The message names the block, the interval and the state at its start, so that an FMU's
    log says why its doStep failed (an escaping loop ends in ``OverflowError`` or ``math.sin(inf)``).
    """
    if cause is None and after is not None and all(math.isfinite(v) for v in after):
        return
    state = ", ".join(f"{v:.6g}" for v in before)
    reason = f" ({type(cause).__name__}: {cause})" if cause is not None else ""
    raise StateEscapeError(
        f"{owner}: the state left the floating-point range during [{t:.9g}, {t + h:.9g}] s{reason}; state at "
        f"{t:.9g} s: [{state}]. The closed loop has escaped (a controller left its funnel, or the input is "
        f"unbounded).")
