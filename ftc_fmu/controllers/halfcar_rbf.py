"""Gaussian radial-basis-function network used by the half-car controller (spec 5.5).

``S_j(Z) = exp(-||Z - c_j||^2 / eta^2)`` for nodes ``j = 1..n``. The minimal-learning-parameter
controllers need only ``S(Z)^T S(Z)``: the single adapted "norm" parameter per channel replaces the
weight vector, so the weights themselves are never formed.
"""

from __future__ import annotations

import math
from typing import Sequence, Tuple


class GaussianRbfBasis:
    """A Gaussian RBF basis with explicit centres and one common width.

    Plain data only (tuples of floats), so the owning block stays copyable and picklable.

    Parameters
    ----------
    centres : sequence of sequence of float
        One centre per node, each of the input's dimension (SI units of the inputs).
    width : float
        Common width ``eta`` (> 0), in the units of the inputs.
    """

    def __init__(self, centres: Sequence[Sequence[float]], width: float) -> None:
        if not centres:
            raise ValueError("an RBF basis needs at least one centre")
        dimension = len(centres[0])
        if any(len(c) != dimension for c in centres):
            raise ValueError("every RBF centre must have the same dimension")
        if not width > 0.0:
            raise ValueError(f"RBF width = {width!r} is not allowed: expected a positive number")
        self.centres: Tuple[Tuple[float, ...], ...] = tuple(tuple(float(v) for v in c) for c in centres)
        self.width = float(width)
        self._inverse_width_squared = 1.0 / (self.width * self.width)

    @classmethod
    def diagonal(cls, n_nodes: int, dimension: int, low: float, high: float, width: float) -> "GaussianRbfBasis":
        """Nodes evenly spaced on the diagonal: ``c_j = (low + (high - low) (j - 1)/(n - 1)) [1, ..., 1]``.

        With ``n_nodes = 1`` the single centre is ``low``.
        """
        if n_nodes < 1:
            raise ValueError(f"n_nodes = {n_nodes!r} is not allowed: expected an integer >= 1")
        spacing = (high - low) / (n_nodes - 1) if n_nodes > 1 else 0.0
        return cls([[low + spacing * j] * dimension for j in range(n_nodes)], width)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return len(self.centres)

    def activations(self, z: Sequence[float]) -> Tuple[float, ...]:
        """``S(z)``: the activation of every node (dimensionless, in (0, 1])."""
        scale = self._inverse_width_squared
        out = []
        for centre in self.centres:
            distance2 = 0.0
            for zi, ci in zip(z, centre):
                d = zi - ci
                distance2 += d * d
            out.append(math.exp(-distance2 * scale))
        return tuple(out)

    def squared_norm(self, z: Sequence[float]) -> float:
        """``S(z)^T S(z)`` (dimensionless)."""
        return sum(s * s for s in self.activations(z))
