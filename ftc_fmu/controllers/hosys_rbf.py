"""Gaussian RBF network with diagonal centres: the squared basis norm ``Phi = ||phi(z)||^2``.

Spec ``high_order_deadzone.md`` §5.2: node ``j`` of ``N`` has the centre vector ``c_j 1`` (every
component equal to ``c_j = centre_step (j - (N + 1) / 2)``, j = 1..N) and width ``sigma``,
``phi_j(z) = exp(-||z - c_j 1||^2 / sigma^2)``, so::

    Phi(z) = sum_j phi_j(z)^2 = sum_j exp(-2 ||z - c_j 1||^2 / sigma^2)

The controller needs only ``Phi``. With ``S1 = sum_k z_k`` and ``S2 = sum_k z_k^2`` over the
``m`` components of ``z``, ``||z - c 1||^2 = S2 - 2 c S1 + m c^2``, which is what
:func:`rbf_energy` evaluates (one exponential per node, no per-component loop).
"""

from __future__ import annotations

import math
from typing import Sequence, Tuple


def rbf_centres(n_nodes: int, centre_step: float) -> Tuple[float, ...]:
    """The scalar centres ``c_j = centre_step (j - (n_nodes + 1) / 2)``, j = 1..n_nodes.

    Examples
    --------
    >>> rbf_centres(9, 1.0)
    (-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0)
    """
    middle = 0.5 * (n_nodes + 1)
    return tuple(centre_step * (j - middle) for j in range(1, n_nodes + 1))


def rbf_energy(z: Sequence[float], centres: Sequence[float], sigma: float) -> float:
    """``Phi(z) = sum_j exp(-2 ||z - c_j 1||^2 / sigma^2)`` (dimensionless, in ``(0, N]``).

    Parameters
    ----------
    z : sequence of float
        The network input (state components and the dynamic signal).
    centres : sequence of float
        Scalar centres ``c_j`` (see :func:`rbf_centres`).
    sigma : float
        Node width (> 0), in the units of ``z``.
    """
    s1 = 0.0
    s2 = 0.0
    for value in z:
        s1 += value
        s2 += value * value
    m = len(z)
    scale = -2.0 / (sigma * sigma)
    total = 0.0
    for c in centres:
        total += math.exp(scale * (s2 - 2.0 * c * s1 + m * c * c))
    return total
