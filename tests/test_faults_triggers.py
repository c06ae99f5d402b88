"""The 'condition' and 'intermittent' activations of the fault blocks, on hand-computed cases.

Condition: a trigger crossing at a known step, each direction, the Boolean label source, latch,
the confirmation delay and the t_on/t_off window; one onset per episode (sensor drift, actuator
stuck). Intermittent: fixed durations step by step; exponential durations equal an independent
reconstruction from numpy's generator in the documented draw order (also interleaved with noise
draws), and their MTTF/MTTR over 10^5 intervals of each kind are within 1 % of the means.
"""

from __future__ import annotations

import math
from typing import Dict, List, Sequence

import numpy as np
import pytest

from ftc_fmu.core.errors import ParameterError
from ftc_fmu.faults import ActuatorFault1, SensorFault1, SensorFault2

H = 1e-3


def _run(block, steps: int, triggers: Sequence[float] = (), labels: Sequence[bool] = (), u=None) -> Dict[str, list]:
    """Drive a one-channel block for ``steps`` points from t = 0; record every output."""
    block.reset(0.0)
    rows: Dict[str, list] = {}
    for k in range(steps):
        block.set_input("u_1", 1.0 if u is None else u(k))
        if triggers:
            block.set_input("trigger_1", float(triggers[k]))
        if labels:
            block.set_input("trigger_label_1", bool(labels[k]))
        for name, value in block.output_values().items():
            rows.setdefault(name, []).append(value)
        block.step(k * H, H)
    return rows


def _active(**parameters) -> ActuatorFault1:
    return ActuatorFault1(effect_1="stuck_value", stuck_value_1=-7.0, **parameters)


def _episodes(active: Sequence[bool]) -> List[tuple]:
    """(first point, points) of every run of True."""
    out, start = [], None
    for k, a in enumerate(list(active) + [False]):
        if a and start is None:
            start = k
        elif not a and start is not None:
            out.append((start, k - start))
            start = None
    return out


# ---------------------------------------------------------------------------------------- condition
X = [0.0, 0.4, 0.6, 0.5, 0.7, 0.2, 0.9, 0.9, 0.1]


@pytest.mark.parametrize("direction, expected", [
    ("above", [0, 0, 1, 0, 1, 0, 1, 1, 0]),    # x > 0.5 (0.5 itself is not above)
    ("below", [1, 1, 0, 0, 0, 1, 0, 0, 1]),    # x < 0.5
    ("rising", [0, 0, 1, 1, 1, 0, 1, 1, 0]),   # x >= 0.5 entered from below: crossings at k = 2 and k = 6
    ("falling", [0, 0, 0, 1, 0, 1, 0, 0, 1]),  # x <= 0.5 entered from above (0.6 -> 0.5 too); k = 0 is not a crossing
])
def test_condition_directions_at_known_steps(direction, expected):
    rows = _run(_active(activation_1="condition", trigger_level_1=0.5, trigger_direction_1=direction), len(X), X)
    assert rows["active_1"] == [bool(e) for e in expected]
    assert rows["y_1"] == [-7.0 if e else 1.0 for e in expected]
    assert rows["mode_1"] == expected


def test_rising_needs_a_crossing_a_signal_starting_above_does_not_trigger():
    rows = _run(_active(activation_1="condition", trigger_level_1=0.5, trigger_direction_1="rising"), 6,
                [1.0, 1.0, 0.2, 0.8, 0.8, 0.8])
    assert rows["active_1"] == [False, False, False, True, True, True]
    above = _run(_active(activation_1="condition", trigger_level_1=0.5), 6, [1.0, 1.0, 0.2, 0.8, 0.8, 0.8])
    assert above["active_1"] == [True, True, False, True, True, True]


def test_latch_holds_from_the_first_crossing_until_t_off():
    x = [0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0]
    rows = _run(_active(activation_1="condition", trigger_level_1=0.5, trigger_direction_1="rising",
                        trigger_latch_1=True, t_off_1=0.0075), len(x), x)
    # crossing at k = 3, latched; t_off = 7.5 ms ends it at k = 8 (t = 8 ms); the crossing at k = 10 is after t_off
    assert rows["active_1"] == [k in range(3, 8) for k in range(len(x))]
    assert _episodes(rows["active_1"]) == [(3, 5)]


def test_confirmation_delay_in_steps_and_episodes_shorter_than_it_never_act():
    x = [0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 1, 1, 1, 0, 1, 1, 1, 1, 1]
    rows = _run(_active(activation_1="condition", trigger_level_1=0.5, trigger_delay_1=0.003), len(x), x)
    # n = round(3 ms / 1 ms) = 3: C must hold at 4 consecutive points; C runs: k = 2..7, 10..12, 14..18
    assert _episodes(rows["active_1"]) == [(5, 3), (17, 2)]
    latched = _run(_active(activation_1="condition", trigger_level_1=0.5, trigger_delay_1=0.003,
                           trigger_latch_1=True), len(x), x)
    assert _episodes(latched["active_1"]) == [(5, len(x) - 5)]


def test_the_trigger_counts_only_inside_t_on_t_off():
    x = [0, 1, 1, 1, 0, 1, 1, 1, 1, 1]
    rows = _run(_active(activation_1="condition", trigger_level_1=0.5, trigger_direction_1="rising",
                        t_on_1=0.0025, t_off_1=0.0085), len(x), x)
    # the crossing at k = 1 is before t_on: C is false there, so k = 2, 3 (already above) are not rising;
    # the crossing at k = 5 counts; t_off ends it at k = 9
    assert rows["active_1"] == [k in range(5, 9) for k in range(len(x))]


def test_label_source_reads_the_boolean_trigger_and_ignores_the_real_one():
    labels = [False, True, True, False, True, False]
    rows = _run(_active(activation_1="condition", trigger_source_1="label", trigger_level_1=100.0), len(labels),
                triggers=[200.0] * len(labels), labels=labels)
    assert rows["active_1"] == labels  # level 0.5 on 1/0: trigger_level and trigger_1 play no part
    falling = _run(_active(activation_1="condition", trigger_source_1="label", trigger_direction_1="falling",
                           trigger_latch_1=True), len(labels), labels=labels)
    assert falling["active_1"] == [False, False, False, True, True, True]


def test_unconnected_triggers_keep_their_start_values():
    block = _active(activation_1="condition", trigger_direction_1="below", trigger_level_1=0.1)
    rows = _run(block, 3)  # trigger_1 stays 0.0 < 0.1
    assert rows["active_1"] == [True, True, True]
    assert {p.name: (p.start, p.optional) for p in ActuatorFault1.inputs if p.name.startswith("trigger")} == {
        "trigger_1": (0.0, True), "trigger_label_1": (False, True)}


def test_each_episode_has_its_own_onset_drift_restarts_and_stuck_hold_relatches():
    x = [1, 1, 1, 0, 0, 1, 1, 1, 1, 0]
    sensor = _run(SensorFault1(effect_1="drift", drift_rate_1=2.0, activation_1="condition", trigger_level_1=0.5),
                  len(x), x, u=lambda k: 10.0)
    # drift b = 2 (t - t_F) with t_F the episode's first point: 0 at k = 0 and k = 5
    expected = [2.0 * (k - 0) * H if k < 3 else (2.0 * (k - 5) * H if 5 <= k < 9 else 0.0) for k in range(len(x))]
    assert sensor["bias_1"] == pytest.approx(expected, abs=1e-15)
    assert _episodes(sensor["active_1"]) == [(0, 3), (5, 4)]
    stuck = _run(ActuatorFault1(effect_1="stuck_hold", activation_1="condition", trigger_level_1=0.5), len(x), x,
                 u=lambda k: float(k))
    assert stuck["y_1"] == [0.0, 0.0, 0.0, 3.0, 4.0, 5.0, 5.0, 5.0, 5.0, 9.0]


def test_condition_and_intermittent_values_are_refused_with_the_parameter_named():
    for activation in ("condition", "intermittent"):
        with pytest.raises(ParameterError, match=rf"t_on_1 = 2 s must be before t_off_1 = 1 s \(activation '{activation}'\)"):
            _active(activation_1=activation, t_on_1=2.0, t_off_1=1.0).reset(0.0)
    with pytest.raises(ParameterError, match="trigger_direction_1.*'up'.*one of 'above', 'below', 'rising', 'falling'"):
        _active(trigger_direction_1="up")
    with pytest.raises(ParameterError, match="mttr_1 = 0.0 s is not allowed"):
        _active(mttr_1=0.0)


# ---------------------------------------------------------------------------------------- intermittent
def test_fixed_intervals_step_by_step():
    rows = _run(_active(activation_1="intermittent", intermittent_durations_1="fixed", mttf_1=0.010, mttr_1=0.004,
                        t_on_1=0.005, t_off_1=0.031), 40)
    # healthy from t_on = 5 ms for 10 steps, faulty 4, healthy 10, faulty 4 ...; t_off = 31 ms cuts the second
    assert _episodes(rows["active_1"]) == [(15, 4), (29, 2)]


def _reconstructed_intervals(uniforms: np.ndarray, mttf: float, mttr: float) -> np.ndarray:
    """Interval lengths, healthy first, from the documented formula ``D = -m ln(1 - U)``."""
    means = np.where(np.arange(len(uniforms)) % 2 == 0, mttf, mttr)
    return -means * np.log1p(-uniforms)


def _realized_active(lengths: np.ndarray, steps: int) -> np.ndarray:
    """The activation at points k h from t_on = 0: an interval started at point s ends at the first
    point t with t + h/2 > s + D (at least one step later)."""
    active = np.zeros(steps, bool)
    start, faulty = 0, False
    for length in lengths:
        span = max(1, math.floor(length / H - 0.5) + 1)
        active[start:start + span] = faulty
        start, faulty = start + span, not faulty
        if start >= steps:
            return active
    raise AssertionError("not enough intervals")


@pytest.mark.parametrize("noise", [False, True])
def test_exponential_intervals_follow_the_documented_draws(noise):
    mttf, mttr, seed, steps = 0.030, 0.012, 11, 20000
    parameters = dict(effect_1="bias+noise" if noise else "bias", bias_offset_1=0.5, noise_std_1=1.0 if noise else 0.0,
                      activation_1="intermittent", mttf_1=mttf, mttr_1=mttr, seed=seed)
    rows = _run(ActuatorFault1(**parameters), steps)
    rng = np.random.default_rng(seed)
    if not noise:
        expected = _realized_active(_reconstructed_intervals(rng.random(2000), mttf, mttr), steps)
        assert rows["active_1"] == list(expected)
        assert len(_episodes(rows["active_1"])) > 400
        return
    # shared generator: the first interval's uniform, z_0; after each step the next interval's
    # uniform if one ends at the next point, then z_{k+1}
    active, noise_values = [], []
    end, faulty = -mttf * math.log1p(-rng.random()), False
    z = rng.standard_normal()
    for k in range(steps):
        active.append(faulty)
        noise_values.append(z)
        t_next = (k + 1) * H
        if t_next + 0.5 * H > end:
            faulty = not faulty
            end = t_next - (mttr if faulty else mttf) * math.log1p(-rng.random())
        z = rng.standard_normal()
    assert rows["active_1"] == active
    y = np.array(rows["y_1"])
    assert np.array_equal(y[np.array(active)], (1.0 + 0.5 + 1.0 * np.array(noise_values))[np.array(active)])


def test_mttf_and_mttr_over_1e5_intervals_each_are_within_1_percent():
    mttf, mttr, seed = 0.030, 0.012, 11
    # the block's stream for an 'intermittent' channel without other draws is default_rng(seed).random()
    # in order (shown exactly by test_exponential_intervals_follow_the_documented_draws)
    lengths = _reconstructed_intervals(np.random.default_rng(seed).random(200000), mttf, mttr)
    healthy, faulty = lengths[0::2], lengths[1::2]
    assert len(healthy) == len(faulty) == 100000
    assert abs(healthy.mean() / mttf - 1.0) < 0.01 and abs(faulty.mean() / mttr - 1.0) < 0.01
    assert abs(healthy.std() / mttf - 1.0) < 0.02  # exponential: standard deviation = mean
    # the block draws those same lengths: its interval ends, read at every switch
    block = ActuatorFault1(effect_1="bias", activation_1="intermittent", mttf_1=mttf, mttr_1=mttr, seed=seed)
    block.reset(0.0)
    drawn, end = [block.int_end_1], block.int_end_1
    for k in range(3000):
        block.step(k * H, H)
        if block.int_end_1 != end:
            drawn.append(block.int_end_1 - block.time)
            end = block.int_end_1
    assert drawn[0] == lengths[0] and np.allclose(drawn[1:], lengths[1:len(drawn)], rtol=1e-12, atol=1e-15)


def test_sensor_intermittent_draws_come_from_its_channel_generator_only():
    # channel 2's episodes do not depend on channel 1's configuration (default_rng([seed, i]) per channel)
    a = SensorFault2(effect_1="noise", noise_std_1=1.0, effect_2="bias", activation_2="intermittent", mttf_2=0.02,
                     mttr_2=0.01, seed=5)
    b = SensorFault2(effect_1="none", effect_2="bias", activation_2="intermittent", mttf_2=0.02, mttr_2=0.01, seed=5)
    runs = []
    for block in (a, b):
        block.reset(0.0)
        active = []
        for k in range(3000):
            block.set_input("u_1", 0.0)
            block.set_input("u_2", 0.0)
            active.append(block.output_values()["active_2"])
            block.step(k * H, H)
        runs.append(active)
    assert runs[0] == runs[1] and len(_episodes(runs[0])) > 50
    rng = np.random.default_rng([5, 2])
    assert runs[0] == list(_realized_active(_reconstructed_intervals(rng.random(1000), 0.02, 0.01), 3000))
