"""The worker side of a campaign: one Master per base scenario and process, reused for every run.

:func:`run_one` runs in a pool process, a Dask worker or the campaign's own process. The first
run of a campaign in a process builds the system and its :class:`~orchestrator.sim.master.Master`
(FMUs unzipped and instantiated once); every later run sets its parameters on the system's
component specs and calls ``master.run()``, which ``fmi2Reset``\\ s the instances. A run that
fails closes its master (an FMU after fmi2Error/fmi2Fatal may not be reusable), so the next run
in that process builds a fresh one. Runs never raise: a failure is returned as a record.
"""

from __future__ import annotations

import atexit
import os
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional

from .design import VIOLATION_FIELDS, RunSpec

#: Masters kept per process (least recently used ones are closed beyond this).
MAX_CACHED_MASTERS = 4


@dataclass(frozen=True)
class WorkerContext:
    """Everything a worker needs to build the campaign's system (picklable, small)."""

    key: str
    scenario_text: str
    scenario_source: str
    base_dir: str
    experiment: Dict[str, Any]
    fixed: Dict[str, Any]
    fmu_paths: Dict[str, str]
    record: Optional[List[str]]
    metrics: Dict[str, Dict[str, Any]]
    timeout: Optional[float]
    timeseries: Any
    decimation: int


class _Entry:
    """A master with its system, the specs' baseline values and a count of the runs it served."""

    counter = 0

    def __init__(self, context: WorkerContext) -> None:
        from ..sim.master import Master
        from ..sim.run import apply_overrides
        from ..sim.scenario import parse_scenario

        system = parse_scenario(context.scenario_text, context.scenario_source, Path(context.base_dir))
        for key, value in context.experiment.items():
            setattr(system, key, value)
        for name, path in context.fmu_paths.items():
            system.components[name].fmu = path  # resolved once by the campaign: no builds in workers
        apply_overrides(system, context.fixed)
        system.record = list(context.record) if context.record is not None else None
        system.metrics = {}  # the campaign computes its own metrics (context.metrics) on each result
        system.figures = []  # no figures per run (and they may draw signals the campaign does not record)
        system.validate()
        self.system = system
        self.baseline = {name: (dict(spec.parameters), dict(spec.start)) for name, spec in system.components.items()}
        self.master = Master(system)
        _Entry.counter += 1
        self.instance = f"{socket.gethostname()}:{os.getpid()}:{_Entry.counter}"
        self.runs = 0
        self.busy = False
        self.last_used = time.monotonic()

    def prepare(self, overrides: Dict[str, Any]) -> None:
        from ..sim.run import apply_overrides

        for name, spec in self.system.components.items():
            parameters, start = self.baseline[name]
            spec.parameters = dict(parameters)
            spec.start = dict(start)
        apply_overrides(self.system, overrides)

    def close(self) -> None:
        try:
            self.master.close()
        except Exception:
            pass


_CACHE: Dict[str, List[_Entry]] = {}
_LOCK = threading.Lock()


def _acquire(context: WorkerContext) -> _Entry:
    """A free cached master for ``context`` (threads of one process never share one)."""
    with _LOCK:
        for entry in _CACHE.get(context.key, []):
            if not entry.busy:
                entry.busy = True
                return entry
    entry = _Entry(context)
    entry.busy = True
    with _LOCK:
        _CACHE.setdefault(context.key, []).append(entry)
        everything = [e for entries in _CACHE.values() for e in entries if not e.busy]
        excess = len(everything) + 1 - MAX_CACHED_MASTERS
        for old in sorted(everything, key=lambda e: e.last_used)[:max(0, excess)]:
            _CACHE[_key_of(old)].remove(old)
            old.close()
    return entry


def _key_of(entry: _Entry) -> str:
    for key, entries in _CACHE.items():
        if entry in entries:
            return key
    raise KeyError(entry)


def _release(context: WorkerContext, entry: _Entry, keep: bool) -> None:
    with _LOCK:
        entry.busy = False
        entry.last_used = time.monotonic()
        if not keep:
            entries = _CACHE.get(context.key, [])
            if entry in entries:
                entries.remove(entry)
    if not keep:
        entry.close()


def _close_cached_masters_at_exit() -> None:
    clear_cache()


atexit.register(_close_cached_masters_at_exit)  # free FMU libraries before the interpreter finalizes


def clear_cache() -> None:
    """Close every cached master of this process."""
    with _LOCK:
        entries = [e for entries in _CACHE.values() for e in entries]
        _CACHE.clear()
    for entry in entries:
        entry.close()


def _number(value: Any) -> Any:
    if value is None or isinstance(value, (bool, int, str)):
        return value
    return float(value)


def compute_metrics(metrics: Dict[str, Dict[str, Any]], result, source: str) -> Dict[str, Any]:
    """The flat metric values of one completed run (``violations`` give three columns)."""
    from ..results.metrics import MetricUndefined, evaluate

    values: Dict[str, Any] = {}
    for name, definition in metrics.items():
        try:
            value = evaluate(definition, result, name, source)
        except MetricUndefined:  # no value for this run (e.g. never settles): an empty cell
            value = ({f: None for f in VIOLATION_FIELDS} if definition.get("kind") == "violations" else None)
        if isinstance(value, dict):
            for field_name in VIOLATION_FIELDS:
                values[f"{name}.{field_name}"] = _number(value[field_name])
        else:
            values[name] = _number(value)
    return values


def empty_metrics(metrics: Dict[str, Dict[str, Any]]) -> Dict[str, Any]:
    """Metric columns of a failed run: all None."""
    values: Dict[str, Any] = {}
    for name, definition in metrics.items():
        if definition.get("kind") == "violations":
            values.update({f"{name}.{f}": None for f in VIOLATION_FIELDS})
        else:
            values[name] = None
    return values


def base_record(run: RunSpec, metrics: Dict[str, Dict[str, Any]]) -> Dict[str, Any]:
    """The record of ``run`` before it ran (metrics None, status unknown)."""
    return {"run_id": run.run_id, "key": run.key, "scenario": run.scenario, "seed": run.seed,
            "design": dict(run.design), "metrics": empty_metrics(metrics), "status": "error", "error": None,
            "wall_time": 0.0, "worker": f"{socket.gethostname()}:{os.getpid()}", "instance": None,
            "instance_run": 0}


def run_one(context: WorkerContext, run: RunSpec) -> Dict[str, Any]:
    """Run ``run`` on this process's master for ``context``; return its record (never raises).

    The record: ``run_id``, ``key``, ``scenario``, ``seed``, ``design``, ``metrics`` (flat; None
    for a failed run), ``status`` (``completed``, ``fmu_error``, ``non_finite``, ``timeout``,
    ``algebraic_loop``, ``refused`` (the FMU refused a value), ``load_error``, ``metric_error``,
    ``error``), ``error`` (the message), ``wall_time`` (s), ``worker`` (host:pid), ``instance``
    (the master that ran it) and ``instance_run`` (how many runs that master has served, this
    one included), and ``timeseries`` (a small :class:`Result`, only when asked for).
    """
    from ..errors import ScenarioError, SimulationError

    started = time.perf_counter()
    record = base_record(run, context.metrics)
    try:
        entry = _acquire(context)
    except Exception as exc:  # the system cannot be built here (missing FMU, bad file, ...)
        record.update(status="load_error", error=f"{type(exc).__name__}: {exc}",
                      wall_time=time.perf_counter() - started)
        return record
    keep = False
    try:
        entry.prepare(run.overrides)
        entry.runs += 1
        record.update(instance=entry.instance, instance_run=entry.runs)
        try:
            result = entry.master.run(timeout=context.timeout)
        except SimulationError as error:
            status = error.result.info.get("status") if error.result is not None else None
            record.update(status=status or getattr(error, "reason", "error"), error=str(error))
        except ScenarioError as error:
            record.update(status="refused", error=str(error))
        else:
            keep = True
            try:
                record["metrics"] = compute_metrics(context.metrics, result, context.scenario_source)
                record["status"] = result.info.get("status", "completed")  # or "terminated" (by an FMU)
                if record["status"] == "terminated":
                    record["error"] = result.info.get("message")
            except Exception as exc:
                record.update(status="metric_error", error=f"{type(exc).__name__}: {exc}")
            if context.timeseries:
                record["timeseries"] = _decimated(result, context.timeseries, context.decimation)
    except Exception as exc:  # anything else: report it, drop the master
        keep = False
        record.update(status="error", error=f"{type(exc).__name__}: {exc}")
    finally:
        _release(context, entry, keep)
    record["wall_time"] = time.perf_counter() - started
    return record


def _decimated(result, signals: Any, decimation: int):
    from ..results.result import Result

    names = result.signals if signals is True else list(signals)
    return Result(result.time[::decimation], {n: result[n][::decimation] for n in names},
                  units={n: result.units.get(n, "") for n in names})


def watch_parent(parent_pid: int, interval: float = 1.0) -> None:
    """Pool initializer: exit this worker when the campaign process is gone (killed)."""

    def watch() -> None:
        while True:
            time.sleep(interval)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="campaign-parent-watch", daemon=True).start()
