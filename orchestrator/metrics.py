"""Metrics of recorded signals: RMS and peak errors, settling time, constraint violations.

Every function takes numpy arrays (time in s, signals in their own units) and an optional
``after`` time (s) from which the metric is computed.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from .errors import ScenarioError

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
    import difflib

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
            close = difflib.get_close_matches(key, list(allowed), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ScenarioError(f"unknown key {key!r}{hint}; a {kind} metric takes {', '.join(sorted(allowed))}",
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


def evaluate(definition: Dict[str, Any], result, name: str = "", source: str = "") -> Any:
    """Compute the metric ``definition`` (a scenario's ``[metrics]`` entry) on ``result``."""
    entry = f"metrics.{name}"
    kind = definition.get("kind")
    if kind not in KINDS:
        raise ScenarioError(f"kind = {kind!r} is not allowed: expected one of {', '.join(KINDS)}", source, entry)

    def signal(key: str, required: bool = True):
        value = definition.get(key)
        if value is None:
            if required:
                raise ScenarioError(f"the metric needs {key} = 'component.variable'", source, entry)
            return None
        if isinstance(value, (int, float)):
            return float(value)
        if value not in result.signals:
            raise ScenarioError(f"{key} = {value!r} is not a recorded signal", source, entry)
        return result[value]

    time = result.time
    after, before = definition.get("after"), definition.get("before")
    if kind == "rms":
        return rms(time, signal("signal"), after, before)
    if kind == "max_abs":
        return max_abs(time, signal("signal"), after, before)
    if kind == "mean":
        return mean(time, signal("signal"), after, before)
    if kind == "mean_abs":
        return mean_abs(time, signal("signal"), after, before)
    if kind == "mean_abs_error":
        return mean_abs(time, np.asarray(signal("signal")) - np.asarray(signal("reference")), after, before)
    if kind in ("rms_error", "max_error"):
        function = rms_error if kind == "rms_error" else max_error
        return function(time, signal("signal"), signal("reference"), after, before)
    if kind == "settling_time":
        values, target = signal("signal"), float(definition.get("target", 0.0))
        if "band" in definition:
            band = float(definition["band"])
        elif "band_fraction" in definition:  # a band relative to the run's own peak deviation
            band = max(float(definition["band_fraction"]) * float(np.max(np.abs(values - target))),
                       float(definition.get("band_floor", 0.0)))
        else:
            raise ScenarioError("a settling_time metric needs band = <number> or band_fraction = <number> "
                                "(of the peak |signal - target|, optionally with band_floor)", source, entry)
        return settling_time(time, values, band, target)
    mask = _window(time, after, before)
    lower, upper = signal("lower", False), signal("upper", False)
    pick = lambda b: b[mask] if isinstance(b, np.ndarray) else b
    return violations(time[mask], signal("signal")[mask], pick(lower), pick(upper))


def evaluate_all(definitions: Dict[str, Dict[str, Any]], result, source: str = "") -> Dict[str, Any]:
    """Every metric of a system's ``[metrics]`` on ``result`` (also a partial one).

    A definition error raises :class:`ScenarioError`; a metric that cannot be computed on this
    result (e.g. ``after`` beyond the last point of a run that stopped early) gets the string
    ``"not computed: <reason>"``.
    """
    import warnings

    values: Dict[str, Any] = {}
    for name, definition in definitions.items():
        after, before = definition.get("after"), definition.get("before")
        if not _window(np.asarray(result.time), after, before).any():
            window = " and ".join(w for w in (f"after {after:g} s" if after is not None else "",
                                              f"before {before:g} s" if before is not None else "") if w)
            values[name] = f"not computed: no recorded point {window or 'at all'}"
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                values[name] = evaluate(definition, result, name, source)
        except ScenarioError:
            raise
        except Exception as exc:  # a metric on a partial run may have nothing to work on
            values[name] = f"not computed: {exc}"
    return values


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
