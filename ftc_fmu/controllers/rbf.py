"""Gaussian radial-basis-function layers of the controllers, as kernels: the squared basis norm.

Node ``j`` has a centre vector on the diagonal, ``c_j [1, ..., 1]``, and width ``w``, so its
activation is ``exp(-||z - c_j 1||^2 / w^2)``. The minimal-learning-parameter controllers need
only the sum of the squared activations (the single adapted "norm" parameter per channel replaces
the weight vector, so the weights are never formed). The node count is a parameter of the
controller, so the sum over the nodes is an ``ops.fold`` and the centres are formed inside it.

Two papers, two ways of writing that sum, each kept as its FMU's numbers are (bit for bit):

- the half-car controller (spec 5.5, :mod:`ftc_fmu.controllers.halfcar_ftc`):
  ``S(Z)^T S(Z) = sum_j exp(-||Z - c_j||^2 / eta^2)^2`` with centres from ``low`` to ``high``,
  ``c_j = low + spacing (j - 1)``, the distance summed component by component
  (:func:`diagonal_squared_norm`);
- the HOSYS controller (spec ``high_order_deadzone.md`` §5.2,
  :mod:`ftc_fmu.controllers.hosys_ppf_nn`): ``Phi(z) = sum_j exp(-2 ||z - c_j 1||^2 / sigma^2)``
  with symmetric centres ``c_j = centre_step (j - (N + 1) / 2)``, the distance from the input's
  moments ``S1 = sum_k z_k``, ``S2 = sum_k z_k^2``: ``||z - c 1||^2 = S2 - 2 c S1 + m c^2``
  (:func:`rbf_energy`, :func:`rbf_energy_grid`; one exponential per node, no per-component loop).

Every function takes an ``ops`` (``ftc_fmu.core.ops``): floats, or the kernels' symbolic ops.
"""

from __future__ import annotations

from typing import Any, Sequence, Tuple

from ..core.ops import FLOAT_OPS


# ------------------------------------------------------------------ the half-car's layer (spec 5.5)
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


# ------------------------------------------------------- the HOSYS layer (high_order_deadzone.md §5.2)
def rbf_centres(n_nodes: int, centre_step: float) -> Tuple[float, ...]:
    """The scalar centres ``c_j = centre_step (j - (n_nodes + 1) / 2)``, j = 1..n_nodes.

    Examples
    --------
    >>> rbf_centres(9, 1.0)
    (-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0)
    """
    middle = 0.5 * (n_nodes + 1)
    return tuple(centre_step * (j - middle) for j in range(1, n_nodes + 1))


def _moments(z: Sequence[float]) -> Tuple[float, float]:
    """``(S1, S2) = (sum_k z_k, sum_k z_k^2)``, summed in the order of ``z``."""
    s1 = 0.0
    s2 = 0.0
    for value in z:
        s1 += value
        s2 += value * value
    return s1, s2


def _node_energy(centre: float, s1: float, s2: float, m: int, scale: float, ops: Any) -> float:
    """``phi_j(z)^2 = exp(scale ||z - c_j 1||^2)`` with ``scale = -2 / sigma^2``."""
    return ops.exp(scale * (s2 - 2.0 * centre * s1 + m * centre * centre))


def rbf_energy(z: Sequence[float], centres: Sequence[float], sigma: float, ops: Any = FLOAT_OPS) -> float:
    """``Phi(z) = sum_j exp(-2 ||z - c_j 1||^2 / sigma^2)`` (dimensionless, in ``(0, N]``).

    Parameters
    ----------
    z : sequence of float
        The network input (state components and the dynamic signal).
    centres : sequence of float
        Scalar centres ``c_j`` (see :func:`rbf_centres`).
    sigma : float
        Node width (> 0), in the units of ``z``.
    ops : kernel ops, optional
        The kernels' math backend (default: floats).
    """
    s1, s2 = _moments(z)
    m = len(z)
    scale = -2.0 / (sigma * sigma)
    total = 0.0
    for c in centres:
        total += _node_energy(c, s1, s2, m, scale, ops)
    return total


def rbf_energy_grid(z: Sequence[float], n_nodes: int, centre_step: float, sigma: float,
                    ops: Any = FLOAT_OPS) -> float:
    """:func:`rbf_energy` over the centres ``rbf_centres(n_nodes, centre_step)``, each computed in the loop.

    Parameters
    ----------
    z : sequence of float
        The network input (state components and the dynamic signal).
    n_nodes : int
        Number of nodes (a parameter: the loop is an ``ops.fold``).
    centre_step : float
        Centre spacing, in the units of ``z``.
    sigma : float
        Node width (> 0), in the units of ``z``.
    ops : kernel ops, optional
        The kernels' math backend (default: floats).
    """
    s1, s2 = _moments(z)
    m = len(z)
    scale = -2.0 / (sigma * sigma)
    middle = 0.5 * (n_nodes + 1)

    def add_node(j, total):
        centre = centre_step * ((j + 1) - middle)  # as rbf_centres, node j + 1
        return (total + _node_energy(centre, s1, s2, m, scale, ops),)

    (total,) = ops.fold(n_nodes, add_node, (0.0,))
    return total
