"""Native FMUs: the blocks' kernels compiled to C, checked against the Python FMUs of the same blocks.

Every FMU whose block is a :class:`~ftc_fmu.core.kernels.KernelBlock` is built both ways and must
agree: no libpython in the binary, 0 problems from FMPy's validator, the same modelDescription
(but ``needsExecutionTool`` and the source list), the same outputs bit for bit over its default
experiment, and the same refusals with the same messages.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Dict, List, Tuple
from xml.etree import ElementTree

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from ftc_fmu.core.formats import NumberRows, StageSet
from ftc_fmu.fmu.registry import available_scripts, has_kernels, load_slave_class
from tests.fmi_helpers import open_fmu

KERNEL_FMUS = [name for name in available_scripts() if has_kernels(name)]
#: Most steps a default experiment is run for here (the scenario corpus runs the full horizons).
MAX_STEPS = 3000
ALLOWED_LIBRARIES = {"libc.so.6", "libm.so.6"}


def _needed_libraries(binary: Path) -> List[str]:
    text = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True, check=True).stdout
    return [line.split("[", 1)[1].split("]", 1)[0] for line in text.splitlines() if "(NEEDED)" in line]


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_binary_needs_only_the_c_library(native_fmu, name, tmp_path):
    with zipfile.ZipFile(native_fmu(name)) as archive:
        archive.extract(f"binaries/linux64/{name}.so", tmp_path)
        members = archive.namelist()
    binary = tmp_path / "binaries" / "linux64" / f"{name}.so"
    assert set(_needed_libraries(binary)) <= ALLOWED_LIBRARIES
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(binary)], capture_output=True, text=True,
                               check=True).stdout
    assert "Py" not in undefined
    assert "sources/model.c" in members and "sources/fmi2_cosim.c" in members


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_fmu_validates_with_zero_problems(native_fmu, name):
    assert validate_fmu(str(native_fmu(name))) == []


def _comparable(path: Path) -> ElementTree.Element:
    """The modelDescription without what may differ between backends."""
    with zipfile.ZipFile(path) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    for key in ("guid", "generationTool", "generationDateAndTime"):
        root.attrib.pop(key, None)
    cosimulation = root.find("CoSimulation")
    cosimulation.attrib.pop("needsExecutionTool")
    for files in cosimulation.findall("SourceFiles"):
        cosimulation.remove(files)
    return root


def _canonical(element: ElementTree.Element) -> str:
    return ElementTree.canonicalize(ElementTree.tostring(element), strip_text=True)


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_model_description_equals_the_python_one(fmu, native_fmu, name):
    native, python = native_fmu(name), fmu(name)
    assert _canonical(_comparable(native)) == _canonical(_comparable(python))
    with zipfile.ZipFile(native) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    cosimulation = root.find("CoSimulation")
    assert cosimulation.get("needsExecutionTool") == "false"
    listed = [f.get("name") for f in cosimulation.find("SourceFiles")]
    assert "model.c" in listed and "fmi2_cosim.c" in listed


def _default_run(path: Path) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    description = fmpy.read_model_description(str(path))
    experiment = description.defaultExperiment
    start, step = float(experiment.startTime), float(experiment.stepSize)
    stop = min(float(experiment.stopTime), start + MAX_STEPS * step)
    outputs = [v.name for v in description.modelVariables if v.causality == "output"]
    result = fmpy.simulate_fmu(str(path), start_time=start, stop_time=stop, output_interval=step,
                               output=outputs)
    return result["time"], {name: result[name] for name in outputs}


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_outputs_equal_the_python_outputs_bit_for_bit(fmu, native_fmu, name):
    time_native, native = _default_run(native_fmu(name))
    time_python, python = _default_run(fmu(name))
    assert np.array_equal(time_native, time_python)
    for output, values in python.items():
        assert values.tobytes() == native[output].tobytes(), f"{name}.{output} differs"


def _refused_values(parameter) -> List:
    """Values each outside what ``parameter`` accepts (its range, its choices, finiteness)."""
    fmt = parameter.format
    if isinstance(fmt, NumberRows):
        too_many = "; ".join(["1"] * (fmt.max_rows + 1))
        return ["1 x", "", "1 2; 3", " ".join(["1"] * (fmt.max_columns + 1)), too_many, "1e999", "-1 1; 2 -1",
                "1 0.5 0.2", "0 1; 0 2", "x" * (fmt.max_length + 1)]
    if isinstance(fmt, StageSet):
        names = [n for group in fmt.groups for n in group]
        pairs = [f"{g[0]}+{g[1]}" for g in fmt.groups if len(g) > 1]
        return ["no such choice", "", f"{names[0]}+{names[0]}", f" {names[-1]} + {names[0]} ",
                *(f"{s}+{names[0]}" for s in fmt.solo[:1]), *pairs[:2], "none+" + names[0]]
    if parameter.kind is str:
        return ["no such choice", ""] if parameter.choices else []
    if parameter.kind is bool:
        return []
    values: List = []
    if parameter.min is not None:
        values.append(parameter.min - max(1.0, abs(parameter.min)) if parameter.kind is float else int(parameter.min) - 1)
    if parameter.max is not None:
        values.append(parameter.max + max(1.0, abs(parameter.max)) if parameter.kind is float else int(parameter.max) + 1)
    if parameter.kind is float:
        values += [math.nan, math.inf]
    if parameter.kind is int and parameter.choices:
        values.append(max(parameter.choices) + 1)
    return [v for v in values if not (isinstance(v, float) and math.isfinite(v) and abs(v) > 1.7e308)]


def _refusal_log(path: Path, name: str, value) -> Tuple[List[str], List[str]]:
    """(log after setting ``name = value``, log of the next doStep)."""
    with open_fmu(path, instance_name="probe") as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        try:
            handle.set(**{name: value})
        except Exception:
            pass
        logged_at_set = list(handle.log)
        try:
            handle.fmu.exitInitializationMode()
            handle.fmu.doStep(0.0, 1e-3)
        except Exception:
            pass
        return logged_at_set, handle.log[len(logged_at_set):]


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_refuses_what_the_python_fmu_refuses_with_the_same_message(fmu, native_fmu, name):
    block_class = load_slave_class(name).block_class
    checked = 0
    for parameter in block_class.parameters:
        for value in _refused_values(parameter):
            python_log = _refusal_log(fmu(name), parameter.name, value)
            native_log = _refusal_log(native_fmu(name), parameter.name, value)
            assert native_log == python_log, f"{name}.{parameter.name} = {value!r}"
            checked += bool(python_log[0])  # (some probes of a format are valid texts: accepted alike)
    for port in block_class.inputs:
        if port.kind is float and not port.allow_nonfinite:
            python_log = _refusal_log(fmu(name), port.name, math.nan)
            assert python_log[0] and _refusal_log(native_fmu(name), port.name, math.nan) == python_log
            checked += 1
    assert checked or not (block_class.parameters or block_class.inputs)


def test_a_native_fmu_built_before_the_cross_compiler_was_installed_is_rebuilt(tmp_path, monkeypatch):
    """The build adds binaries/win64 whenever MinGW-w64 is on PATH; an FMU built without it is out
    of date once the compiler is there (it was kept, found up to date by its sources' times)."""
    from ftc_fmu.backends import build as build_module

    path = build_module.fmu_path("pid_controller", tmp_path, "native")
    path.parent.mkdir(parents=True)
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("binaries/linux64/pid_controller.so", b"")
    real_which = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name: None if "mingw" in name else real_which(name))
    assert build_module.is_up_to_date("pid_controller", tmp_path, "native")
    monkeypatch.setattr(shutil, "which", lambda name: "/usr/bin/" + name if "mingw" in name else real_which(name))
    assert not build_module.is_up_to_date("pid_controller", tmp_path, "native")
    with zipfile.ZipFile(path, "a") as archive:
        archive.writestr("binaries/win64/pid_controller.dll", b"MZ")
    assert build_module.is_up_to_date("pid_controller", tmp_path, "native")


@pytest.mark.skipif(shutil.which("cmake") is None, reason="`fmpy compile` needs CMake")
@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_an_importer_rebuilds_the_binary_from_the_fmus_sources(native_fmu, name, tmp_path):
    """What an importer on a platform without our binary does: ``fmpy compile x.fmu`` (FMPy's
    CMake project, its own flags: Release, no -ffp-contract=off, no -fno-builtin) compiles the
    FMU's ``<SourceFiles>`` from ``sources/`` into the FMU; the rebuilt FMU gives the shipped one's
    outputs bit for bit (x86-64: no fused multiply-add in the base instruction set; elsewhere the
    runtime header's FP_CONTRACT pragma keeps clang and MSVC from contracting)."""
    rebuilt = tmp_path / f"{name}.fmu"
    with zipfile.ZipFile(native_fmu(name)) as shipped, zipfile.ZipFile(rebuilt, "w") as archive:
        for info in shipped.infolist():
            if not info.filename.startswith("binaries/"):
                archive.writestr(info, shipped.read(info))
    completed = subprocess.run([sys.executable, "-m", "fmpy.cli", "compile", str(rebuilt)],
                               capture_output=True, text=True)
    assert completed.returncode == 0, completed.stdout[-3000:] + completed.stderr[-3000:]
    with zipfile.ZipFile(rebuilt) as archive:
        assert f"binaries/linux64/{name}.so" in archive.namelist()
    time_shipped, shipped_outputs = _default_run(native_fmu(name))
    time_rebuilt, rebuilt_outputs = _default_run(rebuilt)
    assert np.array_equal(time_shipped, time_rebuilt)
    for output, values in shipped_outputs.items():
        assert values.tobytes() == rebuilt_outputs[output].tobytes(), f"{name}.{output} differs after the rebuild"


@pytest.mark.skipif(shutil.which("x86_64-w64-mingw32-gcc") is None,
                    reason="the MinGW-w64 cross compiler (Debian: gcc-mingw-w64-x86-64-win32) is not installed")
def test_native_fmu_carries_a_win64_binary_when_the_cross_compiler_is_installed(native_fmu):
    with zipfile.ZipFile(native_fmu("pid_controller")) as archive:
        names = archive.namelist()
        dll = archive.read("binaries/win64/pid_controller.dll")
    assert "binaries/linux64/pid_controller.so" in names
    assert dll[:2] == b"MZ"  # a PE file
    # exports the FMI functions and imports no Python DLL (the refusal messages name the Python FMU)
    assert b"fmi2DoStep" in dll and re.search(rb"python\d*\.dll", dll.lower()) is None
