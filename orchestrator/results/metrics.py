"""Metrics of recorded signals: RMS and peak errors, settling time, constraint violations.

Every function takes numpy arrays (time in s, signals in their own units) and an optional
``after`` time (s) from which the metric is computed.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from ..errors import ScenarioError, did_you_mean

Bound = Union[float, np.ndarray, None]


def _window(time: np.ndarray, after: Optional[float], before: Optional[float] = None) -> np.ndarray:
    mask = np.ones_like(time, dtype=bool)
    if after is not None:
        mask &= time >= after - 1e-12
    if before is not None:
        mask &= time <= before + 1e-12
    return mask


def rms(time: np.ndarray, signal: np.ndarray, after: Optional[float] = None, before: Optional[float] = None) -> float:
    """Root mean square of ``signal`` over the recorded points in ``[after, before]``."""
    mask = _window(time, after, before)
    return float(np.sqrt(np.mean(np.square(signal[mask]))))


def max_abs(time: np.ndarray, signal: np.ndarray, after: Optional[float] = None, before: Optional[float] = None) -> float:
    """Peak ``|signal|`` over ``[after, before]`` (e.g. peak control effort)."""
    mask = _window(time, after, before)
    return float(np.max(np.abs(signal[mask])))


def mean(time: np.ndarray, signal: np.ndarray, after: Optional[float] = None, before: Optional[float] = None) -> float:
    """Mean of ``signal`` over the recorded points in ``[after, before]``."""
    return float(np.mean(signal[_window(time, after, before)]))


def mean_abs(time: np.ndarray, signal: np.ndarray, after: Optional[float] = None, before: Optional[float] = None) -> float:
    """Mean of ``|signal|`` over ``[after, before]``."""
    return float(np.mean(np.abs(signal[_window(time, after, before)])))


def rms_error(time, signal, reference, after=None, before=None) -> float:
    """RMS of ``signal - reference``."""
    return rms(time, np.asarray(signal) - np.asarray(reference), after, before)


def max_error(time, signal, reference, after=None, before=None) -> float:
    """Peak ``|signal - reference|``."""
    return max_abs(time, np.asarray(signal) - np.asarray(reference), after, before)


def settling_time(time: np.ndarray, signal: np.ndarray, band: float, target: float = 0.0) -> float:
    """First time after which ``|signal - target| <= band`` holds until the end (s); ``inf`` if never."""
    outside = np.flatnonzero(np.abs(np.asarray(signal) - target) > band)
    if outside.size == 0:
        return float(time[0])
    if outside[-1] == len(time) - 1:
        return float("inf")
    return float(time[outside[-1] + 1])


def violations(time: np.ndarray, signal: np.ndarray, lower: Bound = None, upper: Bound = None) -> Dict[str, Any]:
    """Constraint check ``lower <= signal <= upper`` (bounds: numbers or arrays like the signal).

    Returns the number of violating points, the first violation time (s, or None) and the worst
    excess beyond a bound.
    """
    signal = np.asarray(signal)
    excess = np.zeros_like(signal)
    if upper is not None:
        excess = np.maximum(excess, signal - upper)
    if lower is not None:
        excess = np.maximum(excess, np.asarray(lower) - signal)
    bad = np.flatnonzero(excess > 0)
    return {"count": int(bad.size), "first_time": float(time[bad[0]]) if bad.size else None,
            "worst_excess": float(excess.max()) if bad.size else 0.0}


KINDS = ("rms", "max_abs", "mean", "mean_abs", "rms_error", "max_error", "mean_abs_error", "settling_time",
         "violations")
_WINDOW = {"after", "before"}
#: Keys each kind needs, and the ones it may have.
REQUIRED_KEYS = {kind: {"signal"} for kind in KINDS}
REQUIRED_KEYS.update({kind: {"signal", "reference"} for kind in ("rms_error", "max_error", "mean_abs_error")})
OPTIONAL_KEYS = {kind: set(_WINDOW) for kind in KINDS}
OPTIONAL_KEYS["settling_time"] = {"band", "band_fraction", "band_floor", "target"}
OPTIONAL_KEYS["violations"] = {"lower", "upper"} | _WINDOW


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def check_definition(name: str, definition: Any, source: str = "") -> List[Tuple[str, str]]:
    """Check one ``[metrics]`` entry before anything runs; return ``(entry, signal)`` it reads.

    Raises :class:`ScenarioError` naming ``metrics.<name>`` and what is allowed.
    """
    entry = f"metrics.{name}"
    if not isinstance(definition, dict):
        raise ScenarioError("expected a table { kind = ..., signal = ... }", source, entry)
    kind = definition.get("kind")
    if kind not in KINDS:
        raise ScenarioError(f"kind = {kind!r} is not allowed: expected one of {', '.join(KINDS)}", source,
                            f"{entry}.kind")
    allowed = REQUIRED_KEYS[kind] | OPTIONAL_KEYS[kind] | {"kind"}
    for key in definition:
        if key not in allowed:
            raise ScenarioError(f"unknown key {key!r}{did_you_mean(key, allowed)}; a {kind} metric takes {', '.join(sorted(allowed))}",
                                source, f"{entry}.{key}")
    for key in sorted(REQUIRED_KEYS[kind]):
        if key not in definition:
            raise ScenarioError(f"a {kind} metric needs {key} = 'component.output'", source, f"{entry}.{key}")
    for key in ("after", "before", "band", "band_fraction", "band_floor", "target"):
        if key in definition and not _is_number(definition[key]):
            raise ScenarioError(f"{key} = {definition[key]!r} is not allowed: expected a finite number", source,
                                f"{entry}.{key}")
    if kind == "settling_time":
        if "band" not in definition and "band_fraction" not in definition:
            raise ScenarioError("a settling_time metric needs band = <number> or band_fraction = <number> (of the "
                                "peak |signal - target|, optionally with band_floor)", source, f"{entry}.band")
        for key in ("band", "band_fraction"):
            if key in definition and not definition[key] > 0:
                raise ScenarioError(f"{key} = {definition[key]!r} is not allowed: expected a number > 0", source,
                                    f"{entry}.{key}")
    if kind == "violations" and "lower" not in definition and "upper" not in definition:
        raise ScenarioError("a violations metric needs lower and/or upper (a number or 'component.output')",
                            source, entry)
    reads = []
    for key in ("signal", "reference", "lower", "upper"):
        value = definition.get(key)
        if value is None or (key in ("lower", "upper") and _is_number(value)):
            continue
        if not isinstance(value, str) or "." not in value:
            raise ScenarioError(f"{key} = {value!r} is not allowed: expected 'component.output'", source,
                                f"{entry}.{key}")
        reads.append((f"{entry}.{key}", value))
    return reads


class MetricUndefined(Exception):
    """A metric has no value for this run; ``reason`` says why (written with a null value)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def check_window(name: str, definition: Dict[str, Any], start: float, stop: float, source: str = "") -> None:
    """Check a metric's ``after``/``before`` window against the experiment ``[start, stop]`` (s).

    Raises :class:`ScenarioError` naming ``metrics.<name>`` if the window is empty or lies
    outside the experiment (the metric could have no value).
    """
    entry = f"metrics.{name}"
    after, before = definition.get("after"), definition.get("before")
    if after is not None and after > stop + 1e-12:
        raise ScenarioError(f"after = {after!r} s lies past the stop time {stop:g} s: the metric would have no "
                            f"recorded point; allowed: after <= {stop:g} s", source, f"{entry}.after")
    if before is not None and before < start - 1e-12:
        raise ScenarioError(f"before = {before!r} s lies before the start time {start:g} s: the metric would have "
                            f"no recorded point; allowed: before >= {start:g} s", source, f"{entry}.before")
    if after is not None and before is not None and after > before:
        raise ScenarioError(f"after = {after!r} s is later than before = {before!r} s: the window is empty",
                            source, entry)


#: Rows read at once when a metric is computed from a CSV file.
CSV_CHUNK_ROWS = 65536


def _csv_chunks(path, names: List[str]):
    """``(time, {name: values})`` blocks of the CSV ``path`` (only the columns ``names``), in order;
    a last line without newline (a killed writer) is left out."""
    with open(path) as stream:
        header = [h.strip().strip('"') for h in stream.readline().strip().split(",")]
        missing = [n for n in names if n not in header]
        if missing:
            raise MetricUndefined(f"{', '.join(missing)} not in {path}")
        columns = [0] + [header.index(n) for n in names]
        lines: List[str] = []
        for line in stream:
            if not line.endswith("\n"):
                break
            lines.append(line)
            if len(lines) >= CSV_CHUNK_ROWS:
                yield _parse_chunk(lines, columns, names)
                lines = []
        if lines:
            yield _parse_chunk(lines, columns, names)


def _parse_chunk(lines: List[str], columns: List[int], names: List[str]):
    data = np.loadtxt(lines, delimiter=",", usecols=columns, ndmin=2)
    return data[:, 0], {name: data[:, i + 1] for i, name in enumerate(names)}


def _reads(definition: Dict[str, Any]) -> List[str]:
    return [definition[k] for k in ("signal", "reference", "lower", "upper")
            if isinstance(definition.get(k), str)]


def _chunks(result, names: List[str]):
    """The data a metric reads: the result in memory (one block) when it holds every recorded
    row, else the run's CSV file read block by block (exact: the CSV holds every row)."""
    every = int(result.info.get("in_memory_every", 1) or 1)
    path = getattr(result, "csv_path", None)
    if every > 1:
        if path is None:
            raise MetricUndefined("the result in memory holds every "
                                  f"{every}th row only and no CSV file of the run is known")
        yield from _csv_chunks(path, names)
        return
    for name in names:
        if name not in result.signals:
            raise MetricUndefined(f"{name} is not a recorded signal")
    yield result.time, {name: result[name] for name in names}


def _no_points(after, before, result) -> MetricUndefined:
    window = f"[{'start' if after is None else f'{after:g}'}, {'stop' if before is None else f'{before:g}'}] s"
    stop = result.info.get("stop")
    if after is not None and stop is not None and after > stop + 1e-12:
        return MetricUndefined(f"no recorded point in {window}: this run stops at {stop:g} s (e.g. a shorter "
                               f"--stop than the scenario's)")
    status = result.info.get("status", "completed")
    why = "" if status == "completed" else f" (the run ended early, status {status})"
    return MetricUndefined(f"no recorded point in {window}{why}")


def evaluate(definition: Dict[str, Any], result, name: str = "", source: str = "") -> Any:
    """Compute the metric ``definition`` (a scenario's ``[metrics]`` entry) on ``result``.

    Every recorded row counts: when the result in memory is thinned out (a long streamed run,
    ``result.info["in_memory_every"] > 1``), the run's CSV file is read block by block.

    Raises
    ------
    MetricUndefined
        The metric has no value for this run (no recorded point in its window, a settling
        time that is never reached, a non-finite value); ``reason`` says why.
    ScenarioError
        The definition itself is invalid.
    """
    entry = f"metrics.{name}"
    kind = definition.get("kind")
    if kind not in KINDS:
        raise ScenarioError(f"kind = {kind!r} is not allowed: expected one of {', '.join(KINDS)}", source, entry)
    if "signal" not in definition:
        raise ScenarioError("the metric needs signal = 'component.variable'", source, entry)
    if kind in ("rms_error", "max_error", "mean_abs_error") and "reference" not in definition:
        raise ScenarioError("the metric needs reference = 'component.variable'", source, entry)
    names = list(dict.fromkeys(_reads(definition)))
    after, before = definition.get("after"), definition.get("before")

    def values(time, data, key):
        bound = definition.get(key)
        return data[bound] if isinstance(bound, str) else (None if bound is None else float(bound))

    if kind == "settling_time":
        if "band" not in definition and "band_fraction" not in definition:
            raise ScenarioError("a settling_time metric needs band = <number> or band_fraction = <number> "
                                "(of the peak |signal - target|, optionally with band_floor)", source, entry)
        value = _settling(definition, lambda: _chunks(result, names))
    elif kind == "violations":
        count, first, worst = 0, None, 0.0
        for time, data in _chunks(result, names):
            mask = _window(time, after, before)
            pick = lambda b: b[mask] if isinstance(b, np.ndarray) else b
            part = violations(time[mask], data[definition["signal"]][mask], pick(values(time, data, "lower")),
                              pick(values(time, data, "upper")))
            if part["count"]:
                if first is None:
                    first = part["first_time"]
                worst = max(worst, part["worst_excess"])
            count += part["count"]
        return {"count": count, "first_time": first, "worst_excess": worst}
    else:
        total, points, peak = 0.0, 0, None
        for time, data in _chunks(result, names):
            mask = _window(time, after, before)
            x = np.asarray(data[definition["signal"]])[mask]
            if kind in ("rms_error", "max_error", "mean_abs_error"):
                x = x - np.asarray(data[definition["reference"]])[mask]
            if not x.size:
                continue
            points += x.size
            if kind in ("rms", "rms_error"):
                total += float(np.sum(np.square(x)))
            elif kind in ("max_abs", "max_error"):
                part = float(np.max(np.abs(x)))
                peak = part if peak is None or part > peak or np.isnan(part) else peak
            elif kind == "mean":
                total += float(np.sum(x))
            else:  # mean_abs, mean_abs_error
                total += float(np.sum(np.abs(x)))
        if not points:
            raise _no_points(after, before, result)
        if kind in ("rms", "rms_error"):
            value = float(np.sqrt(total / points))
        elif kind in ("max_abs", "max_error"):
            value = peak
        else:
            value = total / points
    if isinstance(value, float) and not np.isfinite(value):
        raise MetricUndefined(f"the value is {value} (the signal has non-finite values)")
    return value


def _settling(definition: Dict[str, Any], chunks) -> float:
    """Settling time over every recorded row (one pass; two with ``band_fraction``)."""
    signal, target = definition["signal"], float(definition.get("target", 0.0))
    if "band" in definition:
        band = float(definition["band"])
    else:  # a band relative to the run's own peak deviation
        peak = None
        for _, data in chunks():
            if len(data[signal]):
                part = float(np.max(np.abs(data[signal] - target)))
                peak = part if peak is None else max(peak, part)
        if peak is None:
            raise MetricUndefined("no recorded point")
        band = max(float(definition["band_fraction"]) * peak, float(definition.get("band_floor", 0.0)))
    first_time, candidate, pending = None, None, False
    for time, data in chunks():
        if not len(time):
            continue
        if first_time is None:
            first_time = float(time[0])
        if pending:
            candidate, pending = float(time[0]), False
        outside = np.flatnonzero(np.abs(np.asarray(data[signal]) - target) > band)
        if outside.size:
            if outside[-1] == len(time) - 1:
                candidate, pending = None, True
            else:
                candidate = float(time[outside[-1] + 1])
    if first_time is None:
        raise MetricUndefined("no recorded point")
    if pending:
        raise MetricUndefined(f"the signal is still outside the band of {band:g} around {target:g} at the last "
                              f"recorded point: it never settles in this run")
    return first_time if candidate is None else candidate


def evaluate_all(definitions: Dict[str, Dict[str, Any]], result, source: str = "") -> Tuple[Dict[str, Any],
                                                                                           Dict[str, str]]:
    """Every metric of ``definitions`` on ``result``: ``(values, reasons)``, where a metric without
    a value is None in ``values`` and its reason is in ``reasons``."""
    values: Dict[str, Any] = {}
    reasons: Dict[str, str] = {}
    for name, definition in definitions.items():
        try:
            values[name] = evaluate(definition, result, name, source)
        except MetricUndefined as exc:
            values[name], reasons[name] = None, exc.reason
    return values, reasons


def metric_units(name: str, definition: Dict[str, Any], signal_unit) -> Dict[str, str]:
    """The unit of each value a metric gives, ``{column: unit}``.

    ``signal_unit("comp.var")`` returns a signal's unit (from the FMU's modelDescription). Errors,
    peaks, means and RMS values have the unit of their signal; a settling time is in s; a
    ``violations`` metric gives ``NAME.count`` (points, no unit), ``NAME.first_time`` (s) and
    ``NAME.worst_excess`` (the signal's unit).
    """
    kind = definition.get("kind")
    unit = signal_unit(definition["signal"]) if isinstance(definition.get("signal"), str) else ""
    if kind == "settling_time":
        return {name: "s"}
    if kind == "violations":
        return {f"{name}.count": "", f"{name}.first_time": "s", f"{name}.worst_excess": unit}
    return {name: unit}
