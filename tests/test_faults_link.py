"""The communication-link fault block on hand-computed cases and against theory.

Fixed delays are exact (``y_k = u_{k-d}``), jittered delays equal an independent reconstruction
from numpy's generator and are order preserving, quantization rounds halves away from zero,
Bernoulli and Gilbert-Elliott losses (hold or zero) match their loss rates and mean burst lengths
within 2 % of theory, stuck-at holds, the labels (active, lost, age, mode) say what happened.
"""

from __future__ import annotations

import math
from typing import Dict, List

import numpy as np
import pytest

from ftc_fmu.core.errors import ParameterError
from ftc_fmu.faults import LINK_EFFECTS, LinkFault1, LinkFault2

H = 1e-3


def _run(block, steps: int, u=lambda k: float(k)) -> Dict[str, np.ndarray]:
    block.reset(0.0)
    rows: Dict[str, List] = {}
    for k in range(steps):
        block.set_input("u_1", u(k))
        for name, value in block.output_values().items():
            rows.setdefault(name, []).append(value)
        block.step(k * H, H)
    return {name: np.array(values) for name, values in rows.items()}


def _fast_run(block, steps: int) -> Dict[str, np.ndarray]:
    """Many steps, u = k: the block's attributes directly (the same kernels, less bookkeeping)."""
    block.reset(0.0)
    lost, mode, y = np.zeros(steps, bool), np.zeros(steps, int), np.zeros(steps)
    for k in range(steps):
        block.u_1 = float(k)
        block.update_outputs()
        lost[k], mode[k], y[k] = block.lost_1, block.mode_1, block.y_1
        block.step(k * H, H)
    return {"lost_1": lost, "mode_1": mode, "y_1": y}


def test_effect_names():
    assert LINK_EFFECTS[:4] == ("none", "quantization", "delay", "loss")
    assert "quantization+delay+loss" in LINK_EFFECTS and "stuck_hold" in LINK_EFFECTS
    assert LinkFault1(effect_1="loss+quantization").effect_1 == "quantization+loss"
    with pytest.raises(ParameterError, match="effect_1 = 'stuck_value\\+loss'.*stand-alone"):
        LinkFault1(effect_1="stuck_value+loss")


def test_fixed_delay_is_exact_in_steps_from_the_onset():
    rows = _run(LinkFault1(effect_1="delay", delay_steps_1=4, t_on_1=0.0055, initial_value_1=-1.0), 20)
    # healthy up to k = 5 (t_on = 5.5 ms: active from k = 6); the packet sent at 6 arrives at 10;
    # in between the receiver holds u_5
    expected = [k if k < 6 else (5 if k < 10 else k - 4) for k in range(20)]
    assert list(rows["y_1"]) == expected
    assert list(rows["age_1"]) == [0] * 6 + [1, 2, 3, 4] + [4] * 10
    assert list(rows["active_1"]) == [k >= 6 for k in range(20)] and not rows["lost_1"].any()
    from_start = _run(LinkFault1(effect_1="delay", delay_steps_1=3, activation_1="always", initial_value_1=-1.0), 8)
    assert list(from_start["y_1"]) == [-1, -1, -1, 0, 1, 2, 3, 4]  # nothing received yet: initial_value


def test_jittered_delay_matches_the_documented_draws_and_preserves_order():
    d, jitter, seed, steps = 3, 6, 21, 5000
    rows = _run(LinkFault1(effect_1="delay", delay_steps_1=d, jitter_steps_1=jitter, activation_1="always",
                           initial_value_1=-1.0, seed=seed), steps)
    rng = np.random.default_rng([seed, 1])  # channel 1's generator: one jitter uniform per point
    newest, expected = -1, []
    for k in range(steps):
        newest = max(newest, k - d - math.floor(rng.random() * (jitter + 1)))
        expected.append(float(newest) if newest >= 0 else -1.0)
    assert list(rows["y_1"]) == expected
    sent = np.arange(steps) - rows["age_1"]  # index of the packet the receiver holds
    assert np.all(np.diff(sent) >= 0)  # never an older packet after a newer one
    fresh = np.diff(sent, prepend=-1) > 0
    assert rows["age_1"][fresh].min() == d and rows["age_1"][fresh].max() == d + jitter
    assert np.count_nonzero(~fresh) > 500  # frames bunch up: points without a new packet (held)


def test_quantization_rounds_halves_away_from_zero():
    values = [0.25, -0.25, 0.74, 0.75, -0.75, 1.1, -2.3, 0.0]
    rows = _run(LinkFault1(effect_1="quantization", quant_step_1=0.5), len(values), u=lambda k: values[k])
    assert list(rows["y_1"]) == [0.5, -0.5, 0.5, 1.0, -1.0, 1.0, -2.5, 0.0]
    delayed = _run(LinkFault1(effect_1="quantization+delay", quant_step_1=0.5, delay_steps_1=2), len(values),
                   u=lambda k: values[k])
    assert list(delayed["y_1"][2:]) == [0.5, -0.5, 0.5, 1.0, -1.0, 1.0]  # the sender quantizes


def test_loss_hold_and_zero_with_the_labels():
    every = _run(LinkFault1(effect_1="loss", loss_probability_1=1.0, t_on_1=0.003, t_off_1=0.006), 9)
    assert list(every["y_1"]) == [0, 1, 2, 2, 2, 2, 6, 7, 8]  # hold: the last value received
    assert list(every["lost_1"]) == [k in (3, 4, 5) for k in range(9)]
    assert list(every["age_1"]) == [0, 0, 0, 1, 2, 3, 0, 0, 0]
    zero = _run(LinkFault1(effect_1="loss", loss_probability_1=1.0, on_loss_1="zero", t_on_1=0.003, t_off_1=0.006), 9)
    assert list(zero["y_1"]) == [0, 1, 2, 0, 0, 0, 6, 7, 8]
    seed = 8
    half = _run(LinkFault1(effect_1="loss", loss_probability_1=0.5, on_loss_1="zero", activation_1="always",
                           seed=seed), 400)
    rng = np.random.default_rng([seed, 1])  # one loss uniform per point, drawn ahead
    lost = rng.random(400) < 0.5
    assert np.array_equal(half["lost_1"], lost)
    assert np.array_equal(half["y_1"], np.where(lost, 0.0, np.arange(400.0)))


def test_bernoulli_loss_rate_within_2_percent():
    p, steps = 0.1, 100000
    rows = _fast_run(LinkFault1(effect_1="loss", loss_probability_1=p, activation_1="always", seed=3), steps)
    assert abs(rows["lost_1"].mean() / p - 1.0) < 0.02


def _bursts(lost: np.ndarray) -> np.ndarray:
    edges = np.diff(np.concatenate([[0], lost.astype(int), [0]]))
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


def test_gilbert_elliott_loss_rate_and_mean_burst_within_2_percent_of_theory():
    p, r, steps = 0.2, 0.5, 200000
    rows = _fast_run(LinkFault1(effect_1="loss", loss_model_1="gilbert_elliott", ge_p_1=p, ge_r_1=r,
                                activation_1="always", seed=12), steps)
    lost, bad = rows["lost_1"], rows["mode_1"] == 2
    assert np.array_equal(lost, bad)  # Gilbert's model: every frame lost in the bad state, none in the good
    rate, burst = p / (p + r), 1.0 / r
    assert abs(lost.mean() / rate - 1.0) < 0.02
    bursts = _bursts(lost)
    assert len(bursts) > 20000 and abs(bursts.mean() / burst - 1.0) < 0.02
    # Elliott's extension: losses in both states
    good_loss, bad_loss = 0.05, 0.8
    rows = _fast_run(LinkFault1(effect_1="loss", loss_model_1="gilbert_elliott", ge_p_1=p, ge_r_1=r,
                                ge_loss_good_1=good_loss, ge_loss_bad_1=bad_loss, activation_1="always", seed=13), steps)
    theory = (r * good_loss + p * bad_loss) / (p + r)
    assert abs(rows["lost_1"].mean() / theory - 1.0) < 0.02
    assert abs(np.mean(rows["mode_1"] == 2) / rate - 1.0) < 0.02


def test_gilbert_elliott_follows_the_documented_draws():
    p, r, seed, steps = 0.3, 0.4, 2, 2000
    rows = _run(LinkFault1(effect_1="loss", loss_model_1="gilbert_elliott", ge_p_1=p, ge_r_1=r, ge_loss_good_1=0.1,
                           ge_loss_bad_1=0.9, activation_1="always", seed=seed), steps)
    rng = np.random.default_rng([seed, 1])
    bad, loss_uniform = False, rng.random()
    expected_lost, expected_bad = [], []
    for _ in range(steps):
        expected_bad.append(bad)
        expected_lost.append(loss_uniform < (0.9 if bad else 0.1))
        transition = rng.random()
        bad = transition >= r if bad else transition < p
        loss_uniform = rng.random()
    assert list(rows["lost_1"]) == expected_lost and list(rows["mode_1"] == 2) == expected_bad


def test_stuck_value_and_stuck_hold():
    value = _run(LinkFault1(effect_1="stuck_value", stuck_value_1=9.0, t_on_1=0.002, t_off_1=0.005), 7)
    assert list(value["y_1"]) == [0, 1, 9, 9, 9, 5, 6]
    hold = _run(LinkFault1(effect_1="stuck_hold", t_on_1=0.002, t_off_1=0.005), 7)
    assert list(hold["y_1"]) == [0, 1, 1, 1, 1, 5, 6] and list(hold["age_1"]) == [0, 0, 1, 2, 3, 0, 0]


def test_link_channels_are_independent_and_relations_are_checked():
    a = LinkFault2(effect_1="loss", loss_probability_1=0.5, effect_2="delay", delay_steps_2=2, jitter_steps_2=3, seed=4)
    b = LinkFault2(effect_2="delay", delay_steps_2=2, jitter_steps_2=3, seed=4)
    outs = []
    for block in (a, b):
        block.reset(0.0)
        ys = []
        for k in range(300):
            block.set_input("u_1", float(k))
            block.set_input("u_2", float(k))
            ys.append(block.output_values()["y_2"])
            block.step(k * H, H)
        outs.append(ys)
    assert outs[0] == outs[1]
    with pytest.raises(ParameterError, match="delay_steps_1 \\+ jitter_steps_1 = 70000 steps; a link keeps at most 65535"):
        LinkFault1(effect_1="delay", delay_steps_1=60000, jitter_steps_1=10000).reset(0.0)
