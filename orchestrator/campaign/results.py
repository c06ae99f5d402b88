"""Campaign results: the append-only run log, the tidy table, the text summary and the plot.

The log ``runs.jsonl`` holds one JSON line per finished run, written and flushed by the campaign
process as each run finishes; the table (``runs.csv``, and ``runs.parquet`` when pyarrow is
installed) is rebuilt from it, one row per run sorted by run id. A restarted campaign skips the
runs whose record is in the log with the same key (a torn last line from a killed process is
ignored).
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

#: Statuses of a run that counts as done and successful.
COMPLETED = "completed"


class RunLog:
    """The append-only JSON-lines log of finished runs (one writer: the campaign process)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._stream = None
        self.torn_lines = 0

    def read(self) -> List[Dict[str, Any]]:
        """Every complete record in file order (lines that do not parse are counted and skipped)."""
        records: List[Dict[str, Any]] = []
        self.torn_lines = 0
        if not self.path.exists():
            return records
        with open(self.path, encoding="utf-8") as stream:
            for line in stream:
                line = line.strip()
                if not line:
                    continue
                try:
                    record = json.loads(line)
                except json.JSONDecodeError:
                    self.torn_lines += 1
                    continue
                if isinstance(record, dict) and "run_id" in record and "key" in record:
                    records.append(record)
                else:
                    self.torn_lines += 1
        return records

    def open(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        needs_newline = False
        if self.path.exists() and self.path.stat().st_size:
            with open(self.path, "rb") as stream:
                stream.seek(-1, os.SEEK_END)
                needs_newline = stream.read(1) != b"\n"
        self._stream = open(self.path, "a", encoding="utf-8")
        if needs_newline:  # a torn line from a killed run: end it so the next record stands alone
            self._stream.write("\n")

    def append(self, record: Dict[str, Any]) -> None:
        """Write one record as one line and flush it (it survives a kill of this process)."""
        if self._stream is None:
            self.open()
        self._stream.write(json.dumps(record, default=_jsonable) + "\n")
        self._stream.flush()

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()
            self._stream = None


def _jsonable(value: Any) -> Any:
    if hasattr(value, "item"):
        return value.item()
    return str(value)


def latest_records(records: Iterable[Dict[str, Any]], keys: Dict[int, str]) -> Dict[int, Dict[str, Any]]:
    """The last record of each run id whose key matches the current design (``keys``)."""
    latest: Dict[int, Dict[str, Any]] = {}
    for record in records:
        run_id = record.get("run_id")
        if run_id in keys and record.get("key") == keys[run_id]:
            latest[run_id] = record
    return latest


def table_rows(records: Dict[int, Dict[str, Any]], columns: Sequence[str]) -> List[Dict[str, Any]]:
    """One flat row per run (sorted by run id) with exactly ``columns``."""
    rows = []
    for run_id in sorted(records):
        record = records[run_id]
        flat = {"run_id": record["run_id"], "scenario": record["scenario"], "seed": record.get("seed"),
                "status": record["status"], "error": record.get("error") or None, "wall_time": record.get("wall_time")}
        flat.update(record.get("design", {}))
        flat.update(record.get("metrics", {}))
        rows.append({c: flat.get(c) for c in columns})
    return rows


def _csv_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # shortest text that reads back as the same double
    return str(value)


def write_csv(rows: List[Dict[str, Any]], columns: Sequence[str], path: Path) -> Path:
    """The table as CSV (floats written so they read back bit for bit; None as an empty field)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(".csv.tmp")
    with open(temporary, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_csv_text(row[c]) for c in columns])
    os.replace(temporary, path)
    return path


def read_csv(path: Path) -> List[Dict[str, Any]]:
    """Read a table written by :func:`write_csv` (numbers parsed; empty fields are None)."""
    def parse(text: str) -> Any:
        if text == "":
            return None
        for kind in (int, float):
            try:
                return kind(text)
            except ValueError:
                pass
        return {"true": True, "false": False}.get(text, text)

    with open(path, newline="", encoding="utf-8") as stream:
        reader = csv.DictReader(stream)
        return [{k: (parse(v) if k not in ("scenario", "status", "error") else (v or None)) for k, v in row.items()}
                for row in reader]


def parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def write_parquet(rows: List[Dict[str, Any]], columns: Sequence[str], path: Path) -> Optional[Path]:
    """The table as Parquet, if pyarrow is installed (else None)."""
    if not parquet_available():
        return None
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = {}
    for column in columns:
        values = [row[column] for row in rows]
        kinds = {type(v) for v in values if v is not None}
        if kinds <= {int, float} and float in kinds:  # a metric: ints and floats together are doubles
            values = [None if v is None else float(v) for v in values]
        elif len(kinds) > 1:
            values = [None if v is None else _csv_text(v) for v in values]
        arrays[column] = pa.array(values)
    path = Path(path)
    temporary = path.with_suffix(".parquet.tmp")
    pq.write_table(pa.table(arrays), temporary)
    os.replace(temporary, path)
    return path


# ---------------------------------------------------------------------------------------- summary


def _numeric(values: Iterable[Any]) -> List[float]:
    return [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)]


def _plotted_metrics(metric_columns: Sequence[str]) -> List[str]:
    return [c for c in metric_columns if not c.endswith(".first_time")]


def _with_unit(name: str, units: Optional[Dict[str, str]]) -> str:
    unit = (units or {}).get(name, "")
    return f"{name} [{unit}]" if unit else name


def summary_text(name: str, rows: List[Dict[str, Any]], metric_columns: Sequence[str], total: int,
                 out: Path, max_failures: int = 10, units: Optional[Dict[str, str]] = None,
                 factors: Optional[Sequence[Tuple[str, str]]] = None) -> str:
    """A short text summary: counts by status, metric statistics per scenario and per level of each
    design factor (``factors``: ``(column, "grid" | "lhs")``), the failed runs; units in brackets."""
    import numpy as np

    completed = [r for r in rows if r["status"] == COMPLETED]
    failed = [r for r in rows if r["status"] != COMPLETED]
    lines = [f"campaign {name}: {len(rows)} of {total} runs done: {len(completed)} completed, {len(failed)} failed "
             f"(table in {out})"]
    statuses: Dict[str, int] = {}
    for row in rows:
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
    if failed:
        lines.append("  statuses: " + ", ".join(f"{s} {n}" for s, n in sorted(statuses.items())))
    scenarios: List[str] = []
    for row in rows:
        if row["scenario"] not in scenarios:
            scenarios.append(row["scenario"])
    width = max([len(_with_unit(c, units)) for c in metric_columns] + [6])
    for scenario in scenarios:
        members = [r for r in rows if r["scenario"] == scenario]
        good = [r for r in members if r["status"] == COMPLETED]
        lines.append(f"scenario {scenario}: {len(members)} runs, {len(members) - len(good)} failed")
        if not good:
            continue
        lines.append(f"  {'metric':<{width}}  {'mean':>11} {'std':>11} {'min':>11} {'median':>11} {'max':>11}")
        for column in metric_columns:
            values = _numeric(r[column] for r in good)
            infinite = sum(1 for r in good if isinstance(r[column], float) and math.isinf(r[column]))
            label = _with_unit(column, units)
            if not values:
                note = f"  ({infinite} inf)" if infinite else "  (no finite value)"
                lines.append(f"  {label:<{width}}  {'':>11}{note}")
                continue
            a = np.array(values)
            note = f"  ({infinite} inf left out)" if infinite else ""
            lines.append(f"  {label:<{width}}  {a.mean():11.5g} {a.std(ddof=1) if a.size > 1 else 0.0:11.5g} "
                         f"{a.min():11.5g} {np.median(a):11.5g} {a.max():11.5g}{note}")
    if factors:
        lines += factor_text(factor_table(rows, factors, metric_columns, units), units)
    if failed:
        lines.append("failed runs:")
        for row in failed[:max_failures]:
            seed = f", seed {row['seed']}" if row.get("seed") is not None else ""
            message = str(row.get("error") or "").splitlines()[0] if row.get("error") else ""
            lines.append(f"  run {row['run_id']} (scenario {row['scenario']}{seed}): {row['status']}: "
                         f"{message[:300]}")
        if len(failed) > max_failures:
            lines.append(f"  ... and {len(failed) - max_failures} more (see the table)")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------- design factors
#: Bins of a Latin hypercube factor in the summaries (equal counts of runs).
LHS_BINS = 5
FACTOR_COLUMNS = ("scenario", "factor", "kind", "level", "low", "high", "metric", "unit", "n", "mean", "std", "min",
                  "median", "max")


def _scenarios(rows: Iterable[Dict[str, Any]]) -> List[str]:
    names: List[str] = []
    for row in rows:
        if row["scenario"] not in names:
            names.append(row["scenario"])
    return names


def factor_levels(rows: List[Dict[str, Any]], factor: str, kind: str) -> List[Tuple[str, float, float, List[Dict]]]:
    """The levels of a design factor over ``rows``: ``(label, low, high, members)``.

    A grid factor has one level per value (in increasing order); a Latin hypercube factor has up to
    :data:`LHS_BINS` bins of equal counts, ``[low, high)`` (the last one closed).
    """
    values = [r[factor] for r in rows if isinstance(r.get(factor), (int, float)) and not isinstance(r[factor], bool)]
    if kind == "grid" or not values:
        levels = []
        distinct = list(dict.fromkeys(r.get(factor) for r in rows))
        numbers = sorted(v for v in distinct if isinstance(v, (int, float)) and not isinstance(v, bool))
        for value in numbers + [v for v in distinct if not any(v is n for n in numbers)]:
            members = [r for r in rows if r.get(factor) == value]
            number = float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan
            levels.append((_csv_text(value), number, number, members))
        return levels
    import numpy as np

    count = min(LHS_BINS, len(set(values)))
    edges = np.quantile(np.asarray(values, dtype=float), np.linspace(0.0, 1.0, count + 1))
    levels = []
    for i in range(count):
        low, high = float(edges[i]), float(edges[i + 1])
        last = i == count - 1
        members = [r for r in rows if isinstance(r.get(factor), (int, float))
                   and low <= r[factor] and (r[factor] <= high if last else r[factor] < high)]
        levels.append((f"[{low:.4g}, {high:.4g}{']' if last else ')'}", low, high, members))
    return levels


def factor_table(rows: List[Dict[str, Any]], factors: Sequence[Tuple[str, str]], metric_columns: Sequence[str],
                 units: Optional[Dict[str, str]] = None) -> List[Dict[str, Any]]:
    """Metric statistics per scenario, design factor and level (completed runs; ``by_factor.csv``)."""
    import numpy as np

    table = []
    completed = [r for r in rows if r["status"] == COMPLETED]
    for factor, kind in factors:
        for scenario in _scenarios(completed):
            members = [r for r in completed if r["scenario"] == scenario]
            for label, low, high, level_rows in factor_levels(members, factor, kind):
                for metric in _plotted_metrics(metric_columns):
                    values = _numeric(r[metric] for r in level_rows)
                    a = np.asarray(values)
                    stats = dict(n=len(values), mean=float(a.mean()) if a.size else None,
                                 std=float(a.std(ddof=1)) if a.size > 1 else (0.0 if a.size else None),
                                 min=float(a.min()) if a.size else None,
                                 median=float(np.median(a)) if a.size else None,
                                 max=float(a.max()) if a.size else None)
                    table.append(dict(scenario=scenario, factor=factor, kind=kind, level=label,
                                      low=None if math.isnan(low) else low, high=None if math.isnan(high) else high,
                                      metric=metric, unit=(units or {}).get(metric, ""), **stats))
    return table


def factor_text(table: List[Dict[str, Any]], units: Optional[Dict[str, str]] = None) -> List[str]:
    """Lines of the summary: per factor and scenario, one row per level, mean +- std of each metric."""
    lines: List[str] = []
    groups: Dict[Tuple[str, str], List[Dict[str, Any]]] = {}
    for entry in table:
        groups.setdefault((entry["factor"], entry["scenario"]), []).append(entry)
    if groups:
        lines.append("by design factor (completed runs; mean +- std of each metric per level):")
    for (factor, scenario), entries in groups.items():
        kind = entries[0]["kind"]
        metrics = list(dict.fromkeys(e["metric"] for e in entries))
        levels = list(dict.fromkeys(e["level"] for e in entries))
        cell = {(e["level"], e["metric"]): e for e in entries}
        heads = [_with_unit(m, units) for m in metrics]
        widths = [max(len(h), 23) for h in heads]
        level_width = max([len(level) for level in levels] + [5])
        lines.append(f"{_with_unit(factor, units)} ({'grid' if kind == 'grid' else 'Latin hypercube, binned'}), "
                     f"scenario {scenario}:")
        lines.append(f"  {'level':<{level_width}} {'runs':>4}  " + "  ".join(h.rjust(w) for h, w in zip(heads, widths)))
        for level in levels:
            n = cell[(level, metrics[0])]["n"]
            texts = []
            for metric, w in zip(metrics, widths):
                e = cell[(level, metric)]
                texts.append(("" if e["mean"] is None else f"{e['mean']:.5g} +- {e['std']:.3g}").rjust(w))
            lines.append(f"  {level:<{level_width}} {n:>4}  " + "  ".join(texts))
    return lines


def write_factor_csv(table: List[Dict[str, Any]], path: Path) -> Path:
    """``by_factor.csv``: the rows of :func:`factor_table` (:data:`FACTOR_COLUMNS`)."""
    return write_csv(table, FACTOR_COLUMNS, path)


def factor_figure(name: str, rows: List[Dict[str, Any]], factors: Sequence[Tuple[str, str]],
                  metric_columns: Sequence[str], units: Optional[Dict[str, str]] = None):
    """The matplotlib Figure of every metric against every design factor (one axis each), one colour
    per scenario: the completed runs as points and the mean of each level as a line (None without
    factors or completed runs)."""
    import numpy as np

    from ..figures.plotting import color_cycle, pyplot

    columns = _plotted_metrics(metric_columns)
    completed = [r for r in rows if r["status"] == COMPLETED]
    if not factors or not columns or not completed:
        return None
    plt = pyplot()
    palette = color_cycle()
    scenarios = _scenarios(completed)
    figure, axes = plt.subplots(len(columns), len(factors), squeeze=False,
                                figsize=(4.2 * len(factors), 3.0 * len(columns)))
    for i, metric in enumerate(columns):
        for j, (factor, kind) in enumerate(factors):
            axis = axes[i][j]
            for k, scenario in enumerate(scenarios):
                members = [r for r in completed if r["scenario"] == scenario]
                points = [(float(r[factor]), float(r[metric])) for r in members
                          if _numeric([r.get(factor)]) and _numeric([r.get(metric)])]
                if not points:
                    continue
                x, y = np.array(points).T
                color = palette[k % len(palette)]
                axis.plot(x, y, ".", color=color, alpha=0.5, markersize=4, gid=f"runs:{scenario}")
                levels = [(float(np.mean(_numeric(r[factor] for r in m))), float(np.mean(_numeric(r[metric] for r in m))))
                          for _, _, _, m in factor_levels(members, factor, kind) if _numeric(r[metric] for r in m)]
                if levels:
                    lx, ly = np.array(levels).T
                    axis.plot(lx, ly, "-o", color=color, linewidth=1.2, markersize=3, label=scenario,
                              gid=f"mean:{scenario}")
            axis.set_xlabel(_with_unit(factor, units), fontsize=8)
            axis.set_ylabel(_with_unit(metric, units), fontsize=8)
            axis.grid(True, alpha=0.3)
            if len(scenarios) > 1 and i == 0 and j == 0:
                axis.legend(fontsize=7, loc="best")
    figure.suptitle(f"{name}: metrics against the design factors ({len(completed)} completed runs)")
    figure.tight_layout()
    return figure


def factor_plot(name: str, rows: List[Dict[str, Any]], factors: Sequence[Tuple[str, str]],
                metric_columns: Sequence[str], path: Path, units: Optional[Dict[str, str]] = None) -> Optional[Path]:
    """Write :func:`factor_figure` as ``path`` (``factors.png``); None if there is nothing to plot."""
    from ..figures.plotting import save_figure

    figure = factor_figure(name, rows, factors, metric_columns, units)
    if figure is None:
        return None
    path = Path(path)
    return save_figure(figure, path.with_suffix(""), [path.suffix.lstrip(".") or "png"], 100)[0]


def summary_plot(name: str, rows: List[Dict[str, Any]], metric_columns: Sequence[str], path: Path,
                 units: Optional[Dict[str, str]] = None) -> Optional[Path]:
    """Box plots of every metric per scenario (completed runs, points overlaid); None if nothing to plot."""
    import numpy as np

    from ..figures.plotting import pyplot

    columns = _plotted_metrics(metric_columns)
    completed = [r for r in rows if r["status"] == COMPLETED]
    if not columns or not completed:
        return None
    scenarios: List[str] = []
    for row in rows:
        if row["scenario"] not in scenarios:
            scenarios.append(row["scenario"])
    plt = pyplot()
    n = len(columns)
    ncols = min(3, n)
    nrows = (n + ncols - 1) // ncols
    figure, axes = plt.subplots(nrows, ncols, squeeze=False, figsize=(4.2 * ncols, 3.2 * nrows))
    jitter = np.random.default_rng(0)
    for index, column in enumerate(columns):
        axis = axes[index // ncols][index % ncols]
        data = [_numeric(r[column] for r in completed if r["scenario"] == s) for s in scenarios]
        positions = list(range(1, len(scenarios) + 1))
        shown = [(p, d) for p, d in zip(positions, data) if d]
        if shown:
            axis.boxplot([d for _, d in shown], positions=[p for p, _ in shown], widths=0.5, showfliers=False)
            for p, d in shown:
                axis.plot(p + jitter.uniform(-0.15, 0.15, len(d)), d, ".", alpha=0.5, markersize=4)
        axis.set_xticks(positions)
        axis.set_xticklabels(scenarios, rotation=20, fontsize=8)
        infinite = sum(1 for r in completed if isinstance(r[column], float) and math.isinf(r[column]))
        axis.set_title(_with_unit(column, units) + (f" ({infinite} inf not shown)" if infinite else ""), fontsize=9)
        axis.grid(True, alpha=0.3)
    for index in range(n, nrows * ncols):
        axes[index // ncols][index % ncols].set_visible(False)
    failed = len(rows) - len(completed)
    figure.suptitle(f"{name}: {len(completed)} completed runs" + (f", {failed} failed" if failed else ""))
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def count_by_status(rows: Iterable[Dict[str, Any]]) -> Tuple[int, int]:
    """(completed, failed) counts."""
    completed = failed = 0
    for row in rows:
        if row["status"] == COMPLETED:
            completed += 1
        else:
            failed += 1
    return completed, failed
