"""Time profiles of fault magnitudes: ``rho(t)``, ``b(t)``, ``kappa(t)``, ``c(t)``.

A profile is ``value(t) = offset + amplitude * shape(t - t0)`` with ``t`` the absolute simulation
time (s) and ``tau = t - t0``:

============  ===========================================================================
kind          value(t)
============  ===========================================================================
``constant``  ``offset``
``step``      ``offset`` for ``tau < 0``, ``offset + amplitude`` for ``tau >= 0``
``sine``      ``offset + amplitude * sin(omega * tau + phase)``
``ramp``      ``offset + amplitude * max(tau, 0)`` (``amplitude`` is then a slope, per second)
``square``    ``offset + amplitude * sq(omega * tau + phase)``, ``sq(theta) = +1`` when
              ``theta mod 2 pi < pi``, else ``-1`` (``+amplitude`` on the first half period)
============  ===========================================================================

A cosine is a sine with ``phase = pi/2``. Each magnitude of a fault channel has the six parameters
``<magnitude>_profile_<i>``, ``_offset_<i>``, ``_amplitude_<i>``, ``_omega_<i>``, ``_phase_<i>``
and ``_t0_<i>`` (see :func:`profile_parameters`).
"""

from __future__ import annotations

import math
from typing import Tuple

from ..core import Parameter

PROFILE_KINDS = ("constant", "step", "sine", "ramp", "square")

_TWO_PI = 2.0 * math.pi


def square_wave(ops, theta: float) -> float:
    """``+1`` when ``theta mod 2 pi`` is in ``[0, pi)``, else ``-1`` (theta in rad)."""
    return ops.where(theta % _TWO_PI < math.pi, 1.0, -1.0)


def profile_value(ops, kind, offset, amplitude, omega, phase, t0, t):
    """The magnitude at absolute time ``t`` (s) of a profile (a kernel function)."""
    tau = t - t0
    return ops.cond(kind == "constant", lambda: offset,
                    lambda: ops.cond(kind == "step", lambda: ops.where(tau >= 0.0, offset + amplitude, offset),
                    lambda: ops.cond(kind == "sine", lambda: offset + amplitude * ops.sin(omega * tau + phase),
                    lambda: ops.cond(kind == "ramp", lambda: ops.where(tau > 0.0, offset + amplitude * tau, offset),
                    lambda: offset + amplitude * square_wave(ops, omega * tau + phase)))))


def profile_bounds(ops, kind, offset, amplitude):
    """Smallest and largest value a profile takes over all times (``inf`` for a ramp)."""
    flat = ops.logical_or(kind == "constant", amplitude == 0.0)
    wave = ops.is_one_of(kind, ("sine", "square"))
    low = ops.where(flat, offset, ops.where(kind == "step", ops.min(offset, offset + amplitude),
                    ops.where(wave, offset - ops.abs(amplitude), ops.where(amplitude > 0.0, offset, -math.inf))))
    high = ops.where(flat, offset, ops.where(kind == "step", ops.max(offset, offset + amplitude),
                     ops.where(wave, offset + ops.abs(amplitude), ops.where(amplitude > 0.0, math.inf, offset))))
    return low, high


#: ``describe()`` of each kind, as ``str.format`` templates of (offset, amplitude, omega, phase, t0).
PROFILE_FORMULAS = {"constant": "{0:g}", "step": "{0:g} + {1:g}*[t >= {4:g}]",
                    "sine": "{0:g} + {1:g}*sin({2:g}*(t - {4:g}) + {3:g})",
                    "ramp": "{0:g} + {1:g}*max(t - {4:g}, 0)", "square": "{0:g} + {1:g}*sq({2:g}*(t - {4:g}) + {3:g})"}


class Profile:
    """One fault magnitude as a function of time, for Python use (the blocks read their profile
    parameters in their kernels through :func:`profile_value` directly).

    Parameters
    ----------
    kind : str
        One of :data:`PROFILE_KINDS`.
    offset : float
        Value of the constant part (magnitude units).
    amplitude : float
        Step height, sine or square amplitude (magnitude units), or ramp slope (units per second).
    omega : float
        Angular frequency of ``sine`` and ``square`` (rad/s).
    phase : float
        Phase of ``sine`` and ``square`` (rad).
    t0 : float
        Time origin (s): step time, ramp start, origin of the sine and square arguments.
    """

    __slots__ = ("kind", "offset", "amplitude", "omega", "phase", "t0")

    def __init__(self, kind: str = "constant", offset: float = 0.0, amplitude: float = 0.0,
                 omega: float = 1.0, phase: float = 0.0, t0: float = 0.0) -> None:
        if kind not in PROFILE_KINDS:
            raise ValueError(f"profile kind {kind!r} is not one of {', '.join(PROFILE_KINDS)}")
        self.kind = kind
        self.offset = float(offset)
        self.amplitude = float(amplitude)
        self.omega = float(omega)
        self.phase = float(phase)
        self.t0 = float(t0)

    def value(self, t: float) -> float:
        """The magnitude at absolute time ``t`` (s)."""
        from ..core.ops import FLOAT_OPS

        return profile_value(FLOAT_OPS, self.kind, self.offset, self.amplitude, self.omega, self.phase, self.t0, t)

    def bounds(self) -> Tuple[float, float]:
        """Smallest and largest value the profile takes over all times (``inf`` for a ramp)."""
        from ..core.ops import FLOAT_OPS

        return profile_bounds(FLOAT_OPS, self.kind, self.offset, self.amplitude)

    def describe(self) -> str:
        """The formula with numbers, for error messages."""
        return PROFILE_FORMULAS[self.kind].format(self.offset, self.amplitude, self.omega, self.phase, self.t0)

    def __repr__(self) -> str:
        return f"Profile({self.kind}: {self.describe()})"


PROFILE_FIELDS = ("profile", "offset", "amplitude", "omega", "phase", "t0")


def profile_parameters(magnitude: str, channel: int, meaning: str, unit: str = "", offset: float = 0.0,
                       offset_range: Tuple[float, float] = (-1e12, 1e12),
                       amplitude_range: Tuple[float, float] = (-1e12, 1e12)) -> Tuple[Parameter, ...]:
    """The six parameters of the profile of ``magnitude`` on channel ``channel``.

    Parameters
    ----------
    magnitude : str
        Name prefix, e.g. ``"rho"`` gives ``rho_profile_1``, ``rho_offset_1``, ...
    channel : int
        Channel number (1-based), the name suffix.
    meaning : str
        What the magnitude is, for the descriptions (e.g. "effectiveness rho(t)").
    unit : str
        Unit of the magnitude (the ramp slope is in this unit per second).
    offset : float
        Default offset.
    offset_range, amplitude_range : (float, float)
        Valid ranges of offset and amplitude, checked at set time.
    """
    s = f"_{channel}"
    slope_unit = f"{unit}/s" if unit not in ("", "1") else "1/s"
    return (
        Parameter(f"{magnitude}_profile{s}", "constant", "",
                  f"channel {channel}: time profile of the {meaning}", choices=PROFILE_KINDS),
        Parameter(f"{magnitude}_offset{s}", offset, unit, f"channel {channel}: {meaning}, constant part",
                  min=offset_range[0], max=offset_range[1]),
        Parameter(f"{magnitude}_amplitude{s}", 0.0, unit,
                  f"channel {channel}: {meaning}, step height / sine or square amplitude "
                  f"(ramp: slope in {slope_unit})", min=amplitude_range[0], max=amplitude_range[1]),
        Parameter(f"{magnitude}_omega{s}", 1.0, "rad/s",
                  f"channel {channel}: {meaning}, angular frequency of sine and square", min=0.0, max=1e9),
        Parameter(f"{magnitude}_phase{s}", 0.0, "rad", f"channel {channel}: {meaning}, phase of sine and square",
                  min=-1e3, max=1e3),
        Parameter(f"{magnitude}_t0{s}", 0.0, "s",
                  f"channel {channel}: {meaning}, time origin (step time, ramp start, sine/square origin)",
                  min=-1e12, max=1e12),
    )


def profile_fields(block: object, magnitude: str, channel: int) -> Tuple:
    """``(kind, offset, amplitude, omega, phase, t0)`` of ``magnitude`` on ``channel`` (parameters of ``block``)."""
    s = f"_{channel}"
    return tuple(getattr(block, f"{magnitude}_{field}{s}") for field in PROFILE_FIELDS)


def profile_from(block: object, magnitude: str, channel: int) -> Profile:
    """The :class:`Profile` of ``magnitude`` on ``channel`` from ``block``'s parameters (Python use)."""
    return Profile(*profile_fields(block, magnitude, channel))
