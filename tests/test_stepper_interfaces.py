"""The compiled step loop (orchestrator/sim/stepper.c) runs every interface the master runs (issue 28):
FMI 3.0 co-simulation mixed with FMI 2.0 (typed staging, termination, failures, a value the master's
32-bit integers cannot hold) and Model Exchange components, with the rows of the Python loop byte
for byte (every run here is made by both loops and compared, ``tests/step_loops.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator import System
from orchestrator.errors import SimulationError
from orchestrator.sim import stepper
from tests.native_fmu import build_native_lag, build_test_fmu
from tests.step_loops import runs_through_both_loops  # noqa: F401 (a fixture)

pytestmark = [pytest.mark.usefixtures("runs_through_both_loops"),
              pytest.mark.skipif(stepper.load() is None, reason="no C compiler: only the Python loop runs")]


@pytest.fixture(scope="module")
def test_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("interfaces")
    paths = {name: build_test_fmu(name, folder) for name in ("lag3", "msd_me2", "msd_me3")}
    paths["native_lag"] = build_native_lag(folder)
    return paths


def lag_loop(lag3, stop: float = 1.0, **lag_parameters) -> System:
    """A sine into the FMI 3.0 lag (Float64, Float32, UInt16, Int64, Boolean outputs), whose UInt16 and
    Boolean outputs drive the Int8 and Boolean inputs of a second FMI 3.0 lag; an FMI 2.0 source."""
    system = System(stop=stop, step=0.01)
    system.add("source", "signal_source", parameters=dict(shape="sine", amplitude=1.0, omega=6.0))
    system.add("lag", str(lag3), parameters=dict(K=2.0, T=0.5, **lag_parameters), start=dict(level=0, hold=False))
    system.add("lag2", str(lag3), parameters=dict(K=0.0, T=0.1))
    system.connect("source.y", "lag.u")
    system.connect("lag.steps", "lag2.level")
    system.connect("lag.positive", "lag2.hold")
    system.connect("lag.ku", "lag2.u")
    return system


def test_fmi2_and_fmi3_co_simulation_run_in_the_compiled_loop(test_fmus, runs_through_both_loops):
    result = lag_loop(test_fmus["lag3"]).run()
    assert result.info["status"] == "completed"
    assert [loop for _, loop in runs_through_both_loops] == ["compiled"]
    assert result.info["interfaces"] == {"source": "FMI 2.0 co-simulation", "lag": "FMI 3.0 co-simulation",
                                         "lag2": "FMI 3.0 co-simulation"}
    # the staged values went through: Float32 ku = K u (to float precision), UInt16 steps count the doSteps
    np.testing.assert_allclose(result["lag.ku"], 2.0 * result["source.y"], rtol=1e-6, atol=1e-7)
    assert list(result["lag.steps"][:4]) == [0, 1, 2, 3] and result["lag.count"][-1] == 100
    assert result["lag2.y"][-1] != 0.0


def test_fmi3_termination_and_failure_in_the_compiled_loop(test_fmus, runs_through_both_loops):
    terminated = lag_loop(test_fmus["lag3"], terminate_at=0.25).run()
    assert terminated.info["status"] == "terminated" and terminated.time[-1] == pytest.approx(0.25)
    with pytest.raises(SimulationError, match=r"lag failed doStep\(0\.3.*lag3: injected failure"):
        lag_loop(test_fmus["lag3"], fail_at=0.3).run()
    assert [loop for _, loop in runs_through_both_loops] == ["compiled", "compiled"]


def test_an_int64_output_beyond_32_bits_stops_both_loops_naming_it(test_fmus):
    # count = count_start + doSteps done: 2^31 - 3 + 3 does not fit the master's int buffer at t = 0.03
    with pytest.raises(SimulationError) as caught:
        lag_loop(test_fmus["lag3"], count_start=2**31 - 3).run()
    message = str(caught.value)
    assert "lag failed reading" in message and "at t = 0.03 s" in message
    assert "count = 2147483648 does not fit the orchestrator's 32-bit integer connections (Int64" in message


def demo_loop(**plant_keys) -> System:
    """The demo's closed loop (step reference, our PID controller, our mass-spring-damper)."""
    system = System(stop=1.0, step=1e-3)
    system.add("reference", "signal_source", parameters=dict(shape="step", amplitude=1.0, t_start=0.5))
    system.add("controller", "pid_controller", parameters=dict(kp=50.0, ki=80.0, kd=8.0, tf=0.01))
    system.add("plant", "mass_spring_damper", parameters=dict(m=1.0, c=0.4, k=4.0), **plant_keys)
    system.connect("reference.y", "controller.r")
    system.connect("plant.x", "controller.y")
    system.connect("controller.u", "plant.f")
    return system


def count_go_on(monkeypatch):
    """The calls of the ME components' ``go_on`` (the compiled loop handing a step to Python)."""
    from orchestrator.fmu import model_exchange

    calls = []
    for cls in (model_exchange.ModelExchange2Component, model_exchange.ModelExchange3Component):
        def spy(self, t, h, _original=cls.go_on):
            calls.append(t)
            return _original(self, t, h)
        monkeypatch.setattr(cls, "go_on", spy)
    return calls


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("solver", ["rk4", "cvode"])
def test_our_me_plant_is_integrated_in_c(monkeypatch, runs_through_both_loops, fmi, solver):
    calls = count_go_on(monkeypatch)
    keys = dict(substeps=10) if solver == "rk4" else dict(tolerance=1e-8)
    result = demo_loop(interface="model-exchange", solver=solver, fmi=fmi, **keys).run()
    assert result.info["status"] == "completed" and runs_through_both_loops[-1][1] == "compiled"
    assert calls == []  # Python made no step
    cs = demo_loop().run()  # the CS plant: RK4 with 10 sub-steps inside its doStep
    if solver == "rk4":  # the same arithmetic: bit for bit
        assert np.array_equal(result["plant.x"], cs["plant.x"])
    else:
        assert 0.0 < np.max(np.abs(result["plant.x"] - cs["plant.x"])) <= 1000 * 1e-8


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("solver", ["rk4", "cvode"])
def test_state_events_are_handled_in_c(monkeypatch, tmp_path_factory, runs_through_both_loops, fmi, solver):
    """The Reference FMU BouncingBall (h = 1, e = 0.7) bounces at t = sqrt(2 / g) = 0.4515 s, then
    0.7 times the previous flight later: impacts at 0.45 s and 1.08 s (the third at 1.53 s). The
    compiled loop finds them and makes their event iterations (no step is Python's), and the rows
    are the Python loop's byte for byte."""
    from tests.native_fmu import build_reference_fmu

    calls = count_go_on(monkeypatch)
    path = build_reference_fmu("BouncingBall", fmi, tmp_path_factory.mktemp(f"bouncing{fmi}"))
    system = System(stop=1.5, step=1e-2)
    keys = dict(substeps=10) if solver == "rk4" else dict(tolerance=1e-8)
    system.add("ball", str(path), interface="model-exchange", solver=solver, **keys)
    result = system.run()
    assert runs_through_both_loops[-1][1] == "compiled" and calls == []
    v = result["ball.v"]
    rises = np.flatnonzero((v[1:] > 0) & (v[:-1] <= 0)) + 1  # the rows where the ball goes up again
    assert [round(result.time[i], 2) for i in rises] in ([0.46, 1.09], [0.46, 1.08], [0.45, 1.08], [0.45, 1.09])


def test_discrete_inputs_and_failures_of_an_me_fmu_in_c(monkeypatch, test_fmus, runs_through_both_loops):
    """msd_me3 has a Boolean input (locked): each step starts with an event iteration and ends in
    event mode, made by the compiled loop; its injected failure of the derivatives stops the run
    with the message of the Python loop (compared by the fixture: the same text)."""
    calls = count_go_on(monkeypatch)
    for solver in ("rk4", "cvode"):
        system = System(stop=1.0, step=1e-2)
        system.add("plant", str(test_fmus["msd_me3"]), parameters=dict(fail_at=0.5), start=dict(f=1.0, locked=False),
                   solver=solver)
        with pytest.raises(SimulationError) as caught:
            system.run()
        assert f"{solver}: getDerivatives returned error at t = 0.5" in str(caught.value) or solver == "cvode"
        assert "msd_me3: injected failure of the derivatives" in str(caught.value)
    assert calls == [] and [loop for _, loop in runs_through_both_loops] == ["compiled", "compiled"]


@pytest.mark.parametrize("fmi", [2, 3])
def test_an_me_cvode_component_finishes_the_step_another_ended(tmp_path_factory, runs_through_both_loops, fmi):
    """The Reference FMU Stair (co-simulation) ends the run in its completed step at 9 s; VanDerPol
    (Model Exchange, CVode), after it in the step order, still makes its step, which Python makes,
    with the compiled loop's CVode (so with its history, as the Python loop's CVode has its own):
    the rows are the Python loop's byte for byte, the last is the full communication point 9 s."""
    from tests.native_fmu import build_reference_fmu

    folder = tmp_path_factory.mktemp(f"stair{fmi}")
    system = System(stop=10.0, step=0.2)
    system.add("stair", str(build_reference_fmu("Stair", fmi, folder)))
    system.add("vdp", str(build_reference_fmu("VanDerPol", fmi, folder)), interface="model-exchange",
               solver="cvode")
    result = system.run()
    assert result.info["status"] == "terminated" and result.time[-1] == 9.0
    assert runs_through_both_loops[-1][1] == "compiled"
    assert np.ptp(result["vdp.x0"][-10:]) > 0.1  # still oscillating at the end


def test_a_cvode_component_with_inputs_c_cannot_read_hands_its_steps_to_python(monkeypatch, runs_through_both_loops):
    """(As if its input were of an FMI 3.0 type the C code does not read, e.g. Float32.) The
    compiled loop hands each of its steps to Python and goes on with the next operation; the rows
    are the Python loop's byte for byte."""
    from orchestrator.fmu import model_exchange

    monkeypatch.setattr(model_exchange.ModelExchange2Component, "compiled_input", lambda self, variable: None)
    calls = count_go_on(monkeypatch)
    result = demo_loop(interface="model-exchange", solver="cvode", fmi=2).run()
    assert result.info["status"] == "completed" and runs_through_both_loops[-1][1] == "compiled"
    assert len(calls) == 1000 and calls[:2] == [0.0, 0.001]
