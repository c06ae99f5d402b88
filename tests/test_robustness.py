"""Failing FMUs, killed runs, resource hygiene and property-based input checks."""

import gc
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from ftc_fmu.core import Parameter, ParameterError
from orchestrator import Result, ScenarioError, SimulationError, System, parse_scenario, run_scenario
from orchestrator.fmu.archives import remove_extracted

from .fmi_helpers import bundled_module, open_fmu
from .native_fmu import build_native_lag
from .test_scenario_errors import GOOD

DEMO = Path(__file__).resolve().parents[1] / "scenarios" / "demo.toml"


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


@pytest.mark.parametrize("status,name", [(2, "discard"), (3, "error"), (4, "fatal")])
def test_do_step_failure_statuses_stop_the_run_and_keep_the_data(native_lag, tmp_path, status, name):
    system = System(stop=1.0, step=0.01)
    system.add("lag", str(native_lag), parameters={"fail_at": 0.25, "fail_status": status}, start={"u": 1.0})
    with pytest.raises(SimulationError) as info:
        run_scenario(system, out=tmp_path)
    assert f"with status {name}" in str(info.value) and "injected failure" in str(info.value)
    assert info.value.result.info["status"] == "fmu_error"
    assert len(Result.from_csv(tmp_path / "results.csv").time) == 26


def test_a_python_exception_inside_an_fmu_stops_the_run_with_the_block_message(fmu, tmp_path):
    path = fmu("pid_controller")
    with open_fmu(path):  # imports the FMU's own copy of ftc_fmu in this process
        pid = bundled_module(path, "ftc_fmu.controllers.pid").PID
    original = pid.advance

    def failing(self, t, h):
        if t >= 0.5:
            raise FloatingPointError("controller diverged")
        original(self, t, h)

    pid.advance = failing  # the FMU runs its own code: patch that copy, not the host's PID
    try:
        system = System(stop=1.0, step=0.01, backend="python")  # the patched code is the Python FMU's
        system.add("ctrl", "pid_controller", start={"r": 1.0})
        system.add("plant", "mass_spring_damper")
        system.connect("plant.x", "ctrl.y")
        system.connect("ctrl.u", "plant.f")
        with pytest.raises(SimulationError) as info:
            run_scenario(system, out=tmp_path)
    finally:
        pid.advance = original
    message = str(info.value)
    assert "ctrl failed doStep(0.5, 0.01) at t = 0.5 s with status error" in message
    assert "PID (instance 'ctrl') failed in doStep at t = 0.5 s" in message and "controller diverged" in message
    assert len(Result.from_csv(tmp_path / "results.csv").time) == 51


def test_a_killed_run_leaves_a_readable_csv_of_every_chunk_written(tmp_path):
    csv = tmp_path / "results.csv"
    process = subprocess.Popen([sys.executable, "-m", "ftc_fmu.cli", "run", str(DEMO), "--out", str(tmp_path),
                                "--stop", "2000", "--no-plots"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and (not csv.exists() or csv.stat().st_size < 600_000):
            time.sleep(0.1)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    result = Result.from_csv(csv)
    assert len(result.time) >= 4000
    assert np.allclose(np.diff(result.time), 1e-3) and result.time[0] == 0.0
    assert np.all(np.isfinite(result["plant.x"]))


def _temp_folders():
    return set(Path(tempfile.gettempdir()).iterdir())


def _rss_bytes():
    with open("/proc/self/statm") as stream:
        return int(stream.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_many_load_run_free_cycles_do_not_grow_memory_or_leave_folders(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # count only this test's folders
    def cycle():
        system = System(stop=0.05, step=0.01)
        system.add("ref", "signal_source", parameters={"shape": "sine"})
        system.add("plant", "mass_spring_damper")
        system.connect("ref.y", "plant.f")
        system.run()

    for _ in range(20):  # warm up: imports, caches, first extraction
        cycle()
    gc.collect()
    rss, path_length, folders = _rss_bytes(), len(sys.path), _temp_folders()
    for _ in range(200):
        cycle()
    gc.collect()
    growth = _rss_bytes() - rss
    assert growth < 20e6, f"RSS grew by {growth / 1e6:.1f} MB over 200 cycles"
    assert len(sys.path) <= path_length + 2
    assert len(_temp_folders() - folders) <= 2  # at most one extraction per FMU file
    remove_extracted()


MUTATIONS = st.lists(st.tuples(st.integers(0, len(GOOD) - 1), st.sampled_from(["", "=", "[", "]", '"', "x", "0", "\n", "."])),
                     min_size=1, max_size=4)


@settings(max_examples=150, deadline=None)
@given(MUTATIONS)
def test_the_scenario_parser_never_fails_with_anything_but_a_scenario_error(edits):
    text = GOOD
    for position, replacement in edits:
        text = text[:position] + replacement + text[position + 1:]
    try:
        system = parse_scenario(text, "fuzz.toml")
        system.validate()
    except ScenarioError as error:
        assert str(error).startswith("fuzz.toml")


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(),
                 st.text(max_size=3)))
def test_parameter_checks_accept_exactly_the_finite_numbers_in_range(value):
    parameter = Parameter("k", 1.0, "N/m", "stiffness", min=0.0, max=100.0)
    valid = (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
             and 0.0 <= value <= 100.0)
    if valid:
        assert parameter.check(value, "Spring") == float(value)
    else:
        with pytest.raises(ParameterError, match=r"Spring\.k .* expected a finite float in \[0, 100\] N/m"):
            parameter.check(value, "Spring")
