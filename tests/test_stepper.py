"""The master's compiled step loop (orchestrator/sim/stepper.c) against its generated Python loop:
the same rows byte for byte (multi-rate, decimation, Jacobi, Integer/Boolean outputs, CSV
streaming), the same failures at the same step with the same rows kept."""

import pytest

from orchestrator import SimulationError, System
from orchestrator.sim import stepper
from orchestrator.sim.master import Master

from .native_fmu import build_native_lag


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


def loop_system(backend="native", algorithm="gauss-seidel", rate=1, decimation=1, stop=1.0):
    system = System(stop=stop, step=1e-3, algorithm=algorithm, backend=backend)
    system.add("ref", "signal_source", parameters={"shape": "step", "amplitude": 1.0, "t_start": 0.1})
    system.add("ctrl", "pid_controller", parameters={"kp": 20.0, "ki": 10.0, "kd": 2.0, "tf": 0.01}, rate=rate)
    system.add("fault", "actuator_fault_1", parameters={"effect_1": "loe", "activation_1": "window",
                                                        "t_on_1": 0.4, "rho_offset_1": 0.8})
    system.add("plant", "mass_spring_damper", parameters={"x0": 0.0}, rate=1 if rate == 1 else 2)
    system.connect("ref.y", "ctrl.r")
    system.connect("plant.x", "ctrl.y")
    system.connect("ctrl.u", "fault.u_1")
    system.connect("fault.y_1", "plant.f")
    system.decimation = decimation
    return system  # records every output: Reals, and the fault's Integer/Boolean outputs


def both_loops(monkeypatch, tmp_path, make, **run):
    """results.csv (bytes) and the result of ``make()`` run by the compiled and the Python loop."""
    out = {}
    for loop in ("c", "python"):
        if loop == "python":
            monkeypatch.setenv("FTC_FMU_STEPPER", "python")
        else:
            monkeypatch.delenv("FTC_FMU_STEPPER", raising=False)
        path = tmp_path / f"{loop}.csv"
        try:
            result = make().run(stream_csv=path, **run)
        except SimulationError as error:
            result = error
        out[loop] = (path.read_bytes(), result)
    return out


def test_the_compiled_loop_is_there_where_a_compiler_is():
    from ftc_fmu.fmu.toolchain import find_compiler
    find_compiler()
    assert stepper.load() is not None


def test_a_run_of_fmi2_fmus_uses_the_compiled_loop(monkeypatch):
    if stepper.load() is None:
        pytest.skip("no C compiler: the Python loop runs")
    calls = []
    original = Master._compiled_steps

    def spy(self, *args, **kwargs):
        calls.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Master, "_compiled_steps", spy)
    assert len(loop_system(stop=0.1).run().time) == 101 and calls == [1]


@pytest.mark.parametrize("backend", ["native", "python"])
@pytest.mark.parametrize("algorithm, rate, decimation", [("gauss-seidel", 1, 1), ("gauss-seidel", 5, 7),
                                                         ("jacobi", 4, 1)])
def test_the_compiled_and_the_python_loop_write_the_same_rows(monkeypatch, tmp_path, backend, algorithm, rate,
                                                              decimation):
    runs = both_loops(monkeypatch, tmp_path, lambda: loop_system(backend, algorithm, rate, decimation))
    (c_bytes, c_result), (py_bytes, py_result) = runs["c"], runs["python"]
    assert c_bytes == py_bytes and len(c_bytes) > 1000
    assert any(name.startswith("fault.") and name != "fault.y_1" for name in c_result.signals)  # not only Reals
    assert c_result.info["steps"] == py_result.info["steps"] == 1000


def test_the_two_loops_fail_alike(monkeypatch, tmp_path, native_lag):
    def failing():
        system = System(stop=2.0, step=0.01)
        system.add("source", "signal_source", parameters={"shape": "constant", "offset": 1.0})
        system.add("lag", str(native_lag), parameters={"fail_at": 0.5})
        system.connect("source.y", "lag.u")
        return system

    def not_finite():
        system = System(stop=1.0, step=0.01)
        system.add("lag", str(native_lag), parameters={"nan_at": 0.3}, start={"u": 1.0})
        return system

    for make, message in ((failing, "lag failed doStep(0.5, 0.01) at t = 0.5 s with status error"),
                          (not_finite, "lag.y is not finite (nan) at t = 0.3 s")):
        runs = both_loops(monkeypatch, tmp_path, make)
        (c_bytes, c_error), (py_bytes, py_error) = runs["c"], runs["python"]
        assert isinstance(c_error, SimulationError) and isinstance(py_error, SimulationError)
        assert message in str(c_error) and str(c_error) == str(py_error)
        assert c_error.time == py_error.time and c_bytes == py_bytes


def test_an_algebraic_loop_runs_the_python_loop(monkeypatch):
    system = System(stop=0.1, step=0.01, loop_solver="fixed-point")
    system.add("a", "pid_controller", parameters={"kp": 0.5}, start={"r": 1.0})
    system.add("b", "pid_controller", parameters={"kp": 0.5}, start={"r": 0.0})
    system.connect("a.u", "b.y")
    system.connect("b.u", "a.y")
    system.validate()
    master = Master(system)
    try:
        result = master.run()
        assert master.loop_mode and result.info["loop_iterations_max"] > 2
    finally:
        master.close()
