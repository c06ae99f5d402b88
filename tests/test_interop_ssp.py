"""SSP 1.0: export validates against the SSP 1.0 schema, round-trips, and foreign SSPs run."""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from ftc_fmu.fmu.units import base_unit
from orchestrator import Result, ScenarioError, System, load_scenario, run_scenario
from orchestrator.interop.ssp import NS, export_ssp, import_ssp, schema_problems

from .native_fmu import build_native_lag
from .test_interop_libcosim import SYSTEM_RUNS, short_fault_free

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "demo.toml"


def _ssd(path: Path):
    with zipfile.ZipFile(path) as archive:
        return etree.fromstring(archive.read("SystemStructure.ssd"))


def _find(root, xpath: str):
    return root.xpath(xpath, namespaces=NS)


def test_exported_ssp_validates_and_carries_connectors_parameters_and_experiment(tmp_path):
    system = load_scenario(DEMO)
    path = export_ssp(system, tmp_path / "demo.ssp")
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
    assert names == {"SystemStructure.ssd", "resources/signal_source.fmu", "resources/pid_controller.fmu",
                     "resources/actuator_fault_1.fmu", "resources/mass_spring_damper.fmu"}
    root = _ssd(path)
    assert schema_problems(root) == []  # the SSP 1.0 schema bundled with FMPy, with lxml
    from fmpy.ssp.ssd import read_ssd  # a reader we did not write (it validates too)

    assert {c.name for c in read_ssd(str(path)).system.elements} == set(system.components)

    x = _find(root, "//ssd:Component[@name='plant']/ssd:Connectors/ssd:Connector[@name='x']")[0]
    assert x.get("kind") == "output" and x.find(f"{{{NS['ssc']}}}Real").get("unit") == "m"
    assert _find(root, "//ssd:Component[@name='plant']//ssd:Connector[@name='f']")[0].get("kind") == "input"
    assert _find(root, "//ssd:Component[@name='reference']//ssd:Connector[@name='shape']/ssc:String")
    kp = _find(root, "//ssd:Component[@name='controller']//ssv:Parameter[@name='kp']/ssv:Real")[0]
    assert float(kp.get("value")) == system.components["controller"].parameters["kp"]
    assert _find(root, "//ssd:Units/ssc:Unit[@name='N/m']/ssc:BaseUnit")[0].attrib == {"kg": "1", "s": "-2"}
    # `through = "actuator"` is two ordinary connections
    pairs = {(c.get("startElement") + "." + c.get("startConnector"), c.get("endElement") + "." + c.get("endConnector"))
             for c in _find(root, "//ssd:Connection")}
    assert {("controller.u", "actuator.u_1"), ("actuator.y_1", "plant.f")} <= pairs
    experiment = _find(root, "ssd:DefaultExperiment")[0]
    assert float(experiment.get("startTime")) == 0.0 and float(experiment.get("stopTime")) == system.stop
    assert float(_find(experiment, ".//osp:FixedStepAlgorithm")[0].get("baseStepSize")) == system.step
    ours = _find(root, "ssd:Annotations/ssc:Annotation[@type='org.ftc-fmu.scenario']/ftc:Scenario")[0]
    assert ours.get("algorithm") == system.algorithm and float(ours.get("step")) == system.step
    assert set(json.loads(ours.text)["metrics"]) == set(system.metrics)


@pytest.mark.parametrize("parameter_files", [False, True], ids=["inline", "ssv-files"])
@pytest.mark.parametrize("name,stop", SYSTEM_RUNS[:3], ids=[n for n, _ in SYSTEM_RUNS[:3]])
def test_round_trip_export_import_run_gives_the_toml_result_bit_for_bit(name, stop, parameter_files, tmp_path):
    system = short_fault_free(name, stop)
    path = export_ssp(system, tmp_path / "system.ssp", parameter_files=parameter_files)
    if parameter_files:
        with zipfile.ZipFile(path) as archive:
            ssv = [n for n in archive.namelist() if n.endswith(".ssv")]
            assert ssv and all(schema_problems(etree.fromstring(archive.read(n)),
                                               "SystemStructureParameterValues.xsd") == [] for n in ssv)
    back = import_ssp(path)
    assert (back.start, back.stop, back.step, back.algorithm) == (system.start, system.stop, system.step,
                                                                   system.algorithm)
    assert {n: (s.parameters, s.start, s.rate) for n, s in back.components.items()} == \
        {n: (s.parameters, s.start, s.rate) for n, s in system.components.items()}
    assert [f.name for f in back.figures] == [f.name for f in system.figures] and back.metrics == system.metrics
    expected, result = system.run(), back.run()
    assert result.signals == expected.signals
    for signal in expected.signals:
        assert np.array_equal(result[signal], expected[signal]), signal


def test_multi_rate_and_algorithm_survive_the_round_trip(tmp_path):
    system = short_fault_free("demo.toml", 0.5)
    system.algorithm = "jacobi"
    system.components["controller"].rate = 5
    back = import_ssp(export_ssp(system, tmp_path / "multi.ssp"))
    assert back.algorithm == "jacobi" and back.components["controller"].rate == 5
    assert np.array_equal(back.run()["plant.x"], system.run()["plant.x"])


HAND_WRITTEN_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<!-- written by hand for the test suite, in the style of other SSP tools: no ftc-fmu annotation,
     FMUs at the archive root, a .ssv parameter file, a system-level parameter binding,
     connectors partly untyped, the step from the OSP annotation -->
<ssd:SystemStructureDescription name="lag-under-step" version="1.0"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="lag-under-step" description="a native first-order lag driven by our signal source">
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="system">
            <ssv:Parameters>
              <ssv:Parameter name="src.offset"><ssv:Real value="1.5"/></ssv:Parameter>
              <ssv:Parameter name="src.shape"><ssv:String value="constant"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="src" source="signal_source.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="lag" source="./native_lag.fmu" type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"/>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="T" kind="parameter"><ssc:Real unit="s"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="parameters/lag.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="src" startConnector="y" endElement="lag" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="2">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""

HAND_WRITTEN_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="lag" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="K"><ssv:Real value="2"/></ssv:Parameter>
    <ssv:Parameter name="T"><ssv:Real value="0.25" unit="s"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def write_hand_ssp(folder: Path, fmu, ssd: str = HAND_WRITTEN_SSD, ssv: str = HAND_WRITTEN_SSV) -> Path:
    lag = build_native_lag(folder / "native")
    path = folder / "hand.ssp"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("SystemStructure.ssd", ssd)
        archive.writestr("parameters/lag.ssv", ssv)
        archive.write(lag, "native_lag.fmu")
        archive.write(fmu("signal_source"), "signal_source.fmu")
    return path


def test_runs_a_hand_written_ssp_it_did_not_write(tmp_path, fmu):
    path = write_hand_ssp(tmp_path, fmu)
    system = import_ssp(path)
    assert (system.stop, system.step, system.algorithm) == (2.0, 0.01, "gauss-seidel")
    assert system.components["lag"].parameters == {"K": 2.0, "T": 0.25}
    assert system.components["src"].parameters == {"offset": 1.5, "shape": "constant"}
    result = run_scenario(system, out=tmp_path / "out", plots=False)
    # the native lag integrates exactly: y = K u (1 - exp(-t / T)) with u = 1.5
    assert np.allclose(result["lag.y"], 3.0 * (1.0 - np.exp(-result.time / 0.25)), rtol=0, atol=1e-12)
    assert len(Result.from_csv(tmp_path / "out" / "results.csv").time) == 201


@pytest.mark.parametrize("change,message", [
    (("<ssd:Connections>", "<ssd:Connections><ssd:Connection startConnector=\"y\" endElement=\"lag\" "
      "endConnector=\"T\"/>"), "system's own connectors"),
    (('endConnector="u"/>', 'endConnector="u"><ssc:LinearTransformation factor="2"/></ssd:Connection>'),
     "transformations on connections"),
    (('<ssc:Real unit="s"/>', '<ssc:Real unit="ms"/>'), "unit 'ms' but the FMU variable has unit 's'"),
    (('<ssd:Connector name="u" kind="input"/>', '<ssd:Connector name="u" kind="output"/>'),
     "declared output but the FMU variable is input"),
    (('stopTime="2"', ''), "no ssd:DefaultExperiment stopTime"),
    (('<ssd:Elements>', '<ssd:Elements><ssd:System name="inner"/>'), "nested systems are not supported"),
    (('name="lag-under-step" version="1.0"', 'name="lag-under-step"'), "does not validate against the SSP 1.0"),
])
def test_unsupported_or_invalid_ssp_is_refused_naming_the_element(tmp_path, fmu, change, message):
    ssd = HAND_WRITTEN_SSD.replace(*change)
    assert ssd != HAND_WRITTEN_SSD
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)")):
        import_ssp(write_hand_ssp(tmp_path, fmu, ssd))


def test_ssv_values_in_other_units_are_refused(tmp_path, fmu):
    path = write_hand_ssp(tmp_path, fmu, ssv=HAND_WRITTEN_SSV.replace('unit="s"', 'unit="min"'))
    with pytest.raises(ScenarioError, match="given in 'min' but the FMU variable is in 's'"):
        import_ssp(path)


def test_si_base_units_of_unit_strings():
    """The SSP's Units use the FMUs' own unit parser (ftc_fmu's, also for modelDescription.xml)."""
    assert base_unit("N.s/m") == ({"kg": 1, "s": -1}, 1.0)
    assert base_unit("m/s2") == ({"m": 1, "s": -2}, 1.0)
    assert base_unit("kg.m2") == ({"kg": 1, "m": 2}, 1.0)
    assert base_unit("1/(m2.s)") == ({"m": -2, "s": -1}, 1.0)  # a parenthesised denominator
    assert base_unit("furlong") is None


def test_cli_export_ssp_then_run_the_ssp(tmp_path):
    ssp = tmp_path / "demo.ssp"
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "export-ssp", str(DEMO), str(ssp)],
                               capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(ssp), "--out", str(tmp_path / "run"),
                                "--stop", "1", "--no-plots"], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["steps"] == 1000 and summary["status"] == "completed"
    expected = load_scenario(DEMO)
    expected.stop = 1.0
    written = Result.from_csv(tmp_path / "run" / "results.csv")
    assert np.array_equal(written["plant.x"], expected.run()["plant.x"])
