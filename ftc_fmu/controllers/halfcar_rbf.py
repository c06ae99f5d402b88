"""Gaussian radial-basis-function network used by the half-car controller (spec 5.5), as kernels.

``S_j(Z) = exp(-||Z - c_j||^2 / eta^2)`` for nodes ``j = 1..n`` with centres evenly spaced on the
diagonal, ``c_j = (low + spacing (j - 1)) [1, ..., 1]``. The minimal-learning-parameter controllers
need only ``S(Z)^T S(Z)``: the single adapted "norm" parameter per channel replaces the weight
vector, so the weights themselves are never formed.

The node count is a parameter of the controller, so the sum over the nodes is an ``ops.fold``; the
centres are formed inside it (one multiply-add per node) instead of being stored.
"""

from __future__ import annotations

from typing import Any, Sequence, Tuple

from ..core.ops import FLOAT_OPS


def diagonal_spacing(ops: Any, n_nodes: int, low: float, high: float) -> float:
    """Distance ``(high - low)/(n_nodes - 1)`` between neighbouring diagonal centres; 0 for one node."""
    return ops.cond(n_nodes > 1, lambda: (high - low) / (n_nodes - 1), lambda: 0.0)


def inverse_width_squared(ops: Any, width: float) -> float:
    """``1/eta^2`` of a width ``eta`` (> 0, in the units of the inputs).

    Raises
    ------
    ValueError
        If ``width`` is not positive.
    """
    ops.require(width > 0.0, "RBF width = {:g} is not allowed: expected a positive number", width, error=ValueError)
    return 1.0 / (width * width)


def diagonal_centre(ops: Any, j: int, low: float, spacing: float) -> float:
    """The common coordinate ``low + spacing j`` of centre ``j`` (counted from 0)."""
    return low + spacing * j


def diagonal_squared_norm(ops: Any, z: Sequence[float], n_nodes: int, low: float, spacing: float,
                          inverse_width_sq: float) -> float:
    """``S(z)^T S(z)`` (dimensionless) of the basis with ``n_nodes`` diagonal centres.

    Parameters
    ----------
    ops : FloatOps or SymbolicOps
        The kernel backend.
    z : sequence of float
        The network input (SI units); its length is the dimension of the centres.
    n_nodes : int
        Number of nodes (>= 1).
    low, spacing : float
        First centre coordinate and the distance between centres (:func:`diagonal_spacing`).
    inverse_width_sq : float
        ``1/eta^2`` (:func:`inverse_width_squared`).
    """
    def add_node(j, total):
        centre = diagonal_centre(ops, j, low, spacing)
        distance2 = 0.0
        for zi in z:
            d = zi - centre
            distance2 += d * d
        activation = ops.exp(-distance2 * inverse_width_sq)
        return (total + activation * activation,)

    (total,) = ops.fold(n_nodes, add_node, (0.0,))
    return total


def diagonal_centres(n_nodes: int, dimension: int, low: float, high: float) -> Tuple[Tuple[float, ...], ...]:
    """The centres as a table, ``n_nodes`` tuples of ``dimension`` equal coordinates (for tests and plots).

    Raises
    ------
    ValueError
        If ``n_nodes < 1``.
    """
    if n_nodes < 1:
        raise ValueError(f"n_nodes = {n_nodes!r} is not allowed: expected an integer >= 1")
    spacing = diagonal_spacing(FLOAT_OPS, n_nodes, low, high)
    return tuple((diagonal_centre(FLOAT_OPS, j, low, spacing),) * dimension for j in range(n_nodes))
