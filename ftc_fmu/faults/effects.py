"""The fault effects as pure functions, and the effect names a channel's ``effect_<i>`` accepts.

Actuator effects are stages applied in this order while the channel is active (otherwise
``y = u``); ``effect_<i>`` names one stage or several joined by ``+`` (written in any order,
stored in this canonical order):

1. ``dead_zone``: ``v = D(u)`` (:func:`dead_zone`)
2. at most one multiplicative stage: ``loe`` ``v = rho(t) v`` with ``0 <= rho <= 1``;
   ``gain`` ``v = (1 + c(t)) v`` (any sign); ``markov_loe`` ``v = scaling[mode] v``
3. ``bias``: ``v = v + b(t)``
4. ``noise``: ``v = v + noise_mean + noise_std z_k`` (``z_k ~ N(0, 1)``, one per step)
5. ``saturation``: ``v = min(max(v, sat_min), sat_max)``

``stuck_hold`` (``y`` = the input at onset), ``stuck_value`` (``y = stuck_value``) and ``delay``
(``y_k = u_{k-n}``, a transport delay of ``n = round(delay / h)`` communication steps) stand alone;
``none`` is ``y = u``; ``loe_bias`` is the same as ``loe+bias``.

Sensor effects (``y = kappa(t) u + b(t) + n``, ``f = (kappa - 1) u + b``) stack the kinds
``bias``, ``drift``, ``loss_of_accuracy``, ``loss_of_effectiveness`` and ``noise`` in any
combination joined by ``+``; ``freeze`` (hold the last healthy measurement) and ``none`` stand alone.
"""

from __future__ import annotations

import itertools
from typing import FrozenSet, Iterable, List, Sequence, Tuple

from ..core.formats import StageSet

# ---------------------------------------------------------------------------------------- formulas
# Kernel functions (``ops`` first): the blocks' kernels call them, and so may Python code with
# ``ftc_fmu.core.kernels.FLOAT_OPS``.


def dead_zone(ops, u: float, h_l0: float, h_l_sin: float, h_r0: float, h_r_cos: float, b_l: float, b_r: float) -> float:
    """Dead zone ``D(u)`` of ``high_order_deadzone.md`` §4 (b_l < b_r).

    ``D = h_r(u) (u - b_r)`` for ``u >= b_r``, ``0`` for ``b_l < u < b_r``, ``h_l(u) (u - b_l)`` for
    ``u <= b_l``, with ``h_l(u) = h_l0 + h_l_sin sin(u)`` and ``h_r(u) = h_r0 + h_r_cos cos(u)``.
    """
    return ops.cond(u >= b_r, lambda: (h_r0 + h_r_cos * ops.cos(u)) * (u - b_r),
                    lambda: ops.cond(u <= b_l, lambda: (h_l0 + h_l_sin * ops.sin(u)) * (u - b_l), lambda: 0.0))


def saturate(ops, v: float, low: float, high: float) -> float:
    """``min(max(v, low), high)``, written as ``high if v > high else low if v < low else v``."""
    return ops.where(v > high, high, ops.where(v < low, low, v))


def loss_of_accuracy_square(ops, t: float, t_fault: float, amplitude: float, frequency: float,
                            initial_sign: float) -> float:
    """Square wave ``initial_sign * A * sq(t - t_F; f)`` of ``sensor_fault_mimo.md`` §4.

    ``sq = +1`` while ``floor(2 f (t - t_F))`` is even (the first half period after the onset),
    ``-1`` while it is odd; switching instants ``t_F + k / (2 f)`` belong to the new half period.
    ``f = 0`` gives the constant ``initial_sign * A``.
    """
    half_periods = ops.floor(2.0 * frequency * (t - t_fault))
    return initial_sign * amplitude * ops.where(half_periods % 2 == 0, 1.0, -1.0)


def drift(t: float, rate: float, t_ref: float) -> float:
    """Drift ``b = rate (t - t_ref)``."""
    return rate * (t - t_ref)


# ---------------------------------------------------------------------------------------- names

ACTUATOR_STAGES: Tuple[Tuple[str, ...], ...] = (("dead_zone",), ("loe", "gain", "markov_loe"), ("bias",),
                                                 ("noise",), ("saturation",))
ACTUATOR_SOLO = ("stuck_hold", "stuck_value", "delay")
ACTUATOR_ALIASES = {"loe_bias": "loe+bias"}

SENSOR_STAGES: Tuple[Tuple[str, ...], ...] = (("bias",), ("drift",), ("loss_of_accuracy",),
                                               ("loss_of_effectiveness",), ("noise",))
SENSOR_SOLO = ("freeze",)


def _combinations(groups: Sequence[Tuple[str, ...]]) -> List[str]:
    """Every non-empty choice of at most one name per group, in canonical order, smallest first."""
    combos = []
    for choice in itertools.product(*[(None,) + g for g in groups]):
        names = [n for n in choice if n is not None]
        if names:
            combos.append(names)
    order = {name: k for k, group in enumerate(groups) for name in group}
    flat = [name for group in groups for name in group]
    combos.sort(key=lambda names: (len(names), [flat.index(n) for n in names]))
    return ["+".join(sorted(names, key=order.__getitem__)) for names in combos]


ACTUATOR_EFFECTS: Tuple[str, ...] = ("none", *_combinations(ACTUATOR_STAGES), *ACTUATOR_SOLO, *ACTUATOR_ALIASES)
SENSOR_EFFECTS: Tuple[str, ...] = ("none", *_combinations(SENSOR_STAGES), *SENSOR_SOLO)


ACTUATOR_FORMAT = StageSet(ACTUATOR_STAGES, ACTUATOR_SOLO, tuple(ACTUATOR_ALIASES.items()))
SENSOR_FORMAT = StageSet(SENSOR_STAGES, SENSOR_SOLO)


def effects_with(stage: str, effects: Sequence[str], fmt: StageSet) -> Tuple[str, ...]:
    """The effect names (choices) whose stages include ``stage``."""
    return tuple(e for e in effects if stage in fmt.stages(e))


def canonical_effect(text: str, groups: Sequence[Tuple[str, ...]], solo: Iterable[str], where: str,
                     aliases: dict = {}) -> str:
    """Put an effect string in canonical order (``"bias+loe"`` -> ``"loe+bias"``); see :class:`StageSet`."""
    return StageSet(tuple(groups), tuple(solo), tuple(aliases.items())).canonical(text, where)


def effect_stages(effect: str, aliases: dict = {}) -> FrozenSet[str]:
    """The set of stage names of a canonical effect string (empty for ``none``)."""
    effect = aliases.get(effect, effect)
    return frozenset() if effect == "none" else frozenset(effect.split("+"))
