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


def square_wave(theta: float) -> float:
    """``+1`` when ``theta mod 2 pi`` is in ``[0, pi)``, else ``-1`` (theta in rad)."""
    return 1.0 if theta % _TWO_PI < math.pi else -1.0


class Profile:
    """One fault magnitude as a function of time (plain data: deep-copied with the block state).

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

    def __getstate__(self):
        return {name: getattr(self, name) for name in self.__slots__}

    def __setstate__(self, state) -> None:
        for name, value in state.items():
            setattr(self, name, value)

    def value(self, t: float) -> float:
        """The magnitude at absolute time ``t`` (s)."""
        kind = self.kind
        if kind == "constant":
            return self.offset
        tau = t - self.t0
        if kind == "step":
            return self.offset + self.amplitude if tau >= 0.0 else self.offset
        if kind == "sine":
            return self.offset + self.amplitude * math.sin(self.omega * tau + self.phase)
        if kind == "ramp":
            return self.offset + self.amplitude * tau if tau > 0.0 else self.offset
        return self.offset + self.amplitude * square_wave(self.omega * tau + self.phase)

    def bounds(self) -> Tuple[float, float]:
        """Smallest and largest value the profile takes over all times (``inf`` for a ramp)."""
        offset, amplitude = self.offset, self.amplitude
        if self.kind == "constant" or amplitude == 0.0:
            return offset, offset
        if self.kind == "step":
            return min(offset, offset + amplitude), max(offset, offset + amplitude)
        if self.kind in ("sine", "square"):
            return offset - abs(amplitude), offset + abs(amplitude)
        return (offset, math.inf) if amplitude > 0.0 else (-math.inf, offset)

    def describe(self) -> str:
        """The formula with numbers, for error messages."""
        o, a, w, p, t0 = (f"{x:g}" for x in (self.offset, self.amplitude, self.omega, self.phase, self.t0))
        return {"constant": f"{o}",
                "step": f"{o} + {a}*[t >= {t0}]",
                "sine": f"{o} + {a}*sin({w}*(t - {t0}) + {p})",
                "ramp": f"{o} + {a}*max(t - {t0}, 0)",
                "square": f"{o} + {a}*sq({w}*(t - {t0}) + {p})"}[self.kind]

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


def profile_from(block: object, magnitude: str, channel: int) -> Profile:
    """Build the :class:`Profile` of ``magnitude`` on ``channel`` from ``block``'s parameters."""
    s = f"_{channel}"
    return Profile(*(getattr(block, f"{magnitude}_{field}{s}") for field in PROFILE_FIELDS))
