"""Issue 17, FMI conformance of the master: an FMU that asks to end the simulation; validation
of the default experiments.

The FMU under test is our own native C FMU (tests/native/native_lag.c): with ``terminate_at``
its doStep returns fmi2Discard and ``fmi2GetBooleanStatus(fmi2Terminated)`` is true, the
behaviour of the Modelica Reference FMU ``Stair`` (which does so at t = 8.8 s with 0.2 s steps;
checked by hand against FMPy: the same 45 rows up to 8.8 s, FMPy adds a row of that FMU alone
at its fmi2LastSuccessfulTime 9.0 s).
"""

import json
import subprocess
import sys

import pytest

from ftc_fmu.fmu.validation import validate
from orchestrator import Result, SimulationError, System, run_scenario

from .native_fmu import build_native_lag


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


def lag_system(lag, **parameters):
    system = System(stop=1.0, step=0.01)
    system.add("lag", str(lag), parameters=parameters, start={"u": 1.0})
    system.add("follower", str(lag))
    system.connect("lag.y", "follower.u")
    system.metrics = {"rms_early": {"kind": "rms", "signal": "lag.y", "before": 0.3},
                      "rms_late": {"kind": "rms", "signal": "lag.y", "after": 0.8}}
    return system


def test_an_fmu_that_asks_to_terminate_ends_the_run_as_terminated_keeping_every_row(tmp_path, native_lag):
    result = run_scenario(lag_system(native_lag, terminate_at=0.5), out=tmp_path, plots=False)
    assert result.info["status"] == "terminated"
    assert result.info["terminated_at"] == 0.5 and result.info["last_successful_time"] == 0.5
    assert result.info["failed_component"] == "lag"
    assert "fmi2Discard with fmi2Terminated = true" in result.info["message"]
    csv = Result.from_csv(tmp_path / "results.csv")
    assert len(csv.time) == 51 and csv.time[-1] == pytest.approx(0.5)
    summary = json.loads((tmp_path / "summary.json").read_text(), parse_constant=lambda c: 1 / 0)
    assert summary["status"] == "terminated" and summary["terminated_at"] == 0.5
    assert summary["metrics"]["rms_early"] > 0 and summary["metrics"]["rms_late"] is None
    assert "no recorded point in [0.8, stop] s (the run ended early, status terminated)" == \
        summary["metric_reasons"]["rms_late"]


def test_the_cli_reports_a_termination_as_a_finished_run(tmp_path, native_lag):
    scenario = tmp_path / "lag.toml"
    scenario.write_text(f'[experiment]\nstop = 1.0\nstep = 0.01\n[components.lag]\nfmu = "{native_lag}"\n'
                        f'parameters = {{ terminate_at = 0.25 }}\nstart = {{ u = 1.0 }}\n')
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(scenario), "--out",
                                str(tmp_path / "out"), "--no-plots"], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    assert "terminated by lag at t = 0.25 s (fmi2Terminated) after 25 steps" in completed.stdout


def test_a_discard_without_fmi2terminated_stays_an_error(tmp_path, native_lag):
    with pytest.raises(SimulationError) as info:
        run_scenario(lag_system(native_lag, fail_at=0.5, fail_status=2), out=tmp_path, plots=False)
    assert info.value.result.info["status"] == "fmu_error"
    assert "lag failed doStep(0.5, 0.01) at t = 0.5 s with status discard" in str(info.value)
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "fmu_error"


def test_validation_fails_a_default_experiment_that_ends_before_its_stop_time(tmp_path, native_lag):
    early = build_native_lag(tmp_path / "early", terminate_at=0.5)  # default experiment: 0 .. 2 s
    verdict = validate(early)
    assert not verdict.ok
    assert verdict.problems == ["the default experiment (0 .. 2 s, step 0.01 s, inputs at their start values) "
                                "stopped at t = 0.5 s; FMU log: native_lag: end of the simulation requested "
                                "(fmi2Terminated)"]
    assert validate(native_lag).ok


def test_every_fmu_default_experiment_runs_standalone_to_its_stop_time(built_fmus):
    """Each FMU alone, inputs at their start values, reaches the stop time of its default experiment."""
    failures = [verdict.line() for verdict in (validate(path) for path in built_fmus.values()) if not verdict.ok]
    assert not failures, "\n".join(failures)
