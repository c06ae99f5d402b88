"""When a fault channel is active, independently of what the fault does.

``activation_<i>`` (String) selects one of:

================  ==============================================================================
``always``        active for the whole run (onset ``t_F`` = start time)
``window``        active for ``t_on_<i> <= t < t_off_<i>`` (onset ``t_F = t_on``)
``markov``        active while the channel's Markov chain is in a mode other than 1 (mode 1 is
                  the healthy mode); the chain (``markov_q_<i>``, ``markov_mode0_<i>``) is sampled
                  at communication points, see :mod:`ftc_fmu.faults.markov`; onset ``t_F`` = the
                  communication point at which the chain left mode 1
``probability``   the fault starts at a random time and then stays active until ``t_off_<i>``:
                  exposure starts at ``t_on_<i>``, the fault occurs within one hour of exposure
                  with probability ``p = probability_per_hour_<i>``, i.e. a constant hazard rate
                  ``lambda = -ln(1 - p) / 3600`` 1/s; the onset ``t_F = t_on - ln(1 - U) / lambda``
                  is drawn once, at initialization, from one uniform ``U``; the channel is active
                  at the communication points ``t_F <= t < t_off``
``condition``     active while (or, ``trigger_latch_<i>``, from the first time) the trigger input
                  meets ``trigger_direction_<i>`` against ``trigger_level_<i>`` for at least
                  ``trigger_delay_<i>`` seconds, inside ``t_on <= t < t_off`` (see below)
``intermittent``  alternating healthy and faulty intervals from ``t_on``: healthy ones of mean
                  ``mttf_<i>``, faulty ones of mean ``mttr_<i>`` (exponential, seeded, or fixed
                  lengths), until ``t_off`` (see below)
================  ==============================================================================

Onset comparisons use ``t >= t_on`` with ``t`` the block's time at the communication point.
``condition`` and ``intermittent`` make several fault episodes per run; the onset ``t_F`` is then
the first communication point of the current episode, and ``active_<i>`` is true exactly at the
points of each episode.

Condition (evaluated at every communication point ``t_k``)
---------------------------------------------------------
The trigger value ``x_k`` is the Real input ``trigger_<i>`` (``trigger_source_<i> = "signal"``) or
the Boolean input ``trigger_label_<i>`` as 1/0 (``"label"``: another fault's ``active_<j>`` wired
in, a cascade; the level is then 0.5). With ``L = trigger_level_<i>`` the condition ``C_k`` is

* ``above``: ``x_k > L``;  ``below``: ``x_k < L``;
* ``rising``: ``x_k >= L`` entered by an upward crossing: ``C_k = x_k >= L and (C_{k-1} or
  x_{k-1} < L)`` (no crossing at the first point: a signal that starts at or above ``L`` must
  first fall below it);  ``falling``: the mirror image (``x_k <= L``, crossed from above);

and ``C_k`` is false outside ``t_on <= t_k < t_off``. The delay (``trigger_delay_<i> = d``) is a
confirmation time: ``C`` must have held at ``n + 1`` consecutive points, ``n = round(d / h)``
steps (``h`` the first communication step; with ``d > 0`` nothing is confirmed at the first
point). Not latched, the fault is active at the points where ``C`` has held for ``n`` steps and
ends at the first point ``C`` fails; latched, it stays active from the first confirmed point
until ``t_off``. The trigger is read at the same point it acts (direct feedthrough: the channel's
outputs depend on the trigger inputs; ``n >= 1`` does not remove the declared dependency).

Intermittent
------------
The first interval is healthy and starts at ``t_on``; each interval's length ``D`` is drawn when
it starts: exponential ``D = -m ln(1 - U)`` (``U`` one uniform of the block's generator, ``m`` the
mean: ``mttf_<i>`` for healthy, ``mttr_<i>`` for faulty intervals), or ``D = m``
(``intermittent_durations_<i> = "fixed"``, no draw). An interval that ends at ``e`` ends at the
first communication point ``t`` with ``t + h/2 > e`` (the nearest point; every interval lasts at
least one step), and the next starts there: an interval lasts ``max(1, round(D / h))`` steps of a
fixed step ``h`` (fixed lengths are exact in steps). No switch happens at or after ``t_off``.
"""

from __future__ import annotations

import math

ACTIVATIONS = ("always", "window", "markov", "probability", "condition", "intermittent")
#: Activations that make several fault episodes per run (the onset is that of the current episode).
EPISODIC_ACTIVATIONS = ("condition", "intermittent")
TRIGGER_DIRECTIONS = ("above", "below", "rising", "falling")
TRIGGER_SOURCES = ("signal", "label")
#: The level a Boolean trigger (``trigger_source = "label"``, read as 1/0) is compared with.
LABEL_LEVEL = 0.5
INTERVAL_DISTRIBUTIONS = ("exponential", "fixed")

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


def in_window(ops, t: float, t_on: float, t_off: float):
    """``t_on <= t < t_off`` (a kernel function)."""
    return ops.logical_and(t_on <= t, t < t_off)


def trigger_condition(ops, direction, x: float, level: float, x_previous: float, has_previous, held_before):
    """The condition ``C_k`` of a trigger value ``x`` (see the module docstring; a kernel function).

    Parameters
    ----------
    direction : str
        One of :data:`TRIGGER_DIRECTIONS`.
    x, level : float
        The trigger value at this point and the level (signal units).
    x_previous : float
        The trigger value at the previous point (any value if ``has_previous`` is false).
    has_previous : bool
        Whether there was a previous point.
    held_before : bool
        ``C_{k-1}``.
    """
    rising = ops.logical_and(x >= level, ops.logical_or(held_before, ops.logical_and(has_previous, x_previous < level)))
    falling = ops.logical_and(x <= level,
                              ops.logical_or(held_before, ops.logical_and(has_previous, x_previous > level)))
    return ops.where(direction == "above", x > level,
                     ops.where(direction == "below", x < level, ops.where(direction == "rising", rising, falling)))


def exponential_duration(ops, uniform: float, mean: float) -> float:
    """An exponential interval length (s) of mean ``mean`` from one uniform ``U``: ``-mean ln(1 - U)``."""
    return -mean * ops.log1p(-uniform)
