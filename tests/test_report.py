"""The campaign report (orchestrator.campaign.report): built from a small real campaign and from
synthetic campaign folders with hand-made numbers; opened in a real headless browser (Debian's
chromium): a non-blank screenshot, a DOM whose tables hold the numbers of runs.csv, and no request
to the network (Chromium's own net log, checked on a control page that does load an external image)."""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as scipy_stats

from orchestrator.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (apt-get install "
                                                             "chromium): the report is not opened in a browser")

SMALL_CAMPAIGN = """
base = "{base}"
name = "small"
[experiment]
stop = 1.5
[output]
figures = ["tracking"]
[design.fixed]
actuator.effect_1 = "markov_loe"
actuator.activation_1 = "markov"
actuator.markov_q_1 = "-1 1; 4 -4"
[design.scenarios.mild]
actuator.markov_scaling_1 = "1 0.6"
[design.scenarios.severe]
actuator.markov_scaling_1 = "1 0.2"
[design.grid]
controller.kp = [10.0, 20.0]
[design.seeds]
count = 3
parameters = ["actuator.seed"]
[metrics]
rms_error = {{ kind = "rms", signal = "controller.e", after = 0.2 }}
peak = {{ kind = "fault_transient_peak", label = "actuator.active_1", signal = "controller.e", after = 0.3 }}
recovery = {{ kind = "recovery_time", label = "actuator.active_1", signal = "controller.e", band = 0.05, after = 0.3 }}
delay = {{ kind = "detection_delay", label = "actuator.active_1", alarm = "controller.e", threshold = 0.05, after = 0.3 }}
false_alarms = {{ kind = "false_alarm_rate", label = "actuator.active_1", alarm = "controller.e", threshold = 0.05, after = 0.3 }}
degraded = {{ kind = "violations", signal = "actuator.mode_1", upper = 1 }}
"""


@pytest.fixture(scope="module")
def small_campaign(tmp_path_factory):
    """A 12-run campaign (2 fault severities x 2 gains x 3 seeds), with per-run figures and its report."""
    from orchestrator.campaign import run_campaign

    folder = tmp_path_factory.mktemp("report")
    path = folder / "small.toml"
    path.write_text(SMALL_CAMPAIGN.format(base=(ROOT / "campaigns" / "demo_actuator_fault_loop.toml").as_posix()))
    report = run_campaign(path, out=folder / "out", workers=0, progress=False, plot=False)
    assert report.completed == 12 and report.report_html == folder / "out" / "report.html"
    return folder / "out"


def runs_csv(folder: Path):
    with open(folder / "runs.csv", newline="") as stream:
        return list(csv.DictReader(stream))


def interval(values):
    """mean, std (ddof 1) and the 95 % Student-t interval, computed here with scipy.stats."""
    a = np.asarray(values, dtype=float)
    mean, std = a.mean(), a.std(ddof=1)
    half = scipy_stats.t.ppf(0.975, a.size - 1) * std / math.sqrt(a.size)
    return mean, std, mean - half, mean + half


class Tables(HTMLParser):
    """Every table row of a page: ``(table id or class, row attributes, [(td class, data-value, text)])``,
    every ``src``/``href`` and the tag names."""

    def __init__(self) -> None:
        super().__init__()
        self.rows, self.links, self.tags = [], [], set()
        self.table = None
        self.row = None
        self.cell = None

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        self.tags.add(tag)
        for key in ("src", "href"):
            if key in attributes:
                self.links.append(attributes[key])
        if tag == "table":
            self.table = attributes.get("id") or attributes.get("class")
        elif tag == "tr":
            self.row = (self.table, attributes, [])
        elif tag == "td" and self.row is not None:
            self.cell = [attributes.get("class"), attributes.get("data-value"), ""]

    def handle_data(self, data):
        if self.cell is not None:
            self.cell[2] += data

    def handle_endtag(self, tag):
        if tag == "td" and self.cell is not None and self.row is not None:
            self.row[2].append(tuple(self.cell))
            self.cell = None
        elif tag == "tr" and self.row is not None:
            if self.row[2]:
                self.rows.append(self.row)
            self.row = None


def parse(text: str) -> Tables:
    tables = Tables()
    tables.feed(text)
    return tables


def assert_no_external_resource(text: str) -> None:
    tables = parse(text)
    assert not {"script", "link", "iframe", "img", "object", "embed"} & tables.tags
    assert all(not link.lower().startswith(("http:", "https:", "//", "ftp:")) for link in tables.links), tables.links
    lowered = text.lower()
    for needle in ("@import", "url(http", "url(//", 'src="http', "src='http", 'href="http', "href='http"):
        assert needle not in lowered


def check_stats_row(cells, values):
    """The n, mean, std, low, high cells of a stats row against ``values`` (hand-computed here)."""
    by_class = {c[0]: c for c in cells if c[0]}
    assert int(by_class["n"][1]) == len(values)
    mean, std, low, high = interval(values)
    for name, expected in (("mean", mean), ("std", std), ("low", low), ("high", high)):
        assert float(by_class[name][1]) == pytest.approx(expected, rel=1e-12, abs=1e-15), name
        assert by_class[name][2] == f"{float(by_class[name][1]):.6g}"


def check_report_tables(text: str, folder: Path) -> None:
    """The tables of the page against runs.csv: every cell of the runs table, the per-scenario
    statistics and the paired comparison severe - mild (matched by gain and seed)."""
    tables = parse(text)
    rows = runs_csv(folder)
    columns = [c for c in rows[0] if c != "error"]
    shown = [cells for table, _, cells in tables.rows if table == "table-runs"]
    assert len(shown) == len(rows) == 12
    for row, cells in zip(rows, shown):
        for column, cell in zip(columns, cells):
            assert cell[1] == row[column], (column, cell, row[column])  # the exact text of runs.csv
    metrics = ["rms_error", "peak.max", "recovery.max", "false_alarms", "degraded.count"]
    by_row = {(attrs.get("data-metric"), attrs.get("data-group")): cells for table, attrs, cells in tables.rows
              if table == "table-scenarios"}
    for metric in metrics:
        for scenario in ("mild", "severe"):
            values = [float(r[metric]) for r in rows if r["scenario"] == scenario and r[metric] != ""]
            if len(values) >= 2:
                check_stats_row(by_row[(metric, scenario)], values)
    # per scenario x level of the grid factor (controller.kp): 3 seeds each
    factor_rows = [(attrs, cells) for table, attrs, cells in tables.rows if table == "stats factor"]
    checked = 0
    for attrs, cells in factor_rows:
        if attrs.get("data-metric") in ("rms_error", "peak.max"):
            values = [float(r[attrs["data-metric"]]) for r in rows if r["scenario"] == attrs["data-group"]
                      and float(r["controller.kp"]) == float(attrs["data-level"]) and r[attrs["data-metric"]] != ""]
            check_stats_row(cells, values)
            checked += 1
    assert checked == 2 * 2 * 2  # two metrics x two scenarios x two gains
    paired = {(attrs.get("data-metric"), attrs.get("data-group")): cells for table, attrs, cells in tables.rows
              if table == "table-paired"}
    mild = {(r["controller.kp"], r["seed"]): r for r in rows if r["scenario"] == "mild"}
    for metric in ("rms_error", "false_alarms"):
        differences = [float(r[metric]) - float(mild[(r["controller.kp"], r["seed"])][metric])
                       for r in rows if r["scenario"] == "severe"]
        assert len(differences) == 6
        check_stats_row(paired[(metric, "severe")], differences)


def test_report_of_a_small_campaign(small_campaign):
    text = (small_campaign / "report.html").read_text(encoding="utf-8")
    check_report_tables(text, small_campaign)
    assert_no_external_resource(text)
    manifest = json.loads((small_campaign / "campaign.json").read_text())
    assert manifest["factors"] == [["controller.kp", "grid"]] and len(manifest["seeds"]["values"]) == 3
    # links to the runs' figures, relative, to files that exist
    links = [l for l in parse(text).links if l.endswith(".png")]
    assert len(links) == 12 and links[0] == "runs/run_000000/tracking.png"
    assert all((small_campaign / l).is_file() for l in links)
    for section in ("design", "scenarios", "factors", "paired", "tradeoffs", "recovery", "distributions", "runs"):
        assert f'<h2 id="{section}">' in text
    assert "Student's t distribution" in text and "<svg" in text


def test_report_command_and_out_elsewhere(small_campaign, tmp_path):
    out = tmp_path / "elsewhere" / "r.html"
    done = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "report", str(small_campaign), "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{out} written in" in done.stdout
    links = [l for l in parse(out.read_text()).links if l.endswith(".png")]
    assert all((out.parent / l).resolve().is_file() for l in links) and links[0].startswith("../")
    missing = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "report", str(tmp_path)], capture_output=True,
                             text=True, timeout=300)
    assert missing.returncode == 2
    assert f"{tmp_path} holds no campaign.json and no runs.csv: not the output folder of a campaign" in missing.stderr
    assert "Traceback" not in missing.stderr


def _chromium(args, tmp_path, timeout=180):
    profile = tmp_path / f"profile-{len(list(tmp_path.iterdir()))}"
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
               "--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def page_requests(net_log: Path):
    """The URLs a page asked for (Chromium's own requests have the initiator 'not an origin')."""
    log = json.loads(net_log.read_text())
    names = {number: name for name, number in log["constants"]["logEventTypes"].items()}
    urls = []
    for event in log["events"]:
        params = event.get("params") or {}
        if names.get(event["type"]) == "URL_REQUEST_START_JOB" and params.get("url") \
                and params.get("initiator") != "not an origin" and not params["url"].startswith("file:"):
            urls.append(params["url"])
    return urls


@needs_chromium
def test_report_in_a_headless_browser(small_campaign, tmp_path):
    from PIL import Image

    page = (small_campaign / "report.html").resolve().as_uri()
    shot = tmp_path / "report.png"
    done = _chromium([f"--screenshot={shot}", "--window-size=1280,2000", page], tmp_path)
    assert shot.is_file(), done.stderr[-2000:]
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.shape == (2000, 1280)
    dark = np.mean(pixels < 128)  # text, lines, the figures
    assert pixels.std() > 20 and 0.01 < dark < 0.5, (pixels.std(), dark)
    assert np.mean(pixels[:, :640] < 250) > 0.02 and np.mean(pixels[:1000] < 250) > 0.02  # not one corner only
    dom = _chromium(["--dump-dom", page], tmp_path)
    assert dom.returncode == 0 and "<table" in dom.stdout, dom.stderr[-2000:]
    check_report_tables(dom.stdout, small_campaign)  # what the browser built, not only the file
    assert "<svg" in dom.stdout


@needs_chromium
def test_report_loads_nothing_from_the_network(small_campaign, tmp_path):
    control = tmp_path / "control.html"
    control.write_text('<html><body><img src="http://example.invalid/x.png"></body></html>')
    log = tmp_path / "control.json"
    _chromium([f"--log-net-log={log}", "--dump-dom", control.as_uri()], tmp_path)
    assert page_requests(log) == ["http://example.invalid/x.png"]  # the check sees a page's request
    log = tmp_path / "report.json"
    done = _chromium([f"--log-net-log={log}", "--dump-dom", (small_campaign / "report.html").resolve().as_uri()],
                     tmp_path)
    assert "<table" in done.stdout
    assert page_requests(log) == []


# ------------------------------------------------------------------------------------ synthetic folders


def write_folder(folder: Path, rows, manifest_extra=None):
    """A campaign folder from hand-made rows: campaign.json and runs.csv."""
    from orchestrator.campaign.results import write_csv

    columns = list(rows[0])
    metrics = {"delay": {"kind": "detection_delay", "label": "f.active_1", "alarm": "d.alarm"},
               "far": {"kind": "false_alarm_rate", "label": "f.active_1", "alarm": "d.alarm"},
               "rec": {"kind": "recovery_time", "label": "f.active_1", "signal": "c.e", "band": 0.1}}
    manifest = {"format": 1, "name": "synthetic", "source": "synthetic.toml", "base": "base.toml",
                "experiment": {"start": 0.0, "stop": 10.0, "step": 0.01, "algorithm": "gauss-seidel", "timeout": None},
                "total": len(rows), "fixed": {}, "scenarios": {"a": {"f.x": 1}, "b": {"f.x": 2}},
                "grid": {"d.threshold": [0.1, 0.2]}, "lhs": None,
                "seeds": {"values": [0, 1, 2], "parameters": {"f.seed": 0}}, "metrics": metrics,
                "columns": columns, "design_columns": ["f.x", "d.threshold"], "factors": [["d.threshold", "grid"]],
                "metric_columns": [c for c in columns if c.startswith(("delay", "far", "rec"))],
                "units": {"delay.mean": "s", "rec.max": "s", "far": "1"}, "figures": [], "timeseries": False,
                "report": {}}
    manifest.update(manifest_extra or {})
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "campaign.json").write_text(json.dumps(manifest))
    write_csv(rows, columns, folder / "runs.csv")
    return folder


def synthetic_rows():
    rows = []
    for scenario, x in (("a", 1), ("b", 2)):
        for threshold in (0.1, 0.2):
            for seed in range(3):
                base = (0.5 if scenario == "a" else 0.8) + threshold * (seed + 1)
                rows.append({"run_id": len(rows), "scenario": scenario, "f.x": x, "d.threshold": threshold,
                             "seed": seed, "delay.mean": base, "delay.max": base, "delay.undetected": 0,
                             "delay.episodes": 1, "far": 0.3 - threshold + 0.01 * seed,
                             "rec.mean": None if seed == 2 and scenario == "b" else 1.0 + seed,
                             "rec.max": None if seed == 2 and scenario == "b" else 1.0 + seed,
                             "rec.unrecovered": 1 if seed == 2 and scenario == "b" else 0, "rec.episodes": 1,
                             "status": "completed", "error": None, "wall_time": 0.1})
    rows[-1].update(status="fmu_error", error="an FMU failed", **{k: None for k in ("delay.mean", "far")})
    return rows


def test_synthetic_folder_tradeoff_pairs_recovery(tmp_path):
    from orchestrator.campaign.report import (build_report, load_folder, recovery_sections, scenario_comparisons,
                                              tradeoffs)

    folder = write_folder(tmp_path / "c", synthetic_rows())
    data = load_folder(folder)
    sections = tradeoffs(data, figures=False)
    assert [(s["delay"], s["false_alarms"], s["factor"]) for s in sections] == [("delay.mean", "far", "d.threshold")]
    points = {(r["scenario"], r["level"]): (r["false_alarms"].mean, r["delay"].mean) for r in sections[0]["rows"]}
    # scenario a, threshold 0.1: far = 0.2, 0.21, 0.22; delay = 0.6, 0.7, 0.8
    assert points[("a", "0.1")] == (pytest.approx(0.21), pytest.approx(0.7))
    assert points[("a", "0.2")] == (pytest.approx(0.11), pytest.approx(0.9))
    # b at 0.2: the failed run (seed 2) is left out: far 0.1, 0.11; delay 1.0, 1.2
    assert points[("b", "0.2")] == (pytest.approx(0.105), pytest.approx(1.1))
    comparisons = {c["metric"]: c for c in scenario_comparisons(data)["rows"]}
    # b - a on the same (threshold, seed): delay +0.3 in each of the 5 completed pairs
    assert comparisons["delay.mean"]["stats"].n == 5
    assert comparisons["delay.mean"]["stats"].mean == pytest.approx(0.3)
    assert comparisons["delay.mean"]["stats"].std == pytest.approx(0.0, abs=1e-12)
    assert comparisons["rec.max"]["missing"] == 1  # b's seed 2 at 0.1 did not recover
    recovery = {r["scenario"]: r for r in recovery_sections(data, figures=False)[0]["rows"]}
    # b: 5 completed runs, seed 2 at 0.1 unrecovered (the failed run at 0.2 is not counted): 4 values
    assert recovery["b"]["unrecovered"] == 1 and recovery["b"]["stats"].n == 4 and recovery["a"]["stats"].n == 6
    assert recovery["a"]["median"] == 2.0
    text = build_report(folder)
    assert_no_external_resource(text)
    assert text.count("<svg") == 3  # trade-off, recovery, distributions
    assert 'class="failed"' in text and "an FMU failed" in text


def test_metric_pairs_within_runs(tmp_path):
    from orchestrator.campaign.report import build_report, load_folder, metric_comparisons

    rows = synthetic_rows()
    folder = write_folder(tmp_path / "c", rows, {"report": {"pairs": [["delay.mean", "rec.mean"]]}})
    comparisons = metric_comparisons(load_folder(folder))
    a = next(c for c in comparisons if c["scenario"] == "a")
    expected = [r["rec.mean"] - r["delay.mean"] for r in rows if r["scenario"] == "a"]
    assert a["stats"].n == 6 and a["stats"].mean == pytest.approx(np.mean(expected))
    assert a["stats"].low == pytest.approx(interval(expected)[2], rel=1e-12)
    assert 'id="table-pairs"' in build_report(folder)


def test_report_options_are_checked(tmp_path):
    from orchestrator.campaign.design import parse_campaign

    base = (ROOT / "campaigns" / "markov_actuator.toml").read_text()
    cases = [('[report]\nbaseline = "sever"', r"report\.baseline: baseline = 'sever' is not a scenario of the "
                                              r"design \(did you mean 'severe'\?\); scenarios: mild, severe"),
             ('[report]\npairs = [["rms_error", "rms_eror"]]', r"report\.pairs\[0\]: 'rms_eror' is not a metric column "
                                                                r"of the campaign \(did you mean 'rms_error'\?\)"),
             ('[report]\npair = []', r"report\.pair: unknown key 'pair' \(did you mean 'pairs'\?\)"),
             ('[report]\ntradeoffs = [["rms_error"]]', r"report\.tradeoffs\[0\]: \['rms_error'\] is not allowed")]
    for extra, message in cases:
        with pytest.raises(ScenarioError, match=message):
            parse_campaign(base + "\n" + extra, "c.toml", ROOT / "campaigns")
    campaign = parse_campaign(base + '\n[report]\nbaseline = "severe"', "c.toml", ROOT / "campaigns")
    assert campaign.report == {"baseline": "severe"}


def test_campaign_command_writes_the_report_unless_no_report(tmp_path, capsys):
    from ftc_fmu.cli import main

    campaign = tmp_path / "tiny.toml"
    campaign.write_text(f'base = "{(ROOT / "campaigns" / "demo_actuator_fault_loop.toml").as_posix()}"\n'
                        'name = "tiny"\n[experiment]\nstop = 0.3\n'
                        '[design.scenarios.healthy]\nactuator.effect_1 = "none"\n'
                        '[design.scenarios.loe_50]\nactuator.effect_1 = "loe"\nactuator.rho_offset_1 = 0.5\n')
    common = ["campaign", str(campaign), "--workers", "0", "--no-progress", "--no-plots"]
    assert main(common + ["--out", str(tmp_path / "without"), "--no-report"]) == 0
    assert (tmp_path / "without" / "campaign.json").is_file() and (tmp_path / "without" / "runs.csv").is_file()
    assert not (tmp_path / "without" / "report.html").exists()
    assert "report.html" not in capsys.readouterr().out
    assert main(common + ["--out", str(tmp_path / "with")]) == 0
    assert f"{tmp_path / 'with' / 'report.html'}" in capsys.readouterr().out  # named among the files written
    text = (tmp_path / "with" / "report.html").read_text(encoding="utf-8")
    assert_no_external_resource(text)
    # ftc-fmu report on the folder written without it: a page with the same tables (as many rows)
    assert main(["report", str(tmp_path / "without")]) == 0
    made = (tmp_path / "without" / "report.html").read_text(encoding="utf-8")
    assert len(parse(made).rows) == len(parse(text).rows) > 2


# ---------------------------------------------------------------- the detection showcase's curve
@pytest.fixture(scope="module")
def detection_showcase(tmp_path_factory):
    """The half-car showcase (campaigns/showcase/halfcar_active_vs_passive.toml) cut to 2 seeds:
    2 controllers x 4 CUSUM thresholds x 2 seeds = 16 runs, with its report."""
    from ftc_fmu.cli import main

    folder = tmp_path_factory.mktemp("detection_showcase")
    text = (ROOT / "campaigns" / "showcase" / "halfcar_active_vs_passive.toml").read_text(encoding="utf-8")
    assert text.count("count = 50") == 1
    text = text.replace("count = 50", "count = 2").replace('base = "../../scenarios/',
                                                           f'base = "{(ROOT / "scenarios").as_posix()}/')
    (folder / "halfcar.toml").write_text(text, encoding="utf-8")
    out = folder / "out"
    assert main(["campaign", str(folder / "halfcar.toml"), "--out", str(out), "--workers", "0", "--no-progress",
                 "--no-plots"]) == 0
    return out


def _tradeoff_circles(html: str):
    """Per curve (in drawing order) the (cx, cy) of its points in the trade-off section's first figure."""
    import re

    section = html[html.index('<h2 id="tradeoffs">'):]
    section = section[:section.index("<h2", 5)]
    svg = section[section.index("<svg"):section.index("</svg>")]
    return [[(float(x), float(y)) for x, y in re.findall(r'<circle cx="([-\d.]+)" cy="([-\d.]+)"', group)]
            for group in re.findall(r'<g fill="[^"]*" fill-opacity="[^"]*">(.*?)</g>', svg)]


def _expected_curves(folder: Path):
    """By hand from runs.csv: per scenario, per threshold (increasing), the mean false alarm rate and
    the mean detection delay over the runs that have one (the points drawn: both means defined)."""
    with open(folder / "runs.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    curves = {}
    for scenario in ("passive", "active"):
        points = []
        for level in sorted({float(r["detector.cusum_threshold_1"]) for r in rows}):
            members = [r for r in rows if r["scenario"] == scenario and float(r["detector.cusum_threshold_1"]) == level]
            alarms = [float(r["false_alarms"]) for r in members if r["false_alarms"] != ""]
            delays = [float(r["delay.mean"]) for r in members if r["delay.mean"] != ""]
            if alarms and delays:
                points.append((sum(alarms) / len(alarms), sum(delays) / len(delays)))
        curves[scenario] = points
    return curves


def _pixels(curves):
    """The documented layout of the trade-off figure: a 520 x 300 px plot box at (70, 34), each
    axis from 0 (always included) to the largest point, padded by 6 % of the span on both sides."""
    xs = [x for points in curves.values() for x, _ in points] + [0.0]
    ys = [y for points in curves.values() for _, y in points] + [0.0]

    def limits(values):
        low, high = min(values), max(values)
        pad = (high - low) * 0.06
        return low - pad, high + pad

    (x0, x1), (y0, y1) = limits(xs), limits(ys)
    return {s: [(70 + (x - x0) / (x1 - x0) * 520, 34 + 300 - (y - y0) / (y1 - y0) * 300) for x, y in points]
            for s, points in curves.items()}


@needs_chromium
def test_detection_showcase_report_draws_the_threshold_tradeoff_curve(detection_showcase, tmp_path):
    page = (detection_showcase / "report.html").resolve().as_uri()
    dom = _chromium(["--dump-dom", page], tmp_path)
    assert dom.returncode == 0 and '<h2 id="tradeoffs">' in dom.stdout, dom.stderr[-2000:]
    curves = _expected_curves(detection_showcase)
    # active: the commanded forces make the failures visible; at least three thresholds give a delay
    assert len(curves["active"]) >= 3
    drawn = [c for c in _tradeoff_circles(dom.stdout) if c]
    expected = [p for p in _pixels(curves).values() if p]
    assert len(drawn) == len(expected)
    for got, want in zip(drawn, expected):  # the SVG's coordinates are rounded to 0.01 px
        assert len(got) == len(want)
        np.testing.assert_allclose(np.array(got), np.array(want), rtol=0, atol=0.006)
    # and the curve's table: per scenario and threshold, the means of runs.csv (data-value: exact)
    with open(detection_showcase / "runs.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    table = {(attributes["data-group"], attributes["data-level"]): cells
             for name, attributes, cells in parse(dom.stdout).rows if name == "stats tradeoff"}
    assert len(table) == 8
    linked = [cells for name, _, cells in parse(dom.stdout).rows if name == "linked"]
    assert [c[0][2] for c in linked] == ["detector.cusum_threshold_1"]
    assert linked[0][1][2] == ", ".join(f"detector.cusum_threshold_{j}" for j in (2, 3, 4))
    for (scenario, level), cells in table.items():
        members = [r for r in rows if r["scenario"] == scenario and float(r["detector.cusum_threshold_1"])
                   == float(level)]
        assert len(members) == 2 and int(cells[2][2]) == 2
        alarms = [float(r["false_alarms"]) for r in members]
        delays = [float(r["delay.mean"]) for r in members if r["delay.mean"] != ""]
        assert float(cells[3][1]) == pytest.approx(sum(alarms) / 2, rel=1e-12, abs=1e-15)
        if delays:
            assert float(cells[5][1]) == pytest.approx(sum(delays) / len(delays), rel=1e-12)
        assert int(cells[7][2]) == len(delays)
