"""Continuous-time Markov chains sampled exactly at communication points.

A chain on modes ``1..n`` (``n <= MAX_MODES``) has a generator (transition-rate) matrix ``Q``:
``Q[i, j] >= 0`` is the rate (1/s) from mode ``i`` to mode ``j`` (``i != j``) and every row sums
to zero. Over a communication step ``h`` the exact transition matrix is ``P = expm(Q h)``; for two
modes its closed form (``halfcar_suspension.md`` §4.1, with ``s = q12 + q21``, ``e = exp(-s h)``) is
``P11 = (q21 + q12 e)/s``, ``P12 = q12 (1 - e)/s``, ``P21 = q21 (1 - e)/s``, ``P22 = (q12 + q21 e)/s``.

Sampling (normative): the mode ``m_k`` holds over ``[t_k, t_k + h)``; then one uniform
``U = rng.random()`` gives ``m_{k+1}``, the first mode ``j`` with ``U < P[m_k, 1] + ... + P[m_k, j]``
(for two modes: mode 1 if ``U < P[m_k, 1]``, else mode 2). The block owning the chain draws ``U``;
the chain itself holds no generator.

Strings (FMU parameters): a generator matrix is written by rows, ``"-1 1; 2 -2"`` (entries
separated by spaces or commas, rows by ``;``), mode scalings as ``"1 0.6"``.
"""

from __future__ import annotations

import math
from typing import Dict, List, Sequence

import numpy as np

from ..core.errors import ParameterError

#: Largest number of modes a chain may have.
MAX_MODES = 4
#: Rows of a generator matrix must sum to zero within this tolerance (times max(1, largest rate)).
ROW_SUM_TOLERANCE = 1e-9


def _numbers(text: str) -> List[float]:
    return [float(x) for x in text.replace(",", " ").split()]


def parse_generator(text: str, where: str = "generator") -> np.ndarray:
    """Parse and validate a generator matrix ``"q11 q12; q21 q22"``.

    Raises
    ------
    ParameterError
        Naming ``where``: if the text is not a square matrix of finite numbers with 1 to
        :data:`MAX_MODES` rows, an off-diagonal entry is negative or a row does not sum to zero.
    """
    problem = f"parameter {where} = {text!r} is not allowed: expected a generator matrix 'q11 q12; q21 q22' "
    rows_text = [r for r in str(text).split(";") if r.strip()]
    try:
        rows = [_numbers(r) for r in rows_text]
    except ValueError:
        raise ParameterError(problem + "of numbers (rows separated by ';')") from None
    n = len(rows)
    if not 1 <= n <= MAX_MODES:
        raise ParameterError(problem + f"with 1 to {MAX_MODES} rows (modes); it has {n}")
    if any(len(r) != n for r in rows):
        raise ParameterError(problem + f"that is square: {n} rows of {n} entries; row lengths are "
                             f"{[len(r) for r in rows]}")
    q = np.array(rows, dtype=float)
    if not np.all(np.isfinite(q)):
        raise ParameterError(problem + "of finite numbers")
    for i in range(n):
        for j in range(n):
            if i != j and q[i, j] < 0.0:
                raise ParameterError(problem + f"whose off-diagonal rates are >= 0; Q[{i + 1},{j + 1}] = {q[i, j]:g}")
        row_sum = float(q[i].sum())
        if abs(row_sum) > ROW_SUM_TOLERANCE * max(1.0, float(np.max(np.abs(q[i])))):
            raise ParameterError(problem + f"whose rows sum to zero (within {ROW_SUM_TOLERANCE:g}); "
                                 f"row {i + 1} sums to {row_sum:.6g}")
    return q


def parse_scaling(text: str, where: str = "scaling", low: float = 0.0, high: float = 1.0) -> List[float]:
    """Parse per-mode factors ``"1 0.6"``; each must be in ``[low, high]``.

    Raises
    ------
    ParameterError
        Naming ``where``, if the text is not 1 to :data:`MAX_MODES` numbers in range.
    """
    problem = f"parameter {where} = {text!r} is not allowed: expected 1 to {MAX_MODES} factors in [{low:g}, {high:g}], one per mode"
    try:
        values = _numbers(str(text))
    except ValueError:
        raise ParameterError(problem + " (numbers separated by spaces)") from None
    if not 1 <= len(values) <= MAX_MODES or not all(math.isfinite(v) and low <= v <= high for v in values):
        raise ParameterError(problem)
    return values


def stationary_distribution(q: np.ndarray) -> np.ndarray:
    """The stationary distribution ``pi`` of generator ``q`` (``pi Q = 0``, ``sum(pi) = 1``).

    For an irreducible chain it is unique; least squares otherwise.
    """
    n = q.shape[0]
    a = np.vstack([q.T, np.ones(n)])
    b = np.zeros(n + 1)
    b[-1] = 1.0
    return np.linalg.lstsq(a, b, rcond=None)[0]


def transition_matrix(q: np.ndarray, h: float) -> np.ndarray:
    """``expm(Q h)``: the exact probabilities of going from mode i to mode j over ``h`` seconds."""
    n = q.shape[0]
    if n == 1:
        return np.ones((1, 1))
    if n == 2:
        q12, q21 = float(q[0, 1]), float(q[1, 0])
        s = q12 + q21
        if s == 0.0:
            return np.eye(2)
        e = math.exp(-s * h)
        return np.array([[(q21 + q12 * e) / s, q12 * (1.0 - e) / s],
                         [q21 * (1.0 - e) / s, (q12 + q21 * e) / s]])
    from scipy.linalg import expm

    return expm(q * h)


class MarkovChain:
    """A chain's generator, its current mode (1-based) and a cache of ``expm(Q h)`` by step size.

    Plain data, so it is deep-copied with its block for getFMUstate.
    """

    #: Step sizes kept in the cache before it is cleared (a variable-step master changes h).
    CACHE_SIZE = 16

    def __init__(self, q: np.ndarray, mode0: int = 1) -> None:
        self.q = np.array(q, dtype=float)
        self.n_modes = int(self.q.shape[0])
        if not 1 <= mode0 <= self.n_modes:
            raise ValueError(f"initial mode {mode0} is not in 1..{self.n_modes}")
        self.mode = int(mode0)
        self._cumulative: Dict[float, List[List[float]]] = {}

    def cumulative_rows(self, h: float) -> List[List[float]]:
        """Row-wise cumulative sums of ``expm(Q h)`` (cached by ``h``)."""
        rows = self._cumulative.get(h)
        if rows is None:
            if len(self._cumulative) >= self.CACHE_SIZE:
                self._cumulative.clear()
            p = transition_matrix(self.q, h)
            rows = []
            for i in range(self.n_modes):
                total, row = 0.0, []
                for j in range(self.n_modes):
                    total += float(p[i, j])
                    row.append(total)
                rows.append(row)
            self._cumulative[h] = rows
        return rows

    def advance(self, uniform: float, h: float) -> int:
        """Move to the mode of the next communication point given ``uniform`` ~ U[0, 1); return it."""
        row = self.cumulative_rows(h)[self.mode - 1]
        for j, bound in enumerate(row):
            if uniform < bound:
                self.mode = j + 1
                return self.mode
        self.mode = self.n_modes  # uniform above a row sum rounded below 1
        return self.mode


def time_in_mode_variance(q: np.ndarray, indicator: Sequence[float], horizon: float) -> float:
    """Asymptotic variance of the time average of ``indicator[mode]`` over ``horizon`` seconds.

    ``Var ~ 2 * integral_0^inf C(tau) d tau / T`` with ``C`` the stationary autocovariance of
    ``f(mode)``; the integral is ``pi_f^T Z f`` with the fundamental matrix
    ``Z = (1 pi - Q)^-1 - 1 pi``. For two modes it reduces to ``2 pi1 pi2 / ((q12 + q21) T)``.
    """
    n = q.shape[0]
    pi = stationary_distribution(q)
    f = np.asarray(indicator, dtype=float)
    one_pi = np.outer(np.ones(n), pi)
    z = np.linalg.inv(one_pi - q) - one_pi
    integral = float((pi * f) @ z @ f)
    return 2.0 * integral / horizon
