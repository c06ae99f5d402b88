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

from ..core.formats import NumberRows
from ..core.numbers import parse_numbers

#: Largest number of modes a chain may have.
MAX_MODES = 4
#: Rows of a generator matrix must sum to zero within this tolerance (times max(1, largest rate)).
ROW_SUM_TOLERANCE = 1e-9


def _check_generator(ops, q) -> None:
    """A generator matrix: square, off-diagonal rates >= 0, rows summing to zero (a kernel)."""
    n = q.rows
    ops.require(q.columns == n, "that is square: {:g} rows of {:g} entries; its rows have {:g}", n, n, q.columns)
    for i in range(MAX_MODES):
        in_chain = i < n
        for j in range(MAX_MODES):
            if i != j:
                ops.require(ops.logical_not(ops.logical_and(ops.logical_and(in_chain, j < n), q.cell(i, j) < 0.0)),
                            f"whose off-diagonal rates are >= 0; Q[{i + 1},{j + 1}] = {{:g}}", q.cell(i, j))
        row_sum = 0.0
        largest = 0.0
        for j in range(MAX_MODES):
            row_sum = row_sum + q.cell(i, j)
            largest = ops.max(largest, ops.abs(q.cell(i, j)))
        ops.require(ops.logical_not(ops.logical_and(in_chain, ops.abs(row_sum) > ROW_SUM_TOLERANCE * ops.max(1.0, largest))),
                    f"whose rows sum to zero (within {ROW_SUM_TOLERANCE:g}); row {i + 1} sums to {{:.6g}}", row_sum)


def _check_scaling(ops, factors) -> None:
    """Per-mode factors: one row, each in [0, 1] (a kernel)."""
    for j in range(MAX_MODES):
        value = factors.cell(0, j)
        ops.require(ops.logical_not(ops.logical_and(j < factors.columns, ops.logical_or(value < 0.0, value > 1.0))),
                    f"(factor {j + 1} is {{:g}})", value)


#: Format of a generator-matrix parameter: ``"q11 q12; q21 q22"``, at most :data:`MAX_MODES` modes.
GENERATOR_FORMAT = NumberRows("a generator matrix 'q11 q12; q21 q22'", max_rows=MAX_MODES, max_columns=MAX_MODES,
                              check=_check_generator)
#: Format of per-mode factors: ``"1 0.6"``, each in [0, 1].
SCALING_FORMAT = NumberRows(f"1 to {MAX_MODES} factors in [0, 1], one per mode", max_rows=1, max_columns=MAX_MODES,
                            check=_check_scaling)


def parse_generator(text: str, where: str = "generator") -> np.ndarray:
    """Parse and validate a generator matrix ``"q11 q12; q21 q22"`` (see :data:`GENERATOR_FORMAT`).

    Raises
    ------
    ParameterError
        Naming ``where``: if the text is not a square matrix of finite numbers with 1 to
        :data:`MAX_MODES` rows, an off-diagonal entry is negative or a row does not sum to zero.
    """
    GENERATOR_FORMAT.canonical(str(text), where)
    return np.array(parse_numbers(str(text)).values, dtype=float)


def parse_scaling(text: str, where: str = "scaling") -> List[float]:
    """Parse per-mode factors ``"1 0.6"`` (see :data:`SCALING_FORMAT`)."""
    SCALING_FORMAT.canonical(str(text), where)
    return list(parse_numbers(str(text)).values[0])


# ---------------------------------------------------------------------------------------- the chain
#: Taylor terms of the matrix exponential after scaling the matrix to a norm <= 1/2.
_TAYLOR_TERMS = 18


def _matmul(a, b):
    n = len(a)
    return [[sum_sequential([a[i][l] * b[l][j] for l in range(n)]) for j in range(n)] for i in range(n)]


def sum_sequential(values):
    """``((v0 + v1) + v2) + ...``: the summation order both backends use."""
    total = values[0]
    for value in values[1:]:
        total = total + value
    return total


def _expm(ops, a):
    """``expm(A)`` of a :data:`MAX_MODES` square matrix: Taylor series with scaling and squaring."""
    n = len(a)
    norm = 0.0
    for i in range(n):
        norm = ops.max(norm, sum_sequential([ops.abs(a[i][j]) for j in range(n)]))
    squarings = ops.where(norm > 0.5, ops.ceil(ops.log(norm / 0.5) / math.log(2.0)), 0.0)
    scale = ops.pow(2.0, squarings)
    scaled = [[a[i][j] / scale for j in range(n)] for i in range(n)]
    identity = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]

    def taylor_step(step, *cells):
        """Horner step ``k = _TAYLOR_TERMS - step`` (from the highest term down): ``I + scaled @ series / k``."""
        k = _TAYLOR_TERMS - step
        product = _matmul(scaled, [list(cells[i * n:(i + 1) * n]) for i in range(n)])
        return tuple(identity[i][j] + product[i][j] / k for i in range(n) for j in range(n))

    flat = ops.fold(_TAYLOR_TERMS, taylor_step, tuple(v for row in identity for v in row))

    def square(j, *cells):
        m = [list(cells[i * n:(i + 1) * n]) for i in range(n)]
        return tuple(v for row in _matmul(m, m) for v in row)

    flat = ops.fold(squarings, square, flat)
    return [list(flat[i * n:(i + 1) * n]) for i in range(n)]


def transition_kernel(ops, q, h):
    """``P = expm(Q h)`` of a chain with ``q.rows`` modes, padded to :data:`MAX_MODES` (a kernel).

    One mode: ``[[1]]``; two modes: the closed form of ``halfcar_suspension.md`` §4.1; more:
    :func:`_expm`. Returns the rows of ``P`` as lists.
    """
    n = q.rows
    size = MAX_MODES

    def one():
        return tuple(1.0 if (i == 0 and j == 0) else 0.0 for i in range(size) for j in range(size))

    def two():
        q12, q21 = q.cell(0, 1), q.cell(1, 0)
        s = q12 + q21

        def moving():
            e = ops.exp(-s * h)
            p = [[(q21 + q12 * e) / s, q12 * (1.0 - e) / s], [q21 * (1.0 - e) / s, (q12 + q21 * e) / s]]
            return tuple(p[i][j] if (i < 2 and j < 2) else 0.0 for i in range(size) for j in range(size))

        return ops.cond(s == 0.0, lambda: tuple(1.0 if (i == j and i < 2) else 0.0 for i in range(size)
                                                for j in range(size)), moving)

    def many():
        a = [[q.cell(i, j) * h for j in range(size)] for i in range(size)]
        return tuple(v for row in _expm(ops, a) for v in row)

    flat = ops.cond(n == 1, one, lambda: ops.cond(n == 2, two, many))
    return [list(flat[i * size:(i + 1) * size]) for i in range(size)]


def cumulative_rows_kernel(ops, q, h):
    """Row-wise cumulative sums of ``expm(Q h)``, ``total += P[i][j]`` from 0 (a kernel)."""
    rows = []
    for row in transition_kernel(ops, q, h):
        total, cumulative = 0.0, []
        for value in row:
            total = total + value
            cumulative.append(total)
        rows.append(cumulative)
    return rows


def next_mode_kernel(ops, cumulative, mode, n_modes, uniform):
    """The mode at the next communication point: the first ``j`` with ``U < P[m, 1] + ... + P[m, j]``,
    else the last mode (a uniform above a row sum rounded below 1)."""
    bounds = []
    for j in range(MAX_MODES):
        bound = cumulative[MAX_MODES - 1][j]
        for row in range(MAX_MODES - 2, -1, -1):
            bound = ops.where(mode == row + 1, cumulative[row][j], bound)
        bounds.append(bound)
    result = n_modes
    for j in range(MAX_MODES - 1, -1, -1):
        result = ops.where(ops.logical_and(j < n_modes, uniform < bounds[j]), j + 1, result)
    return result


def transition_matrix(q: np.ndarray, h: float) -> np.ndarray:
    """``expm(Q h)``: the probabilities of going from mode i to mode j over ``h`` seconds, the FMUs'
    very numbers (:func:`transition_kernel` on floats; ``q`` an ``n x n`` generator, ``h`` in s)."""
    from ..core.numbers import Numbers
    from ..core.ops import FLOAT_OPS

    n = q.shape[0]
    p = transition_kernel(FLOAT_OPS, Numbers(tuple(tuple(float(v) for v in row) for row in q)), h)
    return np.array([row[:n] for row in p[:n]])


def stationary_distribution(q: np.ndarray) -> np.ndarray:
    """The stationary distribution ``pi`` of generator ``q`` (``pi Q = 0``, ``sum(pi) = 1``).

    For an irreducible chain it is unique; least squares otherwise.
    """
    n = q.shape[0]
    a = np.vstack([q.T, np.ones(n)])
    b = np.zeros(n + 1)
    b[-1] = 1.0
    return np.linalg.lstsq(a, b, rcond=None)[0]


class MarkovChain:
    """A chain's generator, its current mode (1-based) and the cumulative rows of ``expm(Q h)``
    for the last step size: a Python view of what the fault blocks' kernels do.
    """

    def __init__(self, q: np.ndarray, mode0: int = 1) -> None:
        from ..core.numbers import Numbers

        self.q = np.array(q, dtype=float)
        self.n_modes = int(self.q.shape[0])
        if not 1 <= mode0 <= self.n_modes:
            raise ValueError(f"initial mode {mode0} is not in 1..{self.n_modes}")
        self.mode = int(mode0)
        self._numbers = Numbers(tuple(tuple(float(v) for v in row) for row in self.q))
        self._h = None
        self._rows: List[List[float]] = []

    def cumulative_rows(self, h: float) -> List[List[float]]:
        """Row-wise cumulative sums of ``expm(Q h)`` (kept for the last ``h``)."""
        from ..core.ops import FLOAT_OPS

        if h != self._h:
            self._rows = [row[:self.n_modes] for row in cumulative_rows_kernel(FLOAT_OPS, self._numbers, h)[:self.n_modes]]
            self._h = h
        return self._rows

    def advance(self, uniform: float, h: float) -> int:
        """Move to the mode of the next communication point given ``uniform`` ~ U[0, 1); return it."""
        from ..core.ops import FLOAT_OPS

        self.cumulative_rows(h)
        padded = cumulative_rows_kernel(FLOAT_OPS, self._numbers, h)
        self.mode = int(next_mode_kernel(FLOAT_OPS, padded, self.mode, self.n_modes, uniform))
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
