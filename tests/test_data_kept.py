"""Issue 17, data kept: killed runs, bounded memory, a full disk, concurrent runs, strict summaries."""

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator import Result, ScenarioError, SimulationError, System, run_scenario
from orchestrator.sim import recorder as recorder_module
from orchestrator.results.metrics import evaluate
from orchestrator.sim.output_folder import OutputBusyError, OutputLock

from .native_fmu import build_native_lag

DEMO = Path(__file__).resolve().parents[1] / "scenarios" / "demo.toml"
CLI = [sys.executable, "-m", "ftc_fmu.cli"]


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


def slow_scenario(folder: Path, lag: Path, busy: float = 1e-3, stop: float = 100.0, step: float = 1e-3) -> Path:
    """A scenario of one native lag that spends ``busy`` s of wall time in each doStep."""
    path = folder / "slow.toml"
    path.write_text(f'[experiment]\nstop = {stop}\nstep = {step}\n[components.lag]\nfmu = "{lag}"\n'
                    f'parameters = {{ busy = {busy} }}\nstart = {{ u = 1.0 }}\n'
                    f'[metrics]\nrms_y = {{ kind = "rms", signal = "lag.y" }}\n')
    return path


def strict_json(path: Path):
    def refuse(constant):
        raise ValueError(f"{path} is not strict JSON: it has {constant}")
    return json.loads(path.read_text(), parse_constant=refuse)


# ------------------------------------------------------------------------------------------ item 1
def test_rows_reach_the_csv_at_least_every_fraction_of_a_second_and_a_killed_run_keeps_them(tmp_path, native_lag):
    """1 ms per step: the old 2000-row chunks wrote nothing for 2 s; now the file grows at least
    every 0.2 s of wall time (+ scheduling slack), and after SIGKILL every row is complete."""
    scenario = slow_scenario(tmp_path, native_lag)
    out = tmp_path / "out"
    csv = out / "results.csv"
    process = subprocess.Popen([*CLI, "run", str(scenario), "--out", str(out), "--no-plots"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    sizes = []
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not (csv.exists() and csv.stat().st_size > 0):
            time.sleep(0.01)
        assert csv.exists(), process.stderr.read().decode() if process.poll() is not None else "no CSV"
        started = time.time()
        while time.time() - started < 1.5:
            sizes.append((time.time(), csv.stat().st_size))
            time.sleep(0.01)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    changes = [t for (t, size), (_, before) in zip(sizes[1:], sizes[:-1]) if size != before]
    assert len(changes) >= 4, f"the CSV grew only {len(changes)} times in 1.5 s"
    gaps = np.diff([sizes[0][0], *changes])
    # 0.2 s + an allowance for the scheduling of a loaded 2-core machine (the old 2000-row chunks
    # left 2 s between writes at this step cost)
    assert gaps.max() < 0.2 + 0.3, f"no rows reached the file for {gaps.max():.2f} s"
    text = csv.read_text()
    assert text.endswith("\n")  # the last row is complete
    result = Result.from_csv(csv)
    assert len(result.time) >= 100  # up to ~1.5 s of 1 ms steps (fewer on a loaded machine)
    assert result.time[0] == 0.0 and np.allclose(np.diff(result.time), 1e-3)
    assert all(len(line.split(",")) == 2 for line in text.splitlines())
    assert strict_json(out / "summary.json")["status"] == "running"  # what a killed run leaves


def test_a_killed_runs_extracted_fmus_are_removed_by_the_next_run(tmp_path, native_lag):
    """A SIGKILLed process cannot remove the folders it extracted its FMUs into; the next process
    that extracts an FMU on this host removes the folders of processes that no longer exist."""
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    environment = {**os.environ, "TMPDIR": str(temporary)}
    scenario = slow_scenario(tmp_path, native_lag)
    csv = tmp_path / "killed" / "results.csv"
    process = subprocess.Popen([*CLI, "run", str(scenario), "--out", str(csv.parent), "--no-plots"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=environment)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not (csv.exists() and csv.stat().st_size > 0):
            time.sleep(0.01)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    orphans = [p for p in temporary.iterdir() if p.name.startswith("ftc_fmu_fmu_")]
    assert len(orphans) == 1 and f"-{process.pid}-" in orphans[0].name
    old = time.time() - 3600  # folders younger than ORPHAN_AGE are left alone
    os.utime(orphans[0], (old, old))
    short = slow_scenario(tmp_path, native_lag, busy=0.0, stop=0.01)
    completed = subprocess.run([*CLI, "run", str(short), "--out", str(tmp_path / "next"), "--no-plots"],
                               capture_output=True, text=True, env=environment)
    assert completed.returncode == 0, completed.stderr
    assert [p.name for p in temporary.iterdir() if p.name.startswith("ftc_fmu_fmu_")] == []


def test_only_folders_of_ended_processes_of_this_host_are_removed(tmp_path):
    from orchestrator.fmu.archives import _host_tag, remove_orphaned_folders

    ended = subprocess.Popen([sys.executable, "-c", "pass"])
    ended.wait()
    running = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        names = {"ended": f"ftc_fmu_fmu_{_host_tag()}-{ended.pid}-a", "running": f"ftc_fmu_fmu_{_host_tag()}-{running.pid}-b",
                 "mine": f"ftc_fmu_fmu_{_host_tag()}-{os.getpid()}-c", "other host": f"ftc_fmu_fmu_zzzzzz-{ended.pid}-d",
                 "other prefix": f"ftc_fmu_ssp_{_host_tag()}-{ended.pid}-e", "a file": f"ftc_fmu_fmu_{_host_tag()}-{ended.pid}-f"}
        old = time.time() - 3600
        for what, name in names.items():
            path = tmp_path / name
            path.write_text("") if what == "a file" else path.mkdir()
            os.utime(path, (old, old))
        young = tmp_path / f"ftc_fmu_fmu_{_host_tag()}-{ended.pid}-young"
        young.mkdir()
        removed = remove_orphaned_folders("ftc_fmu_fmu_", str(tmp_path))
        assert removed == [str(tmp_path / names["ended"])]
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
            [young.name] + [n for w, n in names.items() if w != "ended"])
    finally:
        running.kill()
        running.wait()


def test_a_torn_last_line_is_not_read_as_a_row(tmp_path):
    path = tmp_path / "torn.csv"
    path.write_text('"time","a.y"\n0,1.5\n0.001,1.25\n0.002,1.2')  # cut inside the last number
    result = Result.from_csv(path)
    assert list(result.time) == [0.0, 0.001] and list(result["a.y"]) == [1.5, 1.25]


# ------------------------------------------------------------------------------------------ item 2
def test_a_huge_horizon_is_refused_before_the_run_with_the_csv_size_estimate(tmp_path):
    completed = subprocess.run([*CLI, "run", str(DEMO), "--out", str(tmp_path / "huge"), "--stop", "1e6",
                                "--step", "1e-6", "--no-plots"], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 2, completed.stderr
    assert "Traceback" not in completed.stderr and "Unable to allocate" not in completed.stderr
    assert "the run would write about" in completed.stderr and "TiB" in completed.stderr
    assert "1000000000001 rows" in completed.stderr and "free on its disk" in completed.stderr
    assert not (tmp_path / "huge" / "results.csv").exists()


def test_without_a_csv_a_run_that_cannot_fit_in_memory_is_refused():
    system = System(stop=1e6, step=1e-6)
    system.add("ref", "signal_source")
    with pytest.raises(ScenarioError, match=r"keep about .* TiB of results in memory .* stream it to a CSV"):
        system.run()


def test_a_long_streamed_run_keeps_bounded_memory_and_exact_metrics(tmp_path, monkeypatch):
    monkeypatch.setattr(recorder_module, "MEMORY_BUDGET", 8 * 2000 * 8)  # ~2000 rows of 8 columns in memory
    system = System(stop=30.0, step=1e-3)
    system.add("ref", "signal_source", parameters={"shape": "step", "t_start": 1.0})
    system.add("ctrl", "pid_controller", parameters={"kp": 20.0, "ki": 10.0, "kd": 2.0})
    system.add("plant", "mass_spring_damper")
    system.connect("ref.y", "ctrl.r")
    system.connect("plant.x", "ctrl.y")
    system.connect("ctrl.u", "plant.f")
    system.metrics = {
        "rms": {"kind": "rms", "signal": "ctrl.e", "after": 2.0},
        "peak": {"kind": "max_abs", "signal": "ctrl.u"},
        "mean": {"kind": "mean_abs_error", "signal": "plant.x", "reference": "ref.y", "before": 20.0},
        "settle": {"kind": "settling_time", "signal": "ctrl.e", "band_fraction": 0.02},
        "limit": {"kind": "violations", "signal": "plant.x", "upper": 1.05},
    }
    result = run_scenario(system, out=tmp_path, plots=False)
    assert result.info["recorded_points"] == 30001
    assert result.info["in_memory_every"] >= 8 and len(result.time) <= 4000  # thinned out in memory
    assert np.all(np.diff(result.time) > 0) and result.time[0] == 0.0
    full = Result.from_csv(tmp_path / "results.csv")
    assert len(full.time) == 30001
    for name, definition in system.metrics.items():  # every row counts, as if all were in memory
        assert result.metrics[name] == evaluate(definition, full, name), name
    thinned = full["ctrl.e"][::result.info["in_memory_every"]]
    assert np.array_equal(result["ctrl.e"], thinned)
    # the CSV read back block by block gives the same numbers up to the summation order
    monkeypatch.setattr("orchestrator.results.recorded.CSV_CHUNK_ROWS", 1000)
    again = evaluate(system.metrics["rms"], result, "rms")
    assert again == pytest.approx(result.metrics["rms"], rel=1e-14, abs=0)
    for name in ("peak", "settle", "limit"):
        assert evaluate(system.metrics[name], result, name) == result.metrics[name]


# ------------------------------------------------------------------------------------------ item 3
class FillingFile:
    """A raw file that accepts ``budget`` bytes, then writes part of the next chunk and fails with
    ENOSPC, like a disk that fills up during the run."""

    def __init__(self, path: Path, budget: int) -> None:
        self._file = open(path, "wb", buffering=0)
        self.budget = budget

    def write(self, data) -> int:
        if self.budget <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        part = bytes(data[:self.budget])
        self.budget -= len(part)
        return self._file.write(part)

    def fileno(self) -> int:
        return self._file.fileno()

    def close(self) -> None:
        self._file.close()


def test_a_disk_that_fills_up_ends_the_run_with_a_clean_csv_and_a_failed_summary(tmp_path, monkeypatch, capsys):
    """ENOSPC injected through the recorder's file (the disk is not really full here)."""
    monkeypatch.setattr(recorder_module, "_open_stream", lambda path: FillingFile(path, 50_000))
    with pytest.raises(SimulationError) as info:
        run_scenario(DEMO, out=tmp_path, stop=10.0, plots=True)
    partial = info.value.result
    assert partial.info["status"] == "failed" and "No space left on device" in partial.info["reason"]
    text = (tmp_path / "results.csv").read_text()
    assert text.endswith("\n") and len(text) <= 50_000
    rows = text.splitlines()[1:]
    assert len(rows) == partial.info["csv_rows"] > 100
    width = len(text.splitlines()[0].split(","))
    assert all(len(row.split(",")) == width for row in rows)
    csv = Result.from_csv(tmp_path / "results.csv")
    assert np.allclose(np.diff(csv.time), 1e-3) and csv.time[0] == 0.0
    summary = strict_json(tmp_path / "summary.json")
    assert summary["status"] == "failed"
    assert "No space left on device" in summary["reason"] and f"{len(rows)} complete rows" in summary["reason"]
    assert not list(tmp_path.glob("*.png"))  # nothing more is written onto a full disk


def test_the_cli_reports_a_full_disk_in_one_line(tmp_path, monkeypatch, capsys):
    from ftc_fmu.cli import main

    monkeypatch.setattr(recorder_module, "_open_stream", lambda path: FillingFile(path, 20_000))
    assert main(["run", str(DEMO), "--out", str(tmp_path), "--stop", "6", "--no-plots"]) == 1
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "No space left on device" in lines[0] and "results.csv" in lines[0] and "complete rows" in lines[0]


def _unshare_works(folder: Path) -> bool:
    if not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=64k tmpfs {folder}"],
                           capture_output=True)
    return probe.returncode == 0


def test_a_really_full_tmpfs(tmp_path, native_lag):
    """The same on a real 2 MB tmpfs (in a private user + mount namespace) filled during the run."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if not _unshare_works(disk):
        pytest.skip("no unprivileged user+mount namespace here to mount a small tmpfs (unshare -rm)")
    scenario = slow_scenario(tmp_path, native_lag, busy=2e-4, stop=20.0)
    copy = tmp_path / "copy"
    script = f"""
mount -t tmpfs -o size=2m tmpfs {disk} || exit 99
{sys.executable} -m ftc_fmu.cli run {scenario} --out {disk}/out --no-plots 2> {tmp_path}/stderr.txt &
run=$!
while [ ! -s {disk}/out/summary.json ]; do sleep 0.05; done
sleep 0.3
dd if=/dev/zero of={disk}/filler bs=4k 2>/dev/null
wait $run
echo $? > {tmp_path}/rc.txt
cp -r {disk}/out {copy}
"""
    completed = subprocess.run(["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "rc.txt").read_text().strip() == "1"
    stderr = (tmp_path / "stderr.txt").read_text()
    assert "Traceback" not in stderr and "No space left on device" in stderr
    text = (copy / "results.csv").read_text()
    assert text.endswith("\n")
    summary = strict_json(copy / "summary.json")
    assert summary["status"] == "failed" and "No space left on device" in summary["reason"]
    assert len(text.splitlines()) - 1 == summary["csv_rows"]


# ------------------------------------------------------------------------------------------ item 4
def test_a_second_run_into_the_same_folder_fails_at_once_naming_the_folder_and_the_pid(tmp_path, native_lag):
    # the first run must outlive the two others: 15 s of steps (with 1 ms per step, 3 s, a loaded
    # CI machine once started the third run after the first had ended and released the folder)
    scenario = slow_scenario(tmp_path, native_lag, busy=5e-3, stop=3.0)
    out = tmp_path / "out"
    first = subprocess.Popen([*CLI, "run", str(scenario), "--out", str(out), "--no-plots"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not (out / ".ftc-fmu.lock").exists():
            time.sleep(0.01)
        started = time.time()
        second = subprocess.run([*CLI, "run", str(scenario), "--out", str(out), "--no-plots"],
                                capture_output=True, text=True, timeout=60)
        third = subprocess.run([*CLI, "run", str(DEMO), "--out", str(out), "--no-plots"],
                               capture_output=True, text=True, timeout=60)
        assert time.time() - started < 25
    finally:
        stdout, stderr = first.communicate(timeout=120)
    for other in (second, third):
        assert other.returncode == 2, other.stderr
        assert f"output folder {out} is in use by another ftc-fmu process (pid {first.pid})" in other.stderr
        assert "Traceback" not in other.stderr
    assert first.returncode == 0, stderr
    result = Result.from_csv(out / "results.csv")
    assert len(result.time) == 3001 and np.allclose(np.diff(result.time), 1e-3)
    assert strict_json(out / "summary.json")["status"] == "completed"
    assert not (out / ".ftc-fmu.lock").exists()


def test_campaigns_and_exports_lock_their_outputs(tmp_path):
    from orchestrator.campaign import run_campaign
    from orchestrator.interop.ssp import export_ssp

    campaign = DEMO.parents[1] / "campaigns" / "markov_actuator.toml"
    with OutputLock(tmp_path / "campaign"):
        with pytest.raises(OutputBusyError, match=rf"output folder {tmp_path / 'campaign'} is in use .*pid {os.getpid()}"):
            run_campaign(campaign, out=tmp_path / "campaign", workers=0, progress=False, plot=False)
    with OutputLock(tmp_path / "demo.ssp", file=True):
        with pytest.raises(OutputBusyError, match=rf"output file {tmp_path / 'demo.ssp'} is in use .*pid {os.getpid()}"):
            export_ssp(DEMO, tmp_path / "demo.ssp")
    assert not (tmp_path / "demo.ssp").exists()


# ------------------------------------------------------------------------------------------ item 5
def test_a_metric_window_past_the_stop_time_is_refused_before_the_run(tmp_path):
    system = System(stop=1.0, step=0.01)
    system.add("ref", "signal_source")
    system.metrics = {"late": {"kind": "rms", "signal": "ref.y", "after": 2.0}}
    with pytest.raises(ScenarioError, match=r"metrics\.late\.after: after = 2\.0 s lies past the stop time 1 s"):
        run_scenario(system, out=tmp_path)
    system.metrics = {"early": {"kind": "mean", "signal": "ref.y", "before": -1.0}}
    with pytest.raises(ScenarioError, match=r"metrics\.early\.before: before = -1\.0 s lies before the start"):
        run_scenario(system, out=tmp_path)
    assert not (tmp_path / "results.csv").exists()


def test_metrics_without_a_value_are_null_with_a_reason_in_strict_json(tmp_path, native_lag, recwarn):
    system = System(stop=1.0, step=0.01)
    system.add("lag", str(native_lag), parameters={"fail_at": 0.25}, start={"u": 1.0})
    system.metrics = {"before_failure": {"kind": "rms", "signal": "lag.y", "before": 0.2},
                      "after_failure": {"kind": "rms", "signal": "lag.y", "after": 0.5},
                      "peak_late": {"kind": "max_abs", "signal": "lag.y", "after": 0.5},
                      "never": {"kind": "settling_time", "signal": "lag.y", "band": 1e-9, "target": 5.0}}
    with pytest.raises(SimulationError):
        run_scenario(system, out=tmp_path, plots=False)
    summary = strict_json(tmp_path / "summary.json")
    assert summary["status"] == "fmu_error"
    assert summary["metrics"]["before_failure"] > 0
    for name in ("after_failure", "peak_late"):
        assert summary["metrics"][name] is None
        assert "no recorded point in [0.5, stop] s (the run ended early, status fmu_error)" == \
            summary["metric_reasons"][name]
    assert summary["metrics"]["never"] is None and "never settles" in summary["metric_reasons"]["never"]
    assert "before_failure" not in summary["metric_reasons"]
    assert not [w for w in recwarn if "empty slice" in str(w.message)]
