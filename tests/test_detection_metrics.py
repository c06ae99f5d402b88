"""Detection metrics on a real run of a detector FMU (issue 30, "and on a real run").

The half-car detection scenario (scenarios/detection/halfcar_markov_observer.toml: an observer
residual of the linear half-car and a 4-channel CUSUM ``residual_evaluator_4``, whose ``isolated``
output names the alarming measurement with the largest normalised residual) runs as a one-run
campaign (the README's ``ftc-fmu campaign`` path: design, worker, metric code, runs.csv). Its
``isolation_accuracy`` and ``detection_delay`` in runs.csv are checked against

* a computation by hand from the run's recorded time series (``timeseries/run_000000.csv``, every point: the labels
  ``fault.active_1/_2``, ``detector.any_alarm`` and ``detector.isolated``), written here from the
  definition in docs/metrics.md without the metric code;
* the alarm delay tests/test_detection_scenarios.py predicts from the error dynamics of the
  observer (first episode, front actuator from 0.266 s: alarm 17 ms later; the later episodes act
  on idle actuators and are not detected).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "detection" / "halfcar_markov_observer.toml"

CAMPAIGN = f"""
base = "{SCENARIO.as_posix()}"
name = "halfcar_detection_metrics"

[output]
timeseries = ["fault.active_1", "fault.active_2", "detector.any_alarm", "detector.isolated"]

[design.seeds]
values = [0]
parameters = ["fault.seed"]

[metrics]
delay = {{ kind = "detection_delay", label = ["fault.active_1", "fault.active_2"], alarm = "detector.any_alarm" }}
missed = {{ kind = "missed_detection_rate", label = ["fault.active_1", "fault.active_2"], alarm = "detector.any_alarm" }}
isolation = {{ kind = "isolation_accuracy", label = ["fault.active_1", "fault.active_2"], isolated = "detector.isolated", alarm = "detector.any_alarm" }}
isolation_all = {{ kind = "isolation_accuracy", label = ["fault.active_1", "fault.active_2"], isolated = "detector.isolated" }}
"""


def _read_csv(path: Path):
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


@pytest.fixture(scope="module")
def campaign_run(tmp_path_factory):
    from ftc_fmu.cli import main

    folder = tmp_path_factory.mktemp("detection_metrics")
    (folder / "campaign.toml").write_text(CAMPAIGN, encoding="utf-8")
    out = folder / "out"
    assert main(["campaign", str(folder / "campaign.toml"), "--out", str(out), "--workers", "0", "--no-progress",
                 "--no-plots", "--no-report"]) == 0
    (row,) = _read_csv(out / "runs.csv")
    assert row["status"] == "completed", row["error"]
    table = _read_csv(out / "timeseries" / "run_000000.csv")  # output.timeseries, every point
    signals = {name: np.array([float(r[name]) for r in table]) for name in table[0]}
    return row, signals


def _episodes(time, active):
    """(onset index, end index): end = the first healthy point, or the last point if still active."""
    flags = np.asarray(active, dtype=bool)
    edges = np.diff(np.concatenate([[False], flags, [False]]).astype(int))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(s, min(e, len(time) - 1)) for s, e in zip(starts, stops)]


def test_isolation_accuracy_on_the_halfcar_run_is_the_hand_count(campaign_run):
    row, s = campaign_run
    time = s["time"]
    front, rear = s["fault.active_1"] != 0, s["fault.active_2"] != 0
    alarm, isolated = s["detector.any_alarm"] != 0, s["detector.isolated"]
    hold = np.append(np.diff(time), 0.0)  # the time each recorded value holds (s)
    active = front | rear
    right = (front & (isolated == 1)) | (rear & (isolated == 2))  # label j is channel j
    for column, gate in (("isolation", active & alarm), ("isolation_all", active)):
        expected = np.sum(hold[gate & right]) / np.sum(hold[gate])
        assert float(row[column]) == pytest.approx(expected, rel=1e-12, abs=1e-15), column
    # what it says here: the evaluator isolates measurements (z_c, dz_c, phi, dphi), not actuators;
    # the front failure is found on the heave rate (isolated = 2, i.e. "rear" in the labels' numbering)
    first = int(np.argmax(alarm))
    assert isolated[first] == 2 and front[first] and not rear[first]
    assert 0.0 <= float(row["isolation"]) < 1.0 and np.any(active & alarm & ~right)


def test_detection_delay_on_the_halfcar_run_is_the_predicted_alarm_delay(campaign_run):
    row, s = campaign_run
    time = s["time"]
    active = (s["fault.active_1"] != 0) | (s["fault.active_2"] != 0)
    alarm = s["detector.any_alarm"] != 0
    episodes = _episodes(time, active)
    onsets = np.flatnonzero(np.diff(np.concatenate([[False], alarm]).astype(int)) == 1)
    delays = []
    for start, end in episodes:  # the first alarm onset in [onset, end)
        inside = onsets[(onsets >= start) & (onsets < end)]
        delays.append(time[inside[0]] - time[start] if inside.size else None)
    # tests/test_detection_scenarios.py predicts: first episode at 0.266 s detected 17 ms later, the others not
    assert time[episodes[0][0]] == pytest.approx(0.266, abs=1e-9)
    assert delays[0] == pytest.approx(0.017, abs=1e-9) and all(d is None for d in delays[1:])
    assert int(float(row["delay.episodes"])) == len(episodes) >= 2
    assert int(float(row["delay.undetected"])) == len(episodes) - 1
    assert float(row["delay.mean"]) == pytest.approx(0.017, abs=1e-9) == float(row["delay.max"])
    assert float(row["missed"]) == pytest.approx((len(episodes) - 1) / len(episodes), rel=1e-12)
