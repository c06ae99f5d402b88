"""Classical RK4 on a short list of floats (the hosys plants' states have 4 to 10 components).

Numerically the same scheme as :func:`ftc_fmu.core.rk4_step`, written over the kernels' ``ops``
(``ftc_fmu.core.kernels``) so that the plants' kernels trace it into their native FMUs: the
sub-step loop is an ``ops.fold`` (its count is a parameter), the state a tuple of scalars. The
function itself is :func:`ftc_fmu.core.integrators.rk4_ops`, shared by every plant.
"""

from __future__ import annotations

from typing import Any, Callable, List, Optional, Sequence

from ..core.integrators import rk4_ops
from ..core.ops import FLOAT_OPS

#: Right-hand side ``f(t, x) -> dx/dt`` on sequences of floats.
FloatRightHandSide = Callable[[float, Sequence[float]], Sequence[float]]


def rk4_floats(f: FloatRightHandSide, t: float, x: Sequence[float], h: float, substeps: int,
               ops: Any = FLOAT_OPS) -> List[float]:
    """Integrate ``dx/dt = f(t, x)`` from ``t`` to ``t + h`` (s) with ``substeps`` equal RK4 steps.

    The same function as :func:`ftc_fmu.core.integrators.rk4_ops` (the RK4 every plant's kernels
    use; its docstring gives the exact formula), kept under this name for the hosys plants.
    """
    return rk4_ops(f, t, x, h, substeps, ops)


class StateEscapeError(FloatingPointError):
    """A plant state overflowed during a step: the closed loop around the plant has escaped."""


def escape_template(owner: str, n_states: int, reason: str = "") -> str:
    """The message of :class:`StateEscapeError` as a ``str.format`` template (an ``ops.require`` template).

    Its fields are the interval start and end (s), the start again and the ``n_states`` state
    components at the start: ``template.format(t, t + h, t, *state)``.

    Parameters
    ----------
    owner : str
        The block's name.
    n_states : int
        Number of state components.
    reason : str
        Text inserted after the interval (the Python exception that ended the step, if any).
    """
    def literal(text: str) -> str:
        return text.replace("{", "{{").replace("}", "}}")

    state = ", ".join(["{:.6g}"] * n_states)
    return (f"{literal(owner)}: the state left the floating-point range during [{{:.9g}}, {{:.9g}}] s{literal(reason)}; "
            f"state at {{:.9g}} s: [{state}]. The closed loop has escaped (a controller left its funnel, or the input "
            f"is unbounded).")


def require_finite(ops: Any, owner: str, t: float, h: float, before: Sequence[float], after: Sequence[float]) -> None:
    """``ops.require`` that every component of ``after`` is finite, else :class:`StateEscapeError`.

    The message names the block, the interval and the state at its start, so that an FMU's log
    says why its doStep failed.

    Parameters
    ----------
    ops : kernel ops
        The kernels' math backend.
    owner : str
        The block's name.
    t, h : float
        Interval start and length (s).
    before, after : sequence of float
        The state at ``t`` and at ``t + h``.
    """
    finite: Any = True
    for value in after:
        finite = ops.logical_and(finite, ops.isfinite(value))
    ops.require(finite, escape_template(owner, len(before)), t, t + h, t, *before, error=StateEscapeError)


def check_escape(owner: str, t: float, h: float, before: Sequence[float], after: Optional[Sequence[float]] = None,
                 cause: Optional[BaseException] = None) -> None:
    """Raise :class:`StateEscapeError` if ``cause`` is set or ``after`` has a non-finite entry.

    The Python side of :func:`require_finite`: an escaping loop can also end a step with an
    exception (``OverflowError``, or ``ValueError`` from ``math.sin(inf)``; C's ``sin(inf)`` is a
    NaN that :func:`require_finite` catches at the end of the step), named in the message.
    """
    if cause is None and after is not None:
        require_finite(FLOAT_OPS, owner, t, h, before, after)
        return
    reason = f" ({type(cause).__name__}: {cause})" if cause is not None else ""
    raise StateEscapeError(escape_template(owner, len(before), reason).format(t, t + h, t, *before))
