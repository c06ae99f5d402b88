"""The campaign report: one self-contained HTML page from a campaign's output folder.

``ftc-fmu report CAMPAIGN_DIR [--out report.html]`` (and every ``ftc-fmu campaign`` unless
``--no-report``) reads ``campaign.json`` and ``runs.csv`` (nothing else: neither the campaign
file nor the FMUs) and writes ``report.html``:

* the campaign's design (experiment, fixed values, scenarios, grid, Latin hypercube, seeds,
  metric definitions with units) and the runs by status;
* per scenario, and per scenario x level of each design factor, every metric's mean, std and
  95 % confidence interval over the runs (Student t, :mod:`orchestrator.campaign.report_stats`);
* paired comparisons: each scenario against the baseline scenario on the same seeds and design
  values, and the metric pairs of ``[report] pairs`` within each run (difference, its interval);
* detector trade-offs: the mean detection delay against the mean false alarm rate, one point per
  level of a design factor (e.g. a grid over a detector threshold), a curve per scenario;
* recovery-time distributions (of every ``recovery_time`` metric);
* every metric's distribution per scenario; the table of runs, with links (relative paths) to
  each run's figures (``[output] figures``) and time series.

The page embeds its figures as inline SVG and its style sheet; it loads nothing (no script, font
or image from elsewhere) and opens from the file system in any browser without a network.

``[report]`` options of a campaign file (checked with the campaign, :func:`check_report_options`):
``baseline = "scenario"`` (default: the first scenario), ``compare_scenarios = false`` (no
comparison of the scenarios, e.g. when they are different faults), ``pairs = [["metric_a", "metric_b"],
...]`` (metric columns compared run by run: b - a), ``tradeoffs = [["delay.mean",
"false_alarms"], ...]`` (default: each ``detection_delay`` with the ``false_alarm_rate`` of the
same alarm signal).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

from ..errors import ScenarioError, check_keys, did_you_mean
from .report_stats import CONFIDENCE, Stats, describe, finite, paired, within_run

#: The report's file name in the campaign folder (default of ``--out``).
REPORT = "report.html"
_OPTIONS = {"baseline", "compare_scenarios", "pairs", "tradeoffs"}
COMPLETED = "completed"


# ------------------------------------------------------------------------------------------ options


def check_report_options(table: Any, campaign, source: str) -> Dict[str, Any]:
    """Check a campaign file's ``[report]`` table against the campaign; return the options.

    Raises :class:`ScenarioError` naming ``report.<key>`` and what is allowed.
    """
    if not isinstance(table, dict):
        raise ScenarioError("report must be a table: [report] with baseline, pairs, tradeoffs", source, "report")
    check_keys(table, _OPTIONS, source, "report")
    options: Dict[str, Any] = {}
    scenarios = list(campaign.scenarios)
    if "baseline" in table:
        baseline = table["baseline"]
        if baseline not in scenarios:
            hint = did_you_mean(str(baseline), scenarios)
            raise ScenarioError(f"baseline = {baseline!r} is not a scenario of the design{hint}; scenarios: "
                                f"{', '.join(scenarios)}", source, "report.baseline")
        options["baseline"] = baseline
    if "compare_scenarios" in table:
        if not isinstance(table["compare_scenarios"], bool):
            raise ScenarioError(f"compare_scenarios = {table['compare_scenarios']!r} is not allowed: expected true "
                                f"(each scenario against the baseline, run by run) or false", source,
                                "report.compare_scenarios")
        options["compare_scenarios"] = table["compare_scenarios"]
    columns = campaign.metric_columns()
    for key in ("pairs", "tradeoffs"):
        if key not in table:
            continue
        pairs = table[key]
        if not isinstance(pairs, list):
            raise ScenarioError(f"{key} must be a list of [metric, metric] pairs", source, f"report.{key}")
        for index, pair in enumerate(pairs):
            if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)):
                raise ScenarioError(f"{pair!r} is not allowed: expected [\"metric column\", \"metric column\"]",
                                    source, f"report.{key}[{index}]")
            for name in pair:
                if name not in columns:
                    hint = did_you_mean(name, columns)
                    raise ScenarioError(f"{name!r} is not a metric column of the campaign{hint}; its metric "
                                        f"columns: {', '.join(columns)}", source, f"report.{key}[{index}]")
        options[key] = [list(p) for p in pairs]
    return options


# ------------------------------------------------------------------------------------------ the data


@dataclass
class CampaignFolder:
    """A campaign's output folder, read: its manifest, its runs and the files of each run."""

    folder: Path
    manifest: Dict[str, Any]
    rows: List[Dict[str, Any]]
    run_files: Dict[int, List[str]] = field(default_factory=dict)  # paths relative to ``folder``

    @property
    def completed(self) -> List[Dict[str, Any]]:
        return [r for r in self.rows if r.get("status") == COMPLETED]

    @property
    def scenarios(self) -> List[str]:
        names = list(self.manifest.get("scenarios") or {})
        return names + [s for s in dict.fromkeys(r["scenario"] for r in self.rows) if s not in names]

    @property
    def metric_columns(self) -> List[str]:
        return list(self.manifest["metric_columns"])

    def unit(self, column: str) -> str:
        return self.manifest.get("units", {}).get(column, "")


def read_runs_csv(path: Path, columns: Sequence[str]) -> List[Dict[str, Any]]:
    """The rows of ``runs.csv`` (numbers parsed, empty cells None; ``scenario``, ``status`` and
    ``error`` kept as text)."""
    import csv

    text_columns = {"scenario", "status", "error"}

    def parse(text: str) -> Any:
        if text == "":
            return None
        try:
            return int(text)
        except ValueError:
            pass
        try:
            return float(text)
        except ValueError:
            return {"true": True, "false": False}.get(text, text)

    with open(path, newline="", encoding="utf-8") as stream:
        reader = csv.reader(stream)
        header = next(reader, None)
        if header is None:
            return []
        missing = [c for c in ("run_id", "scenario", "status") if c not in header]
        if missing:
            raise ScenarioError(f"{path}: the columns {', '.join(missing)} are missing: not a campaign's runs.csv")
        rows = []
        for values in reader:
            rows.append({name: (value or None) if name in text_columns else parse(value)
                         for name, value in zip(header, values)})
    return rows


def _run_files(folder: Path, names: Sequence[str]) -> Dict[int, List[str]]:
    """The files of each run: ``runs/run_<id>/*`` (figures) and ``timeseries/run_<id>.csv``."""
    files: Dict[int, List[str]] = {}
    runs = folder / "runs"
    if runs.is_dir():
        for entry in os.scandir(runs):
            if entry.is_dir() and entry.name.startswith("run_") and entry.name[4:].isdigit():
                run_id = int(entry.name[4:])
                for item in sorted(os.scandir(entry.path), key=lambda e: e.name):
                    if item.is_file() and item.name.rsplit(".", 1)[-1] in ("png", "svg", "pdf"):
                        files.setdefault(run_id, []).append(f"runs/{entry.name}/{item.name}")
    series = folder / "timeseries"
    if series.is_dir():
        for entry in os.scandir(series):
            if entry.name.startswith("run_") and entry.name.endswith(".csv") and entry.name[4:-4].isdigit():
                files.setdefault(int(entry.name[4:-4]), []).append(f"timeseries/{entry.name}")
    return files


def load_folder(folder: Path) -> CampaignFolder:
    """Read a campaign's output folder (``campaign.json``, ``runs.csv``, the runs' files)."""
    from .manifest import read_manifest

    folder = Path(folder)
    manifest = read_manifest(folder)
    table = folder / "runs.csv"
    if not table.is_file():
        raise ScenarioError(f"{folder} has {'campaign.json'} but no runs.csv: the campaign has not finished a run yet")
    rows = read_runs_csv(table, manifest["columns"])
    return CampaignFolder(folder, manifest, rows, _run_files(folder, manifest.get("figures", [])))


# ------------------------------------------------------------------------------------------ sections


@dataclass
class StatRow:
    """One row of a statistics table: a metric over one group of runs."""

    metric: str
    unit: str
    group: str
    stats: Stats
    runs: int  # completed runs in the group
    level: str = ""


def _numbers(rows: Sequence[Dict[str, Any]], column: str) -> List[float]:
    return [float(r[column]) for r in rows if finite(r.get(column))]


def scenario_table(data: CampaignFolder) -> List[StatRow]:
    """Every metric per scenario (completed runs)."""
    table = []
    completed = data.completed
    for metric in data.metric_columns:
        for scenario in data.scenarios:
            members = [r for r in completed if r["scenario"] == scenario]
            table.append(StatRow(metric, data.unit(metric), scenario, describe(r.get(metric) for r in members),
                                 len(members)))
    return table


def factor_tables(data: CampaignFolder) -> List[Dict[str, Any]]:
    """Per design factor and scenario: every metric per level (grid values; Latin hypercube bins)."""
    from .results import factor_levels

    tables = []
    completed = data.completed
    for factor, kind in data.manifest.get("factors", []):
        for scenario in data.scenarios:
            members = [r for r in completed if r["scenario"] == scenario]
            if not members:
                continue
            levels = factor_levels(members, factor, kind)
            rows = [StatRow(metric, data.unit(metric), scenario, describe(r.get(metric) for r in level_rows),
                            len(level_rows), level=label)
                    for metric in data.metric_columns for label, _, _, level_rows in levels]
            tables.append({"factor": factor, "unit": data.unit(factor), "kind": kind, "scenario": scenario,
                           "rows": rows})
    return tables


def _pair_key(data: CampaignFolder) -> List[str]:
    """What matches two runs of different scenarios: the seed and the design factors."""
    return [c for c, _ in data.manifest.get("factors", [])] + (["seed"] if data.manifest.get("seeds") else [])


def scenario_comparisons(data: CampaignFolder) -> Dict[str, Any]:
    """Each scenario against the baseline, run by run on the same seed and factor values."""
    scenarios = data.scenarios
    options = data.manifest.get("report") or {}
    baseline = options.get("baseline", scenarios[0] if scenarios else None)
    key = _pair_key(data)
    comparisons = []
    if baseline is None or len(scenarios) < 2 or not key or not options.get("compare_scenarios", True):
        return {"baseline": baseline, "key": key, "rows": comparisons}
    completed = data.completed
    base_rows = [r for r in completed if r["scenario"] == baseline]
    for scenario in scenarios:
        if scenario == baseline:
            continue
        rows = [r for r in completed if r["scenario"] == scenario]
        for metric in data.metric_columns:
            stats, missing = paired(base_rows, rows, metric, key)
            comparisons.append({"scenario": scenario, "metric": metric, "unit": data.unit(metric), "stats": stats,
                                "missing": missing, "baseline": describe(_numbers(base_rows, metric)),
                                "other": describe(_numbers(rows, metric))})
    return {"baseline": baseline, "key": key, "rows": comparisons}


def metric_comparisons(data: CampaignFolder) -> List[Dict[str, Any]]:
    """The ``[report] pairs``: ``b - a`` within each run, per scenario."""
    pairs = (data.manifest.get("report") or {}).get("pairs", [])
    comparisons = []
    completed = data.completed
    for first, second in pairs:
        for scenario in data.scenarios:
            rows = [r for r in completed if r["scenario"] == scenario]
            stats, missing = within_run(rows, first, second)
            comparisons.append({"first": first, "second": second, "scenario": scenario, "unit": data.unit(first),
                                "stats": stats, "missing": missing, "a": describe(_numbers(rows, first)),
                                "b": describe(_numbers(rows, second))})
    return comparisons


def tradeoff_pairs(data: CampaignFolder) -> List[Tuple[str, str]]:
    """``(delay column, false alarm column)`` pairs: ``[report] tradeoffs``, else each
    ``detection_delay`` with the ``false_alarm_rate`` metrics of the same alarm (and label)."""
    options = data.manifest.get("report") or {}
    if "tradeoffs" in options:
        return [tuple(p) for p in options["tradeoffs"]]
    metrics = data.manifest.get("metrics", {})
    delays = {n: d for n, d in metrics.items() if d.get("kind") == "detection_delay"}
    alarms = {n: d for n, d in metrics.items() if d.get("kind") == "false_alarm_rate"}
    pairs = []
    for name, definition in delays.items():
        same = [a for a, d in alarms.items() if d.get("alarm") == definition.get("alarm")
                and d.get("threshold") == definition.get("threshold")]
        if not same and len(delays) == 1 and len(alarms) == 1:
            same = list(alarms)
        pairs += [(f"{name}.mean", a) for a in same]
    return pairs


def tradeoffs(data: CampaignFolder, figures: bool = True) -> List[Dict[str, Any]]:
    """Per trade-off pair and design factor: per scenario, one point per level (mean false alarm
    rate, mean detection delay); without factors one point per scenario."""
    from .results import factor_levels
    from . import report_figures

    sections = []
    completed = data.completed
    factors = data.manifest.get("factors", []) or [(None, None)]
    for delay, alarm in tradeoff_pairs(data):
        for factor, kind in factors:
            curves, table = [], []
            for scenario in data.scenarios:
                members = [r for r in completed if r["scenario"] == scenario]
                if not members:
                    continue
                levels = factor_levels(members, factor, kind) if factor else [(scenario, 0, 0, members)]
                points = []
                for label, _, _, rows in levels:
                    x, y = describe(r.get(alarm) for r in rows), describe(r.get(delay) for r in rows)
                    table.append({"scenario": scenario, "level": label, "false_alarms": x, "delay": y,
                                  "runs": len(rows)})
                    if x.mean is not None and y.mean is not None:
                        points.append((x.mean, y.mean, label if factor else ""))
                curves.append((scenario, points))
            title = f"{delay} against {alarm}" + (f" over {factor}" if factor else " per scenario")
            svg = (report_figures.tradeoff(curves, _label(alarm, data.unit(alarm)), _label(delay, data.unit(delay)),
                                           title) if figures else None)
            sections.append({"delay": delay, "false_alarms": alarm, "factor": factor, "svg": svg, "rows": table,
                             "delay_unit": data.unit(delay), "alarm_unit": data.unit(alarm)})
    return sections


def recovery_sections(data: CampaignFolder, figures: bool = True) -> List[Dict[str, Any]]:
    """Per ``recovery_time`` metric: the distribution of each run's worst recovery per scenario."""
    import numpy as np

    from . import report_figures

    sections = []
    completed = data.completed
    for name, definition in (data.manifest.get("metrics") or {}).items():
        if definition.get("kind") != "recovery_time":
            continue
        column = f"{name}.max"
        groups, rows = {}, []
        for scenario in data.scenarios:
            members = [r for r in completed if r["scenario"] == scenario]
            values = _numbers(members, column)
            groups[scenario] = (values, len(members))
            unrecovered = sum(1 for r in members if finite(r.get(f"{name}.unrecovered")) and r[f"{name}.unrecovered"] > 0)
            quantiles = ({q: float(np.quantile(values, q)) for q in (0.5, 0.9)} if values else {0.5: None, 0.9: None})
            rows.append({"scenario": scenario, "runs": len(members), "stats": describe(values),
                         "unrecovered": unrecovered, "median": quantiles[0.5], "q90": quantiles[0.9]})
        svg = (report_figures.ecdf(groups, f"{column} [s] (each run's slowest episode)",
                                   f"{name}: recovery time (band {definition.get('band')}) per scenario")
               if figures else None)
        sections.append({"metric": name, "column": column, "band": definition.get("band"),
                         "signal": definition.get("signal"), "svg": svg, "rows": rows})
    return sections


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


# ------------------------------------------------------------------------------------------ the page


def _number(value: Any) -> str:
    """A cell's text: 6 significant digits, integers as they are, '–' for no value."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _exact(value: Any) -> str:
    """The exact value (``repr`` of a float, as in runs.csv) for the ``data-value`` attribute."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _relative(target: Path, start: Path) -> str:
    return Path(os.path.relpath(target, start)).as_posix()


def build_report(folder: Path, out: Optional[Path] = None, figures: bool = True) -> str:
    """The HTML text of the report of campaign folder ``folder`` (links relative to ``out``'s folder)."""
    import jinja2

    from . import report_figures

    data = load_folder(folder)
    out = Path(out) if out is not None else data.folder / REPORT
    link_base = out.resolve().parent
    completed = data.completed
    statuses: Dict[str, int] = {}
    for row in data.rows:
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
    by_scenario = []
    for scenario in data.scenarios:
        members = [r for r in data.rows if r["scenario"] == scenario]
        by_scenario.append({"scenario": scenario, "runs": len(members),
                            "completed": sum(1 for r in members if r["status"] == COMPLETED)})
    distribution_svg = None
    if figures:
        values = {m: {s: _numbers([r for r in completed if r["scenario"] == s], m) for s in data.scenarios}
                  for m in data.metric_columns if not m.endswith((".first_time", ".episodes"))}
        distribution_svg = report_figures.distributions(values, list(values), data.manifest.get("units", {}),
                                                        f"{data.manifest['name']}: {len(completed)} completed runs")
    columns = [c for c in data.manifest["columns"] if c != "error"]
    run_rows = []
    for row in data.rows:
        links = [{"href": _relative(data.folder / f, link_base), "name": f.rsplit("/", 1)[-1]}
                 for f in data.run_files.get(row["run_id"], [])]
        error = str(row.get("error") or "")
        run_rows.append({"cells": [(_number(row.get(c)), _exact(row.get(c))) for c in columns],
                         "error": error.splitlines()[0][:200] if error else "", "links": links,
                         "failed": row["status"] != COMPLETED})
    environment = jinja2.Environment(loader=jinja2.FileSystemLoader(str(Path(__file__).parent / "templates")),
                                     autoescape=True, trim_blocks=True, lstrip_blocks=True,
                                     undefined=jinja2.StrictUndefined)
    environment.filters["num"] = _number
    environment.filters["exact"] = _exact
    template = environment.get_template("campaign_report.html.j2")
    manifest = data.manifest
    return template.render(
        m=manifest, folder=str(data.folder), generated=time.strftime("%Y-%m-%d %H:%M:%S"),
        confidence=int(round(CONFIDENCE * 100)), statuses=sorted(statuses.items()), by_scenario=by_scenario,
        total=manifest.get("total", len(data.rows)), done=len(data.rows), completed=len(completed),
        scenario_rows=scenario_table(data), factor_tables=factor_tables(data),
        comparisons=scenario_comparisons(data), metric_pairs=metric_comparisons(data),
        tradeoffs=tradeoffs(data, figures), recovery=recovery_sections(data, figures),
        distribution_svg=distribution_svg, columns=columns, runs=run_rows, units=manifest.get("units", {}),
        seeds=_seed_text(manifest.get("seeds")), definitions=_definitions(manifest.get("metrics", {})),
        json_value=_json_value)


def _json_value(value: Any) -> str:
    import json

    return value if isinstance(value, str) else json.dumps(value)


def _seed_text(seeds: Optional[Dict[str, Any]]) -> str:
    if not seeds:
        return ""
    values = seeds["values"]
    contiguous = values == list(range(values[0], values[0] + len(values)))
    span = f"{values[0]} .. {values[-1]}" if contiguous else ", ".join(str(v) for v in values[:20]) + \
        (" ..." if len(values) > 20 else "")
    parameters = ", ".join(f"{p}" + (f" (+{o})" if o else "") for p, o in seeds["parameters"].items())
    return f"{len(values)} seeds ({span}), given to {parameters}"


def _definitions(metrics: Dict[str, Dict[str, Any]]) -> List[Dict[str, str]]:
    rows = []
    for name, definition in metrics.items():
        keys = ", ".join(f"{k} = {_json_value(v)}" for k, v in definition.items() if k != "kind")
        rows.append({"name": name, "kind": str(definition.get("kind")), "text": keys})
    return rows


def write_report(folder: Path, out: Optional[Path] = None, figures: bool = True) -> Path:
    """Write the report of campaign folder ``folder`` to ``out`` (default ``folder/report.html``)."""
    folder = Path(folder)
    out = Path(out) if out is not None else folder / REPORT
    text = build_report(folder, out, figures)
    out.parent.mkdir(parents=True, exist_ok=True)
    temporary = out.with_name(out.name + ".tmp")
    temporary.write_text(text, encoding="utf-8")
    os.replace(temporary, out)
    return out
