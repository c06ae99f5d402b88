"""Fault campaigns: many co-simulations over fault scenarios x parameters x seeds.

A campaign file (:mod:`orchestrator.campaign.design`) names a base scenario and a design; this
module runs its runs and writes, into the output folder:

* ``runs.jsonl``: one JSON line per finished run, appended and flushed as runs finish (the
  campaign's memory: a restarted campaign skips the runs recorded there with the same key);
* ``runs.csv`` (and ``runs.parquet`` when pyarrow is installed): the tidy table, one row per run
  sorted by run id: run id, scenario, design values, seed, metrics, status, error, wall time;
* ``summary.txt`` and ``summary.png``: metric statistics and distributions per scenario, with units;
* with a grid or Latin hypercube: per design factor, ``by_factor.csv`` (metric statistics per
  scenario, factor and level: each grid value, or equal-count bins of a sampled range), the same
  in ``summary.txt``, and ``factors.png`` (every metric against every factor, one colour per
  scenario, level means as lines);
* ``timeseries/run_<id>.csv`` when the campaign asks for per-run time series.

Where the runs run (``run_campaign(workers=..., scheduler=...)``):

* ``workers=0``: one after the other in this process;
* ``workers=N`` (default: the number of CPUs): a pool of N processes (``spawn`` start method,
  never threads: pythonfmu FMUs share the interpreter and its GIL);
* ``scheduler="tcp://host:port"`` (or ``client=`` a ``dask.distributed.Client``): a Dask cluster.

In each process, the first run builds the system and its Master once (FMUs unzipped and
instantiated once); later runs reuse those instances with ``fmi2Reset``. Run ids and seeds come
from the design only, so the table is the same however the runs were scheduled. A failing run is
recorded with its status and error, and the campaign goes on; a worker process that dies (e.g.
an FMU that crashes the interpreter) is replaced, the runs it held are retried one by one, and a
run that kills its worker on its own is recorded as ``crashed``.
"""

from __future__ import annotations

import collections
import multiprocessing
import os
import sys
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Union

from .design import Campaign, RunSpec, load_campaign, parse_campaign
from .results import (RunLog, count_by_status, factor_plot, factor_table, latest_records, parquet_available,
                               summary_plot, summary_text, table_rows, write_csv, write_factor_csv, write_parquet)
from .worker import WorkerContext, base_record, clear_cache, run_one, watch_parent
from ..errors import ScenarioError
from ..sim.output_folder import OutputLock, check_folder

__all__ = ["Campaign", "CampaignReport", "load_campaign", "parse_campaign", "run_campaign", "worker_context"]

#: Start method of the local process pool (never fork: the parent may hold loaded FMUs).
START_METHOD = "spawn"


@dataclass
class CampaignReport:
    """What a campaign invocation did and where its results are."""

    name: str
    out: Path
    total: int
    rows: List[Dict[str, Any]] = field(default_factory=list)
    skipped: int = 0  # already recorded before this invocation
    ran: int = 0  # finished in this invocation
    completed: int = 0
    failed: int = 0
    stale: int = 0  # records of an older design, ignored
    torn_lines: int = 0
    interrupted: bool = False
    where: str = ""
    table_csv: Optional[Path] = None
    table_parquet: Optional[Path] = None
    summary_txt: Optional[Path] = None
    summary_png: Optional[Path] = None
    by_factor_csv: Optional[Path] = None
    factors_png: Optional[Path] = None
    summary: str = ""

    @property
    def finished(self) -> bool:
        return len(self.rows) == self.total


def worker_context(campaign: Campaign) -> WorkerContext:
    """The picklable description of ``campaign``'s system that workers build their Master from."""
    import hashlib
    import json

    system = campaign.system
    fmu_paths = {name: str(system.fmu_path(spec).resolve()) for name, spec in system.components.items()}
    fields = dict(scenario_text=campaign.base_text, scenario_source=str(campaign.base_path),
                  base_dir=str(campaign.base_path.parent), experiment=dict(campaign.experiment),
                  fixed=dict(campaign.fixed), fmu_paths=fmu_paths,
                  record=list(system.record) if system.record is not None else None,
                  metrics=campaign.metrics, timeout=campaign.timeout, timeseries=campaign.timeseries,
                  decimation=campaign.decimation)
    key = hashlib.sha256(json.dumps(fields, sort_keys=True, default=str).encode()).hexdigest()[:20]
    return WorkerContext(key=key, **fields)


class _Progress:
    """tqdm bar: runs done (of all), failed count, ETA."""

    def __init__(self, total: int, initial: int, failed: int, label: str, enabled: bool) -> None:
        self.failed = failed
        self.bar = None
        if enabled and _is_terminal(sys.stderr):  # no bar in logs, pipes and CI
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, desc=label, unit="run", file=sys.stderr,
                            dynamic_ncols=True, smoothing=0.1)
            self.bar.set_postfix(failed=failed, refresh=False)

    def update(self, failed: bool) -> None:
        if failed:
            self.failed += 1
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _default_out(campaign: Campaign) -> Path:
    return campaign.output_folder or Path("results") / "campaigns" / campaign.name


def run_campaign(campaign: Union[str, Path, Campaign], out: Optional[Path] = None, workers: Optional[int] = None,
                 scheduler: Optional[str] = None, client: Any = None, progress: bool = True,
                 retry_failed: bool = False, plot: bool = True,
                 on_record: Optional[Callable[[Dict[str, Any]], None]] = None) -> CampaignReport:
    """Run (or resume) a campaign and write its table, summary and plot.

    Parameters
    ----------
    campaign
        A campaign file or a parsed :class:`Campaign`.
    out : Path, optional
        Output folder (default: the campaign's ``output.folder``, else ``results/campaigns/<name>``).
    workers : int, optional
        ``0``: run in this process; ``N``: a pool of N processes (default: the number of CPUs).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); the runs go to its workers.
    client : dask.distributed.Client, optional
        An existing Dask client (instead of ``scheduler``).
    progress : bool
        Show a progress bar (runs done / failed / ETA) on stderr, when stderr is a terminal.
    retry_failed : bool
        Run again the runs recorded as failed (by default a restart skips every recorded run).
    plot : bool
        Write ``summary.png`` (matplotlib; about a second per campaign).
    on_record : callable, optional
        Called with each new record after it is logged (used by tests and tools).

    Raises
    ------
    ScenarioError
        The campaign or its base scenario is invalid (nothing ran).
    OutputError
        The output folder cannot be written, or another process runs a campaign into it.
    KeyboardInterrupt
        After writing the table of the runs finished so far; rerun to resume.
    """
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(Path(campaign))
    out = Path(out) if out is not None else _default_out(campaign)
    check_folder(out)
    with OutputLock(out):  # one campaign process per output folder
        return _run_locked(campaign, out, workers, scheduler, client, progress, retry_failed, plot, on_record)


def _run_locked(campaign: Campaign, out: Path, workers: Optional[int], scheduler: Optional[str], client: Any,
                progress: bool, retry_failed: bool, plot: bool,
                on_record: Optional[Callable[[Dict[str, Any]], None]]) -> CampaignReport:
    """:func:`run_campaign` once its output folder is checked and locked."""
    runs = campaign.runs()
    keys = {run.run_id: run.key for run in runs}
    log = RunLog(out / "runs.jsonl")
    previous = log.read()
    done = latest_records(previous, keys)
    stale = sum(1 for r in previous if r.get("run_id") not in keys or r.get("key") != keys[r["run_id"]])
    if retry_failed:
        done = {i: r for i, r in done.items() if r.get("status") == "completed"}
    todo = [run for run in runs if run.run_id not in done]
    report = CampaignReport(campaign.name, out, len(runs), skipped=len(done), stale=stale, torn_lines=log.torn_lines)
    _, failed_before = count_by_status(done.values())
    bar = _Progress(len(runs), len(done), failed_before, campaign.name, progress and bool(todo))

    def record_finished(record: Dict[str, Any]) -> None:
        series = record.pop("timeseries", None)
        if series is not None:
            series.to_csv(out / "timeseries" / f"run_{record['run_id']:06d}.csv")
        log.append(record)
        done[record["run_id"]] = record
        report.ran += 1
        bar.update(record["status"] != "completed")
        if on_record is not None:
            on_record(record)

    aborted = False
    try:
        if todo:
            context = worker_context(campaign)
            if scheduler is not None or client is not None:
                report.where = _run_dask(context, todo, record_finished, scheduler, client)
            elif workers == 0:
                report.where = "this process"
                try:
                    for run in todo:
                        record_finished(run_one(context, run))
                finally:
                    clear_cache()  # free this process's FMU instances
            else:
                count = workers if workers is not None else (os.cpu_count() or 1)
                if count < 1:
                    raise ScenarioError(f"workers = {count} is not allowed: expected 0 (this process) or more")
                report.where = f"a pool of {min(count, len(todo))} processes"
                _run_pool(context, todo, record_finished, min(count, len(todo)))
    except KeyboardInterrupt:
        report.interrupted = True
        raise
    except BaseException:
        aborted = True  # e.g. no Dask scheduler: write a table only if there is something in it
        raise
    finally:
        bar.close()
        log.close()
        if done or not aborted:
            _finish(campaign, report, done, plot)
    return report


def _finish(campaign: Campaign, report: CampaignReport, done: Dict[int, Dict[str, Any]], plot: bool) -> None:
    """Rebuild the table, summary and plot from the records (also after an interruption)."""
    out = report.out
    out.mkdir(parents=True, exist_ok=True)
    columns = campaign.columns()
    rows = table_rows(done, columns)
    report.rows = rows
    report.completed, report.failed = count_by_status(rows)
    report.table_csv = write_csv(rows, columns, out / "runs.csv")
    report.table_parquet = write_parquet(rows, columns, out / "runs.parquet") if parquet_available() else None
    units = campaign.units()
    factors = [(f, "grid" if f in campaign.grid else "lhs") for f in campaign.factor_columns()]
    report.summary = summary_text(campaign.name, rows, campaign.metric_columns(), report.total, report.table_csv,
                                  units=units, factors=factors)
    if factors:
        report.by_factor_csv = write_factor_csv(factor_table(rows, factors, campaign.metric_columns(), units),
                                                out / "by_factor.csv")
    if report.interrupted:
        report.summary += f"interrupted: rerun the same command to finish the {report.total - len(rows)} runs left\n"
    report.summary_txt = out / "summary.txt"
    report.summary_txt.write_text(report.summary, encoding="utf-8")
    if not plot:
        return
    try:
        report.summary_png = summary_plot(campaign.name, rows, campaign.metric_columns(), out / "summary.png", units)
        if factors:
            report.factors_png = factor_plot(campaign.name, rows, factors, campaign.metric_columns(),
                                             out / "factors.png", units)
    except Exception as exc:  # a plot must never lose the table
        report.summary += f"(summary plot not written: {exc})\n"


# ---------------------------------------------------------------------------------------- local pool


def _crashed(run: RunSpec, context: WorkerContext, message: str) -> Dict[str, Any]:
    record = base_record(run, context.metrics)
    record.update(status="crashed", error=message, worker=None)
    return record


def _run_pool(context: WorkerContext, todo: List[RunSpec], finished: Callable[[Dict[str, Any]], None],
              workers: int) -> None:
    """Run ``todo`` on a pool of ``workers`` spawned processes, at most one run in flight per worker.

    With one run per worker in flight, a dead worker can only have held the runs in flight: they
    are retried one at a time in a new pool, and one that kills its worker alone is recorded as
    crashed.
    """
    method = START_METHOD if START_METHOD in multiprocessing.get_all_start_methods() else None
    mp_context = multiprocessing.get_context(method)
    pending = collections.deque(todo)
    suspects: collections.deque = collections.deque()
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp_context, initializer=watch_parent,
                               initargs=(os.getpid(),))
    in_flight: Dict[Any, RunSpec] = {}
    isolated = False  # the one run in flight is a suspect running alone
    try:
        while pending or suspects or in_flight:
            if suspects:
                if not in_flight:
                    run = suspects.popleft()
                    in_flight[pool.submit(run_one, context, run)] = run
                    isolated = True
            else:
                isolated = False
                while pending and len(in_flight) < workers:
                    run = pending.popleft()
                    in_flight[pool.submit(run_one, context, run)] = run
            completed, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
            broken = False
            for future in completed:
                run = in_flight.pop(future)
                try:
                    finished(future.result())
                except BrokenProcessPool:
                    broken = True
                    if isolated:
                        finished(_crashed(run, context, "the worker process died while running this run "
                                          "(alone, after a first crash with other runs in flight)"))
                    else:
                        suspects.append(run)
            if broken:
                for future, run in list(in_flight.items()):
                    try:
                        finished(future.result())
                    except BrokenProcessPool:
                        suspects.append(run)
                in_flight.clear()
                pool.shutdown(wait=True, cancel_futures=True)
                pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp_context, initializer=watch_parent,
                                           initargs=(os.getpid(),))
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


# ---------------------------------------------------------------------------------------- Dask


def _run_dask(context: WorkerContext, todo: List[RunSpec], finished: Callable[[Dict[str, Any]], None],
              scheduler: Optional[str], client: Any) -> str:
    """Run ``todo`` on a Dask cluster (each worker process keeps its own cached Master)."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise ScenarioError('--scheduler needs Dask: pip install "dask[distributed]" '
                            '(or the campaign extra: pip install -e ".[campaign]")') from None
    own_client = client is None
    if own_client:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as exc:
            raise ScenarioError(f"cannot connect to the Dask scheduler at {scheduler!r}: {exc}") from None
    where = f"the Dask cluster at {client.scheduler.address}"
    futures = {}
    try:
        shared = client.scatter(context, broadcast=True)
        for run in todo:
            future = client.submit(run_one, shared, run, pure=False, key=f"campaign-run-{run.key}-{run.run_id}")
            futures[future] = run
        for future in as_completed(list(futures)):
            run = futures.pop(future)
            try:
                record = future.result()
            except Exception as exc:  # e.g. KilledWorker after the scheduler's retries
                record = _crashed(run, context, f"{type(exc).__name__}: {exc}")
            finished(record)
            future.release()
    except BaseException:
        if futures:
            client.cancel(list(futures))
        raise
    finally:
        if own_client:
            client.close()
    return where
