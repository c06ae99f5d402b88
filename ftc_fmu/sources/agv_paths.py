"""Reference paths and speed plans of the AGV path-following tests (AGV spec §3).

A path is stored sampled by arc length, every ``ds`` metres, as (s, x, y, psi_s, kappa, dkappa/ds):
:class:`PathTable`. Two geometries are provided:

* :func:`scurve_path` - two clothoid bends with piecewise-linear curvature (left then right) and a
  straight lead-out (spec §3.1, Fig. 3); the heading is integrated in closed form and the
  position by Simpson's rule on each sample interval;
* :func:`dlc_path` - the tanh double lane change of Falcone et al. (2007), stretched along X
  (spec §3.2, Fig. 4); heading and curvature are analytic functions of X, resampled at equal arc
  length.

The speed plan of the S-curve (:func:`scurve_speed_plan`, eq. (53)) is in closed form; the double
lane change runs at constant speed.

The tables' transcendental functions (sin, cos, tanh, atan, powers) are computed one value at a
time by the native runtime's math functions (:data:`ftc_fmu.core.libm.FUNCTIONS`), not by numpy's
array functions, whose SIMD code numpy picks for the CPU at run time (AVX-512 and AVX2 give other
last bits): a table is the same on every machine. numpy does only + - * / sqrt on arrays (exactly
rounded, whatever the CPU) and the sequential cumulative sums and interpolation.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, Tuple

import numpy as np

from ..core.libm import FUNCTIONS as _libm


def _each(function, values: np.ndarray) -> np.ndarray:
    """``function`` (a scalar function of :mod:`ftc_fmu.core.libm`) of every element of ``values``."""
    return np.fromiter((function(v) for v in np.asarray(values, dtype=float).tolist()), dtype=float,
                       count=np.size(values))


class PathTable:
    """An immutable path sampled at equal arc-length steps ``ds``.

    Attributes
    ----------
    ds : float
        Sample spacing (m).
    count : int
        Number of samples.
    s, x, y, psi, kappa, dkappa : tuple of float
        Arc length (m), world position (m), tangent heading, unwrapped (rad), curvature (1/m,
        positive for left turns) and its arc-length derivative (1/m^2), one entry per sample.
    cos_psi, sin_psi : tuple of float
        The unit tangent of every sample.

    The columns are tuples of constants, so kernels can index them with ``ops.index``.

    Being immutable, a table is shared, not copied, by ``copy.deepcopy`` (FMU state save/restore),
    and pickles as the call that builds it.
    """

    def __init__(self, builder: str, arguments: Tuple[float, ...], ds: float, x: np.ndarray, y: np.ndarray,
                 psi: np.ndarray, kappa: np.ndarray, dkappa: np.ndarray) -> None:
        self._builder = builder
        self._arguments = arguments
        self.ds = float(ds)
        self.count = len(x)
        self.s = tuple(i * self.ds for i in range(self.count))
        self.x = tuple(x.tolist())
        self.y = tuple(y.tolist())
        self.psi = tuple(psi.tolist())
        self.kappa = tuple(kappa.tolist())
        self.dkappa = tuple(dkappa.tolist())
        self.cos_psi = tuple(_libm.cos(v) for v in self.psi)
        self.sin_psi = tuple(_libm.sin(v) for v in self.psi)

    @property
    def length(self) -> float:
        """Arc length of the last sample (m)."""
        return self.s[-1]

    def __deepcopy__(self, memo) -> "PathTable":
        return self

    def __reduce__(self):
        return (_rebuild, (self._builder, self._arguments))

    def as_arrays(self) -> dict:
        """The samples as numpy arrays, by name (s, x, y, psi, kappa, dkappa)."""
        return {name: np.asarray(getattr(self, name)) for name in ("s", "x", "y", "psi", "kappa", "dkappa")}


def _rebuild(builder: str, arguments: Tuple[float, ...]) -> PathTable:
    return {"scurve": scurve_path, "dlc": dlc_path}[builder](*arguments)


# ---------------------------------------------------------------------------------------- S-curve
def _scurve_knots(half_length: float, kappa_max: float, leadout: float):
    l = half_length
    knots = np.array([0.0, 0.5 * l, l, 1.5 * l, 2.0 * l, 2.0 * l + leadout])
    kappas = np.array([0.0, kappa_max, 0.0, -kappa_max, 0.0, 0.0])
    return knots, kappas


def scurve_curvature(s: np.ndarray, half_length: float, kappa_max: float, leadout: float = 700.0
                     ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Heading psi_s (rad), curvature kappa (1/m) and dkappa/ds (1/m^2) of the S-curve at ``s`` (m).

    kappa rises linearly from 0 to ``kappa_max`` over [0, l/2), falls back to 0 at l, reaches
    ``-kappa_max`` at 3l/2 and 0 at 2l, then stays 0 (straight lead-out). psi_s(0) = 0.
    Segments are closed on the left: at a knot the slope is that of the segment that starts there.
    """
    s = np.asarray(s, dtype=float)
    knots, kappas = _scurve_knots(half_length, kappa_max, leadout)
    slopes = np.diff(kappas) / np.diff(knots)
    psi_knots = np.concatenate(([0.0], np.cumsum(kappas[:-1] * np.diff(knots) + 0.5 * slopes * np.diff(knots) ** 2)))
    segment = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, len(slopes) - 1)
    offset = s - knots[segment]
    slope = np.where(s < knots[-1], slopes[segment], 0.0)
    slope = np.where(s < 0.0, 0.0, slope)
    kappa = np.where(s < 0.0, 0.0, kappas[segment] + slopes[segment] * offset)
    kappa = np.where(s >= knots[-1], 0.0, kappa)
    psi = psi_knots[segment] + kappas[segment] * offset + 0.5 * slopes[segment] * offset ** 2
    psi = np.where(s < 0.0, 0.0, psi)
    psi = np.where(s >= knots[-1], psi_knots[-1], psi)
    return psi, kappa, slope


def scurve_path(half_length: float = 250.0, kappa_max: float = 0.01, leadout: float = 700.0,
                ds: float = 0.05) -> PathTable:
    """The S-curve of spec §3.1 sampled every ``ds`` (m), starting at the origin heading along +X.

    Parameters
    ----------
    half_length : float
        l, half the S-curve length (m): each bend is l long.
    kappa_max : float
        Peak curvature (1/m), at s = l/2 (left) and 3l/2 (right).
    leadout : float
        Length of the straight after the S (m).
    ds : float
        Sample spacing (m).

    Tables are cached: the same arguments give the same (immutable) table.
    """
    return _scurve_path(float(half_length), float(kappa_max), float(leadout), float(ds))


@lru_cache(maxsize=16)
def _scurve_path(half_length: float, kappa_max: float, leadout: float, ds: float) -> PathTable:
    total = 2.0 * half_length + leadout
    n = int(math.floor(total / ds + 1e-9))
    s = ds * np.arange(n + 1)
    psi, kappa, dkappa = scurve_curvature(s, half_length, kappa_max, leadout)
    psi_mid, _, _ = scurve_curvature(s[:-1] + 0.5 * ds, half_length, kappa_max, leadout)
    cos_psi, sin_psi = _each(_libm.cos, psi), _each(_libm.sin, psi)
    dx = ds / 6.0 * (cos_psi[:-1] + 4.0 * _each(_libm.cos, psi_mid) + cos_psi[1:])
    dy = ds / 6.0 * (sin_psi[:-1] + 4.0 * _each(_libm.sin, psi_mid) + sin_psi[1:])
    x = np.concatenate(([0.0], np.cumsum(dx)))
    y = np.concatenate(([0.0], np.cumsum(dy)))
    return PathTable("scurve", (half_length, kappa_max, leadout, ds), ds, x, y, psi, kappa, dkappa)


def _g_speed(ops: Any, sigma: Any, half_length: Any, alpha_s: Any) -> Any:
    """G(sigma) of the speed plan (m^2/s^2) on one bend, sigma in [0, l] (m)."""
    l = half_length
    return ops.where(sigma <= 0.25 * l, -alpha_s * sigma * sigma / 2.0,
                     ops.where(sigma <= 0.75 * l, alpha_s * ((sigma - 0.5 * l) ** 2 / 2.0 - (0.25 * l) ** 2),
                               -alpha_s * (l - sigma) ** 2 / 2.0))


def scurve_speed_plan(ops: Any, s: Any, v_d0: Any, half_length: Any, alpha_s: Any) -> Tuple[Any, Any]:
    """Desired speed v_d(s) (m/s) and its time derivative dv_d/dt (m/s^2) on the S-curve, eq. (53).

    dv_d/dt is piecewise linear in s with slopes -+alpha_s (1/s^2) over [0, 2l] and 0 elsewhere;
    since dv_d/dt = v_d dv_d/ds, v_d(s)^2 = v_d0^2 + 2 F(s), F(s) = G(s mod l) on [0, 2l], 0 elsewhere.
    A kernel helper: ``ops`` first (:data:`~ftc_fmu.core.kernels.FLOAT_OPS` for floats).
    """
    l = half_length
    sigma = ops.where(s > l, s - l, s)
    v_squared = v_d0 * v_d0 + 2.0 * _g_speed(ops, sigma, l, alpha_s)
    v_d = ops.sqrt(ops.where(v_squared > 0.0, v_squared, 0.0))
    rate = ops.where(s <= 0.25 * l, -alpha_s * s,
                     ops.where(s <= 0.75 * l, -alpha_s * (0.5 * l - s),
                               ops.where(s <= 1.25 * l, alpha_s * (l - s),
                                         ops.where(s <= 1.75 * l, -alpha_s * (1.5 * l - s),
                                                   alpha_s * (2.0 * l - s)))))
    outside = ops.logical_or(s <= 0.0, s >= 2.0 * l)
    return ops.where(outside, v_d0, v_d), ops.where(outside, 0.0, rate)


def scurve_minimum_speed(v_d0: float, half_length: float, alpha_s: float) -> float:
    """The lowest desired speed of the S-curve plan (m/s), reached at s = l/2 and 3l/2."""
    return math.sqrt(v_d0 * v_d0 - alpha_s * half_length * half_length / 8.0)


# ---------------------------------------------------------------------------------------- double lane change
def dlc_lateral(x: np.ndarray, dy1: float, dy2: float, dx1: float, dx2: float, xs1: float, xs2: float
                ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Y(X) of the tanh double lane change and its first three derivatives in X (spec §3.2).

    Y = dy1/2 (1 + tanh z1) - dy2/2 (1 + tanh z2),  z_i = (2.4/dx_i)(X - xs_i) - 1.2.
    The constants passed are the ones actually used (already stretched).
    """
    x = np.asarray(x, dtype=float)
    y = np.zeros_like(x)
    y1 = np.zeros_like(x)
    y2 = np.zeros_like(x)
    y3 = np.zeros_like(x)
    for sign, dy, dx, xs in ((1.0, dy1, dx1, xs1), (-1.0, dy2, dx2, xs2)):
        k = 2.4 / dx
        z = k * (x - xs) - 1.2
        t = _each(_libm.tanh, z)
        sech2 = 1.0 - t * t
        y += sign * dy / 2.0 * (1.0 + t)
        y1 += sign * dy / 2.0 * k * sech2
        y2 += -sign * dy * k * k * t * sech2
        y3 += -sign * dy * _libm.pow(k, 3.0) * sech2 * (sech2 - 2.0 * t * t)
    return y, y1, y2, y3


def dlc_path(stretch: float = 1.5, dy1: float = 4.05, dy2: float = 5.7, dx1: float = 25.0, dx2: float = 21.95,
             xs1: float = 27.19, xs2: float = 56.46, x_end: float = 450.0, ds: float = 0.05) -> PathTable:
    """The double lane change of spec §3.2 over X in [0, x_end], sampled every ``ds`` of arc (m).

    ``dx1, dx2, xs1, xs2`` are the standard (unstretched) constants; they are multiplied by
    ``stretch``. Heading psi_s = atan Y', curvature kappa = Y''/(1+Y'^2)^{3/2} and its arc-length
    derivative are evaluated analytically at the X of each arc-length sample (arc length from a
    trapezoidal integral of sqrt(1 + Y'^2) on a grid ten times finer than ``ds``). Tables are cached.
    """
    return _dlc_path(*(float(a) for a in (stretch, dy1, dy2, dx1, dx2, xs1, xs2, x_end, ds)))


@lru_cache(maxsize=16)
def _dlc_path(stretch: float, dy1: float, dy2: float, dx1: float, dx2: float, xs1: float, xs2: float,
              x_end: float, ds: float) -> PathTable:
    arguments = (stretch, dy1, dy2, dx1, dx2, xs1, xs2, x_end, ds)
    dx1, dx2, xs1, xs2 = dx1 * stretch, dx2 * stretch, xs1 * stretch, xs2 * stretch
    fine = np.linspace(0.0, x_end, int(math.ceil(x_end / (ds / 10.0))) + 1)
    _, slope_fine, _, _ = dlc_lateral(fine, dy1, dy2, dx1, dx2, xs1, xs2)
    speed = np.sqrt(1.0 + slope_fine ** 2)
    arc = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(fine))))
    n = int(math.floor(arc[-1] / ds + 1e-9))
    s = ds * np.arange(n + 1)
    x = np.interp(s, arc, fine)
    y, y1, y2, y3 = dlc_lateral(x, dy1, dy2, dx1, dx2, xs1, xs2)
    q = 1.0 + y1 * y1
    psi = _each(_libm.atan, y1)
    q_15, q_25 = _each(lambda v: _libm.pow(v, 1.5), q), _each(lambda v: _libm.pow(v, 2.5), q)
    kappa = y2 / q_15
    dkappa_dx = y3 / q_15 - 3.0 * y1 * y2 * y2 / q_25
    dkappa = dkappa_dx / np.sqrt(q)
    return PathTable("dlc", arguments, ds, x, y, psi, kappa, dkappa)
