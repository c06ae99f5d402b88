"""Fault metrics (orchestrator.results.fault_metrics): hand-computed answers on synthetic signals,
the checks of their definitions, and real runs (the demo loop, whose actuator loses half its
effectiveness at t = 5 s; the half-car's Markov failures, several episodes per run)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.errors import ScenarioError
from orchestrator.results.fault_metrics import (FaultRun, alarm_onsets, detection_delay, evaluate, false_alarm_rate,
                                                fault_transient_peak, find_episodes, ftti_violations,
                                                isolation_accuracy, missed_detection_rate, recovery_time)
from orchestrator.results.metrics import MetricUndefined, evaluate_all
from orchestrator.results.result import Result

ROOT = Path(__file__).resolve().parents[1]

# Two episodes on 11 points 1 s apart:
#   t      0 1 2 3 4 5 6 7 8 9 10
#   label  0 0 1 1 1 0 0 1 1 0 0     -> episodes [2, 5] and [7, 9] (onset, first healthy point)
#   alarm  1 0 0 1 1 1 0 1 1 0 0     -> alarm onsets at 0, 3, 7
T = np.arange(11.0)
LABEL = np.array([0, 0, 1, 1, 1, 0, 0, 1, 1, 0, 0], dtype=float)
ALARM = np.array([1, 0, 0, 1, 1, 1, 0, 1, 1, 0, 0], dtype=bool)


def run_of(label, time=T, **window):
    return FaultRun(time, np.asarray(label) != 0, **window)


def test_episodes_and_alarm_onsets():
    episodes = find_episodes(T, LABEL != 0)
    assert [(e.onset, e.end, e.open) for e in episodes] == [(2.0, 5.0, False), (7.0, 9.0, False)]
    assert list(alarm_onsets(ALARM)) == [0, 3, 7]
    still = find_episodes(T, np.arange(11) >= 8)
    assert [(e.onset, e.end, e.open) for e in still] == [(8.0, 10.0, True)]
    assert find_episodes(T, np.zeros(11, bool)) == []


def test_detection_delay_several_episodes():
    value = detection_delay(run_of(LABEL), ALARM)
    # episode 1: first onset in [2, 5] is 3 -> 1 s; episode 2: onset at 7 -> 0 s
    assert value == {"mean": 0.5, "max": 1.0, "undetected": 0, "episodes": 2}
    assert missed_detection_rate(run_of(LABEL), ALARM) == 0.0
    # within 0.5 s: episode 1 (1 s) is not detected
    late = detection_delay(run_of(LABEL), ALARM, within=0.5)
    assert late == {"mean": 0.0, "max": 0.0, "undetected": 1, "episodes": 2}
    assert missed_detection_rate(run_of(LABEL), ALARM, within=0.5) == 0.5
    # within 3 s the window of episode 1 is [2, 5]; an onset after its end but before the next
    # episode detects it: alarm only at 6 -> delay 4 s with within = 4.5, none without within
    alarm = np.zeros(11, bool)
    alarm[6] = True
    assert detection_delay(run_of(LABEL), alarm, within=4.5)["max"] == 4.0
    assert detection_delay(run_of(LABEL), alarm)["undetected"] == 2


def test_false_alarm_rate_fraction_hour_grace():
    # fault-free points 0, 1, 5, 6, 9, 10 hold 1, 1, 1, 1, 1, 0 s: 5 s; the alarm is on at 0 and 5: 2 s
    assert false_alarm_rate(run_of(LABEL), ALARM) == pytest.approx(2 / 5)
    # onsets in fault-free time: only the one at 0 (at 5 the alarm continues): 1 per 5 s
    assert false_alarm_rate(run_of(LABEL), ALARM, per="hour") == pytest.approx(1 / (5 / 3600))
    # grace 1.5 s after each episode: 5, 6 and 9, 10 do not count -> points 0, 1: 1 s of 2 s
    assert false_alarm_rate(run_of(LABEL), ALARM, grace=1.5) == pytest.approx(0.5)
    # a window from 2 s on: fault-free 5, 6, 9, 10 (3 s), alarm at 5 (1 s)
    assert false_alarm_rate(run_of(LABEL, after=2.0), ALARM[2:]) == pytest.approx(1 / 3)


def test_alarm_before_the_onset_never_cleared():
    time = np.arange(7.0)
    label = np.array([0, 0, 0, 1, 1, 1, 1])  # one episode from 3 s, still active at the end
    alarm = np.array([0, 1, 1, 1, 1, 1, 1], dtype=bool)  # raised at 1 s, never cleared
    run = run_of(label, time)
    assert [(e.onset, e.end, e.open) for e in run.episodes] == [(3.0, 6.0, True)]
    value = detection_delay(run, alarm)
    assert value == {"mean": None, "max": None, "undetected": 1, "episodes": 1}
    assert value.reasons["mean"] == "no episode detected (1 episode(s))"
    assert missed_detection_rate(run, alarm) == 1.0
    assert false_alarm_rate(run, alarm) == pytest.approx(2 / 3)  # 1 and 2 of the fault-free 0, 1, 2
    # no onset inside the episode: the FTTI is violated whatever the interval
    assert ftti_violations(run, 100.0, alarm=alarm) == {"count": 1, "episodes": 1}
    # isolation is judged over the fault time (3, 4, 5: 1 s each; 6 holds nothing) while the alarm
    # is on, which it is all along: right at 3 and 4 -> 2 of 3 s
    assert isolation_accuracy(run, np.array([0, 0, 0, 1, 1, 0, 1]), alarm) == pytest.approx(2 / 3)


def test_alarm_never_cleared_after_the_fault():
    time = np.arange(7.0)
    label = np.array([0, 0, 1, 1, 0, 0, 0])
    alarm = np.array([0, 0, 0, 1, 1, 1, 1], dtype=bool)
    run = run_of(label, time)
    assert detection_delay(run, alarm) == {"mean": 1.0, "max": 1.0, "undetected": 0, "episodes": 1}
    # fault-free 0, 1, 4, 5 hold 1 s each (6 holds nothing): alarm at 4, 5 -> 2 of 4 s; no onset there
    assert false_alarm_rate(run, alarm) == pytest.approx(0.5)
    assert false_alarm_rate(run, alarm, per="hour") == 0.0


def test_no_fault_episode():
    label = np.zeros(11)
    run = run_of(label)
    value = detection_delay(run, ALARM)
    assert value == {"mean": None, "max": None, "undetected": 0, "episodes": 0}
    assert value.reasons == {"mean": "no fault episode", "max": "no fault episode"}
    with pytest.raises(MetricUndefined, match="no fault episode"):
        missed_detection_rate(run, ALARM)
    with pytest.raises(MetricUndefined, match="no fault episode"):
        isolation_accuracy(run, np.ones(11))
    # over the whole run: 10 s, alarm on at 0, 3, 4, 5, 7, 8 -> 6 s
    assert false_alarm_rate(run, ALARM) == pytest.approx(0.6)
    assert recovery_time(run, np.zeros(11), 0.1) == {"mean": None, "max": None, "unrecovered": 0, "episodes": 0}
    assert fault_transient_peak(run, np.zeros(11))["episodes"] == 0
    assert ftti_violations(run, 1.0, alarm=ALARM) == {"count": 0, "episodes": 0}
    with pytest.raises(MetricUndefined, match="no fault-free time"):
        false_alarm_rate(run_of(np.ones(11)), ALARM)


def test_recovery_time_and_transient_peak():
    label = np.array([0, 1, 1, 1, 0, 0, 1, 1, 1, 1, 0])  # episodes [1, 4] and [6, 10]
    error = np.array([0, .2, .01, .01, 0, .3, -.5, .1, .02, .01, 0])
    run = run_of(label)
    # episode 1: outside 0.05 at 1 -> back at 2 (1 s); episode 2: outside at 6, 7 -> back at 8 (2 s)
    assert recovery_time(run, error, 0.05) == {"mean": 1.5, "max": 2.0, "unrecovered": 0, "episodes": 2}
    # peaks over the spans (5 lies between the episodes): 0.2 and 0.5
    assert fault_transient_peak(run, error) == {"mean": pytest.approx(0.35), "max": 0.5, "episodes": 2}
    assert fault_transient_peak(run, error, target=0.1, window=1.0)["max"] == pytest.approx(0.6)
    # FTTI 1.5 s: episode 2 recovers in 2 s
    assert ftti_violations(run, 1.5, error=error, band=0.05) == {"count": 1, "episodes": 2}
    # an error still outside the band at the episode's end: not recovered
    stuck = error.copy()
    stuck[10] = 1.0
    value = recovery_time(run, stuck, 0.05)
    assert value == {"mean": 1.0, "max": 1.0, "unrecovered": 1, "episodes": 2}
    assert ftti_violations(run, 5.0, error=stuck, band=0.05) == {"count": 1, "episodes": 2}
    # the error in the band over the whole span: recovered at the onset
    assert recovery_time(run, np.zeros(11), 0.05)["max"] == 0.0


def test_ftti_with_detection():
    run = run_of(LABEL)
    # detections after 1 s and 0 s: an interval of 0.5 s is violated once, 1 s never
    assert ftti_violations(run, 0.5, alarm=ALARM) == {"count": 1, "episodes": 2}
    assert ftti_violations(run, 1.0, alarm=ALARM) == {"count": 0, "episodes": 2}


def test_isolation_accuracy():
    time = np.arange(9.0)
    channels = np.column_stack([[0, 1, 1, 1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 1, 1, 1, 0]]).astype(bool)
    isolated = np.array([0, 2, 1, 1, 1, 2, 2, 1, 0])
    alarm = np.array([0, 1, 1, 1, 1, 1, 1, 1, 0], dtype=bool)
    run = FaultRun(time, channels)
    # fault time 1, 2, 3, 5, 6, 7 (1 s each); right at 2, 3 (channel 1) and 5, 6 (channel 2)
    assert isolation_accuracy(run, isolated, alarm) == pytest.approx(4 / 6)
    late = alarm.copy()
    late[1] = False  # judged only while the alarm is on
    assert isolation_accuracy(run, isolated, late) == pytest.approx(4 / 5)
    # the detector numbers its channels 3 and 7
    renumbered = np.where(isolated == 1, 3, np.where(isolated == 2, 7, 0))
    assert isolation_accuracy(run, renumbered, alarm, channels=[3, 7]) == pytest.approx(4 / 6)
    with pytest.raises(MetricUndefined, match="never on while a fault is active"):
        isolation_accuracy(run, isolated, np.zeros(9, bool))


def test_episode_cut_by_the_window():
    time = np.arange(8.0)
    label = np.array([1, 1, 1, 0, 0, 1, 1, 0])
    run = run_of(label, time, after=1.0)  # the first episode started before the window
    assert [(e.onset, e.end) for e in run.episodes] == [(5.0, 7.0)]
    assert false_alarm_rate(run, np.zeros(7, bool)) == 0.0
    # its points are fault time: fault-free 3, 4 and 7 (which holds nothing) -> 2 s
    assert false_alarm_rate(run, np.array([0, 0, 1, 0, 0, 0, 0], bool)) == pytest.approx(0.5)
    assert run_of(label, time).episodes[0].onset == 0.0  # at the run's start it is an episode


# ------------------------------------------------------------------------------------ through Result


def result_of(**signals):
    return Result(T, {f"x.{k}": np.asarray(v, dtype=float) for k, v in signals.items()})


def test_evaluate_on_a_result_labels_markov_mode_and_threshold():
    mode = np.where(LABEL != 0, 2, 1)  # a Markov mode: 1 is healthy
    residual = np.where(ALARM, 0.3, 0.1) * np.where(np.arange(11) % 2, 1, -1)
    result = result_of(mode=mode, residual=residual, active=LABEL)
    definition = {"kind": "detection_delay", "label": "x.mode", "healthy": 1, "alarm": "x.residual",
                  "threshold": 0.2}
    assert evaluate(definition, result) == {"mean": 0.5, "max": 1.0, "undetected": 0, "episodes": 2}
    # two labels: the fault is active when either is
    split = result_of(a=np.r_[LABEL[:6], np.zeros(5)], b=np.r_[np.zeros(6), LABEL[6:]], alarm=ALARM)
    two = {"kind": "false_alarm_rate", "label": ["x.a", "x.b"], "alarm": "x.alarm", "per": "hour"}
    assert evaluate(two, split) == pytest.approx(720.0)


def test_nan_in_a_signal_is_a_clear_error():
    alarm = ALARM.astype(float)
    alarm[4] = math.nan
    result = result_of(active=LABEL, alarm=alarm)
    definition = {"kind": "detection_delay", "label": "x.active", "alarm": "x.alarm"}
    with pytest.raises(MetricUndefined, match=r"x\.alarm is nan at t = 4 s \(1 non-finite value\(s\)\)"):
        evaluate(definition, result)
    values, reasons = evaluate_all({"dd": definition, "far": dict(definition, kind="false_alarm_rate")}, result)
    assert values == {"dd": None, "far": None}
    assert "x.alarm is nan at t = 4 s" in reasons["dd"]
    label = LABEL.copy()
    label[0] = math.inf
    with pytest.raises(MetricUndefined, match=r"x\.active is inf at t = 0 s"):
        evaluate(definition, result_of(active=label, alarm=ALARM))


EVERY_KIND = {  # each fault metric kind, reading x.active and (as it needs) x.alarm, x.e, x.iso
    "detection_delay": {"alarm": "x.alarm"},
    "false_alarm_rate": {"alarm": "x.alarm"},
    "missed_detection_rate": {"alarm": "x.alarm"},
    "isolation_accuracy": {"isolated": "x.iso", "alarm": "x.alarm"},
    "recovery_time": {"signal": "x.e", "band": 0.1},
    "fault_transient_peak": {"signal": "x.e"},
    "ftti_violations": {"interval": 1.0, "alarm": "x.alarm", "signal": "x.e", "band": 0.1},
}


@pytest.mark.parametrize("kind", sorted(EVERY_KIND))
def test_every_kind_names_a_nan_in_each_signal_it_reads(kind):
    from orchestrator.results.fault_metrics import KINDS

    assert sorted(EVERY_KIND) == sorted(KINDS)
    definition = {"kind": kind, "label": "x.active", **EVERY_KIND[kind]}
    signals = {"active": LABEL, "alarm": ALARM.astype(float), "e": np.zeros(11), "iso": LABEL}
    assert evaluate(definition, result_of(**signals)) is not None  # finite signals: a value
    for name in ["active"] + [v.split(".")[1] for k, v in EVERY_KIND[kind].items() if isinstance(v, str)]:
        broken = dict(signals)
        broken[name] = signals[name].copy()
        broken[name][6] = math.nan
        with pytest.raises(MetricUndefined, match=rf"x\.{name} is nan at t = 6 s \(1 non-finite value\(s\)\)"):
            evaluate(definition, result_of(**broken))


def test_summary_json_has_no_nan_and_gives_reasons(tmp_path):
    result = result_of(active=np.zeros(11), alarm=ALARM, e=np.zeros(11))
    metrics = {"dd": {"kind": "detection_delay", "label": "x.active", "alarm": "x.alarm"},
               "rec": {"kind": "recovery_time", "label": "x.active", "signal": "x.e", "band": 0.1},
               "mdr": {"kind": "missed_detection_rate", "label": "x.active", "alarm": "x.alarm"},
               "far": {"kind": "false_alarm_rate", "label": "x.active", "alarm": "x.alarm"}}
    values, reasons = evaluate_all(metrics, result)
    result.metrics.update(values)
    result.metric_reasons.update(reasons)
    text = (result.write_summary(tmp_path / "summary.json")).read_text()
    assert "NaN" not in text and "Infinity" not in text
    summary = json.loads(text)
    assert summary["metrics"]["dd"] == {"mean": None, "max": None, "undetected": 0, "episodes": 0}
    assert summary["metrics"]["mdr"] is None and summary["metrics"]["far"] == pytest.approx(0.6)
    assert summary["metric_reasons"] == {"dd.mean": "no fault episode", "dd.max": "no fault episode",
                                         "rec.mean": "no fault episode", "rec.max": "no fault episode",
                                         "mdr": "no fault episode"}


# ------------------------------------------------------------------------------------ checks


@pytest.mark.parametrize("definition, message", [
    ({"kind": "detection_delay", "alarm": "c.e"}, r"metrics\.m\.label: a detection_delay metric needs label"),
    ({"kind": "detection_delay", "label": "f.active_1"}, r"metrics\.m\.alarm: a detection_delay metric needs alarm"),
    ({"kind": "detection_delay", "label": "f.active_1", "alarm": "c.e", "withn": 1.0},
     r"metrics\.m\.withn: unknown key 'withn' \(did you mean 'within'\?\)"),
    ({"kind": "detection_delay", "label": "f.active_1", "alarm": "c.e", "within": -1.0},
     r"metrics\.m\.within: within = -1\.0 is not allowed: expected a number > 0"),
    ({"kind": "false_alarm_rate", "label": "f.active_1", "alarm": "c.e", "per": "day"},
     r"metrics\.m\.per: per = 'day' is not allowed: expected one of fraction, hour"),
    ({"kind": "recovery_time", "label": "f.active_1", "signal": "c.e"}, r"metrics\.m\.band: .* needs band"),
    ({"kind": "ftti_violations", "label": "f.active_1", "interval": 1.0},
     r"metrics\.m: an ftti_violations metric needs alarm .* and/or signal"),
    ({"kind": "ftti_violations", "label": "f.active_1", "interval": 1.0, "signal": "c.e"},
     r"recovery needs both signal and band: give band"),
    ({"kind": "isolation_accuracy", "label": ["f.active_1", "f.active_2"], "isolated": "d.i", "channels": [1]},
     r"metrics\.m\.channels: channels = \[1\] is not allowed: expected a list of 2 integers"),
    ({"kind": "detection_delay", "label": [], "alarm": "c.e"}, r"metrics\.m\.label: label = \[\] is not allowed"),
    ({"kind": "detection_delay", "label": "active_1", "alarm": "c.e"},
     r"metrics\.m\.label: label = 'active_1' is not allowed: expected 'component.output'"),
    ({"kind": "fault_transient_peak", "label": "f.active_1", "target": 1.0, "signal": "c.e", "window": 0},
     r"metrics\.m\.window: window = 0 is not allowed: expected a number > 0"),
    ({"kind": "detection_delay", "label": "f.active_1", "alarm": "c.e", "threshold": math.nan},
     r"threshold = nan is not allowed: expected a finite number"),
    ({"kind": "detectin_delay", "label": "f.active_1"},
     r"metrics\.m\.kind: kind = 'detectin_delay' is not allowed: expected one of .*detection_delay, false_alarm_rate"),
])
def test_definition_errors(definition, message):
    from orchestrator.results.metrics import check_definition

    with pytest.raises(ScenarioError, match=message):
        check_definition("m", definition, "s.toml")


DEMO = (ROOT / "scenarios" / "demo.toml").read_text()


def demo_with(metrics: str) -> str:
    return DEMO.split("[metrics]")[0] + "[metrics]\n" + metrics


@pytest.mark.parametrize("metrics, message", [
    ('m = { kind = "detection_delay", label = "plant.x", alarm = "controller.e", threshold = 0.01 }',
     r"demo\.toml: metrics\.m\.label: a label is the fault's ground truth, a Boolean or Integer output .* Real"),
    ('m = { kind = "detection_delay", label = "actuator.active_1", alarm = "controller.e" }',
     r"metrics\.m\.alarm: the alarm is a Real output: give threshold"),
    ('m = { kind = "detection_delay", label = "actuator.activ_1", alarm = "actuator.active_1" }',
     r"metrics\.m\.label: component 'actuator' has no variable 'activ_1' \(did you mean 'active_1'\?\)"),
])
def test_scenario_checks_the_signals(tmp_path, metrics, message):
    from orchestrator.sim.scenario import parse_scenario

    system = parse_scenario(demo_with(metrics), str(tmp_path / "demo.toml"), ROOT / "scenarios")
    with pytest.raises(ScenarioError, match=message):
        system.validate()


# ------------------------------------------------------------------------------------ a real run


def test_demo_loop_fault_metrics(tmp_path):
    """The demo loop: LOE 50 % from t = 5 s; the alarm is |e| > 0.01 m on the tracking error."""
    from orchestrator.sim.scenario import run_scenario
    from orchestrator.sim.scenario import parse_scenario

    metrics = """
dd = { kind = "detection_delay", label = "actuator.active_1", alarm = "controller.e", threshold = 0.01, after = 3.0 }
far = { kind = "false_alarm_rate", label = "actuator.active_1", alarm = "controller.e", threshold = 0.01 }
rec = { kind = "recovery_time", label = "actuator.active_1", signal = "controller.e", band = 0.005 }
peak = { kind = "fault_transient_peak", label = "actuator.active_1", signal = "controller.e" }
ftti = { kind = "ftti_violations", label = "actuator.active_1", interval = 1.0, signal = "controller.e", band = 0.005 }
mdr = { kind = "missed_detection_rate", label = "actuator.active_1", alarm = "controller.e", threshold = 0.01, within = 0.05 }
"""
    system = parse_scenario(demo_with(metrics), str(ROOT / "scenarios" / "demo.toml"), ROOT / "scenarios")
    result = run_scenario(system, out=tmp_path / "run", plots=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    data = np.genfromtxt(tmp_path / "run" / "results.csv", delimiter=",", names=True, deletechars="")
    t, e, active = data["time"], data["controller.e"], data["actuator.active_1"]
    onset_index = int(np.argmax(active > 0))
    # the label: one episode from the scenario's t_on_1 = 5 s to the end
    assert t[onset_index] == 5.0 and active[onset_index:].all() and not active[:onset_index].any()
    # independently: the first point at or after 5 s where |e| > 0.01 (the alarm is off just before)
    first = next(k for k in range(onset_index, len(t)) if abs(e[k]) > 0.01)
    assert abs(e[first - 1]) <= 0.01
    assert summary["metrics"]["dd"] == {"mean": t[first] - 5.0, "max": t[first] - 5.0, "undetected": 0,
                                        "episodes": 1}
    assert 0.05 < t[first] - 5.0 < 0.2  # the error needs about a tenth of a second to grow past 1 cm
    assert summary["metrics"]["mdr"] == 1.0  # not within 50 ms
    # false alarms: |e| > 0.01 before 5 s is the step response from 1 s on, in time
    healthy = np.arange(len(t)) < onset_index
    weights = np.append(np.diff(t), 0.0)
    expected = sum(w for w, x, h in zip(weights, e, healthy) if h and abs(x) > 0.01) / sum(weights[healthy])
    assert summary["metrics"]["far"] == pytest.approx(expected, rel=1e-12) and expected > 0.1
    # recovery: the last point after the onset where |e| > 0.005, plus one
    last_out = max(k for k in range(onset_index, len(t)) if abs(e[k]) > 0.005)
    assert last_out < len(t) - 1
    assert summary["metrics"]["rec"]["max"] == pytest.approx(t[last_out + 1] - 5.0, abs=1e-12)
    assert summary["metrics"]["peak"]["max"] == float(np.max(np.abs(e[onset_index:])))
    assert summary["metrics"]["ftti"] == {"count": int(t[last_out + 1] - 5.0 > 1.0), "episodes": 1}
    assert result.metrics["dd"] == summary["metrics"]["dd"]


def _episodes_by_hand(active: np.ndarray):
    """``[(onset index, end index)]``: maximal runs of active points; the end is the first healthy
    point after the run, or the last point if the run lasts to the end (docs/metrics.md)."""
    episodes, k = [], 0
    while k < len(active):
        if active[k]:
            start = k
            while k < len(active) and active[k]:
                k += 1
            episodes.append((start, min(k, len(active) - 1)))
        else:
            k += 1
    return episodes


def test_halfcar_markov_failures_several_episodes_per_run(tmp_path):
    """A real run with several episodes: the half-car's two Markov actuator chains (seed 0, 5 s);
    every value computed again by hand from results.csv with the conventions of docs/metrics.md."""
    from orchestrator.sim.scenario import parse_scenario, run_scenario

    labels = '["fault.active_1", "fault.active_2"]'
    text = (ROOT / "scenarios" / "halfcar" / "s1_active_faulty.toml").read_text().split("[metrics]")[0]
    text += f"""
[metrics]
rec = {{ kind = "recovery_time", label = {labels}, signal = "plant.z_c", band = 0.002 }}
peak = {{ kind = "fault_transient_peak", label = {labels}, signal = "plant.ddz_c" }}
dd = {{ kind = "detection_delay", label = {labels}, alarm = "plant.ddz_c", threshold = 0.5 }}
far = {{ kind = "false_alarm_rate", label = {labels}, alarm = "plant.ddz_c", threshold = 0.5 }}
ftti = {{ kind = "ftti_violations", label = {labels}, interval = 0.5, signal = "plant.z_c", band = 0.002 }}
"""
    folder = ROOT / "scenarios" / "halfcar"
    run_scenario(parse_scenario(text, str(folder / "s1_active_faulty.toml"), folder), out=tmp_path, plots=False)
    summary = json.loads((tmp_path / "summary.json").read_text())["metrics"]
    data = np.genfromtxt(tmp_path / "results.csv", delimiter=",", names=True, deletechars="")
    t, z, ddz = data["time"], data["plant.z_c"], data["plant.ddz_c"]
    active = (data["fault.active_1"] != 0) | (data["fault.active_2"] != 0)
    episodes = _episodes_by_hand(active)
    assert len(episodes) >= 3  # the chains fail and repair several times in 5 s
    recoveries, peaks, delays = [], [], []
    alarm = np.abs(ddz) > 0.5
    for onset, end in episodes:
        outside = [k for k in range(onset, end + 1) if abs(z[k]) > 0.002]
        recoveries.append(None if outside and outside[-1] == end else
                          (t[outside[-1] + 1] - t[onset] if outside else 0.0))
        peaks.append(max(abs(ddz[k]) for k in range(onset, end + 1)))
        rises = [k for k in range(onset, end + 1) if alarm[k] and (k == 0 or not alarm[k - 1])]
        delays.append(t[rises[0]] - t[onset] if rises else None)
    recovered = [r for r in recoveries if r is not None]
    assert summary["rec"]["episodes"] == len(episodes) and summary["rec"]["unrecovered"] == recoveries.count(None)
    assert summary["rec"]["max"] == pytest.approx(max(recovered), abs=1e-12)
    assert summary["rec"]["mean"] == pytest.approx(np.mean(recovered), rel=1e-12)
    assert summary["peak"] == {"mean": pytest.approx(np.mean(peaks), rel=1e-12), "max": max(peaks),
                               "episodes": len(episodes)}
    detected = [d for d in delays if d is not None]
    assert summary["dd"]["undetected"] == delays.count(None) and summary["dd"]["episodes"] == len(episodes)
    assert summary["dd"]["max"] == pytest.approx(max(detected), abs=1e-12) and detected
    weights = np.append(np.diff(t), 0.0)
    assert summary["far"] == pytest.approx(np.sum(weights[alarm & ~active]) / np.sum(weights[~active]), rel=1e-12)
    late = sum(r is None or r > 0.5 + 1e-9 for r in recoveries)
    assert summary["ftti"] == {"count": late, "episodes": len(episodes)}
