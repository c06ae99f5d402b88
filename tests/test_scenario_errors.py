"""Every invalid scenario is refused before anything runs, with an error naming file and entry."""

import zipfile
from pathlib import Path

import pytest

from orchestrator import FmuLoadError, ScenarioError, System, load_scenario

from .native_fmu import build_native_lag

GOOD = """
[experiment]
stop = 1.0
step = 0.01

[components.ref]
fmu = "signal_source"
parameters = { shape = "step" }

[components.ctrl]
fmu = "pid_controller"
parameters = { kp = 2.0 }

[components.plant]
fmu = "mass_spring_damper"

[[connections]]
from = "ref.y"
to = "ctrl.r"

[[connections]]
from = "plant.x"
to = "ctrl.y"

[[connections]]
from = "ctrl.u"
to = "plant.f"
"""


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


def write(tmp_path, text, name="scenario.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def check(tmp_path, text, *fragments, error=ScenarioError):
    path = write(tmp_path, text)
    with pytest.raises(error) as info:
        load_scenario(path).validate()
    message = str(info.value)
    assert str(path) in message, message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_the_good_scenario_validates(tmp_path):
    load_scenario(write(tmp_path, GOOD)).validate()


def test_malformed_toml_names_the_line(tmp_path):
    check(tmp_path, GOOD.replace("stop = 1.0", "stop = = 1.0"), "malformed TOML", "line 3")


def test_unknown_top_level_key_suggests_the_right_one(tmp_path):
    check(tmp_path, GOOD.replace("[[connections]]\nfrom = \"ref.y\"", "[[conections]]\nfrom = \"ref.y\"", 1),
          "unknown key 'conections' (did you mean 'connections'?)")


def test_unknown_component_key(tmp_path):
    check(tmp_path, GOOD.replace("parameters = { kp = 2.0 }", "paramters = { kp = 2.0 }"),
          "components.ctrl.paramters", "did you mean 'parameters'?")


def test_missing_experiment_stop(tmp_path):
    check(tmp_path, GOOD.replace("stop = 1.0\n", ""), "experiment.stop", "missing stop")


def test_stop_not_after_start(tmp_path):
    check(tmp_path, GOOD.replace("stop = 1.0", "start = 2.0\nstop = 1.0"), "experiment.stop",
          "must be greater than start")


@pytest.mark.parametrize("step", ["0.0", "-0.01"])
def test_step_must_be_positive(tmp_path, step):
    check(tmp_path, GOOD.replace("step = 0.01", f"step = {step}"), "experiment.step", "positive")


def test_step_must_divide_the_horizon(tmp_path):
    check(tmp_path, GOOD.replace("step = 0.01", "step = 0.3"), "experiment.step", "does not divide")


def test_unknown_algorithm(tmp_path):
    check(tmp_path, GOOD.replace("step = 0.01", "step = 0.01\nalgorithm = \"runge\""), "experiment.algorithm",
          "gauss-seidel, jacobi")


def test_missing_fmu_file(tmp_path):
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "nowhere/plant.fmu"'),
          "components.plant.fmu", "does not exist", error=FmuLoadError)


def test_a_file_that_is_not_a_zip(tmp_path):
    (tmp_path / "fake.fmu").write_text("hello")
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "fake.fmu"'), "not a zip archive",
          error=FmuLoadError)


def test_a_zip_without_model_description(tmp_path):
    with zipfile.ZipFile(tmp_path / "empty.fmu", "w") as archive:
        archive.writestr("readme.txt", "no model here")
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "empty.fmu"'), "no modelDescription.xml",
          error=FmuLoadError)


def _variant(native_lag: Path, target: Path, edit, binaries=True) -> Path:
    with zipfile.ZipFile(native_lag) as source, zipfile.ZipFile(target, "w") as out:
        for item in source.namelist():
            data = source.read(item)
            if item == "modelDescription.xml":
                data = edit(data.decode()).encode()
            elif not binaries:
                item = item.replace("linux64", "win64").replace(".so", ".dll")
            out.writestr(item, data)
    return target


def test_an_fmu_for_another_platform_only(tmp_path, native_lag):
    _variant(native_lag, tmp_path / "windows.fmu", lambda text: text, binaries=False)
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "windows.fmu"'), "win64",
          "needs binaries/linux64/native_lag.so; its binaries are for win64", error=FmuLoadError)


def test_a_model_exchange_only_fmu_run_as_co_simulation(tmp_path, native_lag):
    """A Model Exchange-only FMU runs as ME (tests/test_orchestrator_fmi3_me.py); asked for as
    co-simulation, it is refused naming the interface key."""
    _variant(native_lag, tmp_path / "me.fmu", lambda text: text.replace(
        '<CoSimulation modelIdentifier="native_lag" canHandleVariableCommunicationStepSize="true"/>',
        '<ModelExchange modelIdentifier="native_lag"/>'))
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "me.fmu"\ninterface = "co-simulation"'),
          "components.plant.interface", "me.fmu has no co-simulation interface (it offers model-exchange)",
          error=FmuLoadError)


def test_an_fmi_1_fmu(tmp_path):
    description = ('<?xml version="1.0"?><fmiModelDescription fmiVersion="1.0" modelName="old" '
                   'modelIdentifier="old" guid="{x}" numberOfContinuousStates="0" numberOfEventIndicators="0">'
                   '<ModelVariables/></fmiModelDescription>')
    with zipfile.ZipFile(tmp_path / "old.fmu", "w") as archive:
        archive.writestr("modelDescription.xml", description)
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "old.fmu"'), "FMI 1.0",
          error=FmuLoadError)


def test_unknown_fmu_name_suggests_ours(tmp_path):
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "mass_spring_dampr"'),
          "components.plant.fmu", "did you mean 'mass_spring_damper'?")


def test_unknown_component_in_a_connection(tmp_path):
    check(tmp_path, GOOD.replace('from = "plant.x"', 'from = "plnt.x"'), "connections[1].from",
          "unknown component 'plnt' (did you mean 'plant'?)")


def test_unknown_variable_suggests_the_close_one(tmp_path):
    check(tmp_path, GOOD.replace('to = "ctrl.y"', 'to = "ctrl.yy"'), "connections[1].to",
          "has no variable 'yy' (did you mean 'y'?)")


def test_connection_into_an_output_is_refused(tmp_path):
    check(tmp_path, GOOD.replace('to = "ctrl.y"', 'to = "ctrl.u"'), "connections[1].to",
          "ctrl.u is an output, not an input")


def test_connection_from_an_input_is_refused(tmp_path):
    check(tmp_path, GOOD.replace('from = "plant.x"', 'from = "plant.f"'), "connections[1].from",
          "plant.f is an input, not an output")


def test_an_input_connected_twice(tmp_path):
    check(tmp_path, GOOD + '\n[[connections]]\nfrom = "plant.v"\nto = "ctrl.y"\n', "connections[3]",
          "input ctrl.y is connected twice")


def test_parameter_out_of_range(tmp_path):
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "mass_spring_damper"\nparameters = { m = -1.0 }'),
          "components.plant.parameters.m", "out of range", "[1e-09, 1e+09] kg")


@pytest.mark.parametrize("value", ["nan", "inf", '"heavy"'])
def test_parameter_not_a_finite_number(tmp_path, value):
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', f'fmu = "mass_spring_damper"\nparameters = {{ m = {value} }}'),
          "components.plant.parameters.m", "expected a finite number kg")


def test_unknown_parameter(tmp_path):
    check(tmp_path, GOOD.replace("parameters = { kp = 2.0 }", "parameters = { kpp = 2.0 }"),
          "components.ctrl.parameters.kpp", "has no parameter 'kpp' (did you mean 'kp'?)")


def test_a_start_value_for_something_that_is_not_an_input(tmp_path):
    check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "mass_spring_damper"\nstart = { x = 1.0 }'),
          "components.plant.start.x", "has no input 'x'")


def test_rate_must_be_a_positive_integer(tmp_path):
    check(tmp_path, GOOD.replace('fmu = "pid_controller"', 'fmu = "pid_controller"\nrate = 0'),
          "components.ctrl.rate", "integer >= 1")


def test_an_unconnected_input_without_a_start_value(tmp_path, native_lag):
    _variant(native_lag, tmp_path / "nostart.fmu", lambda text: text.replace(
        'causality="input" variability="continuous"><Real start="0"/>', 'causality="input" variability="continuous"><Real/>'))
    message = check(tmp_path, GOOD.replace('fmu = "mass_spring_damper"', 'fmu = "nostart.fmu"').replace(
        '[[connections]]\nfrom = "ctrl.u"\nto = "plant.f"\n', "").replace('from = "plant.x"', 'from = "plant.y"'),
        error=FmuLoadError)
    assert '"u"' in message and "no start value" in message


def test_duplicate_component_names_are_refused():
    system = System()
    system.add("plant", "mass_spring_damper")
    with pytest.raises(ScenarioError, match="component 'plant' is defined twice"):
        system.add("plant", "pid_controller")


def test_missing_scenario_file(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "missing.toml")


def test_a_type_mismatch_is_refused(tmp_path):
    text = GOOD.replace('[components.plant]', '[components.fault]\nfmu = "actuator_fault_1"\n\n[components.plant]')
    text = text.replace('[[connections]]\nfrom = "ctrl.u"\nto = "plant.f"', '[[connections]]\nfrom = "fault.mode_1"\nto = "plant.f"')
    check(tmp_path, text, "connections[2]", "type mismatch: fault.mode_1 is Integer but plant.f is Real")


def test_a_bad_metric_is_refused_before_anything_runs(tmp_path):
    check(tmp_path, GOOD + '\n[metrics]\ne = { kind = "rms", signal = "ctrl.ee" }\n', "metrics.e.signal",
          "has no variable 'ee' (did you mean 'e'?)")
    check(tmp_path, GOOD + '\n[metrics]\ns = { kind = "settling_time", signal = "ctrl.e", bnd = 0.1 }\n', "metrics.s.bnd",
          "unknown key 'bnd' (did you mean 'band'?)")
