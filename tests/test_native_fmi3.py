"""FMI 3.0 co-simulation FMUs: the same kernels and runtime as the FMI 2.0 native FMUs, checked against them.

Every FMU whose block is a :class:`~ftc_fmu.core.kernels.KernelBlock` is built as an FMI 3.0 FMU
(``ftc-fmu build --fmi 3``) and must: validate with 0 problems in FMPy (modelDescription and
buildDescription against the FMI 3.0 schemas, model structure, units); declare the same
variables, units and ranges as the FMI 2.0 modelDescription; give the same outputs bit for bit
over its default experiment as the FMI 2.0 native FMU; reproduce the rest of a run bit for bit
from a saved, a copied or a serialized and deserialized FMU state; refuse what the FMI 2.0 FMU
refuses, with fmi3Error and the same messages; and print in a plain C host (``tests/native/c_host3.c``)
what the FMI 2.0 FMU prints in ``tests/native/c_host.c``.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import zipfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Dict, Iterator, List, Tuple
from xml.etree import ElementTree

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.model_description import read_build_description
from fmpy.validation import validate_fmu

from ftc_fmu.cli import main as cli_main
from ftc_fmu.backends.build import ensure_built
from ftc_fmu.fmu.registry import available_scripts, has_kernels, load_slave_class
from tests.fmi_helpers import extracted, open_fmu
from tests.test_native_fmus import ALLOWED_LIBRARIES, _needed_libraries, _refused_values

KERNEL_FMUS = [name for name in available_scripts() if has_kernels(name)]
NATIVE = Path(__file__).resolve().parent / "native"
#: Most steps a default experiment is run for here (as in tests/test_native_fmus.py).
MAX_STEPS = 3000
#: Steps of the FMU-state test: run half, save the state, run the rest (repeated from the state).
STATE_STEPS = 400
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
FMI3_ERROR = 3


@pytest.fixture(scope="session")
def fmi3_fmu() -> Callable[[str], Path]:
    """``fmi3_fmu("name")`` builds the FMI 3.0 FMU ``name`` if needed and returns its path."""
    cache: Dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in cache:
            cache[name] = ensure_built([name], backend="native", fmi_version=3)[0]
        return cache[name]
    return get


@pytest.fixture(scope="session")
def unzipped() -> Callable[[Path], str]:
    """``unzipped(path)``: the FMU extracted once per process (instantiating many times is then cheap)."""
    return extracted


class OpenFmu3:
    """An instantiated FMI 3.0 co-simulation FMU with value references by name and a captured log."""

    def __init__(self, path: Path, unzip_dir: str, instance_name: str = "instance") -> None:
        self.description = fmpy.read_model_description(str(path))
        self.vr: Dict[str, int] = {v.name: v.valueReference for v in self.description.modelVariables}
        self.types: Dict[str, str] = {v.name: v.type for v in self.description.modelVariables}
        self.log: List[str] = []
        self.statuses: List[int] = []
        self.fmu = FMU3Slave(guid=self.description.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, environment, status, category, message) -> None:
        self.statuses.append(status)
        self.log.append(message.decode("utf-8", "replace"))

    def set(self, **values) -> None:
        for name, value in values.items():
            kind = self.types[name]
            if kind == "Float64":
                self.fmu.setFloat64([self.vr[name]], [float(value)])
            elif kind == "Int32":
                self.fmu.setInt32([self.vr[name]], [int(value)])
            elif kind == "Boolean":
                self.fmu.setBoolean([self.vr[name]], [bool(value)])
            else:
                self.fmu.setString([self.vr[name]], [str(value)])

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


@contextmanager
def open_fmu3(path: Path, unzip_dir: str, instance_name: str = "instance") -> Iterator[OpenFmu3]:
    handle = OpenFmu3(path, unzip_dir, instance_name)
    try:
        yield handle
    finally:
        try:
            handle.close()
        except Exception:
            pass


def _root(path: Path, member: str = "modelDescription.xml") -> ElementTree.Element:
    with zipfile.ZipFile(path) as archive:
        return ElementTree.fromstring(archive.read(member))


def _canonical(element: ElementTree.Element) -> str:
    return ElementTree.canonicalize(ElementTree.tostring(element), strip_text=True)


# ------------------------------------------------------------------------------ the archive
@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_fmi3_fmu_validates_with_zero_problems(fmi3_fmu, name, tmp_path):
    path = fmi3_fmu(name)
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as archive:
        members = archive.namelist()
        archive.extract(f"binaries/x86_64-linux/{name}.so", tmp_path)
    assert set(_needed_libraries(tmp_path / "binaries" / "x86_64-linux" / f"{name}.so")) <= ALLOWED_LIBRARIES
    (configuration,) = read_build_description(str(path))  # validated against fmi3BuildDescription.xsd
    assert configuration.modelIdentifier == name
    listed = [f for s in configuration.sourceFileSets for f in s.sourceFiles]
    assert "model.c" in listed and "fmi3_cosim.c" in listed and "ftc_instance.c" in listed
    assert all(f"sources/{f}" in members for f in listed)
    assert "sources/fmi2_cosim.c" not in members


def test_fmi3_with_the_python_backend_is_refused_in_one_line(capsys):
    assert cli_main(["build", "--fmi", "3", "--backend", "python", "pid_controller"]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "FMI 3.0 FMUs are native-only" in error


# ------------------------------------------------------------------------------ the description
@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_fmi3_variables_units_and_ranges_equal_the_fmi2_ones(native_fmu, fmi3_fmu, name):
    fmi2, fmi3 = _root(native_fmu(name)), _root(fmi3_fmu(name))
    assert fmi3.get("fmiVersion") == "3.0"
    assert fmi3.get("instantiationToken", "").startswith("{")
    for key in ("modelName", "description", "author", "license", "version", "variableNamingConvention"):
        assert fmi3.get(key) == fmi2.get(key), key
    cs2, cs3 = fmi2.find("CoSimulation"), fmi3.find("CoSimulation")
    assert cs3.get("modelIdentifier") == cs2.get("modelIdentifier") == name
    assert cs3.get("canGetAndSetFMUState") == cs2.get("canGetAndSetFMUstate") == "true"
    assert cs3.get("canSerializeFMUState") == cs2.get("canSerializeFMUstate") == "true"
    assert cs3.get("canHandleVariableCommunicationStepSize") == cs2.get("canHandleVariableCommunicationStepSize")
    assert (cs3.get("needsExecutionTool"), cs3.get("providesIntermediateUpdate"), cs3.get("hasEventMode")) == \
        ("false", "false", "false")
    for element in ("UnitDefinitions", "DefaultExperiment"):
        old, new = fmi2.find(element), fmi3.find(element)
        assert (old is None) == (new is None), element
        if old is not None:
            assert _canonical(new) == _canonical(old), element

    variables2 = list(fmi2.find("ModelVariables"))
    variables3 = {v.get("name"): v for v in fmi3.find("ModelVariables")}
    (time,) = [v for v in variables3.values() if v.get("causality") == "independent"]
    assert (time.tag, time.get("name"), time.get("valueReference")) == ("Float64", "time", str(len(variables2)))
    assert set(variables3) == {v.get("name") for v in variables2} | {"time"}
    for scalar in variables2:
        typed, new = scalar[0], variables3[scalar.get("name")]
        assert new.tag == FMI3_TYPES[typed.tag]
        for key in ("valueReference", "description", "causality", "variability", "initial"):
            assert new.get(key) == scalar.get(key), (scalar.get("name"), key)
        for key in ("unit", "min", "max"):
            assert new.get(key) == typed.get(key), (scalar.get("name"), key)
        start = new.find("Start").get("value") if new.tag == "String" and new.find("Start") is not None \
            else new.get("start")
        assert start == typed.get("start"), scalar.get("name")

    # ModelStructure: value references (FMI 2.0: 1-based indices), the FMI 2.0 dependencies included
    index_to_vr = {k + 1: int(v.get("valueReference")) for k, v in enumerate(variables2)}
    parameters = {int(v.get("valueReference")) for v in variables2 if v.get("causality") == "parameter"}
    inputs = {int(v.get("valueReference")) for v in variables2 if v.get("causality") == "input"}
    knowns = parameters | inputs | {len(variables2)}
    structure2, structure3 = fmi2.find("ModelStructure"), fmi3.find("ModelStructure")
    listed2 = structure2.find("Outputs")
    outputs2 = {index_to_vr[int(u.get("index"))]: {index_to_vr[int(k)] for k in u.get("dependencies").split()}
                for u in (list(listed2) if listed2 is not None else [])}
    outputs3 = {int(u.get("valueReference")): {int(k) for k in u.get("dependencies").split()}
                for u in structure3.findall("Output")}
    assert list(outputs3) == list(outputs2)
    for vr, dependencies in outputs3.items():
        assert dependencies >= outputs2[vr] and dependencies <= knowns
        assert dependencies & inputs == outputs2[vr]  # the inputs read directly: as declared
    initial3 = {int(u.get("valueReference")): {int(k) for k in u.get("dependencies").split()}
                for u in structure3.findall("InitialUnknown")}
    assert list(initial3) == list(outputs3)
    for vr, dependencies in initial3.items():
        assert dependencies >= outputs3[vr] and dependencies <= knowns


# ------------------------------------------------------------------------------ simulation
def _default_run(path: Path) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    description = fmpy.read_model_description(str(path))
    experiment = description.defaultExperiment
    start, step = float(experiment.startTime), float(experiment.stepSize)
    stop = min(float(experiment.stopTime), start + MAX_STEPS * step)
    outputs = [v.name for v in description.modelVariables if v.causality == "output"]
    result = fmpy.simulate_fmu(str(path), start_time=start, stop_time=stop, output_interval=step, output=outputs)
    return result["time"], {name: result[name] for name in outputs}


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_fmi3_outputs_equal_the_fmi2_native_outputs_bit_for_bit(native_fmu, fmi3_fmu, name):
    time3, outputs3 = _default_run(fmi3_fmu(name))
    time2, outputs2 = _default_run(native_fmu(name))
    assert len(time3) > 1 and time3.tobytes() == time2.tobytes()
    assert list(outputs3) == list(outputs2)
    for output, values in outputs2.items():
        assert values.tobytes() == outputs3[output].tobytes(), f"{name}.{output} differs"


def _inputs_at(handle: OpenFmu3, t: float) -> None:
    """Deterministic, changing values of the Float64 inputs (the same in every repetition)."""
    k = 0
    for variable in handle.description.modelVariables:
        if variable.causality == "input" and variable.type == "Float64":
            k += 1
            handle.fmu.setFloat64([variable.valueReference], [0.1 * k * math.sin(7.0 * k * t)])


def _run(handle: OpenFmu3, start: float, step: float, first: int, last: int) -> np.ndarray:
    """Steps first..last-1 (from t = start + first * step); every output (and the time) after each."""
    outputs = {kind: [v.valueReference for v in handle.description.modelVariables
                      if v.causality == "output" and v.type == kind] for kind in ("Float64", "Int32", "Boolean")}
    time_vr = handle.vr["time"]
    rows = []
    for n in range(first, last):
        t = start + n * step
        _inputs_at(handle, t)
        handle.fmu.doStep(t, step)
        rows.append([*handle.fmu.getFloat64([time_vr, *outputs["Float64"]]),
                     *(handle.fmu.getInt32(outputs["Int32"]) if outputs["Int32"] else []),
                     *(handle.fmu.getBoolean(outputs["Boolean"]) if outputs["Boolean"] else [])])
    return np.array(rows, dtype=float)


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_fmi3_fmu_state_get_set_and_serialize_reproduce_the_rest_of_a_run(fmi3_fmu, unzipped, name):
    path = fmi3_fmu(name)
    unzip_dir = unzipped(path)
    with open_fmu3(path, unzip_dir) as handle:
        experiment = handle.description.defaultExperiment
        start, step = float(experiment.startTime), float(experiment.stepSize)
        steps = min(STATE_STEPS, int(round((float(experiment.stopTime) - start) / step)))
        half = steps // 2
        handle.fmu.enterInitializationMode(startTime=start)
        handle.fmu.exitInitializationMode()
        _run(handle, start, step, 0, half)
        saved = handle.fmu.getFMUState()
        serialized = handle.fmu.serializeFMUState(saved)
        rest = _run(handle, start, step, half, steps)
        assert rest[-1, 0] == start + (steps - 1) * step + step  # the time variable: t + h of the last step

        handle.fmu.setFMUState(saved)
        assert _run(handle, start, step, half, steps).tobytes() == rest.tobytes()
        restored = handle.fmu.deserializeFMUState(serialized)
        handle.fmu.setFMUState(restored)
        assert _run(handle, start, step, half, steps).tobytes() == rest.tobytes()
        handle.fmu.freeFMUState(restored)
        handle.fmu.freeFMUState(saved)

        tampered = bytearray(serialized)
        tampered[40] ^= 0xFF  # in the header's instantiation token: the checksum no longer matches
        with pytest.raises(FMICallException):
            handle.fmu.deserializeFMUState(bytes(tampered))
        assert "fmi3DeserializeFMUState: not a serialized state of this FMU: its checksum does not match" in \
            handle.log[-1]
    with open_fmu3(path, unzip_dir, "other") as other:  # a new instance continues the serialized run
        other.fmu.enterInitializationMode(startTime=start)
        other.fmu.exitInitializationMode()
        other.fmu.setFMUState(other.fmu.deserializeFMUState(serialized))
        assert _run(other, start, step, half, steps).tobytes() == rest.tobytes()
        other.fmu.reset()  # a reset instance runs as a new one
        other.fmu.enterInitializationMode(startTime=start)
        other.fmu.exitInitializationMode()
        _run(other, start, step, 0, half)
        assert _run(other, start, step, half, steps).tobytes() == rest.tobytes()


# ------------------------------------------------------------------------------ refusals
def _refusal_log2(path: Path, unzip_dir: str, name: str, value) -> Tuple[List[str], List[str]]:
    """FMI 2.0: (log after setting ``name = value``, log of the next doStep), '%%' written '%'."""
    with open_fmu(path, instance_name="probe", unzip_dir=unzip_dir) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        try:
            handle.set(**{name: value})
        except Exception:
            pass
        at_set = [m.replace("%%", "%") for m in handle.log]
        try:
            handle.fmu.exitInitializationMode()
            handle.fmu.doStep(0.0, 1e-3)
        except Exception:
            pass
        return at_set, [m.replace("%%", "%") for m in handle.log[len(at_set):]]


def _refusal_log3(path: Path, unzip_dir: str, name: str, value) -> Tuple[List[str], List[str], List[int]]:
    """FMI 3.0: (log after setting ``name = value``, log of the next doStep, the set's status)."""
    with open_fmu3(path, unzip_dir, "probe") as handle:
        handle.fmu.enterInitializationMode(startTime=0.0)
        status = [0]
        try:
            handle.set(**{name: value})
        except FMICallException as exc:
            status = [exc.status]
        at_set = list(handle.log)
        try:
            handle.fmu.exitInitializationMode()
            handle.fmu.doStep(0.0, 1e-3)
        except FMICallException:
            pass
        return at_set, handle.log[len(at_set):], status


def _version_free(lines: List[str]) -> List[str]:
    """The messages with the FMI functions' names of either version written alike (the state
    machine's refusals name the function: fmi2ExitInitializationMode, fmi3ExitInitializationMode)."""
    return [re.sub(r"\bfmi[23](\w+)", r"fmi\1", line).replace("FMUState", "FMUstate") for line in lines]


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_fmi3_refuses_what_fmi2_refuses_with_fmi3_error_and_the_same_message(native_fmu, fmi3_fmu, unzipped, name):
    block_class = load_slave_class(name).block_class
    fmi2, fmi3 = native_fmu(name), fmi3_fmu(name)
    unzip2, unzip3 = unzipped(fmi2), unzipped(fmi3)
    probes = [(p.name, value) for p in block_class.parameters for value in _refused_values(p)]
    probes += [(port.name, math.nan) for port in block_class.inputs if port.kind is float and not port.allow_nonfinite]
    refused = 0
    for variable, value in probes:
        at_set2, at_step2 = _refusal_log2(fmi2, unzip2, variable, value)
        at_set3, at_step3, status = _refusal_log3(fmi3, unzip3, variable, value)
        assert _version_free(at_set3 + at_step3) == _version_free(at_set2 + at_step2), f"{name}.{variable} = {value!r}"
        assert (len(at_set3), len(at_step3)) == (len(at_set2), len(at_step2)), f"{name}.{variable} = {value!r}"
        if at_set2:  # (some probes of a format are valid texts: accepted alike)
            assert status == [FMI3_ERROR], f"{name}.{variable} = {value!r}"
            refused += 1
    assert refused or not probes


# ------------------------------------------------------------------------------ a C host
C_HOST_STEPS = 300


@pytest.fixture(scope="module")
def c_hosts(tmp_path_factory) -> Dict[int, Path]:
    """The test suite's C hosts, FMI 2.0 (``tests/native/c_host.c``) and FMI 3.0 (``c_host3.c``), compiled."""
    if sys.platform != "linux" or shutil.which("gcc") is None:
        pytest.skip("the C hosts use dlopen and gcc")
    folder = tmp_path_factory.mktemp("c_hosts")
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    hosts = {}
    for version, source in ((2, "c_host.c"), (3, "c_host3.c")):
        hosts[version] = folder / source[:-2]
        subprocess.run(["gcc", "-O2", "-Wall", "-Werror", f"-I{headers}", str(NATIVE / source), "-o",
                        str(hosts[version]), "-ldl"], check=True, capture_output=True, text=True)
    return hosts


def _host_run(host: Path, path: Path, unzip_dir: str) -> subprocess.CompletedProcess:
    description = fmpy.read_model_description(str(path))
    floats = {"Real", "Float64"}
    inputs = [v for v in description.modelVariables if v.causality == "input" and v.type in floats]
    outputs = [v for v in description.modelVariables if v.causality == "output" and v.type in floats]
    step = float(description.defaultExperiment.stepSize)
    arguments = [str(host), unzip_dir, description.coSimulation.modelIdentifier, description.guid, repr(step),
                 str(C_HOST_STEPS), str(inputs[0].valueReference) if inputs else "-",
                 ",".join(str(v.valueReference) for v in outputs) or "-"]
    t = np.arange(C_HOST_STEPS + 1) * step
    stdin = "\n".join(repr(float(u)) for u in 0.05 * np.sin(3.0 * t) + 0.02 * t) + "\n"
    environment = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "LD_PRELOAD"}
    return subprocess.run(arguments, input=stdin, capture_output=True, text=True, env=environment, timeout=120)


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_fmi3_fmu_in_a_c_host_prints_what_the_fmi2_fmu_prints(c_hosts, native_fmu, fmi3_fmu, unzipped, name):
    run3 = _host_run(c_hosts[3], fmi3_fmu(name), unzipped(fmi3_fmu(name)))
    run2 = _host_run(c_hosts[2], native_fmu(name), unzipped(native_fmu(name)))
    assert run3.returncode == 0, run3.stderr
    assert run2.returncode == 0, run2.stderr
    assert len(run3.stdout.splitlines()) == C_HOST_STEPS + 1
    assert run3.stdout == run2.stdout  # %.17g: every double exactly
