"""Fault metrics: detection, false alarms, isolation, recovery and the FTTI, from the ground truth.

Every fault block outputs its ground truth (``active_<i>``: Boolean, the fault acts now;
``mode_<i>``: the Markov mode). These metric kinds compare that truth with what the closed loop
and its detector did. Definitions, keys and units: ``docs/metrics.md``; the code here is the one
definition used by runs (``summary.json``), campaigns (``runs.csv``) and the campaign report.

Conventions (all times in s, on the recorded points ``t_0 < t_1 < ... < t_{n-1}``)
---------------------------------------------------------------------------------
* A recorded value holds from its point to the next one (sample and hold): point ``k`` weighs
  ``t_{k+1} - t_k`` in a time fraction, the last point nothing.
* **Fault active** at point k: any label is active; a label is active while its value is not 0
  (``healthy = h``: while it is not ``h``, e.g. ``healthy = 1`` for a Markov ``mode_<i>``).
* **Episode**: a maximal run of points where the fault is active. Onset ``t_on`` = its first
  point; end ``t_end`` = the first point after it where no fault is active (the fault has
  cleared), or the last recorded point if it is still active there (an *open* episode). Its
  span is the points ``t_on <= t <= t_end``. A run may hold several (intermittent, Markov).
* **Alarm** at point k: the alarm signal is not 0 (a Boolean or Integer output of a detector),
  or with ``threshold = c``: ``|signal| > c`` (any output, e.g. a tracking error or a residual).
  An *alarm onset* is a point where the alarm is on and was off at the point before (or the
  first recorded point, if it is on there).
* **Detection** of an episode: the first alarm onset in its detection window, ``[t_on, t_end]``
  (its span), or with ``within = w``: ``[t_on, t_on + w]``; either way before the next episode's
  onset. An alarm that is already on at the onset (raised before it and not cleared) does not
  detect the episode: it is a false alarm, and the episode is detected by the next alarm onset.
* ``after`` / ``before``: the metric sees only the points in ``[after, before]``, as if the run
  were cut there; an episode already active at ``after`` (its onset lies before) is left out, but
  its points are fault time, not fault-free time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..errors import ScenarioError, did_you_mean
from .recorded import MetricUndefined, signal_chunks

#: The fault metric kinds (registered with the others in :mod:`orchestrator.metrics`).
KINDS = ("detection_delay", "false_alarm_rate", "missed_detection_rate", "isolation_accuracy", "recovery_time",
         "fault_transient_peak", "ftti_violations")

#: The values of the kinds that give several: metric ``NAME`` gives columns ``NAME.<field>``.
FIELDS: Dict[str, Tuple[str, ...]] = {
    "detection_delay": ("mean", "max", "undetected", "episodes"),
    "recovery_time": ("mean", "max", "unrecovered", "episodes"),
    "fault_transient_peak": ("mean", "max", "episodes"),
    "ftti_violations": ("count", "episodes"),
}

_WINDOW = {"after", "before"}
_LABEL = {"label", "healthy"}
_ALARM = {"alarm", "threshold"}
REQUIRED_KEYS: Dict[str, set] = {
    "detection_delay": {"label", "alarm"},
    "false_alarm_rate": {"label", "alarm"},
    "missed_detection_rate": {"label", "alarm"},
    "isolation_accuracy": {"label", "isolated"},
    "recovery_time": {"label", "signal", "band"},
    "fault_transient_peak": {"label", "signal"},
    "ftti_violations": {"label", "interval"},
}
OPTIONAL_KEYS: Dict[str, set] = {
    "detection_delay": _LABEL | _ALARM | _WINDOW | {"within"},
    "false_alarm_rate": _LABEL | _ALARM | _WINDOW | {"per", "grace"},
    "missed_detection_rate": _LABEL | _ALARM | _WINDOW | {"within"},
    "isolation_accuracy": _LABEL | _ALARM | _WINDOW | {"channels"},
    "recovery_time": _LABEL | _WINDOW | {"target"},
    "fault_transient_peak": _LABEL | _WINDOW | {"target", "window"},
    "ftti_violations": _LABEL | _ALARM | _WINDOW | {"signal", "band", "target"},
}
#: ``false_alarm_rate`` units: ``per = "fraction"`` (of the fault-free time) or ``"hour"`` (onsets per hour).
PER = ("fraction", "hour")
_NUMBERS = ("after", "before", "threshold", "within", "grace", "band", "target", "window", "interval", "healthy")
_POSITIVE = ("band", "within", "interval", "window")
_TIME_TOLERANCE = 1e-12  # s: points "at" a time bound


# ------------------------------------------------------------------------------------------ checks


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _signal_reads(definition: Dict[str, Any]) -> List[Tuple[str, Any]]:
    """``(key, signal)`` of every signal a definition reads, in order (labels first)."""
    reads: List[Tuple[str, Any]] = []
    label = definition.get("label")
    if isinstance(label, list):
        reads += [(f"label[{i}]", s) for i, s in enumerate(label)]
    elif label is not None:
        reads.append(("label", label))
    for key in ("alarm", "isolated", "signal"):
        if definition.get(key) is not None:
            reads.append((key, definition[key]))
    return reads


def check_definition(name: str, definition: Dict[str, Any], source: str = "") -> List[Tuple[str, str]]:
    """Check a fault metric's ``[metrics]`` entry; return the ``(entry, signal)`` it reads.

    Raises :class:`ScenarioError` naming ``metrics.<name>.<key>`` and what is allowed.
    """
    entry = f"metrics.{name}"
    kind = definition["kind"]
    allowed = REQUIRED_KEYS[kind] | OPTIONAL_KEYS[kind] | {"kind"}
    for key in definition:
        if key not in allowed:
            raise ScenarioError(f"unknown key {key!r}{did_you_mean(key, allowed)}; a {kind} metric takes "
                                f"{', '.join(sorted(allowed))}",
                                source, f"{entry}.{key}")
    for key in sorted(REQUIRED_KEYS[kind]):
        if key not in definition:
            what = {"label": "label = 'fault.active_1' (the ground truth; or a list of them)",
                    "alarm": "alarm = 'detector.alarm_1' (a Boolean/Integer output, or any output with threshold)",
                    "isolated": "isolated = 'detector.isolated' (the index of the isolated channel)",
                    "signal": "signal = 'component.output' (the error)",
                    "band": "band = <number > 0> (in the signal's unit)",
                    "interval": "interval = <number > 0> (s, the fault-tolerant time interval)"}[key]
            raise ScenarioError(f"a {kind} metric needs {what}", source, f"{entry}.{key}")
    for key in _NUMBERS:
        if key in definition and not _is_number(definition[key]):
            raise ScenarioError(f"{key} = {definition[key]!r} is not allowed: expected a finite number", source,
                                f"{entry}.{key}")
    for key in _POSITIVE:
        if key in definition and not definition[key] > 0:
            raise ScenarioError(f"{key} = {definition[key]!r} is not allowed: expected a number > 0", source,
                                f"{entry}.{key}")
    for key in ("threshold", "grace"):
        if key in definition and definition[key] < 0:
            raise ScenarioError(f"{key} = {definition[key]!r} is not allowed: expected a number >= 0", source,
                                f"{entry}.{key}")
    label = definition["label"]
    if isinstance(label, list):
        if not label:
            raise ScenarioError("label = [] is not allowed: expected 'fault.active_1' or a non-empty list of them",
                                source, f"{entry}.label")
    elif not isinstance(label, str):
        raise ScenarioError(f"label = {label!r} is not allowed: expected 'component.output' or a list of them",
                            source, f"{entry}.label")
    if kind == "false_alarm_rate" and definition.get("per", "fraction") not in PER:
        raise ScenarioError(f"per = {definition['per']!r} is not allowed: expected one of {', '.join(PER)}", source,
                            f"{entry}.per")
    if kind == "isolation_accuracy" and "channels" in definition:
        channels = definition["channels"]
        count = len(label) if isinstance(label, list) else 1
        if not (isinstance(channels, list) and len(channels) == count
                and all(isinstance(c, int) and not isinstance(c, bool) for c in channels)):
            raise ScenarioError(f"channels = {channels!r} is not allowed: expected a list of {count} integers, the "
                                f"channel index the isolated output gives for each label", source,
                                f"{entry}.channels")
        if len(set(channels)) != len(channels):
            raise ScenarioError(f"channels = {channels!r} has a repeated index; each label is one channel", source,
                                f"{entry}.channels")
    if "threshold" in definition and "alarm" not in definition:
        raise ScenarioError("threshold is the alarm's: give alarm = 'component.output' too", source,
                            f"{entry}.threshold")
    if kind == "ftti_violations":
        if "alarm" not in definition and "signal" not in definition:
            raise ScenarioError("an ftti_violations metric needs alarm = 'detector.alarm' (detection within the "
                                "interval) and/or signal = 'component.error' with band (recovery within it)", source,
                                entry)
        if ("signal" in definition) != ("band" in definition):
            missing = "band = <number > 0>" if "signal" in definition else "signal = 'component.output'"
            raise ScenarioError(f"recovery needs both signal and band: give {missing}", source, entry)
    if "target" in definition and "signal" not in definition:
        raise ScenarioError("target is the signal's: give signal = 'component.output' too", source, f"{entry}.target")
    if definition.get("after") is not None and definition.get("before") is not None \
            and definition["after"] > definition["before"]:
        raise ScenarioError(f"after = {definition['after']!r} s is later than before = {definition['before']!r} s: "
                            f"the window is empty", source, entry)
    reads = []
    for key, value in _signal_reads(definition):
        if not isinstance(value, str) or "." not in value:
            raise ScenarioError(f"{key} = {value!r} is not allowed: expected 'component.output'", source,
                                f"{entry}.{key}")
        reads.append((f"{entry}.{key}", value))
    return reads


def check_signal_type(definition: Dict[str, Any], entry: str, fmi_type: str, source: str = "") -> None:
    """Check the FMI type of a signal a fault metric reads (``entry``: ``metrics.NAME.KEY``).

    Labels and the isolated index are Boolean or Integer outputs; an alarm is Boolean or Integer,
    or a Real output with ``threshold``.
    """
    key = entry.rsplit(".", 1)[-1].split("[", 1)[0]
    discrete = fmi_type in ("Boolean", "Integer", "Enumeration")
    if key == "label" and not discrete:
        raise ScenarioError(f"a label is the fault's ground truth, a Boolean or Integer output (active_<i>, mode_<i>); "
                            f"this one is {fmi_type}", source, entry)
    if key == "isolated" and not discrete:
        raise ScenarioError(f"isolated is the index of the isolated channel, an Integer output; this one is "
                            f"{fmi_type}", source, entry)
    if key == "alarm" and not discrete and "threshold" not in definition:
        raise ScenarioError(f"the alarm is a {fmi_type} output: give threshold = <number> (alarm while |signal| > "
                            f"threshold), or use a Boolean/Integer alarm output", source, entry)


def units(name: str, definition: Dict[str, Any], signal_unit: Callable[[str], str]) -> Dict[str, str]:
    """The unit of each column a fault metric gives (``""``: a count; ``"1"``: a fraction)."""
    kind = definition["kind"]
    if kind == "detection_delay":
        return {f"{name}.mean": "s", f"{name}.max": "s", f"{name}.undetected": "", f"{name}.episodes": ""}
    if kind == "recovery_time":
        return {f"{name}.mean": "s", f"{name}.max": "s", f"{name}.unrecovered": "", f"{name}.episodes": ""}
    if kind == "fault_transient_peak":
        unit = signal_unit(definition["signal"])
        return {f"{name}.mean": unit, f"{name}.max": unit, f"{name}.episodes": ""}
    if kind == "ftti_violations":
        return {f"{name}.count": "", f"{name}.episodes": ""}
    if kind == "false_alarm_rate":
        return {name: "1/h" if definition.get("per", "fraction") == "hour" else "1"}
    return {name: "1"}  # missed_detection_rate, isolation_accuracy: fractions


# ------------------------------------------------------------------------------------------ episodes


@dataclass(frozen=True)
class Episode:
    """One maximal interval where a fault is active.

    Attributes
    ----------
    onset, end : float
        Time of its first point and of the first point after it where no fault is active (or
        of the last recorded point, if it is still active there), s.
    onset_index, end_index : int
        Indices of those points.
    open : bool
        The fault is still active at the last recorded point.
    """

    onset: float
    end: float
    onset_index: int
    end_index: int
    open: bool

    @property
    def duration(self) -> float:
        """``end - onset`` (s)."""
        return self.end - self.onset


class SignalValues(dict):
    """The values of a metric that gives several (``{field: value}``); ``reasons`` says why a
    field is None."""

    def __init__(self, values: Dict[str, Any], reasons: Optional[Dict[str, str]] = None) -> None:
        super().__init__(values)
        self.reasons: Dict[str, str] = dict(reasons or {})


def _check_time(time: np.ndarray) -> np.ndarray:
    time = np.asarray(time, dtype=float)
    if time.ndim != 1 or not time.size:
        raise MetricUndefined("no recorded point")
    if not np.all(np.isfinite(time)):
        raise MetricUndefined("the time has non-finite values")
    if time.size > 1 and not np.all(np.diff(time) > 0):
        raise MetricUndefined("the time does not increase strictly from point to point")
    return time


def _finite(name: str, time: np.ndarray, values: Any) -> np.ndarray:
    """``values`` as a float array of the length of ``time``; a non-finite value is an error."""
    values = np.asarray(values, dtype=float)
    if values.shape != time.shape:
        raise MetricUndefined(f"{name} has {values.size} values for {time.size} points")
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise MetricUndefined(f"{name} is {values[bad[0]]} at t = {time[bad[0]]:.9g} s ({bad.size} non-finite "
                              f"value(s)): the metric is not defined on it")
    return values


def label_active(time: np.ndarray, label: Any, healthy: Optional[float] = None, name: str = "label") -> np.ndarray:
    """Where a label says the fault is active: ``label != 0``, or ``label != healthy``."""
    values = _finite(name, time, label)
    return values != (0.0 if healthy is None else float(healthy))


def alarm_on(time: np.ndarray, alarm: Any, threshold: Optional[float] = None, name: str = "alarm") -> np.ndarray:
    """Where the alarm is on: ``alarm != 0``, or ``|alarm| > threshold``."""
    values = _finite(name, time, alarm)
    return values != 0.0 if threshold is None else np.abs(values) > threshold


def find_episodes(time: np.ndarray, active: np.ndarray) -> List[Episode]:
    """The episodes of a boolean ``active`` array (see the module docstring)."""
    time = _check_time(time)
    active = np.asarray(active, dtype=bool)
    if not active.any():
        return []
    change = np.diff(active.astype(np.int8))
    starts = list(np.flatnonzero(change == 1) + 1)
    ends = list(np.flatnonzero(change == -1) + 1)
    if active[0]:
        starts.insert(0, 0)
    episodes = []
    for i, start in enumerate(starts):
        if i < len(ends):
            episodes.append(Episode(float(time[start]), float(time[ends[i]]), int(start), int(ends[i]), False))
        else:
            last = len(time) - 1
            episodes.append(Episode(float(time[start]), float(time[last]), int(start), last, True))
    return episodes


def alarm_onsets(alarm: np.ndarray) -> np.ndarray:
    """Indices of the alarm onsets: on, and off at the point before (or the first point)."""
    alarm = np.asarray(alarm, dtype=bool)
    if not alarm.size:
        return np.zeros(0, dtype=int)
    rising = np.flatnonzero(alarm[1:] & ~alarm[:-1]) + 1
    return np.concatenate(([0], rising)) if alarm[0] else rising


def _weights(time: np.ndarray) -> np.ndarray:
    """Time each point's value holds (s): ``t_{k+1} - t_k``, the last point 0."""
    return np.append(np.diff(time), 0.0)


def _window_mask(time: np.ndarray, after: Optional[float], before: Optional[float]) -> np.ndarray:
    mask = np.ones(time.shape, dtype=bool)
    if after is not None:
        mask &= time >= after - _TIME_TOLERANCE
    if before is not None:
        mask &= time <= before + _TIME_TOLERANCE
    return mask


class FaultRun:
    """The signals of one run a fault metric reads, cut to its ``[after, before]`` window.

    Parameters
    ----------
    time : array
        Recorded points (s), strictly increasing.
    active : array of bool, or 2-D (points x channels)
        Where the fault is active (one column per label); a point is fault time if any column is.
    after, before : float, optional
        The window (s).
    """

    def __init__(self, time: np.ndarray, active: np.ndarray, after: Optional[float] = None,
                 before: Optional[float] = None) -> None:
        time = _check_time(time)
        active = np.asarray(active, dtype=bool)
        channels = active.reshape(time.size, -1) if active.ndim > 1 else active.reshape(time.size, 1)
        mask = _window_mask(time, after, before)
        if not mask.any():
            raise MetricUndefined(f"no recorded point in [{'start' if after is None else f'{after:g}'}, "
                                  f"{'stop' if before is None else f'{before:g}'}] s")
        first = int(np.flatnonzero(mask)[0])
        self.cut_at_start = bool(first > 0 and channels[first - 1].any() and channels[first].any())
        self.mask = mask
        self.time = time[mask]
        self.channels = channels[mask]
        self.active = self.channels.any(axis=1)
        episodes = find_episodes(self.time, self.active)
        if self.cut_at_start and episodes and episodes[0].onset_index == 0:
            episodes = episodes[1:]  # its onset lies before the window
        self.episodes: List[Episode] = episodes

    def cut(self, values: Optional[np.ndarray]) -> Optional[np.ndarray]:
        """``values`` (aligned with the full time) on the window's points."""
        return None if values is None else np.asarray(values)[self.mask]


# ------------------------------------------------------------------------------------------ the metrics


def detection_times(run: FaultRun, alarm: np.ndarray, within: Optional[float] = None) -> List[Optional[float]]:
    """The detection delay (s) of each episode of ``run``, None where it is not detected.

    ``alarm``: boolean, on ``run``'s points. The detection window of an episode is its span
    ``[t_on, t_end]``, or ``[t_on, t_on + within]``; either way before the next episode's onset.
    """
    onsets = alarm_onsets(alarm)
    onset_times = run.time[onsets]
    delays: List[Optional[float]] = []
    for i, episode in enumerate(run.episodes):
        limit = episode.end if within is None else episode.onset + within
        inside = (onset_times >= episode.onset) & (onset_times <= limit + _TIME_TOLERANCE)
        if i + 1 < len(run.episodes):
            inside &= onset_times < run.episodes[i + 1].onset
        found = np.flatnonzero(inside)
        delays.append(float(onset_times[found[0]] - episode.onset) if found.size else None)
    return delays


def _no_episode_reason(run: FaultRun) -> str:
    if run.cut_at_start and not run.episodes:
        return "no fault episode (the only one starts before the metric's window)"
    return "no fault episode"


def detection_delay(run: FaultRun, alarm: np.ndarray, within: Optional[float] = None) -> SignalValues:
    """Delay from each episode's onset to its detection (s): mean and max over the detected
    episodes, the count of episodes not detected (within ``within`` s, if given), the episodes."""
    delays = detection_times(run, alarm, within)
    found = [d for d in delays if d is not None]
    values = {"mean": float(np.mean(found)) if found else None, "max": float(np.max(found)) if found else None,
              "undetected": len(delays) - len(found), "episodes": len(delays)}
    reasons = {}
    if not delays:
        reasons = {"mean": _no_episode_reason(run), "max": _no_episode_reason(run)}
    elif not found:
        why = f"no episode detected ({len(delays)} episode(s)" + (f", within {within:g} s)" if within else ")")
        reasons = {"mean": why, "max": why}
    return SignalValues(values, reasons)


def missed_detection_rate(run: FaultRun, alarm: np.ndarray, within: Optional[float] = None) -> float:
    """The fraction of episodes not detected (within ``within`` s, if given)."""
    delays = detection_times(run, alarm, within)
    if not delays:
        raise MetricUndefined(_no_episode_reason(run))
    return sum(d is None for d in delays) / len(delays)


def _grace_mask(run: FaultRun, grace: float) -> np.ndarray:
    """Points in ``[t_end, t_end + grace)`` after a cleared episode (also one cut at the start)."""
    mask = np.zeros(run.time.shape, dtype=bool)
    if grace <= 0:
        return mask
    for episode in find_episodes(run.time, run.active):
        if not episode.open:
            mask |= (run.time >= episode.end) & (run.time < episode.end + grace - _TIME_TOLERANCE)
    return mask


def false_alarm_rate(run: FaultRun, alarm: np.ndarray, per: str = "fraction", grace: float = 0.0,
                     onset_mask: Optional[np.ndarray] = None) -> float:
    """False alarms while no fault is active (nor within ``grace`` s after one cleared).

    ``per = "fraction"``: the alarm time over the fault-free time (1); ``"hour"``: the alarm
    onsets in the fault-free time per hour of it (1/h). With no fault episode, over the whole run.
    ``onset_mask`` (on ``run``'s points): where an alarm onset may be (the window's onsets of the
    full signal; default: the onsets of ``alarm`` itself).
    """
    if per not in PER:
        raise ValueError(f"per = {per!r}: expected one of {', '.join(PER)}")
    healthy = ~run.active & ~_grace_mask(run, grace)
    weights = _weights(run.time)
    healthy_time = float(np.sum(weights[healthy]))
    if healthy_time <= 0:
        raise MetricUndefined("no fault-free time in the run (a fault is active at every point)")
    if per == "fraction":
        return float(np.sum(weights[healthy & alarm])) / healthy_time
    onsets = np.zeros(run.time.shape, dtype=bool)
    if onset_mask is None:
        onsets[alarm_onsets(alarm)] = True
    else:
        onsets = np.asarray(onset_mask, dtype=bool)
    return float(np.count_nonzero(onsets & healthy)) / (healthy_time / 3600.0)


def isolation_accuracy(run: FaultRun, isolated: np.ndarray, alarm: Optional[np.ndarray] = None,
                       channels: Optional[Sequence[int]] = None) -> float:
    """The fraction of the fault time of the episodes (with the alarm on, if given) during which
    ``isolated`` names an active channel (channel numbers: ``channels``, default 1, 2, ...)."""
    numbers = np.asarray(list(channels) if channels is not None else range(1, run.channels.shape[1] + 1), dtype=float)
    if not run.episodes:
        raise MetricUndefined(_no_episode_reason(run))
    counted = np.zeros(run.time.shape, dtype=bool)
    for episode in run.episodes:
        counted[episode.onset_index:episode.end_index + (1 if episode.open else 0)] = True
    counted &= run.active
    if alarm is not None:
        counted &= alarm
    weights = _weights(run.time)
    total = float(np.sum(weights[counted]))
    if total <= 0:
        raise MetricUndefined("the alarm is never on while a fault is active" if alarm is not None
                              else "no fault time to judge (an episode at the last point only)")
    isolated = np.asarray(isolated, dtype=float)
    correct = np.zeros(run.time.shape, dtype=bool)
    for column, number in enumerate(numbers):
        correct |= run.channels[:, column] & (isolated == number)
    return float(np.sum(weights[counted & correct])) / total


def recovery_times(run: FaultRun, error: np.ndarray, band: float, target: float = 0.0) -> List[Optional[float]]:
    """Per episode: the time from its onset until ``|error - target| <= band`` holds up to its end
    (s; 0 if it holds at every point of its span), None if the error is outside the band at its end."""
    outside = np.abs(np.asarray(error, dtype=float) - target) > band
    times: List[Optional[float]] = []
    for episode in run.episodes:
        span = outside[episode.onset_index:episode.end_index + 1]
        bad = np.flatnonzero(span)
        if not bad.size:
            times.append(0.0)
        elif bad[-1] == span.size - 1:
            times.append(None)
        else:
            times.append(float(run.time[episode.onset_index + bad[-1] + 1] - episode.onset))
    return times


def recovery_time(run: FaultRun, error: np.ndarray, band: float, target: float = 0.0) -> SignalValues:
    """Recovery after each onset (s): mean and max over the recovered episodes, the count of the
    episodes not recovered by their end, the episodes."""
    times = recovery_times(run, error, band, target)
    found = [t for t in times if t is not None]
    values = {"mean": float(np.mean(found)) if found else None, "max": float(np.max(found)) if found else None,
              "unrecovered": len(times) - len(found), "episodes": len(times)}
    reasons = {}
    if not times:
        reasons = {"mean": _no_episode_reason(run), "max": _no_episode_reason(run)}
    elif not found:
        why = (f"no episode recovered ({len(times)} episode(s): the error is outside the band of {band:g} at the "
               f"end of each)")
        reasons = {"mean": why, "max": why}
    return SignalValues(values, reasons)


def fault_transient_peak(run: FaultRun, signal: np.ndarray, target: float = 0.0,
                         window: Optional[float] = None) -> SignalValues:
    """Peak ``|signal - target|`` of each episode, over its span or ``[t_on, t_on + window]``:
    mean and max over the episodes (signal unit), the episodes."""
    deviation = np.abs(np.asarray(signal, dtype=float) - target)
    peaks = []
    for episode in run.episodes:
        if window is None:
            part = deviation[episode.onset_index:episode.end_index + 1]
        else:
            part = deviation[(run.time >= episode.onset) & (run.time <= episode.onset + window + _TIME_TOLERANCE)]
        peaks.append(float(part.max()))
    values = {"mean": float(np.mean(peaks)) if peaks else None, "max": float(np.max(peaks)) if peaks else None,
              "episodes": len(peaks)}
    reasons = {} if peaks else {"mean": _no_episode_reason(run), "max": _no_episode_reason(run)}
    return SignalValues(values, reasons)


def ftti_violations(run: FaultRun, interval: float, alarm: Optional[np.ndarray] = None,
                    error: Optional[np.ndarray] = None, band: Optional[float] = None,
                    target: float = 0.0) -> SignalValues:
    """Episodes not detected within ``interval`` s of their onset (with ``alarm``), or whose error
    is not back in the band for good within ``interval`` s (with ``error`` and ``band``; an
    episode not recovered by its end counts): the count, and the episodes."""
    late = [False] * len(run.episodes)
    if alarm is not None:
        late = [flag or delay is None for flag, delay in zip(late, detection_times(run, alarm, interval))]
    if error is not None:
        recovered = recovery_times(run, error, float(band), target)
        late = [flag or t is None or t > interval + _TIME_TOLERANCE for flag, t in zip(late, recovered)]
    return SignalValues({"count": int(sum(late)), "episodes": len(late)})


# ------------------------------------------------------------------------------------------ on a result


def _gather(result, names: List[str]) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """Every recorded row of ``names`` (in memory, or read from the run's CSV file)."""
    times, parts = [], {name: [] for name in names}
    for time, data in signal_chunks(result, names):
        times.append(np.asarray(time, dtype=float))
        for name in names:
            parts[name].append(np.asarray(data[name], dtype=float))
    if not times:
        raise MetricUndefined("no recorded point")
    return np.concatenate(times), {name: np.concatenate(parts[name]) for name in names}


def evaluate(definition: Dict[str, Any], result, name: str = "", source: str = "") -> Any:
    """Compute the fault metric ``definition`` on ``result`` (a :class:`~orchestrator.result.Result`).

    Returns a float, or :class:`SignalValues` for the kinds of :data:`FIELDS`.

    Raises
    ------
    MetricUndefined
        No value for this run; ``reason`` says why (e.g. ``"no fault episode"``, a NaN in a signal).
    """
    kind = definition["kind"]
    labels = definition["label"] if isinstance(definition["label"], list) else [definition["label"]]
    reads = [signal for _, signal in _signal_reads(definition)]
    time, data = _gather(result, list(dict.fromkeys(reads)))
    time = _check_time(time)
    healthy = definition.get("healthy")
    active = np.column_stack([label_active(time, data[label], healthy, label) for label in labels])
    run = FaultRun(time, active, definition.get("after"), definition.get("before"))
    alarm_full = None
    if "alarm" in definition:
        alarm_full = alarm_on(time, data[definition["alarm"]], definition.get("threshold"), definition["alarm"])
    alarm = run.cut(alarm_full)

    def signal() -> np.ndarray:
        return run.cut(_finite(definition["signal"], time, data[definition["signal"]]))

    target = float(definition.get("target", 0.0))
    if kind == "detection_delay":
        return detection_delay(run, alarm, definition.get("within"))
    if kind == "missed_detection_rate":
        return missed_detection_rate(run, alarm, definition.get("within"))
    if kind == "false_alarm_rate":
        onsets = np.zeros(time.shape, dtype=bool)
        onsets[alarm_onsets(alarm_full)] = True  # an alarm on since before `after` has no onset in the window
        return false_alarm_rate(run, alarm, definition.get("per", "fraction"), float(definition.get("grace", 0.0)),
                                run.cut(onsets))
    if kind == "isolation_accuracy":
        isolated = run.cut(_finite(definition["isolated"], time, data[definition["isolated"]]))
        return isolation_accuracy(run, isolated, alarm, definition.get("channels"))
    if kind == "recovery_time":
        return recovery_time(run, signal(), float(definition["band"]), target)
    if kind == "fault_transient_peak":
        return fault_transient_peak(run, signal(), target, definition.get("window"))
    if kind == "ftti_violations":
        error = signal() if "signal" in definition else None
        return ftti_violations(run, float(definition["interval"]), alarm, error, definition.get("band"), target)
    raise ScenarioError(f"kind = {kind!r} is not a fault metric kind", source, f"metrics.{name}.kind")
