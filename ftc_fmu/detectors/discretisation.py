"""Discrete models for :class:`~ftc_fmu.detectors.observer.ObserverResidual`, and their parameter texts.

A plant of this project integrates ``x' = A_c x + B_c u`` (input held over the step) with the
classical RK4 (:func:`ftc_fmu.core.integrators.rk4_ops`) in ``n`` sub-steps of ``dt = h / n``.
On a linear right-hand side one RK4 sub-step is exactly a matrix polynomial of ``M = A_c dt``::

    k1 = A x + B u
    k2 = A (x + dt/2 k1) + B u
    k3 = A (x + dt/2 k2) + B u
    k4 = A (x + dt k3) + B u
    x+ = x + dt/6 (k1 + 2 k2 + 2 k3 + k4)
       = P x + Q dt B u,   P = I + M + M^2/2 + M^3/6 + M^4/24,   Q = I + M/2 + M^2/6 + M^3/24

(expand the stages: ``k2 = (A + dt/2 A^2) x + (I + dt/2 A) B u`` and so on), so the communication
step of ``h`` is, with the input held,

    x_{k+1} = P^n x_k + (I + P + ... + P^{n-1}) Q dt B u_k        (:func:`rk4_discrete_model`)

This is the plant's own discrete map: an observer with these matrices, started at the plant's
state, reproduces the plant to round-off (not merely to the integrator's error, as the exact
zero-order hold ``expm(A_c h)`` would: :func:`zoh_discrete_model`, for comparison).
"""

from __future__ import annotations

from typing import Sequence, Tuple

import numpy as np


def rk4_discrete_model(a: np.ndarray, b: np.ndarray, h: float, substeps: int) -> Tuple[np.ndarray, np.ndarray]:
    """The exact discrete map of ``substeps`` RK4 sub-steps of ``x' = a x + b u`` over ``h`` seconds.

    Parameters
    ----------
    a : ndarray, shape (n, n)
        Continuous-time state matrix (1/s).
    b : ndarray, shape (n, m)
        Continuous-time input matrix (state unit / (s input unit)).
    h : float
        Communication step (s).
    substeps : int
        RK4 sub-steps per communication step (the plant's ``substeps``).

    Returns
    -------
    (ad, bd) : ndarray, ndarray
        ``x_{k+1} = ad x_k + bd u_k`` with ``u`` held over the step.
    """
    a, b = np.atleast_2d(np.asarray(a, dtype=float)), np.asarray(b, dtype=float)
    b = b.reshape(a.shape[0], -1)
    dt = h / substeps
    identity = np.eye(a.shape[0])
    m = a * dt
    m2 = m @ m
    m3 = m2 @ m
    p = identity + m + m2 / 2.0 + m3 / 6.0 + (m3 @ m) / 24.0
    q = identity + m / 2.0 + m2 / 6.0 + m3 / 24.0
    ad = np.linalg.matrix_power(p, substeps)
    geometric = sum((np.linalg.matrix_power(p, i) for i in range(substeps)), np.zeros_like(identity))
    return ad, geometric @ q @ (b * dt)


def zoh_discrete_model(a: np.ndarray, b: np.ndarray, h: float) -> Tuple[np.ndarray, np.ndarray]:
    """The exact zero-order-hold discretisation ``(expm(a h), int_0^h expm(a s) ds b)`` (scipy)."""
    from scipy.linalg import expm

    a, b = np.atleast_2d(np.asarray(a, dtype=float)), np.asarray(b, dtype=float)
    n = a.shape[0]
    b = b.reshape(n, -1)
    block = np.zeros((n + b.shape[1], n + b.shape[1]))
    block[:n, :n], block[:n, n:] = a * h, b * h
    exponential = expm(block)
    return exponential[:n, :n], exponential[:n, n:]


def number_rows(matrix: Sequence) -> str:
    """A matrix as a NumberRows parameter text: rows by ``"; "``, each number as ``repr`` (exact)."""
    rows = np.atleast_2d(np.asarray(matrix, dtype=float))
    return "; ".join(" ".join(repr(float(v)) for v in row) for row in rows)
