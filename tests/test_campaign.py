"""Fault campaigns: design files, determinism across schedulers, resume after a kill, failures.

The 50-run campaign is the demo loop with an ``actuator_fault_1`` on the controller -> plant line
in Markov LOE mode (2-mode chain, rates 2 and 4 1/s, effectiveness 0.3 in mode 2) over 50 seeds
of the fault block: the seed is the only thing that changes between runs.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator import ScenarioError
from orchestrator.campaign import load_campaign, run_campaign
from orchestrator.campaign.results import RunLog, read_csv

from .native_fmu import HERE as NATIVE_DIR
from .native_fmu import build_native_lag

ROOT = Path(__file__).resolve().parents[1]
FAULT_LOOP = ROOT / "campaigns" / "demo_actuator_fault_loop.toml"

MARKOV_CAMPAIGN = f"""
base = "{FAULT_LOOP}"
name = "markov50"

[experiment]
stop = 1.0

[design.fixed]
actuator.effect_1 = "markov_loe"
actuator.activation_1 = "markov"
actuator.markov_q_1 = "-2 2; 4 -4"
actuator.markov_scaling_1 = "1 0.3"

[design.seeds]
count = 50
parameters = ["actuator.seed"]

[metrics]
rms_error = {{ kind = "rms", signal = "controller.e", after = 0.2 }}
peak_force = {{ kind = "max_abs", signal = "actuator.y_1" }}
faulty_steps = {{ kind = "violations", signal = "actuator.mode_1", upper = 1 }}
settling = {{ kind = "settling_time", signal = "controller.e", band = 0.05 }}
"""


def comparable(rows):
    """Table rows without the wall time (the only column that depends on the machine's load)."""
    return [{k: v for k, v in row.items() if k != "wall_time"} for row in rows]


@pytest.fixture(scope="module")
def markov_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("markov") / "markov50.toml"
    path.write_text(MARKOV_CAMPAIGN)
    return path


@pytest.fixture(scope="module")
def serial_markov(markov_file, tmp_path_factory):
    """The 50-run Markov campaign run one after the other in this process (the reference table)."""
    out = tmp_path_factory.mktemp("serial")
    report = run_campaign(markov_file, out=out, workers=0, progress=False)
    return report


# ------------------------------------------------------------------------------------------ design


def test_design_is_the_product_of_scenarios_grid_lhs_and_seeds_with_seeds_fastest(tmp_path):
    path = tmp_path / "design.toml"
    path.write_text(f"""
base = "{ROOT / 'scenarios' / 'demo.toml'}"
[design.fixed]
reference.shape = "noise"
[design.scenarios.nominal]
[design.scenarios.weak]
"controller.u_max" = 5.0
[design.grid]
controller.kp = [10.0, 30.0]
[design.lhs]
samples = 4
seed = 11
ranges = {{ "plant.c" = [0.2, 0.8], plant.k = [2.0, 6.0] }}
[design.seeds]
values = [3, 7]
parameters = {{ "reference.seed" = 100 }}
[metrics]
rms = {{ kind = "rms", signal = "controller.e" }}
""")
    campaign = load_campaign(path)
    runs = campaign.runs()
    assert len(runs) == 2 * 2 * 4 * 2
    assert [r.run_id for r in runs] == list(range(32))
    assert [r.seed for r in runs[:4]] == [3, 7, 3, 7]  # seeds vary fastest
    assert [r.scenario for r in runs[::16]] == ["nominal", "weak"]
    assert campaign.design_columns() == ["controller.u_max", "controller.kp", "plant.c", "plant.k"]
    assert campaign.columns()[:7] == ["run_id", "scenario", "controller.u_max", "controller.kp", "plant.c",
                                      "plant.k", "seed"]
    # Every run sets every varied parameter: its own value or the base one (u_max = 50 in demo.toml).
    assert all(set(r.overrides) == {"controller.u_max", "controller.kp", "plant.c", "plant.k", "reference.seed"}
               for r in runs)
    assert runs[0].design["controller.u_max"] == 50.0 and runs[16].design["controller.u_max"] == 5.0
    assert runs[1].overrides["reference.seed"] == 107  # seed + offset
    # Latin hypercube: each of the 4 equal strata of each range holds exactly one sample.
    points = campaign.lhs_points()
    for name, (low, high) in campaign.lhs_ranges.items():
        strata = sorted(int((p[name] - low) / (high - low) * 4) for p in points)
        assert strata == [0, 1, 2, 3], name
    # Deterministic: parsing again gives the same runs, values and keys.
    again = load_campaign(path).runs()
    assert [(r.key, r.overrides) for r in again] == [(r.key, r.overrides) for r in runs]
    assert len({r.key for r in runs}) == 32


BAD_CAMPAIGNS = [
    ('basis = "x.toml"', "unknown key 'basis' (did you mean 'base'?)", "basis"),
    ('base = "missing.toml"', "does not exist", "base"),
    ('[design.grid]\ncontroler.kp = [1.0]', "no component 'controler' (did you mean 'controller'?)",
     "design.grid.controler.kp"),
    ('[design.grid]\ncontroller.kpp = [1.0]', "has no parameter or input 'kpp' (did you mean 'kp'?)",
     "design.grid.controller.kpp"),
    ('[design.grid]\ncontroller.kp = 3.0', "expected a non-empty list of values", "design.grid.controller.kp"),
    ('[design.grid]\nreference.seed = [1, -4]', "reference.seed = -4 is out of range", "design.grid.reference.seed[1]"),
    ('[design.lhs]\nsamples = 3\nranges = { "reference.seed" = [0.0, 9.0] }', "Latin hypercube sampling takes Real",
     "design.lhs.ranges.reference.seed"),
    ('[design.lhs]\nsamples = 3\nranges = { "plant.k" = [6.0, 2.0] }', "expected [low, high] with low < high",
     "design.lhs.ranges.plant.k"),
    ('[design.seeds]\ncount = 3\nparameters = ["plant.k"]', "a seed parameter must be an Integer",
     "design.seeds.parameters.plant.k"),
    ('[design.seeds]\ncount = 0\nparameters = ["reference.seed"]', "count = 0 is not allowed", "design.seeds.count"),
    ('[design.grid]\nplant.k = [1.0]\n[design.lhs]\nsamples = 2\nranges = { "plant.k" = [2.0, 6.0] }',
     "plant.k is varied by both design.grid and design.lhs", "design.lhs.ranges.plant.k"),
    ('[metrics]\nbad = { kind = "median", signal = "controller.e" }', "kind = 'median' is not allowed: expected one of rms",
     "metrics.bad.kind"),
    ('[metrics]\nbad = { kind = "rms", signal = "controller.r" }', "controller.r is an input, not an output",
     "metrics.bad.signal"),
    ('[metrics]\nbad = { kind = "settling_time", signal = "controller.e" }', "needs band = <number> or band_fraction",
     "metrics.bad.band"),
    ('[experiment]\nstep = 0.003', "does not divide the horizon", "experiment.step"),
    ('[experiment]\ntimeout = -1', "timeout = -1 is not allowed", "experiment.timeout"),
    ('[experiment]\nstop = 0.5\n[metrics]\nlate = { kind = "rms", signal = "controller.e", after = 0.5 }',
     "after = 0.5 s leaves no point to compute the metric on: the experiment stops at 0.5 s", "metrics.late.after"),
]


@pytest.mark.parametrize("body, message, entry", BAD_CAMPAIGNS, ids=[b[2] for b in BAD_CAMPAIGNS])
def test_campaign_errors_name_the_file_the_entry_and_what_is_allowed(tmp_path, body, message, entry):
    path = tmp_path / "bad.toml"
    base = "" if body.startswith(("base", "basis")) else f'base = "{ROOT / "scenarios" / "demo.toml"}"\n'
    metrics = "" if "[metrics]" in body else '\n[metrics]\nrms = { kind = "rms", signal = "controller.e" }\n'
    path.write_text(base + body + metrics)
    with pytest.raises(ScenarioError) as info:
        load_campaign(path)
    text = str(info.value)
    assert message in text
    assert text.startswith(f"{path}: {entry}: ")


# ------------------------------------------------------------------------------------------ determinism


def test_markov_campaign_serial_reference(serial_markov):
    """The reference table itself: every run completed, the seeds matter, and faults occurred.

    ``faulty_steps.count`` counts the communication points in Markov mode 2: with a leaving rate
    of 2 1/s some of the 50 runs stay healthy for the whole second (probability e^-2 each) and
    most do not; the seed must change the metrics.
    """
    rows = serial_markov.rows
    assert serial_markov.total == 50 and len(rows) == 50 and serial_markov.completed == 50
    assert [r["run_id"] for r in rows] == list(range(50)) and [r["seed"] for r in rows] == list(range(50))
    faulty = [r["faulty_steps.count"] for r in rows]
    assert 0 < sum(1 for f in faulty if f == 0) < 25 and max(faulty) > 100
    assert len({r["rms_error"] for r in rows}) > 40
    healthy = [r["rms_error"] for r in rows if r["faulty_steps.count"] == 0]
    assert max(healthy) - min(healthy) == 0.0  # no fault: the seed has nothing to change


def test_campaign_runs_equal_fresh_single_runs_bit_for_bit(markov_file, serial_markov):
    """Instance reuse (fmi2Reset between runs) gives exactly what a freshly instantiated system gives."""
    from orchestrator.campaign.worker import compute_metrics
    from orchestrator.sim.run import apply_overrides
    from orchestrator.sim.scenario import load_scenario

    rows = {r["seed"]: r for r in serial_markov.rows}
    for seed in (0, 17, 49):
        system = load_scenario(FAULT_LOOP)
        system.stop = 1.0
        apply_overrides(system, {"actuator.effect_1": "markov_loe", "actuator.activation_1": "markov",
                                 "actuator.markov_q_1": "-2 2; 4 -4", "actuator.markov_scaling_1": "1 0.3",
                                 "actuator.seed": seed})
        result = system.run()
        metrics = compute_metrics(load_campaign(markov_file).metrics, result, "fresh")
        for name, value in metrics.items():
            assert rows[seed][name] == value, (seed, name)


def test_local_process_pool_gives_the_serial_table_and_reuses_one_master_per_worker(markov_file, serial_markov,
                                                                                     tmp_path):
    report = run_campaign(markov_file, out=tmp_path, workers=2, progress=False, plot=False)
    assert report.where == "a pool of 2 processes"
    assert comparable(report.rows) == comparable(serial_markov.rows)
    # The CSV tables are the same text apart from the wall-time column.
    strip = lambda path: [line.rsplit(",", 1)[0] for line in path.read_text().splitlines()]
    assert strip(report.table_csv) == strip(serial_markov.table_csv)
    records = RunLog(tmp_path / "runs.jsonl").read()
    instances = {}
    for record in records:
        instances.setdefault(record["instance"], []).append(record["instance_run"])
    # One Master (one set of FMU instances) per worker process, serving run after run.
    assert 1 <= len(instances) <= 2 and len({i.rsplit(":", 1)[0] for i in instances}) == len(instances)
    assert all(sorted(counts) == list(range(1, len(counts) + 1)) for counts in instances.values())
    assert sum(len(c) for c in instances.values()) == 50


def test_dask_local_cluster_gives_the_serial_table(markov_file, serial_markov, tmp_path):
    import distributed
    with distributed.LocalCluster(processes=True, n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        report = run_campaign(markov_file, out=tmp_path, scheduler=cluster.scheduler_address, progress=False, plot=False)
    assert report.where.startswith("the Dask cluster at tcp://127.0.0.1:")
    assert comparable(report.rows) == comparable(serial_markov.rows)
    instances = {r["instance"] for r in RunLog(tmp_path / "runs.jsonl").read()}
    assert len(instances) <= 2  # each Dask worker process reused its Master


def test_parquet_table_equals_the_csv_table(serial_markov):
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(serial_markov.table_parquet).to_pylist()
    assert comparable(table) == comparable(read_csv(serial_markov.table_csv))
    assert comparable(table) == comparable(serial_markov.rows)


def test_summary_text_and_plot(serial_markov):
    text = serial_markov.summary_txt.read_text()
    assert text.startswith("campaign markov50: 50 of 50 runs done: 50 completed, 0 failed")
    assert "scenario base: 50 runs, 0 failed" in text
    rms = [r["rms_error"] for r in serial_markov.rows]
    line = next(l for l in text.splitlines() if l.strip().startswith("rms_error"))
    assert float(line.split()[1]) == pytest.approx(np.mean(rms), rel=1e-4)
    assert float(line.split()[5]) == pytest.approx(max(rms), rel=1e-4)
    assert serial_markov.summary_png.stat().st_size > 10000


# ------------------------------------------------------------------------------------------ resume


def test_a_campaign_killed_midway_resumes_and_finishes_with_every_run_exactly_once(markov_file, serial_markov,
                                                                                   tmp_path):
    log_path = tmp_path / "runs.jsonl"
    process = subprocess.Popen([sys.executable, "-m", "ftc_fmu.cli", "campaign", str(markov_file), "--workers", "2",
                                "--out", str(tmp_path), "--no-progress", "--no-plot"], cwd=ROOT, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and process.poll() is None:
            if log_path.exists() and len(log_path.read_text().splitlines()) >= 12:
                break
            time.sleep(0.02)
        assert process.poll() is None, process.stderr.read().decode()
        os.kill(process.pid, signal.SIGKILL)  # no chance to clean up
        process.wait(timeout=30)
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)  # the pool workers, if still there
        except ProcessLookupError:
            pass
    before = len(RunLog(log_path).read())
    assert 12 <= before < 50
    with open(log_path, "a") as stream:  # a torn line, as a kill in the middle of a write leaves
        stream.write('{"run_id": 49, "key": "trunc')
    seen = []
    report = run_campaign(markov_file, out=tmp_path, workers=2, progress=False, plot=False, on_record=seen.append)
    assert report.skipped == before and report.ran == 50 - before and report.torn_lines == 1
    records = RunLog(log_path).read()
    ids = [r["run_id"] for r in records]
    assert sorted(ids) == list(range(50))  # every run exactly once in the log
    assert not set(r["run_id"] for r in seen) & set(ids[:before])
    assert comparable(report.rows) == comparable(serial_markov.rows)
    again = run_campaign(markov_file, out=tmp_path, workers=2, progress=False, plot=False)
    assert again.ran == 0 and again.skipped == 50 and len(RunLog(log_path).read()) == 50


def test_a_changed_design_reruns_only_the_runs_whose_definition_changed(tmp_path):
    path = tmp_path / "c.toml"
    body = f"""
base = "{ROOT / 'scenarios' / 'demo.toml'}"
[experiment]
stop = 0.2
[design.grid]
controller.kp = [10.0, KP2]
[metrics]
rms = {{ kind = "rms", signal = "controller.e" }}
"""
    path.write_text(body.replace("KP2", "20.0"))
    first = run_campaign(path, out=tmp_path / "out", workers=0, progress=False, plot=False)
    path.write_text(body.replace("KP2", "30.0"))
    second = run_campaign(path, out=tmp_path / "out", workers=0, progress=False, plot=False)
    assert (second.skipped, second.ran, second.stale) == (1, 1, 1)
    assert second.rows[0]["rms"] == first.rows[0]["rms"] and second.rows[1]["controller.kp"] == 30.0


# ------------------------------------------------------------------------------------------ failures


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


def lag_campaign(tmp_path: Path, lag_fmu: Path, scenarios: str) -> Path:
    base = tmp_path / "lag.toml"
    base.write_text(f"""
[experiment]
stop = 1.0
step = 0.01
[components.source]
fmu = "signal_source"
parameters = {{ shape = "constant", offset = 1.0 }}
[components.lag]
fmu = "{lag_fmu}"
parameters = {{ K = 2.0, T = 0.25 }}
[[connections]]
from = "source.y"
to = "lag.u"
[metrics]
final = {{ kind = "max_abs", signal = "lag.y" }}
""")
    path = tmp_path / "lag_campaign.toml"
    path.write_text(f'base = "lag.toml"\n{scenarios}\n[design.grid]\nlag.T = [0.25, 0.5]\n')
    return path


def expected_final(K: float, T: float) -> float:
    """The native lag integrates exactly with u held: y(1 s) = K (1 - exp(-1/T)) from y(0) = 0."""
    return K * (1.0 - math.exp(-1.0 / T))


@pytest.mark.parametrize("workers", [0, 2])
def test_failing_runs_are_recorded_with_their_error_and_the_others_complete(native_lag, tmp_path, workers):
    """Healthy runs around failing ones get exactly the analytic value (to 1e-12).

    Scenario ``strong`` sets K = 3 and the others do not: they must run with the base K = 2 even on
    an instance that ran ``strong`` before (this FMU's fmi2Reset keeps parameter values).
    """
    path = lag_campaign(tmp_path, native_lag, """
[design.scenarios.healthy]
[design.scenarios.strong]
lag.K = 3.0
[design.scenarios.fails]
lag.fail_at = 0.5
[design.scenarios.diverges]
lag.nan_at = 0.3
[design.scenarios.refused]
source.shape = "table"
source.table = "0 1; 0 2"
[design.scenarios.after]
""")
    report = run_campaign(path, out=tmp_path / "out", workers=workers, progress=False, plot=False)
    rows = {(r["scenario"], r["lag.T"]): r for r in report.rows}
    assert len(report.rows) == 12 and report.completed == 6 and report.failed == 6
    for T in (0.25, 0.5):
        for scenario, K in (("healthy", 2.0), ("strong", 3.0), ("after", 2.0)):
            row = rows[(scenario, T)]
            assert row["status"] == "completed" and row["error"] is None
            assert abs(row["final"] - expected_final(K, T)) <= 1e-12, (scenario, T)
        fails = rows[("fails", T)]
        assert fails["status"] == "fmu_error" and fails["final"] is None
        assert "lag failed doStep(0.5, 0.01) at t = 0.5 s with status error" in fails["error"]
        assert "injected failure in doStep at t = 0.5 s" in fails["error"]
        diverges = rows[("diverges", T)]
        assert diverges["status"] == "non_finite" and "lag.y is not finite (nan) at t = 0.3 s" in diverges["error"]
        refused = rows[("refused", T)]
        assert refused["status"] == "refused" and "source.table" in refused["error"]
    text = report.summary_txt.read_text()
    assert "12 of 12 runs done: 6 completed, 6 failed" in text and "fmu_error 2, non_finite 2, refused 2" in text
    assert "run 4 (scenario fails): fmu_error: " in text


@pytest.fixture(scope="module")
def crashing_lag(tmp_path_factory):
    """The native lag whose fatal doStep takes its process down (as a crashing FMU does)."""
    import fmpy
    import zipfile

    out = tmp_path_factory.mktemp("crash")
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    (out / "wrap.c").write_text("""
#include <unistd.h>
#include "fmi2Functions.h"
fmi2Status lag_do_step(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean p) {
    fmi2Status status = lag_do_step(c, t, h, p);
    if (status == fmi2Fatal) _exit(70);
    return status;
}
""")
    subprocess.run(["gcc", "-c", "-fPIC", "-O2", f"-I{headers}", str(NATIVE_DIR / "native_lag.c"), "-o",
                    str(out / "lag.o")], check=True)
    subprocess.run(["objcopy", "--redefine-sym", "fmi2DoStep=lag_do_step", str(out / "lag.o")], check=True)
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{headers}", str(out / "wrap.c"), str(out / "lag.o"),
                    "-o", str(out / "native_lag.so"), "-lm"], check=True)
    fmu = out / "native_lag.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(NATIVE_DIR / "modelDescription.xml", "modelDescription.xml")
        archive.write(out / "native_lag.so", "binaries/linux64/native_lag.so")
    return fmu


def test_a_run_that_kills_its_worker_is_recorded_as_crashed_and_the_campaign_goes_on(crashing_lag, tmp_path):
    path = lag_campaign(tmp_path, crashing_lag, """
[design.scenarios.healthy]
[design.scenarios.crash]
lag.fail_at = 0.5
lag.fail_status = 4
[design.scenarios.after]
""")
    report = run_campaign(path, out=tmp_path / "out", workers=2, progress=False, plot=False)
    rows = {(r["scenario"], r["lag.T"]): r for r in report.rows}
    assert [r["run_id"] for r in report.rows] == list(range(6))
    for T in (0.25, 0.5):
        assert rows[("crash", T)]["status"] == "crashed" and "worker process died" in rows[("crash", T)]["error"]
        for scenario in ("healthy", "after"):
            assert abs(rows[(scenario, T)]["final"] - expected_final(2.0, T)) <= 1e-12
    assert len(RunLog(tmp_path / "out" / "runs.jsonl").read()) == 6


# ------------------------------------------------------------------------------------------ CLI, time series


def test_cli_reports_a_bad_campaign_without_a_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(f'base = "{ROOT / "scenarios" / "demo.toml"}"\n[design.grid]\ncontroller.kp = [1.0, "x"]\n')
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "campaign", str(path)], capture_output=True,
                               text=True, cwd=tmp_path)
    assert completed.returncode == 2
    assert f"{path}: design.grid.controller.kp[1]: controller.kp = 'x' is not allowed: expected a finite number" \
        in completed.stderr
    assert "Traceback" not in completed.stderr


def test_per_run_time_series_are_written_when_asked(tmp_path):
    from orchestrator import Result

    path = tmp_path / "ts.toml"
    path.write_text(f"""
base = "{ROOT / 'scenarios' / 'demo.toml'}"
[experiment]
stop = 0.5
[output]
timeseries = ["plant.x", "controller.u"]
decimation = 10
[design.grid]
controller.kp = [10.0, 20.0]
[metrics]
peak = {{ kind = "max_abs", signal = "plant.x" }}
""")
    report = run_campaign(path, out=tmp_path / "out", workers=0, progress=False, plot=False)
    for row in report.rows:
        series = Result.from_csv(tmp_path / "out" / "timeseries" / f"run_{row['run_id']:06d}.csv")
        assert series.signals == ["plant.x", "controller.u"] and len(series.time) == 51
        assert series.time[1] == pytest.approx(0.01)
        assert np.max(np.abs(series["plant.x"])) <= row["peak"]
