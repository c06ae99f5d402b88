"""The orchestrator: masters against monolithic runs, foreign FMUs, failures, CLI."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftc_fmu.controllers.pid import PID
from ftc_fmu.core import BlockDiagram
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper
from ftc_fmu.sources.signal import SignalSource
from orchestrator import Result, ScenarioError, SimulationError, System, run_scenario

from .native_fmu import build_native_lag

PID_GAINS = dict(kp=20.0, ki=10.0, kd=2.0, tf=0.01)
DEMO = Path(__file__).resolve().parents[1] / "scenarios" / "demo.toml"


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


def closed_loop_system(stop=3.0, step=1e-3, algorithm="gauss-seidel", step_time=1.0, rate=1):
    system = System(stop=stop, step=step, algorithm=algorithm)
    system.add("ref", "signal_source", parameters={"shape": "step", "amplitude": 1.0, "t_start": step_time})
    system.add("ctrl", "pid_controller", parameters=PID_GAINS, rate=rate)
    system.add("plant", "mass_spring_damper", parameters={"x0": 0.0})
    system.connect("ref.y", "ctrl.r")
    system.connect("plant.x", "ctrl.y")
    system.connect("ctrl.u", "plant.f")
    return system


def test_gauss_seidel_matches_the_monolithic_block_diagram():
    result = closed_loop_system().run()
    diagram = BlockDiagram()
    diagram.add("ref", SignalSource(shape="step", amplitude=1.0, t_start=1.0))
    diagram.add("ctrl", PID(**PID_GAINS))
    diagram.add("plant", MassSpringDamper(x0=0.0))
    diagram.connect("ref.y", "ctrl.r")
    diagram.connect("plant.x", "ctrl.y")
    diagram.connect("ctrl.u", "plant.f")
    reference = diagram.run(0.0, 3.0, 1e-3)
    assert result.info["status"] == "completed" and len(result.time) == 3001
    for signal in ("plant.x", "plant.v", "plant.a", "ctrl.u", "ctrl.e", "ref.y"):
        assert np.max(np.abs(result[signal] - reference[signal])) <= 1e-9, signal
    assert np.ptp(result["plant.x"]) > 0.5


def test_jacobi_adds_one_step_of_delay_on_feedthrough_links():
    result = closed_loop_system(algorithm="jacobi").run()
    # The controller's error read at t_k was computed from the inputs set at t_(k-1).
    expected = result["ref.y"][:-1] - result["plant.x"][:-1]
    assert np.array_equal(result["ctrl.e"][1:], expected)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_both_masters_converge_linearly_to_the_continuous_closed_loop(algorithm):
    def rhs(t, s):
        x, v, integral, xd = s
        e = 1.0 - x
        u = PID_GAINS["kp"] * e + PID_GAINS["ki"] * integral + PID_GAINS["kd"] * (e - xd) / PID_GAINS["tf"]
        return [v, u - 0.4 * v - 4.0 * x, e, (e - xd) / PID_GAINS["tf"]]

    exact = solve_ivp(rhs, (0.0, 2.0), [0.0, 0.0, 0.0, 0.0], method="Radau", rtol=1e-10, atol=1e-12,
                      dense_output=True)
    errors = []
    for h in (4e-3, 2e-3, 1e-3):
        result = closed_loop_system(stop=2.0, step=h, algorithm=algorithm, step_time=0.0).run()
        errors.append(np.max(np.abs(result["plant.x"] - exact.sol(result.time)[0])))
    assert errors[0] > errors[1] > errors[2]
    assert all(1.6 < errors[i] / errors[i + 1] < 2.6 for i in range(2)), errors


def test_multi_rate_controller_holds_its_output_between_its_steps():
    result = closed_loop_system(stop=1.0, rate=10, step_time=0.0).run()
    u = result["ctrl.u"]
    for k0 in range(0, 1000, 10):
        assert np.all(u[k0:k0 + 10] == u[k0])
    ctrl, plant = PID(**PID_GAINS), MassSpringDamper(x0=0.0)
    expected = []
    for k in range(1001):
        if k % 10 == 0:
            ctrl.set_inputs(r=1.0, y=plant.output_values()["x"])
            command = ctrl.output_values()["u"]
        plant.set_input("f", command)
        expected.append(plant.output_values()["x"])
        if k < 1000:
            if k % 10 == 0:
                ctrl.step(k * 1e-3, 1e-2)
            plant.step(k * 1e-3, 1e-3)
    assert np.max(np.abs(result["plant.x"] - np.array(expected))) <= 1e-12


def test_runs_a_native_fmu_it_did_not_build(native_lag):
    system = System(stop=2.0, step=0.01)
    system.add("source", "signal_source", parameters={"shape": "constant", "offset": 1.5})
    system.add("lag", str(native_lag), parameters={"K": 2.0, "T": 0.25})
    system.connect("source.y", "lag.u")
    result = system.run()
    assert np.allclose(result["lag.y"], 3.0 * (1.0 - np.exp(-result.time / 0.25)), rtol=0, atol=1e-12)


def test_native_fmu_in_a_closed_loop_with_our_controller(native_lag):
    system = System(stop=2.0, step=0.01)
    system.add("ctrl", "pid_controller", parameters={"kp": 1.0, "ki": 2.0}, start={"r": 1.0})
    system.add("lag", str(native_lag), parameters={"K": 1.0, "T": 0.2})
    system.connect("lag.y", "ctrl.y")
    system.connect("ctrl.u", "lag.u")
    result = system.run()
    ctrl, y, expected = PID(kp=1.0, ki=2.0), 0.0, []
    ctrl.set_input("r", 1.0)
    for k in range(201):
        ctrl.set_input("y", y)
        u = ctrl.output_values()["u"]
        expected.append(y)
        ctrl.step(k * 0.01, 0.01)
        y = u + (y - u) * math.exp(-0.01 / 0.2)  # the native lag's exact step with K = 1
    assert np.max(np.abs(result["lag.y"] - np.array(expected))) <= 1e-12
    assert result["lag.y"][-1] > 0.9


def test_a_failing_fmu_stops_the_run_and_keeps_every_step_before(native_lag, tmp_path):
    system = System(stop=2.0, step=0.01, source="failing.toml")
    system.add("source", "signal_source", parameters={"shape": "constant", "offset": 1.0})
    system.add("lag", str(native_lag), parameters={"fail_at": 0.5})
    system.connect("source.y", "lag.u")
    with pytest.raises(SimulationError) as info:
        run_scenario(system, out=tmp_path)
    error = info.value
    assert error.component == "lag" and error.time == pytest.approx(0.5)
    assert "lag failed doStep(0.5, 0.01) at t = 0.5 s with status error" in str(error)
    assert "injected failure in doStep at t = 0.5 s" in str(error)
    written = Result.from_csv(tmp_path / "results.csv")
    assert len(written.time) == 51 and written.time[-1] == pytest.approx(0.5)
    assert np.allclose(written["lag.y"], error.result["lag.y"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "fmu_error" and summary["failed_component"] == "lag"


def test_a_non_finite_output_stops_the_run_naming_the_signal(native_lag, tmp_path):
    system = System(stop=1.0, step=0.01)
    system.add("lag", str(native_lag), parameters={"nan_at": 0.3}, start={"u": 1.0})
    with pytest.raises(SimulationError, match=r"lag\.y is not finite \(nan\) at t = 0\.3 s"):
        run_scenario(system, out=tmp_path)
    system.allow_nonfinite = True
    assert np.isnan(system.run()["lag.y"][-1])


def test_wall_clock_timeout_stops_cleanly_with_a_partial_result(tmp_path):
    system = closed_loop_system(stop=100.0)
    with pytest.raises(SimulationError, match="wall-clock timeout of 0.2 s") as info:
        run_scenario(system, out=tmp_path, timeout=0.2)
    partial = info.value.result
    assert partial.info["status"] == "timeout" and 10 < len(partial.time) < 100001
    assert len(Result.from_csv(tmp_path / "results.csv").time) == len(partial.time)


def test_algebraic_loop_is_reported_by_name_and_solved_by_fixed_point_on_request():
    def loop(solver):
        system = System(stop=0.1, step=0.01, loop_solver=solver)
        system.add("a", "pid_controller", parameters={"kp": 0.5}, start={"r": 1.0})
        system.add("b", "pid_controller", parameters={"kp": 0.5}, start={"r": 0.0})
        system.connect("a.u", "b.y")
        system.connect("b.u", "a.y")
        return system

    with pytest.raises(ScenarioError, match=r"algebraic loop .*a\.u.*b\.u"):
        loop("error").run()
    result = loop("fixed-point").run()
    # u_a = 0.5 (1 - y_a) with y_a = u_b, and u_b = 0.5 (0 - u_a)  =>  u_a = 2/3, u_b = -1/3
    assert result["a.u"][-1] == pytest.approx(2.0 / 3.0, abs=1e-9)
    assert result["b.u"][-1] == pytest.approx(-1.0 / 3.0, abs=1e-9)
    assert result.info["algebraic_loop"].startswith("solved by fixed-point") and result.info["loop_iterations_max"] > 2


def test_record_subset_and_decimation():
    system = closed_loop_system(stop=1.0)
    system.record = ["plant.x", "ctrl.u"]
    system.decimation = 10
    result = system.run()
    assert result.signals == ["plant.x", "ctrl.u"] and len(result.time) == 101
    full = closed_loop_system(stop=1.0).run()
    assert np.array_equal(result["plant.x"], full["plant.x"][::10])


def test_through_places_a_component_on_a_connection():
    system = System(stop=1.0, step=0.1)
    system.add("ctrl", "pid_controller")
    system.add("plant", "mass_spring_damper")
    system.add("fault", "pid_controller")  # any component with u_<i>/y_<i> ports would do
    system.connect("ctrl.u", "plant.f", through="fault[2]")
    pairs = [(c.source, c.target) for c in system.connections]
    assert pairs == [(("ctrl", "u"), ("fault", "u_2")), (("fault", "y_2"), ("plant", "f"))]


def test_csv_has_time_first_and_quoted_names(tmp_path):
    result = closed_loop_system(stop=0.01).run()
    path = result.to_csv(tmp_path / "out.csv")
    header = path.read_text().splitlines()[0]
    assert header.startswith('"time","ref.y"')
    back = Result.from_csv(path)
    assert np.array_equal(back["plant.x"], result["plant.x"])


def test_cli_run_writes_csv_figures_and_summary(tmp_path):
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(DEMO), "--out", str(tmp_path),
                                "--stop", "2", "--set", "controller.kp=30"], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] == 2000 and summary["status"] == "completed"
    assert set(summary["metrics"]) == {"rms_error_after_step", "settling_time_2cm", "peak_force", "rms_error_after_fault"}
    assert (tmp_path / "tracking.png").stat().st_size > 10000
    assert len(Result.from_csv(tmp_path / "results.csv").time) == 2001


def test_cli_reports_a_bad_override_without_a_traceback(tmp_path):
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(DEMO), "--out", str(tmp_path),
                                "--set", "controller.kpp=3"], capture_output=True, text=True)
    assert completed.returncode == 2
    assert "has no parameter 'kpp' (did you mean 'kp'?)" in completed.stderr
    assert "Traceback" not in completed.stderr


def test_demo_runs_end_to_end(tmp_path):
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "demo", "--out", str(tmp_path)],
                               capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    result = Result.from_csv(tmp_path / "results.csv")
    assert abs(result["plant.x"][-1] - 1.0) < 0.02
    assert (tmp_path / "tracking.png").is_file()


def test_one_master_serves_many_runs_with_reset():
    from orchestrator.sim.master import Master

    system = closed_loop_system(stop=1.0, step_time=0.0)
    system.validate()
    master = Master(system)
    try:
        first = master.run()
        system.components["ctrl"].parameters["kp"] = 5.0
        second = master.run()
        system.components["ctrl"].parameters["kp"] = PID_GAINS["kp"]
        third = master.run()
    finally:
        master.close()
    assert np.array_equal(first["plant.x"], third["plant.x"])
    assert not np.array_equal(first["plant.x"], second["plant.x"])
    fresh = closed_loop_system(stop=1.0, step_time=0.0)
    fresh.components["ctrl"].parameters["kp"] = 5.0
    assert np.array_equal(second["plant.x"], fresh.run()["plant.x"])


def test_metrics_against_their_definitions():
    from orchestrator.results.metrics import evaluate, max_abs, rms, settling_time, violations

    time = np.linspace(0.0, 1.0, 11)
    signal = np.array([0.0, 1.0, -2.0, 0.5, 0.1, 0.05, 0.01, 0.0, 0.0, 0.0, 0.0])
    assert rms(time, signal) == pytest.approx(np.sqrt(np.mean(signal ** 2)))
    assert max_abs(time, signal, after=0.25) == 0.5
    assert settling_time(time, signal, band=0.2) == pytest.approx(0.4)
    assert settling_time(time, signal, band=0.001) == pytest.approx(0.7)
    check = violations(time, signal, lower=-1.0, upper=0.75)
    assert check == {"count": 2, "first_time": pytest.approx(0.1), "worst_excess": pytest.approx(1.0)}
    result = Result(time, {"s.e": signal})
    assert evaluate({"kind": "mean", "signal": "s.e", "after": 0.3}, result) == pytest.approx(np.mean(signal[3:]))
    assert evaluate({"kind": "mean_abs", "signal": "s.e"}, result) == pytest.approx(np.mean(np.abs(signal)))
    assert evaluate({"kind": "settling_time", "signal": "s.e", "band_fraction": 0.1}, result) == pytest.approx(0.4)
    with pytest.raises(ScenarioError, match="needs band"):
        evaluate({"kind": "settling_time", "signal": "s.e"}, result, "settle", "x.toml")
    with pytest.raises(ScenarioError, match="kind = 'median' is not allowed"):
        evaluate({"kind": "median", "signal": "s.e"}, result, "m", "x.toml")
