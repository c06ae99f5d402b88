"""Native FMUs in a plain C host (``tests/native/c_host.c``: dlopen + the FMI 2.0 C API), with no
Python anywhere: no LD_PRELOAD, no PYTHONPATH. Outputs equal the Python FMU's through FMPy bit for
bit, and 200 consecutive host processes all exit 0."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import List, Optional, Tuple

import fmpy
import numpy as np
import pytest

from ftc_fmu.fmu.registry import available_scripts, has_kernels

from .fmi_helpers import open_fmu

NATIVE = Path(__file__).resolve().parent / "native"
KERNEL_FMUS = [name for name in available_scripts() if has_kernels(name)]
N_STEPS = 300
PROCESSES = 200

pytestmark = [
    pytest.mark.skipif(sys.platform != "linux", reason="the C host uses dlopen and binaries/linux64"),
    pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed"),
]


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("c_host") / "c_host"
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    subprocess.run(["gcc", "-O2", "-Wall", "-Werror", f"-I{headers}", str(NATIVE / "c_host.c"), "-o", str(out),
                    "-ldl"], check=True, capture_output=True, text=True)
    return out


def _clean_environment() -> dict:
    """The environment of a tool that knows nothing of Python."""
    return {key: value for key, value in os.environ.items()
            if key not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV") and not key.startswith("PYTHON")}


def _signals(path: Path) -> Tuple[Optional[str], List[str], float]:
    description = fmpy.read_model_description(str(path))
    inputs = [v.name for v in description.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.name for v in description.modelVariables if v.causality == "output" and v.type == "Real"]
    return (inputs[0] if inputs else None), outputs, float(description.defaultExperiment.stepSize)


def _input_values(step: float) -> np.ndarray:
    t = np.arange(N_STEPS + 1) * step
    return 0.05 * np.sin(3.0 * t) + 0.02 * t


def _run_host(c_host: Path, path: Path, unzip: Path) -> subprocess.CompletedProcess:
    description = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    driven, outputs, step = _signals(path)
    arguments = [str(c_host), str(unzip), description.coSimulation.modelIdentifier, description.guid, repr(step),
                 str(N_STEPS), str(vr[driven]) if driven else "-", ",".join(str(vr[o]) for o in outputs)]
    stdin = "\n".join(repr(float(u)) for u in _input_values(step)) + "\n"
    return subprocess.run(arguments, input=stdin, capture_output=True, text=True, env=_clean_environment(),
                          cwd=unzip, timeout=120)


def _fmpy_run(path: Path) -> np.ndarray:
    driven, outputs, step = _signals(path)
    rows = []
    with open_fmu(path, instance_name="c_host") as handle:
        handle.initialize()
        for k, u in enumerate(_input_values(step)):
            if driven:
                handle.set(**{driven: float(u)})
            rows.append([k * step, *handle.get(*outputs)])
            if k < N_STEPS:
                handle.fmu.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
    return np.array(rows)


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_c_host_runs_the_native_fmu_without_python_and_matches_the_python_fmu(c_host, fmu, native_fmu, name,
                                                                             tmp_path):
    path = native_fmu(name)
    unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / name)))
    completed = _run_host(c_host, path, unzip)
    assert completed.returncode == 0, completed.stderr
    printed = np.loadtxt(completed.stdout.splitlines(), ndmin=2)
    expected = _fmpy_run(fmu(name))
    assert printed.shape == expected.shape
    assert printed.tobytes() == expected.tobytes()  # %.17g round-trips every double


def test_two_hundred_c_host_processes_exit_zero(c_host, native_fmu, tmp_path):
    unzipped = []
    for name in KERNEL_FMUS:
        path = native_fmu(name)
        unzipped.append((path, Path(fmpy.extract(str(path), unzipdir=str(tmp_path / name)))))
    codes = [_run_host(c_host, *unzipped[k % len(unzipped)]).returncode for k in range(PROCESSES)]
    aborts = sum(1 for code in codes if code != 0)
    assert aborts == 0, f"{aborts} of {PROCESSES} host processes did not exit 0: {sorted(set(codes))}"
