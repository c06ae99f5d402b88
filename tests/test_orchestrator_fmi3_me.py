"""The orchestrator runs FMI 3.0 co-simulation FMUs and Model Exchange FMUs (FMI 2.0 and 3.0) mixed
with FMI 2.0 FMUs, with the step semantics of CONVENTIONS.md (issue 18, item 3).

* FMI 3.0 CS: our own (``fmi = 3``: ``ftc-fmu build --fmi 3``) and foreign ones (``tests/native/lag3.c``,
  compiled here: the first-order lag of ``native_lag.c`` with variables of most FMI 3.0 types)
  give, mixed with FMI 2.0 FMUs, the all-FMI 2.0 run bit for bit.
* Model Exchange: the mass-spring-damper of ``tests/native/msd_model.h`` (``msd_me2``: FMI 2.0 ME +
  CS, ``msd_me3``: FMI 3.0 ME), whose derivatives are the operations of our CS plant's kernel,
  coupled with our PID controller FMU: ``solver = "rk4"`` with the CS plant's ``substeps`` gives the
  CS plant run bit for bit; ``solver = "cvode"`` stays within its tolerance (per step) of it.
* State events and time of events, FMU failures, termination; scenario errors in one line naming the
  file and key.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator import System
from orchestrator.errors import FmuLoadError, ScenarioError, SimulationError
from orchestrator.sim.scenario import load_scenario
from tests.native_fmu import build_native_lag, build_test_fmu

STEP = 1e-3
STOP = 3.0


@pytest.fixture(scope="module")
def test_fmus(tmp_path_factory):
    """The test suite's FMI 3.0 and ME FMUs, compiled once: name -> path."""
    folder = tmp_path_factory.mktemp("fmi3_me")
    paths = {name: build_test_fmu(name, folder) for name in ("lag3", "msd_me2", "msd_me3")}
    paths["native_lag"] = build_native_lag(folder)
    return paths


def pid_loop(plant: str, stop: float = STOP, **plant_keys) -> System:
    """Our demo's closed loop (scenarios/demo.toml without the fault): step reference, our PID
    controller FMU, the plant ``plant`` (our FMU name or a path)."""
    system = System(stop=stop, step=STEP)
    system.add("reference", "signal_source", parameters=dict(shape="step", amplitude=1.0, t_start=0.5))
    system.add("controller", "pid_controller",
               parameters=dict(kp=50.0, ki=80.0, kd=8.0, tf=0.01, u_min=-50.0, u_max=50.0))
    system.add("plant", plant, parameters=dict(m=1.0, c=0.4, k=4.0, x0=0.0), **plant_keys)
    system.connect("reference.y", "controller.r")
    system.connect("plant.x", "controller.y")
    system.connect("controller.u", "plant.f")
    system.record = ["plant.x", "plant.v", "controller.u"]
    return system


@pytest.fixture(scope="module")
def cs_run():
    """The loop with our CS mass-spring-damper FMU (RK4, substeps = 10)."""
    return pid_loop("mass_spring_damper").run()


# ---------------------------------------------------------------------------------------- ME: RK4
@pytest.mark.parametrize("fmu, keys", [
    ("msd_me3", {}),                                   # FMI 3.0, ME only: runs as ME without interface
    ("msd_me2", {"interface": "model-exchange"}),      # FMI 2.0 with both interfaces: ME on request
])
def test_me_plant_with_rk4_matches_the_cs_plant_bit_for_bit(test_fmus, cs_run, fmu, keys):
    result = pid_loop(str(test_fmus[fmu]), solver="rk4", substeps=10, **keys).run()
    assert result.info["status"] == "completed"
    for signal in ("plant.x", "plant.v", "controller.u"):
        assert np.array_equal(result[signal], cs_run[signal]), signal
    # the loop did something: the plant tracks the step
    assert abs(result["plant.x"][-1] - 1.0) < 0.05


def test_rk4_with_other_substeps_differs_slightly(test_fmus, cs_run):
    result = pid_loop(str(test_fmus["msd_me3"]), solver="rk4", substeps=3).run()
    difference = np.max(np.abs(result["plant.x"] - cs_run["plant.x"]))
    assert 0.0 < difference < 1e-9


def test_the_cs_interface_of_a_two_interface_fmu_is_the_default(test_fmus, cs_run):
    system = pid_loop(str(test_fmus["msd_me2"]))
    assert system.description("plant").interface == "co-simulation"
    assert np.array_equal(system.run()["plant.x"], cs_run["plant.x"])


# ---------------------------------------------------------------------------------------- ME: CVode
@pytest.mark.parametrize("fmu", ["msd_me2", "msd_me3"])
def test_me_plant_with_cvode_stays_within_its_tolerance(test_fmus, cs_run, fmu):
    """CVode bounds the local error of each communication step by its relative tolerance (absolute:
    tolerance x nominal = tolerance); it restarts at every step (the command changes), so over N steps
    the error is within N x tolerance. The CS plant's RK4 (dt = 1e-4 s, error ~1e-14) is the reference."""
    interface = {"interface": "model-exchange"} if fmu == "msd_me2" else {}
    errors = {}
    for tolerance in (1e-6, 1e-8):
        result = pid_loop(str(test_fmus[fmu]), solver="cvode", tolerance=tolerance, **interface).run()
        assert result.info["status"] == "completed"
        steps = len(result.time) - 1
        errors[tolerance] = float(np.max(np.abs(result["plant.x"] - cs_run["plant.x"])))
        assert errors[tolerance] <= steps * tolerance, (tolerance, errors[tolerance])
    assert errors[1e-8] < errors[1e-6] / 10  # it converges with the tolerance


def test_cvode_is_the_default_solver_and_open_loop_error_is_of_the_tolerance(test_fmus):
    def run(plant, **keys):
        system = System(stop=2.0, step=STEP)
        system.add("plant", plant, parameters=dict(m=1.0, c=0.4, k=4.0, x0=1.0), start=dict(f=0.5), **keys)
        return system.run()
    reference = run("mass_spring_damper")
    result = run(str(test_fmus["msd_me3"]))  # no solver: cvode, tolerance 1e-6
    error = np.max(np.abs(result["plant.x"] - reference["plant.x"]))
    assert error < 1e-4  # the input never changes: one CVode integration over the run


# ---------------------------------------------------------------------------------------- ME: events
@pytest.mark.parametrize("solver", ["rk4", "cvode"])
def test_me_state_events_are_handled(test_fmus, solver):
    """x crosses 0 (counted) and hits a wall at x = -0.5 (v := -0.8 v): both are state events."""
    system = System(stop=4.0, step=1e-2)
    keys = dict(substeps=20) if solver == "rk4" else dict(tolerance=1e-8)
    system.add("plant", str(test_fmus["msd_me3"]), parameters=dict(c=0.0, x0=1.0, wall=-0.5, e=0.8),
               start=dict(f=0.0), solver=solver, **keys)
    result = system.run()
    x, v = result["plant.x"], result["plant.v"]
    assert result["plant.bounces"][-1] >= 2
    assert result["plant.crossings"][-1] >= 2
    assert x.min() > -0.5 - 0.02  # the wall holds (to one sub-step for RK4)
    # energy is lost at each bounce: the amplitude above 0 decreases
    assert v.max() <= 2.0 + 1e-6


def test_me_failure_stops_the_run_with_the_fmu_message(test_fmus):
    system = pid_loop(str(test_fmus["msd_me3"]), stop=1.0, solver="rk4")
    system.components["plant"].parameters["fail_at"] = 0.5
    with pytest.raises(SimulationError) as caught:
        system.run()
    message = str(caught.value)
    # the RK4 stage at t + h of the step from 0.499 s evaluates the derivatives at 0.5 s
    assert "plant failed doStep(0.499, 0.001) at t = 0.499 s with status error" in message
    assert "rk4: getDerivatives returned error at t = 0.5 s" in message
    assert "msd_me3: injected failure of the derivatives at t = 0.5 s" in message
    assert caught.value.result is not None and caught.value.result.time[-1] == pytest.approx(0.499)


def test_an_me_component_runs_again_after_reset(test_fmus):
    """A master reused for a second run (campaigns) resets and re-initializes the ME FMU."""
    from orchestrator.sim.master import Master

    system = pid_loop(str(test_fmus["msd_me2"]), stop=0.5, interface="model-exchange", solver="cvode")
    system.validate()
    master = Master(system)
    try:
        first = master.run()
        second = master.run()
    finally:
        master.close()
    assert np.array_equal(first["plant.x"], second["plant.x"])


# ---------------------------------------------------------------------------------------- FMI 3.0 CS
def test_our_fmi3_fmus_mixed_with_fmi2_ones_give_the_fmi2_run(cs_run):
    """The controller and the reference as FMI 3.0 FMUs (fmi = 3), the plant FMI 2.0."""
    system = pid_loop("mass_spring_damper")
    system.components["controller"].fmi = 3
    system.components["reference"].fmi = 3
    assert system.description("controller").fmi_major == 3
    result = system.run()
    for signal in ("plant.x", "controller.u"):
        assert np.array_equal(result[signal], cs_run[signal]), signal


def test_fmi3_plant_with_fmi2_controller(cs_run):
    system = pid_loop("mass_spring_damper", fmi=3)
    assert np.array_equal(system.run()["plant.x"], cs_run["plant.x"])


def lag_system(lag: Path, stop: float = 1.0, **lag_parameters) -> System:
    system = System(stop=stop, step=0.01)
    system.add("source", "signal_source", parameters=dict(shape="sine", amplitude=1.0, omega=6.0))
    system.add("lag", str(lag), parameters=dict(K=2.0, T=0.5, **lag_parameters))
    system.connect("source.y", "lag.u")
    return system


def test_a_foreign_fmi3_fmu_mixed_with_fmi2_gives_the_fmi2_fmu_run(test_fmus):
    fmi3 = lag_system(test_fmus["lag3"]).run()
    fmi2 = lag_system(test_fmus["native_lag"]).run()
    assert np.array_equal(fmi3["lag.y"], fmi2["lag.y"])
    assert fmi3["lag.ku"].dtype == np.float64  # Float32 output, widened
    np.testing.assert_allclose(fmi3["lag.ku"], 2.0 * fmi3["source.y"], rtol=1e-6, atol=1e-7)
    # UInt16 and Int64 outputs: doSteps done (read at t_k after k steps), Boolean output
    assert list(fmi3["lag.steps"][:4]) == [0, 1, 2, 3]
    assert fmi3["lag.count"][-1] == 100
    assert set(np.unique(fmi3["lag.positive"])) <= {0, 1}


def test_fmi3_typed_inputs_parameters_and_connections(test_fmus):
    """Int8 and Boolean inputs from start values and from connections (UInt16 -> Int8, Boolean ->
    Boolean, staged through the orchestrator's integer buffer), Int64 and String parameters."""
    base = lag_system(test_fmus["lag3"]).run()
    system = lag_system(test_fmus["lag3"], count_start=5, label="another")
    system.components["lag"].start.update(level=1, hold=False)
    system.add("lag2", str(test_fmus["lag3"]), parameters=dict(K=0.0, T=0.1))
    system.connect("lag.steps", "lag2.level")
    system.connect("lag.positive", "lag2.hold")
    result = system.run()
    assert result["lag.count"][-1] == 105
    # the Int8 level adds 1 to the target K u: y - y_base = 1 - exp(-t / T) (exactly, the lag is linear)
    np.testing.assert_allclose(result["lag.y"] - base["lag.y"], 1.0 - np.exp(-result.time / 0.5), atol=1e-12)
    # lag2 follows lag.steps (its target) while lag is not positive, and holds otherwise
    y2, positive = result["lag2.y"], result["lag.positive"].astype(bool)
    held = np.flatnonzero(positive[:-1])
    assert len(held) > 10 and np.array_equal(y2[held + 1], y2[held])
    assert y2[-1] > 0.1  # and moved towards lag.steps (> 0) while not held


def test_fmi3_termination_ends_the_run_as_terminated(test_fmus):
    result = lag_system(test_fmus["lag3"], terminate_at=0.25).run()
    assert result.info["status"] == "terminated"
    assert "terminateSimulation = true" in result.info["message"]
    assert result.time[-1] == pytest.approx(0.25)


def test_fmi3_failure_names_the_component_and_the_fmu_message(test_fmus):
    with pytest.raises(SimulationError) as caught:
        lag_system(test_fmus["lag3"], fail_at=0.3).run()
    assert "lag failed doStep(0.3" in str(caught.value)
    assert "lag3: injected failure in doStep" in str(caught.value)


# ---------------------------------------------------------------------------------------- scenario errors
SCENARIO = """
[experiment]
stop = 1.0
step = 0.01

[components.plant]
fmu = "{fmu}"
start = {{ f = 0.0 }}
{keys}
"""


@pytest.mark.parametrize("fmu, keys, entry, expected", [
    ("msd_me3", 'solver = "euler"', "components.plant.solver", "expected 'rk4' (with substeps"),
    ("msd_me3", 'solver = "cvode"\nsubsteps = 4', "components.plant.substeps", "substeps is for solver = 'rk4'"),
    ("msd_me3", 'solver = "rk4"\ntolerance = 1e-6', "components.plant.tolerance", "tolerance is for solver = 'cvode'"),
    ("msd_me3", 'solver = "rk4"\nsubsteps = 0', "components.plant.substeps", "expected an integer >= 1"),
    ("msd_me3", 'solver = "rk4"\nsubsteps = 2.5', "components.plant.substeps", "expected an integer >= 1"),
    ("msd_me3", 'tolerance = 2.0', "components.plant.tolerance", "expected a number in (0, 1)"),
    ("msd_me3", 'tolerance = "tight"', "components.plant.tolerance", "expected a number in (0, 1)"),
    ("msd_me3", 'interface = "co-simulation"', "components.plant.interface", "has no co-simulation interface"),
    ("msd_me3", 'interface = "me"', "components.plant.interface", "expected one of co-simulation, model-exchange"),
    ("msd_me2", 'solver = "rk4"', "components.plant.solver", "only for Model Exchange components"),
    ("lag3", 'interface = "model-exchange"', "components.plant.interface", "has no model-exchange interface"),
    ("msd_me3", 'fmi = 3', "components.plant.fmi", "only for our FMUs named by name"),
])
def test_bad_solver_settings_are_one_line_naming_file_and_key(test_fmus, tmp_path, fmu, keys, entry, expected):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(SCENARIO.format(fmu=test_fmus[fmu].as_posix(), keys=keys))
    if fmu == "lag3":
        scenario.write_text(scenario.read_text().replace("f = 0.0", "u = 0.0"))
    system = load_scenario(scenario)
    with pytest.raises(ScenarioError) as caught:
        system.validate()
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{scenario}: {entry}: "), message
    assert expected in message


def test_fmi_key_of_our_fmus(tmp_path):
    scenario = tmp_path / "fmi.toml"
    scenario.write_text(SCENARIO.format(fmu="mass_spring_damper", keys="fmi = 4"))
    with pytest.raises(ScenarioError, match=r"components\.plant\.fmi: fmi = 4 is not allowed: expected 2 or 3"):
        load_scenario(scenario).validate()


def test_a_scenario_file_with_an_me_plant_runs(test_fmus, tmp_path):
    scenario = tmp_path / "me.toml"
    scenario.write_text(SCENARIO.format(fmu=test_fmus["msd_me3"].as_posix(), keys='solver = "rk4"\nsubsteps = 5'))
    system = load_scenario(scenario)
    result = system.run()
    assert result.info["status"] == "completed"
    assert math.isclose(result["plant.x"][0], 1.0)


# ---------------------------------------------------------------------------------------- our ME plants
@pytest.mark.parametrize("fmi", [2, 3])
def test_our_me_plant_with_our_controller_rk4_is_the_cs_plant_bit_for_bit(cs_run, fmi):
    """Our native ME mass-spring-damper (``ftc-fmu build --interface me``, FMI 2.0 and 3.0) named in
    the scenario with interface = "model-exchange", coupled with our PID controller FMU: RK4 with
    the CS plant's substeps (10) gives the CS plant run bit for bit."""
    system = pid_loop("mass_spring_damper", interface="model-exchange", solver="rk4", substeps=10, fmi=fmi)
    description = system.description("plant")
    assert (description.interface, description.fmi_major) == ("model-exchange", fmi)
    result = system.run()
    for signal in ("plant.x", "plant.v", "controller.u"):
        assert np.array_equal(result[signal], cs_run[signal]), signal
    assert result.info["interfaces"] == {"reference": "FMI 2.0 co-simulation", "controller": "FMI 2.0 co-simulation",
                                         "plant": f"FMI {fmi}.0 model-exchange (rk4, 10 substeps)"}


@pytest.mark.parametrize("fmi", [2, 3])
def test_our_me_plant_with_cvode_is_within_its_tolerance_of_the_cs_plant(cs_run, fmi):
    tolerance = 1e-8
    result = pid_loop("mass_spring_damper", interface="model-exchange", solver="cvode", tolerance=tolerance,
                      fmi=fmi).run()
    steps = len(result.time) - 1
    error = float(np.max(np.abs(result["plant.x"] - cs_run["plant.x"])))
    assert 0.0 < error <= steps * tolerance


@pytest.mark.parametrize("plant", ["arm_one_link", "mimo_pendulum_plant", "halfcar_plant", "agv_vehicle",
                                   "hosys_coupled_pendulum_plant", "hosys_plant3", "mimo_quadrotor_attitude_plant"])
def test_other_me_plants_run_open_loop_like_their_cs_plant(plant):
    """Every input at its start value: the ME plant with RK4 and the CS plant's sub-steps per
    communication step (``kernel_substeps``) gives the CS plant's outputs bit for bit."""
    from ftc_fmu.fmu.registry import load_slave_class

    step = 1e-3
    substeps = load_slave_class(plant).block_class().rk4_substeps(step)

    moving = {"mimo_quadrotor_attitude_plant": dict(phi_dot_0=0.5, theta_dot_0=-0.3, psi_dot_0=0.2)}

    def run(**keys):
        system = System(stop=0.3, step=step)
        system.add("plant", plant, parameters=moving.get(plant), **keys)
        return system.run()
    cs = run()
    me = run(interface="model-exchange", solver="rk4", substeps=int(substeps))
    assert cs.signals == me.signals
    assert any(np.ptp(cs[name]) > 0 for name in cs.signals), "the plant stays at rest: nothing compared"
    for name in cs.signals:
        assert np.array_equal(cs[name], me[name]), name


def test_a_block_without_me_build_is_refused_naming_interface():
    system = pid_loop("mass_spring_damper")
    system.components["controller"].interface = "model-exchange"
    with pytest.raises(ScenarioError, match=r"components\.controller\.interface: interface = 'model-exchange': "
                                            r"pid_controller has no Model Exchange FMU \(only our plants"):
        system.validate()


def test_the_demo_with_our_fmi3_me_plant_and_fmi3_controller_is_the_demo_bit_for_bit():
    """scenarios/demo.toml (reference, PID controller, actuator fault, plant) over its 10 s, once as it
    is (FMI 2.0 CS) and once with the plant as our FMI 3.0 ME FMU (RK4, substeps 10) and the
    controller as our FMI 3.0 CS FMU, mixed with the FMI 2.0 fault and reference FMUs."""
    demo = Path(__file__).resolve().parent.parent / "scenarios" / "demo.toml"
    reference = load_scenario(demo).run()
    mixed = load_scenario(demo)
    plant = mixed.components["plant"]
    plant.interface, plant.solver, plant.substeps, plant.fmi = "model-exchange", "rk4", 10, 3
    mixed.components["controller"].fmi = 3
    result = mixed.run()
    assert (mixed.description("plant").interface, mixed.description("plant").fmi_major) == ("model-exchange", 3)
    assert result.signals == reference.signals
    for signal in reference.signals:
        assert np.array_equal(result[signal], reference[signal]), signal


@pytest.mark.parametrize("fmu, solver", [("msd_me3", "rk4"), ("msd_me3", "cvode"), ("msd_me2", "cvode")])
def test_me_time_events_are_handled_at_their_time(test_fmus, fmu, solver):
    """The FMU's nextEventTime (kick_at = 0.2505 s, inside a communication step and, for RK4 with
    substeps = 4, at the end of a sub-step): v := v + 1 there. CVode integrates exactly up to it;
    RK4 handles it at the end of the sub-step that reaches it. The CS reference is the ME run
    without the kick plus the kick's free response, here checked through v's jump."""
    interface = {"interface": "model-exchange"} if fmu == "msd_me2" else {}
    keys = dict(substeps=4) if solver == "rk4" else dict(tolerance=1e-10)

    def run(kick):
        system = System(stop=0.5, step=2e-3)
        system.add("plant", str(test_fmus[fmu]), parameters=dict(x0=0.0, kick_at=0.2505, kick=kick),
                   start=dict(f=0.0), solver=solver, **keys, **interface)
        system.record = ["plant.v", "plant.kicks"]
        return system.run()
    kicked, still = run(1.0), run(0.0)
    assert kicked["plant.kicks"][-1] == 1 and still["plant.kicks"][-1] == 1  # the event happens either way
    jump = kicked["plant.v"] - still["plant.v"]
    before = kicked.time < 0.2505
    assert np.all(jump[before] == 0.0)
    # after the kick: the free response of v to v(t_kick) = 1 (x = 0), m = 1, c = 0.4, k = 4
    t = kicked.time[~before] - 0.2505
    wd = math.sqrt(4.0 - 0.04)
    expected = np.exp(-0.2 * t) * (np.cos(wd * t) - 0.2 / wd * np.sin(wd * t))
    np.testing.assert_allclose(jump[~before], expected, atol=1e-6 if solver == "cvode" else 1e-9)


@pytest.mark.parametrize("fmu, solver", [("msd_me3", "rk4"), ("msd_me3", "cvode"), ("msd_me2", "rk4")])
def test_me_discrete_inputs_are_set_in_event_mode(test_fmus, fmu, solver):
    """``locked`` (a Boolean input, discrete) is refused by the test FMUs in continuous-time mode, as
    FMI requires: driven by a connection (an FMI 3.0 Boolean output: lag3.positive, true once the
    lag's output rises after the step at 0.3 s), it is set at the communication points in event
    mode, and from the next step on the mass is held."""
    interface = {"interface": "model-exchange"} if fmu == "msd_me2" else {}
    system = System(stop=1.0, step=1e-2)
    system.add("source", "signal_source", parameters=dict(shape="step", amplitude=1.0, t_start=0.3))
    system.add("lag", str(test_fmus["lag3"]))
    system.add("plant", str(test_fmus[fmu]), parameters=dict(x0=1.0), start=dict(f=0.0), solver=solver,
               **interface)
    system.connect("source.y", "lag.u")
    system.connect("lag.positive", "plant.locked")
    system.record = ["lag.positive", "plant.x", "plant.v"]
    result = system.run()
    assert result.info["status"] == "completed"
    positive = result["lag.positive"].astype(bool)
    first = int(np.flatnonzero(positive)[0])
    x = result["plant.x"]
    assert np.all(np.diff(x[:first + 1]) != 0.0)  # moving until the command arrives
    assert np.all(x[first:] == x[first])  # held from the communication point where locked became true


def test_me_discrete_input_start_value(test_fmus):
    system = System(stop=0.5, step=1e-2)
    system.add("plant", str(test_fmus["msd_me3"]), parameters=dict(x0=1.0), start=dict(f=0.0, locked=True),
               solver="cvode")
    result = system.run()
    assert np.all(result["plant.x"] == 1.0)


@pytest.mark.parametrize("scenario", ["arm/case1.toml", "agv/dlc_pos_cbc_ftc.toml", "mimo/pend_bias.toml",
                                      "hosys/ex1_dead_zone.toml"])
def test_closed_loop_scenarios_with_our_me_plants_are_bit_for_bit(scenario):
    """Our systems' own scenarios (plant, controllers, faults, sources; 400 steps), once as they are
    and once with every plant as our ME FMU integrated by the orchestrator's RK4 with the CS plant's
    sub-steps: every recorded signal is the same. (The half-car is not here: its CS step extrapolates
    the road input over the step, z0 + dz0 (s - t), which inputs held by the importer cannot be.)"""
    from ftc_fmu.fmu.registry import is_plant, load_slave_class

    path = Path(__file__).resolve().parent.parent / "scenarios" / scenario
    reference, me = load_scenario(path), load_scenario(path)
    for system in (reference, me):
        system.stop = system.start + 400 * system.step
    plants = [n for n, spec in me.components.items() if not spec.fmu.endswith(".fmu") and is_plant(spec.fmu)]
    assert plants
    for name in plants:
        spec = me.components[name]
        block = load_slave_class(spec.fmu).block_class(**spec.parameters)
        spec.interface, spec.solver = "model-exchange", "rk4"
        spec.substeps = int(block.rk4_substeps(me.step * spec.rate))
    a, b = reference.run(), me.run()
    assert all(me.description(n).interface == "model-exchange" for n in plants)
    assert a.signals == b.signals
    for signal in a.signals:
        assert np.array_equal(a[signal], b[signal]), signal


@pytest.mark.parametrize("where, expected", [
    ("parameter", "lag.blob: FMI 3.0 Binary variables are not supported by the orchestrator"),
    ("record", "lag.gains: FMI 3.0 array variables (<Dimension>) are not supported by the orchestrator"),
])
def test_fmi3_variables_the_orchestrator_does_not_exchange_are_named(test_fmus, where, expected):
    system = lag_system(test_fmus["lag3"])
    if where == "parameter":
        system.components["lag"].parameters["blob"] = "00"
    else:
        system.record = ["lag.y", "lag.gains"]
    with pytest.raises(ScenarioError) as caught:
        system.validate()
    assert expected in str(caught.value)
    # and the rest of the FMU runs
    assert lag_system(test_fmus["lag3"]).run().info["status"] == "completed"
