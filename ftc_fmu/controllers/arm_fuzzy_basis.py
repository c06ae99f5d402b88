"""Normalised Gaussian fuzzy basis with a shared rule index (spec ``pure_feedback_arm.md`` §5.2).

Rule ``l`` has the same center ``c_l`` on every input; the membership of input ``v`` in rule ``l``
is ``exp(-(v - c_l)^2 / (2 w^2))`` and the rule strength is the product over the inputs of the
vector ``Z``. The basis is ``S_l(Z) = strength_l / sum_k strength_k``.

The product of memberships underflows to 0/0 once every rule is far from ``Z`` (the filter
derivative reaches tens of rad/s^2), so the basis is computed in log space:
``d_l = sum_j (Z_j - c_l)^2 / (2 w^2)`` and ``S_l = exp(-(d_l - min_k d_k)) / sum_k exp(-(d_k - min_k d_k))``.
Only the differences ``d_l - d_k`` matter, and the common term ``sum_j Z_j^2`` cancels in them, so
they are formed as ``(m c_l^2 - 2 c_l sum_j Z_j) / (2 w^2)`` (``m`` inputs): exact cancellation, no
overflow of ``Z_j^2`` for huge inputs, and one pass over ``Z``.
The adaptive laws use only the scalar ``S^T S``, which lies in ``[1/g, 1]`` for ``g`` rules.

The functions are kernels' helpers: they take the ``ops`` backend first (``FLOAT_OPS`` to call
them from Python, see :mod:`ftc_fmu.core.kernels`), and the length of ``Z`` and the centers are
Python constants (the loops over them are unrolled when traced to C).
"""

from __future__ import annotations

from typing import Any, List, Sequence

#: Rule centers of the arm controller (spec §5.2): five rules at -2, -1, 0, 1, 2.
DEFAULT_CENTERS = (-2.0, -1.0, 0.0, 1.0, 2.0)


def sum_left_to_right(values: Sequence[Any]) -> Any:
    """``0.0 + v_0 + v_1 + ...`` in this order: what ``sum`` does on Python 3.11, written out so that
    it stays so where ``sum`` of floats is compensated (Python >= 3.12) and so that C repeats it."""
    total = 0.0
    for value in values:
        total = total + value
    return total


def _relative_distances(ops: Any, z: Sequence[float], centers: Sequence[float], width: float) -> List[float]:
    """``d_l - min_k d_k`` for every rule (see the module docstring).

    ``sum_j Z_j`` is summed left to right (C repeats that; ``math.fsum``, used before the kernels,
    it cannot): its rounding error is below ``(m - 1) eps sum_j |Z_j|``, which moves ``S^T S`` by
    rounding only.
    """
    scale = 0.5 / (width * width)
    total = sum_left_to_right(z)
    m = len(z)
    d = [scale * c * (m * c - 2.0 * total) for c in centers]
    d_min = d[0]
    for dl in d[1:]:
        d_min = ops.min(d_min, dl)  # the comparisons of builtin min(d)
    return [dl - d_min for dl in d]


def fuzzy_basis(ops: Any, z: Sequence[float], centers: Sequence[float] = DEFAULT_CENTERS,
                width: float = 1.0) -> List[float]:
    """The normalised basis vector ``S(Z)`` (one entry per rule, summing to 1).

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernels' backend.
    z : sequence of float
        The fuzzy input vector ``Z`` (mixed units; each entry is compared with the same centers).
    centers : sequence of float
        Rule centers ``c_l``, shared by every input.
    width : float
        Gaussian width ``w`` (> 0).
    """
    e = [ops.exp(-dl) for dl in _relative_distances(ops, z, centers, width)]
    total = sum_left_to_right(e)
    return [el / total for el in e]


def fuzzy_basis_sts(ops: Any, z: Sequence[float], centers: Sequence[float] = DEFAULT_CENTERS,
                    width: float = 1.0) -> float:
    """``S(Z)^T S(Z)``, the squared norm of the normalised basis, in ``[1/len(centers), 1]``.

    Computed in log space, so it stays finite for any finite ``Z`` whose sum is finite (it tends
    to 1 far from the centers). Arguments as in :func:`fuzzy_basis`.
    """
    total = 0.0
    squares = 0.0
    for dl in _relative_distances(ops, z, centers, width):
        el = ops.exp(-dl)
        total += el
        squares += el * el
    return squares / (total * total)
