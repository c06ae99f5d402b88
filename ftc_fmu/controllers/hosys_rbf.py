"""Gaussian RBF network with diagonal centres: the squared basis norm ``Phi = ||phi(z)||^2``.

Spec ``high_order_deadzone.md`` §5.2: node ``j`` of ``N`` has the centre vector ``c_j 1`` (every
component equal to ``c_j = centre_step (j - (N + 1) / 2)``, j = 1..N) and width ``sigma``,
``phi_j(z) = exp(-||z - c_j 1||^2 / sigma^2)``, so::

    Phi(z) = sum_j phi_j(z)^2 = sum_j exp(-2 ||z - c_j 1||^2 / sigma^2)

The controller needs only ``Phi``. With ``S1 = sum_k z_k`` and ``S2 = sum_k z_k^2`` over the
``m`` components of ``z``, ``||z - c 1||^2 = S2 - 2 c S1 + m c^2``, which is what
:func:`rbf_energy` and :func:`rbf_energy_grid` evaluate (one exponential per node, no
per-component loop). Both take an optional ``ops`` (``ftc_fmu.core.kernels``): floats by default,
the controller's kernels pass theirs (:func:`rbf_energy_grid` loops over the nodes with
``ops.fold``, the node count being a parameter).
"""

from __future__ import annotations

from typing import Any, Sequence, Tuple

from ..core.ops import FLOAT_OPS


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
