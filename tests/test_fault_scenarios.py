"""The shipped fault-trigger and link-fault scenarios (``scenarios/faults/``: the demo loop; and the
trigger scenarios of the research systems: ``halfcar/s1_condition_deflection``,
``halfcar/s1_cascade_front_to_rear``, ``arm/intermittent_dropout``): each runs, and its labels and
signals in the recorded results follow the activation or link fault it configures, recomputed here
from the recorded signals and, for random faults, from numpy's generator in the documented draw order.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
FAULTS = SCENARIOS / "faults"
STOP = 6.0
H = 1e-3


def _run(name: str, stop: float = STOP, folder: Path = FAULTS):
    result = run_scenario(folder / f"{name}.toml", stop=stop, write=False, plots=False, backend="native")
    return lambda signal: np.asarray(result[signal])


def _confirmed_latch(condition: np.ndarray, steps: int) -> np.ndarray:
    """Latched from the first point where ``condition`` has held at ``steps + 1`` consecutive points."""
    run = 0
    for k, holds in enumerate(condition):
        run = run + 1 if holds else 0
        if run > steps:
            return np.arange(len(condition)) >= k
    return np.zeros(len(condition), bool)


def _episode_starts(active: np.ndarray) -> np.ndarray:
    return np.flatnonzero(np.diff(active.astype(int), prepend=0) == 1)


def _episodes(active: np.ndarray) -> int:
    return int(np.count_nonzero(np.diff(active.astype(int), prepend=0) == 1))


def test_every_fault_scenario_is_tested():
    assert sorted(p.stem for p in FAULTS.glob("*.toml")) == sorted(
        name[len("test_"):] for name in globals() if name.startswith("test_") and (FAULTS / f"{name[5:]}.toml").exists())


def test_condition_overshoot():
    r = _run("condition_overshoot")
    x, active = r("plant.x"), r("actuator.active_1").astype(bool)
    rising = np.zeros(len(x), bool)  # x >= 0.9 entered from below
    for k in range(1, len(x)):
        rising[k] = x[k] >= 0.9 and (rising[k - 1] or x[k - 1] < 0.9)
    expected = _confirmed_latch(rising, round(0.05 / H))
    assert expected.any() and np.array_equal(active, expected)
    assert np.array_equal(r("actuator.y_1")[active], 0.5 * r("controller.u")[active])


def _intermittent(uniforms, t_on: float, mttf: float, mttr: float, steps: int) -> np.ndarray:
    """Active points of an exponential 'intermittent' activation from t_on (documented rule)."""
    active = np.zeros(steps, bool)
    end, faulty, draws = t_on - mttf * math.log1p(-next(uniforms)), False, 0
    for k in range(steps):
        active[k] = faulty and k * H >= t_on
        t_next = (k + 1) * H
        if t_next + 0.5 * H > end:
            faulty = not faulty
            end = t_next - (mttr if faulty else mttf) * math.log1p(-next(uniforms))
    return active


def test_intermittent_dropout():
    r = _run("intermittent_dropout")
    active, u, y = r("actuator.active_1").astype(bool), r("controller.u"), r("actuator.y_1")
    rng = np.random.default_rng(7)
    expected = _intermittent(iter(rng.random(10000)), 2.0, 1.2, 0.15, len(active))
    assert np.array_equal(active, expected) and _episodes(active) >= 3
    assert np.all(y[active] == 0.0) and np.array_equal(y[~active], u[~active])


def test_cascade_actuator_to_sensor():
    r = _run("cascade_actuator_to_sensor")
    upstream, downstream = r("actuator.active_1").astype(bool), r("sensor.active_1").astype(bool)
    assert _episodes(upstream) >= 3
    expected = _confirmed_latch(upstream, round(0.3 / H))  # the label is read at the same point
    assert expected.any() and np.array_equal(downstream, expected)
    assert np.array_equal(r("sensor.y_1")[downstream], r("plant.x")[downstream] + 0.1)
    assert np.array_equal(r("sensor.y_1")[~downstream], r("plant.x")[~downstream])


def test_link_loss_bernoulli():
    r = _run("link_loss_bernoulli")
    x, y, lost, age = r("plant.x"), r("link.y_1"), r("link.lost_1").astype(bool), r("link.age_1")
    k_on = round(3.0 / H)
    uniforms = np.random.default_rng([1, 1]).random(len(x))  # one loss uniform per point
    expected = (uniforms < 0.2) & (np.arange(len(x)) >= k_on)
    assert np.array_equal(lost, expected)
    for k in np.flatnonzero(lost):  # hold: the last value received, whose age grows
        assert y[k] == y[k - 1] and age[k] == age[k - 1] + 1
    assert np.array_equal(y[~lost], x[~lost]) and np.all(age[~lost] == 0)


def test_link_loss_bursts():
    r = _run("link_loss_bursts")
    u, y, lost, mode = r("controller.u"), r("link.y_1"), r("link.lost_1").astype(bool), r("link.mode_1")
    k_on = round(3.0 / H)
    assert not lost[:k_on].any() and lost.sum() > 50
    assert np.array_equal(lost[k_on:], mode[k_on:] == 2)  # Gilbert: every frame of the bad state is lost
    rng = np.random.default_rng([2, 1])  # documented order: U_0 of loss; after each step transition, loss
    bad, expected = False, np.zeros(len(u), bool)
    rng.random()
    for k in range(len(u)):
        expected[k] = bad and k >= k_on
        bad = rng.random() >= 0.1 if bad else rng.random() < 0.01
        rng.random()
    assert np.array_equal(lost, expected)
    assert np.all(y[lost] == 0.0) and np.array_equal(y[~lost], u[~lost])  # zero on loss
    bursts = np.diff(np.concatenate([[0], lost.astype(int), [0]]))
    assert np.mean(np.flatnonzero(bursts == -1) - np.flatnonzero(bursts == 1)) > 3  # bursts, not single losses


def test_link_delay_jitter():
    r = _run("link_delay_jitter")
    x, y, age = r("plant.x"), r("link.y_1"), r("link.age_1").astype(int)
    k = np.arange(len(x))
    k_on = round(3.0 / H)
    assert np.array_equal(y, x[k - age]) and np.all(age[:k_on] == 0)
    sent = k - age
    assert np.all(np.diff(sent) >= 0)  # order preserving
    fresh = np.diff(sent, prepend=-1) > 0
    assert age[k_on:][fresh[k_on:]].min() >= 20 and age[fresh].max() <= 30 and age[k_on + 20:].min() >= 20


def test_link_quantization():
    r = _run("link_quantization")
    x, y = r("plant.x"), r("link.y_1")
    k_on = round(3.0 / H)
    q = 0.05 * np.sign(x / 0.05) * np.floor(np.abs(x / 0.05) + 0.5)
    assert np.array_equal(y[:k_on], x[:k_on]) and np.array_equal(y[k_on:], q[k_on:])
    assert len(np.unique(y[k_on:])) < 50


def test_link_stuck():
    r = _run("link_stuck")
    x, y, active = r("plant.x"), r("link.y_1"), r("link.active_1").astype(bool)
    on, off = round(4.5 / H), round(4.8 / H)
    assert np.array_equal(np.flatnonzero(active), np.arange(on, off))
    assert np.all(y[on:off] == x[on - 1]) and np.array_equal(y[~active], x[~active])
    assert list(r("link.age_1")[on:on + 3]) == [1, 2, 3]


@pytest.mark.parametrize("name, stop, signals", [
    ("faults/cascade_actuator_to_sensor", 4.5, ("sensor.active_1", "plant.x", "controller.u")),
    ("faults/link_loss_bursts", 4.5, ("link.lost_1", "plant.x", "controller.u")),
    ("halfcar/s1_cascade_front_to_rear", 0.4, ("fault_r.active_1", "fault_f.active_1", "plant.z_c", "ctrl.v_r"))])
def test_python_fmus_give_the_same_results(name, stop, signals):
    native = run_scenario(SCENARIOS / f"{name}.toml", stop=stop, write=False, plots=False, backend="native")
    python = run_scenario(SCENARIOS / f"{name}.toml", stop=stop, write=False, plots=False, backend="python")
    assert np.any(np.asarray(native[signals[0]]))
    for signal in signals:
        assert np.array_equal(np.asarray(native[signal]), np.asarray(python[signal])), signal


# ------------------------------------------------------------------- the research systems' closed loops
def test_halfcar_condition_on_the_front_deflection():
    """Front LOE 0.5 latched once defl_f has fallen through -0.04 m and stayed at or below it for
    5 ms: the onset is the first point at or below -0.04 m (the run starts above it) plus 5 steps."""
    r = _run("s1_condition_deflection", stop=1.0, folder=SCENARIOS / "halfcar")
    defl, active = r("plant.defl_f"), r("fault.active_1").astype(bool)
    at_or_below = defl <= -0.04
    assert not at_or_below[0]
    first = int(np.argmax(at_or_below))
    stays = int(np.argmax(~at_or_below[first:]))  # points from the crossing until it is above again
    assert 0.1 < first * H < 0.25 and stays > 5  # the bump compresses the front suspension
    onset = first + round(0.005 / H)
    assert np.array_equal(np.flatnonzero(active), np.arange(onset, len(defl)))
    u_f, u_r = r("ctrl.v_f"), r("ctrl.v_r")
    assert np.array_equal(r("fault.y_1")[active], 0.5 * u_f[active])
    assert np.array_equal(r("fault.y_1")[~active], u_f[~active]) and np.array_equal(r("fault.y_2"), u_r)
    assert np.max(np.abs(u_f[onset:onset + 200])) > 100.0  # the fault acts while the controller works


def test_halfcar_cascade_front_dropout_sets_off_rear_loe():
    """Front: exponential intermittent dropouts (seed 24), recomputed from numpy's generator; rear:
    latched LOE 0.3 from the point the front dropout has held at 21 consecutive points (20 ms)."""
    r = _run("s1_cascade_front_to_rear", stop=1.0, folder=SCENARIOS / "halfcar")
    front, rear = r("fault_f.active_1").astype(bool), r("fault_r.active_1").astype(bool)
    rng = np.random.default_rng(24)
    assert np.array_equal(front, _intermittent(iter(rng.random(1000)), 0.05, 0.25, 0.06, len(front)))
    assert _episodes(front) >= 3 and 0.1 < _episode_starts(front)[0] * H < 0.25  # during the bump
    expected = _confirmed_latch(front, round(0.02 / H))
    assert expected.any() and np.array_equal(rear, expected)
    assert np.flatnonzero(rear)[0] == _episode_starts(front)[0] + 20  # the first dropout lasts > 20 ms
    u_f, u_r = r("ctrl.v_f"), r("ctrl.v_r")
    assert np.all(r("fault_f.y_1")[front] == 0.0) and np.array_equal(r("fault_f.y_1")[~front], u_f[~front])
    assert np.array_equal(r("fault_r.y_1")[rear], 0.3 * u_r[rear])
    assert np.array_equal(r("fault_r.y_1")[~rear], u_r[~rear])


def test_arm_intermittent_fault_of_section_4_1():
    """The arm's fault rho(t) u + b(t) in exponential intermittent episodes from 5 s (MTTF 2 s, MTTR
    0.5 s, seed 11): episodes from numpy's generator, the delivered torque from the section 4.1 formula."""
    r = _run("intermittent_dropout", stop=12.0, folder=SCENARIOS / "arm")
    active, u, y, t = r("act.active_1").astype(bool), r("ctrl.u"), r("act.y_1"), r("time")
    rng = np.random.default_rng(11)
    assert np.array_equal(active, _intermittent(iter(rng.random(1000)), 5.0, 2.0, 0.5, len(active)))
    assert _episodes(active) >= 3
    rho, b = 0.8 + 0.1 * np.sin(t), 0.5 + 0.2 * np.cos(t)
    assert np.allclose(y[active], rho[active] * u[active] + b[active], rtol=1e-14, atol=1e-14)
    assert np.array_equal(y[~active], u[~active])


def test_arm_angle_over_a_gilbert_elliott_link():
    """From 5 s the angle's frames are lost in bursts: state and losses recomputed from numpy's
    generator in the documented order (U_0 of loss; after each step the transition, then the loss
    uniform), the controller holds the last angle received."""
    r = _run("link_bursts_angle", stop=8.0, folder=SCENARIOS / "arm")
    q, y, lost, mode = r("plant.q"), r("link.y_1"), r("link.lost_1").astype(bool), r("link.mode_1")
    k_on = round(5.0 / H)
    rng = np.random.default_rng([6, 1])
    bad, loss_uniform = False, rng.random()
    expected_lost, expected_bad = np.zeros(len(q), bool), np.zeros(len(q), bool)
    for k in range(len(q)):
        expected_bad[k] = bad
        expected_lost[k] = k >= k_on and loss_uniform < (1.0 if bad else 0.0)
        transition = rng.random()
        bad = transition >= 0.25 if bad else transition < 0.02
        loss_uniform = rng.random()
    assert np.array_equal(lost, expected_lost) and lost.sum() > 50
    assert np.array_equal(mode[k_on:] == 2, expected_bad[k_on:])
    for k in np.flatnonzero(lost):
        assert y[k] == y[k - 1]
    assert np.array_equal(y[~lost], q[~lost])
