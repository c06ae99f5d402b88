"""Unconnected inputs: one warning before the run, an error with strict = true, listed in summary.json.

An input left unconnected with a start value given in the scenario is intentional (like a binding
in Modelica) and gives no warning; one left at its FMU's start value is reported.
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from orchestrator import ScenarioError, System, UnconnectedInputWarning, load_scenario, run_scenario

ROOT = Path(__file__).resolve().parents[1]

LOOP = """
[experiment]
stop = 0.05
step = 0.01
{strict}

[components.ctrl]
fmu = "pid_controller"
parameters = {{ kp = 2.0 }}
{start}

[components.plant]
fmu = "mass_spring_damper"

[[connections]]
from = "plant.x"
to = "ctrl.y"

[[connections]]
from = "ctrl.u"
to = "plant.f"
"""


def _loop(**start) -> System:
    """plant <-> ctrl with the controller's reference ctrl.r left unconnected."""
    system = System(stop=0.05, step=0.01)
    system.add("ctrl", "pid_controller", parameters={"kp": 2.0}, start=start)
    system.add("plant", "mass_spring_damper")
    system.connect("plant.x", "ctrl.y")
    system.connect("ctrl.u", "plant.f")
    return system


def _write(tmp_path: Path, strict: str = "", start: str = "") -> Path:
    path = tmp_path / "loop.toml"
    path.write_text(LOOP.format(strict=strict, start=start), encoding="utf-8")
    return path


def test_an_input_left_at_its_fmu_start_value_is_reported_once_before_the_run():
    with pytest.warns(UnconnectedInputWarning) as record:
        result = _loop().run()
    assert len(record) == 1
    warning = record[0].message
    assert warning.inputs == ["ctrl.r"]
    assert "ctrl.r = 0.0" in str(warning) and "\n" not in str(warning)
    assert "start = { r = ... }" in str(warning)
    assert result.info["unconnected_inputs"] == {"ctrl.r": {"value": 0.0, "from": "fmu"}}


def test_a_start_value_in_the_system_marks_the_input_as_intended():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnconnectedInputWarning)
        result = _loop(r=3.0).run()
    assert result.info["unconnected_inputs"] == {"ctrl.r": {"value": 3.0, "from": "scenario"}}
    assert result["ctrl.e"][0] == pytest.approx(2.0)  # e = r - x with x(0) = x0 = 1 m


def test_strict_refuses_the_unconnected_inputs_naming_them():
    system = _loop()
    system.strict = True
    with pytest.raises(ScenarioError, match=r"experiment\.strict: strict = true: 1 input\(s\).*: ctrl\.r"):
        system.validate()
    system.components["ctrl"].start["r"] = 0.5
    system.validate()  # given a value: accepted


def test_strict_in_a_scenario_file(tmp_path):
    path = _write(tmp_path, strict="strict = true")
    with pytest.raises(ScenarioError) as error:
        run_scenario(path, write=False)
    assert str(path) in str(error.value) and "ctrl.r" in str(error.value)
    with pytest.raises(ScenarioError, match="strict = 'yes' is not allowed: expected true or false"):
        load_scenario(_write(tmp_path, strict='strict = "yes"'))
    run_scenario(_write(tmp_path, strict="strict = true", start="start = { r = 0.0 }"), write=False)


def test_the_command_line_prints_one_warning_line_and_summary_lists_the_inputs(tmp_path):
    path = _write(tmp_path)
    out = tmp_path / "out"
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(path), "--out", str(out),
                                "--no-plots"], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    lines = [line for line in completed.stderr.splitlines() if "warning" in line]
    assert len(lines) == 1 and lines[0].startswith("ftc-fmu run: warning: ") and "ctrl.r = 0.0" in lines[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["unconnected_inputs"] == {"ctrl.r": {"value": 0.0, "from": "fmu"}}
    # --set gives the input a value: intended, no warning
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(path), "--out", str(out),
                                "--no-plots", "--set", "ctrl.r=1.0"], capture_output=True, text=True)
    assert completed.returncode == 0 and "warning" not in completed.stderr, completed.stderr


def _shipped_scenarios():
    return sorted((ROOT / "scenarios").rglob("*.toml")) + [ROOT / "campaigns" / "demo_actuator_fault_loop.toml"]


@pytest.mark.parametrize("path", _shipped_scenarios(), ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_scenarios_leave_no_input_at_an_fmu_start_value(path, fmu):
    system = load_scenario(path)
    for component in system.components.values():
        fmu(component.fmu)
    system.strict = True
    system.validate()  # would name every input left at its FMU start value


def _fault_loop() -> System:
    """plant <-> ctrl with an actuator fault on the command; the fault's trigger inputs unconnected."""
    system = System(stop=0.05, step=0.01)
    system.add("ctrl", "pid_controller", parameters={"kp": 2.0}, start={"r": 1.0})
    system.add("fault", "actuator_fault_1", parameters={"effect_1": "loe", "rho_offset_1": 0.5})
    system.add("plant", "mass_spring_damper")
    system.connect("plant.x", "ctrl.y")
    system.connect("ctrl.u", "plant.f", through="fault")
    return system


def test_inputs_the_fmu_marks_optional_run_unconnected_without_a_warning(fmu):
    import zipfile
    from xml.etree import ElementTree

    with warnings.catch_warnings():
        warnings.simplefilter("error", UnconnectedInputWarning)
        result = _fault_loop().run()
    assert result.info["unconnected_inputs"] == {
        "ctrl.r": {"value": 1.0, "from": "scenario"},
        "fault.trigger_1": {"value": 0.0, "from": "optional"},
        "fault.trigger_label_1": {"value": False, "from": "optional"}}
    system = _fault_loop()
    system.strict = True
    system.validate()  # optional inputs are not refused
    root = ElementTree.fromstring(zipfile.ZipFile(fmu("actuator_fault_1")).read("modelDescription.xml"))
    marked = {v.get("name") for v in root.iter("ScalarVariable")
              if v.find("Annotations/Tool[@name='ftc-fmu']/Input[@optional='true']") is not None}
    assert marked == {"trigger_1", "trigger_label_1"}


def test_an_optional_input_is_still_reported_by_other_fmus_rules(fmu):
    # the rule is the FMU's annotation, not the input's name: the controller's r is still reported
    system = _fault_loop()
    del system.components["ctrl"].start["r"]
    with pytest.warns(UnconnectedInputWarning) as record:
        system.run()
    assert [w.message.inputs for w in record] == [["ctrl.r"]]


def test_fmi3_fmus_carry_the_optional_annotation_too(tmp_path):
    from ftc_fmu.backends.build import ensure_built
    from orchestrator.fmu.optional_inputs import optional_inputs

    from fmpy.validation import validate_fmu

    path = ensure_built(["link_fault_2"], backend="native", fmi_version=3)[0]
    assert optional_inputs(path) == {"trigger_1", "trigger_label_1", "trigger_2", "trigger_label_2"}
    assert validate_fmu(str(path)) == []  # <Annotation type="ftc-fmu"> is FMI 3.0's form (2.0: <Tool name=...>)
    assert optional_inputs(tmp_path / "missing.fmu") == frozenset()
