"""An FMU runs the code it carries, and any number of our FMUs coexist in one process (issues 19, 20).

Each FMU imports the ``ftc_fmu`` bundled in its ``resources`` under ``_ftc_fmu_<content hash>``:
never the host's ``ftc_fmu``, never another build's copy, and a deleted extraction folder never
breaks a later FMU with the same code.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import fmpy
import numpy as np
import pytest

from ftc_fmu.backends.python.bundle import code_identity
from ftc_fmu.fmu.registry import SCRIPTS_DIR
from ftc_fmu.fmu.script import PACKAGE_DIR
from orchestrator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
#: The modification: the acceleration output of the mass-spring-damper gets an offset of 1000.
ORIGINAL = "self.a = self.acceleration(x, v)"
MODIFIED = "self.a = self.acceleration(x, v) + 1000.0"


@pytest.fixture(scope="module")
def modified_fmu(tmp_path_factory) -> Path:
    """mass_spring_damper.fmu built from a temporary copy of ftc_fmu whose block was modified."""
    folder = tmp_path_factory.mktemp("modified")
    package = folder / "src" / "ftc_fmu"
    shutil.copytree(PACKAGE_DIR, package, ignore=shutil.ignore_patterns("__pycache__"))
    block = package / "plants" / "mass_spring_damper.py"
    text = block.read_text()
    assert ORIGINAL in text
    block.write_text(text.replace(ORIGINAL, MODIFIED))
    code = (f"import sys; sys.path.insert(0, {str(folder / 'src')!r}); import ftc_fmu; "
            f"assert ftc_fmu.__file__.startswith({str(folder)!r}), ftc_fmu.__file__; "
            f"from ftc_fmu.backends.build import build_script; "
            f"print(build_script({str(SCRIPTS_DIR / 'mass_spring_damper.py')!r}, {str(folder / 'out')!r}))")
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=folder)
    assert completed.returncode == 0, completed.stderr
    return Path(completed.stdout.strip())


def test_an_fmu_built_from_modified_code_runs_that_code_next_to_an_unmodified_one(fmu, modified_fmu, tmp_path):
    """Through the orchestrator (which has imported the repository's ftc_fmu) and FMPy."""
    unmodified = fmu("mass_spring_damper")
    assert code_identity(modified_fmu)["hash"] != code_identity(unmodified)["hash"]
    scenario = tmp_path / "two_plants.toml"
    scenario.write_text(textwrap.dedent(f"""
        [experiment]
        stop = 0.1
        step = 0.01
        backend = "python"   # the Python FMU of our own block (native FMUs carry no Python code)
        [components.modified]
        fmu = "{modified_fmu}"
        start = {{ f = 1.0 }}
        [components.original]
        fmu = "mass_spring_damper"
        start = {{ f = 1.0 }}
        """))
    result = run_scenario(scenario, out=tmp_path / "out", plots=False)
    difference = result["modified.a"] - result["original.a"]
    assert np.allclose(difference, 1000.0)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["fmu_code"]["modified"]["hash"] == code_identity(modified_fmu)["hash"]
    assert summary["fmu_code"]["original"]["hash"] == code_identity(unmodified)["hash"]

    def a_at_start(path: Path) -> float:
        trace = fmpy.simulate_fmu(str(path), stop_time=0.01, step_size=0.01, output_interval=0.01,
                                  start_values={"f": 1.0}, output=["a"])
        return float(trace["a"][0])

    expected = (1.0 - 4.0 * 1.0) / 1.0  # (f - k x0) / m with the default k = 4, x0 = 1, m = 1
    assert a_at_start(modified_fmu) == pytest.approx(expected + 1000.0)
    assert a_at_start(unmodified) == pytest.approx(expected)
    assert a_at_start(modified_fmu) == pytest.approx(expected + 1000.0)  # after the other: still its own code


#: Run in a fresh interpreter where ftc_fmu cannot be imported at all.
_CLEAN_PROCESS = r"""
import importlib.abc, sys
class NoFtcFmu(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "ftc_fmu" or name.startswith("ftc_fmu."):
            raise ImportError("ftc_fmu is not importable in this process")
sys.meta_path.insert(0, NoFtcFmu())
import json, fmpy
paths = json.loads(sys.argv[1])
def run(name):
    result = fmpy.simulate_fmu(paths[name], stop_time=0.05, step_size=1e-3, output_interval=1e-3)
    return len(result)
lengths = [run(name) for name in paths]            # one after the other (FMPy deletes each folder)
lengths += [run(name) for name in reversed(paths)]  # again, interleaved with the others' leftovers
from fmpy.fmi2 import FMU2Slave
handles = []
for name in paths:                                  # all instantiated at once, stepped in turn
    description = fmpy.read_model_description(paths[name])
    slave = FMU2Slave(guid=description.guid, unzipDirectory=fmpy.extract(paths[name]),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate(); slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode(); slave.exitInitializationMode()
    handles.append(slave)
for k in range(20):
    for slave in handles:
        slave.doStep(k * 1e-3, 1e-3)
for slave in handles:
    slave.terminate(); slave.freeInstance()
assert "ftc_fmu" not in sys.modules
print(json.dumps({"lengths": lengths, "private": sorted(m for m in sys.modules if m.startswith("_ftc_fmu_")
                                                        and m.count(".") == 0)}))
"""


def test_many_different_fmus_one_after_another_and_interleaved_in_a_clean_fmpy_process(built_fmus, tmp_path):
    names = ["mass_spring_damper", "halfcar_plant", "pid_controller", "signal_source", "actuator_fault_2",
             "sensor_fault_1", "agv_vehicle"]
    paths = {name: str(built_fmus[name]) for name in names}
    completed = subprocess.run([sys.executable, "-I", "-c", _CLEAN_PROCESS, json.dumps(paths)],
                               capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert completed.returncode == 0, completed.stderr[-3000:]
    report = json.loads(completed.stdout.strip().splitlines()[-1])
    assert report["lengths"] == [51] * (2 * len(names))
    assert len(report["private"]) == 1  # one build: one shared, provably identical copy of ftc_fmu


def test_a_later_fmu_with_the_same_code_survives_the_deletion_of_the_first_folder(built_fmus, tmp_path):
    """The first FMU's folder is deleted; the second (same hash) lazily imports new submodules."""
    code = textwrap.dedent("""
        import shutil, sys, fmpy
        first, second = sys.argv[1], sys.argv[2]
        folder = fmpy.extract(first)
        fmpy.simulate_fmu(folder, stop_time=0.01, step_size=1e-3, output_interval=1e-3)
        shutil.rmtree(folder)
        result = fmpy.simulate_fmu(second, stop_time=0.01, step_size=1e-3, output_interval=1e-3)
        print(len(result))
        """)
    completed = subprocess.run([sys.executable, "-I", "-c", code, str(built_fmus["mass_spring_damper"]),
                                str(built_fmus["halfcar_plant"])], capture_output=True, text=True, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert completed.stdout.strip().splitlines()[-1] == "11"
