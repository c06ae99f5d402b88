"""``ftc-fmu validate``, ``info``, ``list``, ``export-ssp`` and ``export-container`` with FMI 3.0 and
Model Exchange FMUs (issue 18, item 4): each handles them, or refuses one clearly where the target
format cannot hold it (a container FMU cannot hold a Model Exchange component)."""

from __future__ import annotations

import zipfile

import fmpy
import numpy as np
import pytest
from lxml import etree

from ftc_fmu.cli import main
from orchestrator.sim.scenario import load_scenario
from orchestrator.interop.ssp import import_ssp
from tests.native_fmu import build_test_fmu


@pytest.fixture(scope="module")
def test_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmi3_me_cli")
    return {name: build_test_fmu(name, folder) for name in ("lag3", "msd_me2", "msd_me3")}


def scenario_file(folder, plant: str, plant_keys: str = "", controller_keys: str = "") -> str:
    path = folder / "loop.toml"
    path.write_text(f"""
[experiment]
stop = 1.0
step = 0.001

[output]
record = ["plant.x", "controller.u"]

[components.reference]
fmu = "signal_source"
parameters = {{ shape = "step", amplitude = 1.0, t_start = 0.2 }}

[components.controller]
fmu = "pid_controller"
parameters = {{ kp = 50.0, ki = 80.0, kd = 8.0, tf = 0.01, u_min = -50.0, u_max = 50.0 }}
{controller_keys}

[components.plant]
fmu = "{plant}"
parameters = {{ m = 1.0, c = 0.4, k = 4.0, x0 = 0.0 }}
{plant_keys}

[[connections]]
from = "reference.y"
to = "controller.r"

[[connections]]
from = "plant.x"
to = "controller.y"

[[connections]]
from = "controller.u"
to = "plant.f"
""")
    return str(path)


# ---------------------------------------------------------------------------------------- validate
def test_validate_simulates_every_interface_and_names_it(test_fmus, capsys):
    assert main(["validate", str(test_fmus["lag3"]), str(test_fmus["msd_me2"]), str(test_fmus["msd_me3"])]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "OK    lag3.fmu: 0 problems, simulated 200 steps (FMI 3.0 co-simulation)"
    assert lines[1] == ("OK    msd_me2.fmu: 0 problems, simulated 10000 steps (FMI 2.0 co-simulation), "
                        "10000 steps (FMI 2.0 Model Exchange, CVode)")
    assert lines[2] == "OK    msd_me3.fmu: 0 problems, simulated 10000 steps (FMI 3.0 Model Exchange, CVode)"


# ---------------------------------------------------------------------------------------- info, list
def test_info_of_fmi3_and_me_files(test_fmus, capsys):
    assert main(["info", str(test_fmus["msd_me2"])]) == 0
    out = capsys.readouterr().out
    assert "FMI 2.0 co-simulation and model exchange" in out
    assert ("model exchange: 2 continuous states, 2 event indicators; the orchestrator runs it as co-simulation; "
            'interface = "model-exchange" integrates it instead') in out
    assert main(["info", str(test_fmus["msd_me3"])]) == 0
    out = capsys.readouterr().out
    assert "FMI 3.0 model exchange" in out and "integrates it over each communication step" in out
    assert main(["info", str(test_fmus["lag3"])]) == 0
    out = capsys.readouterr().out
    assert "FMI 3.0 co-simulation" in out
    rows = {line.split()[1]: line for line in out.splitlines()[3:] if line.split()}
    assert rows["steps"].split()[2] == "UInt16" and rows["count"].split()[2] == "Int64"
    assert rows["ku"].split()[2] == "Float32" and rows["level"].split()[2] == "Int8"
    assert "[-100, 100]" in rows["K"]  # FMI 3.0 Float64 ranges as for Real
    assert "reads u" in rows["ku"] and "state output" in rows["y"]


def test_list_and_info_say_what_each_fmu_builds_as(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert all(len(line) <= 100 for line in lines)
    assert next(line for line in lines if line.startswith("mass_spring_damper ")).endswith("[FMI 2.0/3.0 CS+ME]")
    assert next(line for line in lines if line.startswith("pid_controller ")).endswith("[FMI 2.0/3.0 CS]")
    assert main(["info", "mass_spring_damper"]) == 0
    assert "builds: FMI 2.0 CS: python, native; FMI 3.0 CS: native; FMI 2.0 and 3.0 ME: native" in \
        capsys.readouterr().out


# ---------------------------------------------------------------------------------------- export-ssp
def test_export_ssp_keeps_interfaces_and_solver_and_the_round_trip_runs_the_same(test_fmus, tmp_path, capsys):
    scenario = scenario_file(tmp_path, test_fmus["msd_me3"].as_posix(), 'solver = "rk4"\nsubsteps = 10',
                             "fmi = 3")
    direct = load_scenario(scenario).run()
    out = tmp_path / "loop.ssp"
    assert main(["export-ssp", scenario, str(out)]) == 0
    capsys.readouterr()
    with zipfile.ZipFile(out) as archive:
        ssd = etree.fromstring(archive.read("SystemStructure.ssd"))
        fmus = [name for name in archive.namelist() if name.endswith(".fmu")]
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    plant = ssd.find(".//ssd:Component[@name='plant']", ns)
    assert plant.get("implementation") == "ModelExchange"
    ours = plant.find(".//{urn:ftc-fmu:ssp-annotation:1.0}Component")
    assert ours.get("solver") == "rk4" and ours.get("substeps") == "10"
    assert ssd.find(".//ssd:Component[@name='controller']", ns).get("implementation") == "CoSimulation"
    assert len(fmus) == 3
    imported = import_ssp(out)
    assert imported.components["plant"].solver == "rk4" and imported.components["plant"].substeps == 10
    assert imported.description("controller").fmi_major == 3
    again = imported.run()
    assert np.array_equal(again["plant.x"], direct["plant.x"])
    assert np.array_equal(again["controller.u"], direct["controller.u"])


def test_an_ssp_asking_for_model_exchange_of_a_two_interface_fmu(test_fmus, tmp_path):
    scenario = scenario_file(tmp_path, test_fmus["msd_me2"].as_posix(),
                             'interface = "model-exchange"\nsolver = "cvode"\ntolerance = 1e-7')
    out = tmp_path / "me2.ssp"
    assert main(["export-ssp", scenario, str(out)]) == 0
    imported = import_ssp(out)
    assert imported.description("plant").interface == "model-exchange"
    assert imported.components["plant"].tolerance == 1e-7
    assert imported.run().info["status"] == "completed"


# ---------------------------------------------------------------------------------------- export-container
def test_export_container_holds_fmi3_components_and_gives_the_fmi2_container_run(tmp_path, capsys):
    fmi3 = tmp_path / "fmi3"
    fmi2 = tmp_path / "fmi2"
    fmi3.mkdir()
    fmi2.mkdir()
    assert main(["export-container", scenario_file(fmi3, "mass_spring_damper", "fmi = 3", "fmi = 3"),
                 str(tmp_path / "c3.fmu")]) == 0
    assert "validated by FMPy" in capsys.readouterr().out
    assert main(["export-container", scenario_file(fmi2, "mass_spring_damper"), str(tmp_path / "c2.fmu"),
                 "--no-validate"]) == 0
    a = fmpy.simulate_fmu(str(tmp_path / "c3.fmu"), output=["plant.x", "controller.u"], output_interval=0.001)
    b = fmpy.simulate_fmu(str(tmp_path / "c2.fmu"), output=["plant.x", "controller.u"], output_interval=0.001)
    assert np.array_equal(a["plant.x"], b["plant.x"]) and np.array_equal(a["controller.u"], b["controller.u"])


def test_export_container_refuses_a_model_exchange_component(test_fmus, tmp_path, capsys):
    scenario = scenario_file(tmp_path, test_fmus["msd_me3"].as_posix(), 'solver = "rk4"')
    assert main(["export-container", scenario, str(tmp_path / "c.fmu")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert err.startswith(f"ftc-fmu export-container: error: {scenario}: components.plant.fmu: plant is a Model "
                          f"Exchange component (solver = 'rk4'), which a container FMU cannot hold")
    assert "export-ssp" in err
    assert not (tmp_path / "c.fmu").exists()


def test_export_container_refuses_fmi3_types_fmi2_cannot_declare(test_fmus, tmp_path, capsys):
    path = tmp_path / "lag.toml"
    path.write_text(f"""
[experiment]
stop = 1.0
step = 0.01

[components.lag]
fmu = "{test_fmus['lag3'].as_posix()}"
""")
    assert main(["export-container", str(path), str(tmp_path / "c.fmu")]) == 2
    err = capsys.readouterr().err.strip()
    assert "lag.hold" not in err  # Boolean is fine
    assert "is an FMI 3.0 UInt16, which the FMI 2.0 container FMU cannot expose" in err


def test_libcosim_refuses_fmi3_and_me_components(test_fmus, tmp_path):
    from orchestrator.errors import ScenarioError
    from orchestrator.interop.libcosim import libcosim_missing, run_libcosim

    if libcosim_missing():
        pytest.skip(libcosim_missing())
    scenario = scenario_file(tmp_path, test_fmus["msd_me3"].as_posix(), 'solver = "rk4"')
    with pytest.raises(ScenarioError, match=r"components\.plant\.fmu: plant is an FMI 3\.0 model-exchange component: "
                                            r"libcosim runs FMI 2\.0 co-simulation FMUs only"):
        run_libcosim(scenario)
