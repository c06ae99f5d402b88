"""When a fault channel is active, independently of what the fault does.

``activation_<i>`` (String) selects one of:

===============  ==============================================================================
``always``       active for the whole run (onset ``t_F`` = start time)
``window``       active for ``t_on_<i> <= t < t_off_<i>`` (onset ``t_F = t_on``)
``markov``       active while the channel's Markov chain is in a mode other than 1 (mode 1 is
                 the healthy mode); the chain (``markov_q_<i>``, ``markov_mode0_<i>``) is sampled
                 at communication points, see :mod:`ftc_fmu.faults.markov`; onset ``t_F`` = the
                 communication point at which the chain left mode 1
``probability``  the fault starts at a random time and then stays active until ``t_off_<i>``:
                 exposure starts at ``t_on_<i>``, the fault occurs within one hour of exposure
                 with probability ``p = probability_per_hour_<i>``, i.e. a constant hazard rate
                 ``lambda = -ln(1 - p) / 3600`` 1/s; the onset ``t_F = t_on - ln(1 - U) / lambda``
                 is drawn once, at initialization, from one uniform ``U``; the channel is active
                 at the communication points ``t_F <= t < t_off``
===============  ==============================================================================

Onset comparisons use ``t >= t_on`` with ``t`` the block's time at the communication point.
"""

from __future__ import annotations

import math

ACTIVATIONS = ("always", "window", "markov", "probability")

SECONDS_PER_HOUR = 3600.0


def hazard_rate(ops, probability_per_hour: float) -> float:
    """Constant failure rate (1/s) for which a fault occurs within one hour with this probability."""
    p = probability_per_hour
    return ops.cond(p <= 0.0, lambda: 0.0,
                    lambda: ops.cond(p >= 1.0, lambda: math.inf, lambda: -ops.log1p(-p) / SECONDS_PER_HOUR))


def onset_time(ops, uniform: float, t_on: float, probability_per_hour: float) -> float:
    """The random onset (s) from one uniform draw ``U`` in [0, 1): ``t_on - ln(1 - U) / lambda``.

    ``inf`` if the probability is zero; ``t_on`` if it is one.
    """
    rate = hazard_rate(ops, probability_per_hour)
    return ops.cond(rate == 0.0, lambda: math.inf,
                    lambda: ops.cond(rate == math.inf, lambda: t_on, lambda: t_on - ops.log1p(-uniform) / rate))


def in_window(t: float, t_on: float, t_off: float) -> bool:
    """``t_on <= t < t_off``."""
    return t_on <= t < t_off
