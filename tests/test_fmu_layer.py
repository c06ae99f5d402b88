"""The authoring layer: every FMU validates, declares its variables correctly and runs in FMPy."""

import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from ftc_fmu.controllers.pid import PID
from ftc_fmu.fmu.registry import available_scripts, load_slave_class
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper, analytic_response
from ftc_fmu.sources.signal import SignalSource

from .fmi_helpers import bundled_module, extracted, open_fmu

ALL_FMUS = sorted(available_scripts())


@pytest.mark.parametrize("name", ALL_FMUS)
def test_fmpy_validate_reports_zero_problems(fmu, name):
    path = fmu(name)
    assert validate_fmu(str(path)) == []
    completed = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(path)],
                               capture_output=True, text=True)
    assert completed.returncode == 0, completed.stdout + completed.stderr


@pytest.mark.parametrize("name", ALL_FMUS)
def test_model_description_declares_variables_correctly(fmu, name):
    path = fmu(name)
    block_class = load_slave_class(name).block_class
    description = fmpy.read_model_description(str(path))
    by_name = {v.name: v for v in description.modelVariables}
    assert description.coSimulation.canGetAndSetFMUstate
    assert description.coSimulation.modelIdentifier == name
    experiment = block_class.default_experiment
    assert float(description.defaultExperiment.stepSize) == experiment.step_size
    assert float(description.defaultExperiment.stopTime) == experiment.stop_time
    for variable in description.modelVariables:
        if variable.type in ("Integer", "Boolean", "String"):
            assert variable.variability != "continuous", variable.name
        if variable.causality == "parameter":
            assert variable.variability in ("fixed", "tunable"), variable.name
    for parameter in block_class.parameters:
        variable = by_name[parameter.name]
        if variable.type == "Real":
            assert (variable.unit or "") == parameter.unit
            if parameter.min is not None:
                assert float(variable.min) == pytest.approx(parameter.min)
        assert variable.description.startswith(parameter.description)
    index = {v.name: i + 1 for i, v in enumerate(description.modelVariables)}
    outputs = {u.variable.name: u for u in description.outputs}
    assert set(outputs) == {o.name for o in block_class.outputs}
    for output in block_class.outputs:
        declared = sorted(v.name for v in outputs[output.name].dependencies)
        assert declared == sorted(output.depends_on), output.name
        assert by_name[output.name].initial == "calculated"
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        assert "documentation/index.html" in names
        assert any(n.startswith("resources/ftc_fmu/core/") for n in names)
        page = archive.read("documentation/index.html").decode()
    for port in (*block_class.parameters, *block_class.inputs, *block_class.outputs):
        assert f"<td>{port.name}</td>" in page


def test_state_outputs_have_empty_dependencies_and_feedthrough_lists_inputs(fmu):
    root = ET.fromstring(zipfile.ZipFile(fmu("mass_spring_damper")).read("modelDescription.xml"))
    variables = [v.get("name") for v in root.find("ModelVariables")]
    deps = {variables[int(u.get("index")) - 1]: u.get("dependencies")
            for u in root.find("ModelStructure/Outputs")}
    assert deps["x"] == "" and deps["v"] == ""
    assert deps["a"] == str(variables.index("f") + 1)


def _drive_block_and_fmu(block, handle, inputs, steps, h, outputs):
    """Step the block directly and inside its FMU with the same inputs; return both traces."""
    direct, via_fmu = [], []
    for k in range(steps):
        t = k * h
        values = {name: signal(t) for name, signal in inputs.items()}
        block.set_inputs(**values)
        handle.set(**values)
        direct.append([block.output_values()[o] for o in outputs])
        via_fmu.append(handle.get(*outputs))
        block.step(t, h)
        handle.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    return np.array(direct), np.array(via_fmu)


def test_block_and_its_fmu_give_identical_outputs(fmu):
    h = 1e-3
    force = lambda t: 2.0 * np.sin(3.0 * t) + (1.0 if t > 1.0 else 0.0)
    block = MassSpringDamper(c=0.7, x0=0.2)
    with open_fmu(fmu("mass_spring_damper")) as handle:
        handle.initialize(c=0.7, x0=0.2)
        direct, via_fmu = _drive_block_and_fmu(block, handle, {"f": force}, 3000, h, ["x", "v", "a"])
    assert np.max(np.abs(direct - via_fmu)) <= 1e-12
    assert np.ptp(direct[:, 0]) > 0.1  # the trace actually moves

    block = PID(kp=2.0, ki=1.5, kd=0.1, tf=0.02, u_min=-1.0, u_max=1.5)
    with open_fmu(fmu("pid_controller")) as handle:
        handle.initialize(kp=2.0, ki=1.5, kd=0.1, tf=0.02, u_min=-1.0, u_max=1.5)
        direct, via_fmu = _drive_block_and_fmu(
            block, handle, {"r": lambda t: 1.0, "y": lambda t: np.tanh(t)}, 3000, h, ["u", "e"])
    assert np.max(np.abs(direct - via_fmu)) <= 1e-12


def test_mass_spring_damper_fmu_matches_the_analytic_solution(fmu):
    """RK4 global error is C (h/n)^4; the bound uses C from the x'''' = wn^4 x envelope.

    For x'' + 0.4 x' + 4 x = 2 (underdamped, wn = 2 rad/s), h = 1 ms and n sub-steps, the local
    error per sub-step is about (h/n)^5 wn^5 |x| / 120 and accumulates over T/(h/n) sub-steps, so
    the global error is below T wn^5 (h/n)^4 max|x| / 120 ~ 10 * 32 * 1e-12 * 1.5 / 120 = 4e-12
    for n = 1. The test checks both this bound and the fourth-order fall when n doubles.
    """
    h, steps = 1e-3, 10000
    t = np.arange(1, steps + 1) * h
    errors = {}
    for substeps in (1, 2):
        result = fmpy.simulate_fmu(str(fmu("mass_spring_damper")), start_values={"substeps": substeps},
                                   input=np.array([(0.0, 2.0), (10.0, 2.0)], dtype=[("time", float), ("f", float)]),
                                   output_interval=h, step_size=h, stop_time=10.0, output=["x"])
        x = result["x"][1:]
        errors[substeps] = np.max(np.abs(x - analytic_response(t, 1.0, 0.4, 4.0, 1.0, 0.0, force=2.0)))
    bound = 10.0 * 2.0**5 * h**4 * 1.5 / 120.0
    assert errors[1] < bound
    assert errors[2] < bound / 16.0 * 1.5


def test_fmu_state_restore_reproduces_the_run_bit_for_bit(fmu):
    """getFMUstate -> run -> setFMUstate -> run again, for integrator, filter and RNG state."""
    h = 1e-3
    cases = [("pid_controller", dict(kp=1.0, ki=2.0, kd=0.05), {"r": 1.0}, "y", ["u"]),
             ("mass_spring_damper", {}, {}, "f", ["x", "v"]),
             ("signal_source", dict(shape="noise", seed=11), {}, None, ["y"])]
    for name, parameters, inputs, driven, outputs in cases:
        with open_fmu(fmu(name)) as handle:
            handle.initialize(**parameters, **inputs)

            def run(k0, n):
                trace = []
                for k in range(k0, k0 + n):
                    if driven:
                        handle.set(**{driven: np.sin(0.01 * k)})
                    trace.append(handle.get(*outputs))
                    handle.fmu.doStep(k * h, h)
                return trace

            run(0, 500)
            state = handle.fmu.getFMUstate()
            first = run(500, 500)
            handle.fmu.setFMUstate(state)
            second = run(500, 500)
            serialized = handle.fmu.serializeFMUstate(state)
            handle.fmu.setFMUstate(handle.fmu.deSerializeFMUstate(serialized))
            third = run(500, 500)
            handle.fmu.freeFMUstate(state)
        assert first == second == third, name
        assert len({tuple(r) for r in first}) > 1, name


def test_two_fmus_and_two_instances_of_one_fmu_side_by_side(fmu):
    h = 1e-2
    with open_fmu(fmu("mass_spring_damper"), "plant_a") as a, \
            open_fmu(fmu("mass_spring_damper"), "plant_b") as b, \
            open_fmu(fmu("signal_source"), "source") as s:
        a.initialize(x0=1.0)
        b.initialize(x0=-0.5, k=9.0)
        s.initialize(shape="sine", amplitude=2.0)
        for k in range(300):
            force = s.get("y")[0]
            a.set(f=force)
            b.set(f=-force)
            for handle in (a, b, s):
                handle.fmu.doStep(k * h, h)
        xa, xb = a.get("x")[0], b.get("x")[0]
    reference_a = MassSpringDamper(x0=1.0)
    reference_b = MassSpringDamper(x0=-0.5, k=9.0)
    source = SignalSource(shape="sine", amplitude=2.0)
    for k in range(300):
        force = source.output_values()["y"]
        reference_a.set_input("f", force)
        reference_b.set_input("f", -force)
        for block in (reference_a, reference_b, source):
            block.step(k * h, h)
    assert xa == reference_a.output_values()["x"]
    assert xb == reference_b.output_values()["x"]
    assert xa != xb


def test_many_instances_of_one_fmu_in_one_process(fmu):
    """Regression (pythonfmu 0.7 dropped a reference to the slave module's globals per instance)."""
    unzip = extracted(fmu("signal_source"))
    for i in range(60):
        with open_fmu(fmu("signal_source"), f"i{i}", unzip_dir=unzip) as handle:
            handle.initialize(shape="ramp", slope=float(i))
            handle.fmu.doStep(0.0, 1.0)
            assert handle.get("y") == [float(i)]


def test_out_of_range_parameter_through_fmi_is_an_error_at_set_time(fmu):
    """fmi2SetReal returns fmi2Error with a logged message naming variable, value and range; the
    old value stays (a getter reads it: FMI 2.0 allows the getters after an error, for diagnosis),
    the instance is in FMI's error state until fmi2Reset, and runs as a new one after it."""
    with open_fmu(fmu("mass_spring_damper")) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
            handle.set(m=-1.0)
        assert any("parameter MassSpringDamper.m = -1.0 kg is not allowed: expected a finite float in "
                   "[1e-09, 1e+09] kg" in line for line in handle.log), handle.log
        assert handle.fmu.getReal([handle.vr["m"]]) == [1.0]  # the old value stays
        with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed with status 3"):
            handle.fmu.exitInitializationMode()
        assert handle.log[-1] == ("fmi2ExitInitializationMode: not allowed in state 'error' (an earlier call "
                                  "returned an error: call fmi2Reset or fmi2SetFMUstate first)")
        handle.fmu.reset()
        handle.initialize(m=2.0)
        handle.fmu.doStep(0.0, 0.01)
        assert handle.fmu.getReal([handle.vr["m"]]) == [2.0]


def test_a_refused_parameter_raises_in_fmpy_simulate_fmu_with_the_message_logged(fmu):
    """In a fresh FMPy process, as a user runs it. (In this test process, after the other tests of
    an xdist worker, FMPy's default logger printed nothing here although the exception came: not
    explained yet; see the issue note.)"""
    code = textwrap.dedent(f"""
        import fmpy
        from fmpy.fmi1 import FMICallException
        try:
            fmpy.simulate_fmu({str(fmu("mass_spring_damper"))!r}, start_values={{"k": -1.0}}, output_interval=1e-3)
        except FMICallException as exc:
            print("raised:", exc)
        """)
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert "raised: fmi2SetReal failed with status 3" in completed.stdout
    # FMPy's default logger prints the FMU's messages
    assert "parameter MassSpringDamper.k = -1.0 N/m is not allowed: expected a finite float in [0, 1e+12] N/m" \
        in completed.stdout


def test_a_refused_parameter_relation_is_an_error_from_exit_initialization_mode(fmu):
    with open_fmu(fmu("pid_controller")) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        handle.set(u_min=2.0, u_max=1.0)  # each value is in range; together they are not
        with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed with status 3"):
            handle.fmu.exitInitializationMode()
        assert any("u_min = 2 must be below u_max = 1" in line for line in handle.log), handle.log
        with pytest.raises(FMICallException, match="status 3"):
            handle.fmu.doStep(0.0, 0.01)


def test_non_finite_input_through_fmi_is_an_error_at_set_time(fmu):
    with open_fmu(fmu("pid_controller")) as handle:
        handle.initialize()
        with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
            handle.set(y=float("nan"))
        assert any("input PID.y = nan is not allowed: expected a finite number" in line for line in handle.log)
        with pytest.raises(FMICallException, match="fmi2DoStep failed with status 3"):  # FMI's error state
            handle.fmu.doStep(0.0, 0.01)
        handle.fmu.reset()  # ... until fmi2Reset
        handle.initialize()
        handle.fmu.doStep(0.0, 0.01)


def test_failing_output_evaluation_is_an_error_from_get_real(fmu):
    def broken(self):
        raise ValueError("sqrt of a negative number")

    path = fmu("pid_controller")
    with open_fmu(path) as handle:
        handle.initialize()
        pid = bundled_module(path, "ftc_fmu.controllers.pid").PID
        original = pid.update_outputs
        pid.update_outputs = broken
        try:
            handle.set(r=1.0)
            with pytest.raises(FMICallException, match="fmi2GetReal failed with status 3"):
                handle.get("u")
        finally:
            pid.update_outputs = original
        assert any("failed evaluating outputs" in line and "ValueError" in line for line in handle.log)


def test_exception_inside_a_block_becomes_a_logged_fmi_error(fmu):
    def broken(self, t, h):
        raise ZeroDivisionError("division by zero in the model")

    path = fmu("pid_controller")
    with open_fmu(path, "ctrl") as handle:
        handle.initialize()
        handle.fmu.doStep(0.0, 0.1)
        pid = bundled_module(path, "ftc_fmu.controllers.pid").PID
        original = pid.advance
        pid.advance = broken
        try:
            with pytest.raises(FMICallException, match="status 3"):
                handle.fmu.doStep(0.1, 0.1)
            with pytest.raises(FMICallException, match="status 3"):  # no further steps after the error
                handle.fmu.doStep(0.2, 0.1)
        finally:
            pid.advance = original
    message = [line for line in handle.log if "ZeroDivisionError" in line]
    assert message and "PID (instance 'ctrl')" in message[0] and "t = 0.1 s" in message[0]
    assert handle.log[-1] == ("fmi2DoStep: not allowed in state 'error' (an earlier call returned an error: call "
                              "fmi2Reset or fmi2SetFMUstate first)")
