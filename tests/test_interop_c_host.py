"""A non-Python host: a C program (tests/native/c_host.c, gcc) loads our FMU through the FMI 2.0
C API with dlopen, steps it and prints outputs; they equal FMPy's for the same inputs.

The FMU's binary (pythonfmu) calls libpython but does not link it: a C host must preload the
libpython of a Python that has numpy and scipy (``LD_PRELOAD`` on Linux). The test uses the
shared libpython of ``sys.executable`` and says so (skip) when this Python is a static build.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import fmpy
import numpy as np
import pytest

from .fmi_helpers import open_fmu

NATIVE = Path(__file__).resolve().parent / "native"
STEP, N_STEPS = 0.01, 300
PARAMETERS = {"k": 9.0, "c": 0.8}
OUTPUTS = ("x", "v", "a")


def shared_libpython() -> Path | None:
    """The shared libpython of this interpreter (what LD_PRELOAD needs), or None for a static build."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    for name in (sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")):
        if name:
            path = Path(sysconfig.get_config_var("LIBDIR")) / name
            if path.is_file():
                return path
    return None


LIBPYTHON = shared_libpython()
pytestmark = [
    pytest.mark.skipif(sys.platform != "linux", reason="the C host uses dlopen and binaries/linux64"),
    pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed"),
    pytest.mark.skipif(LIBPYTHON is None, reason=f"{sys.executable} is a static build without a shared "
                       f"libpython: a non-Python host cannot load pythonfmu FMUs with this Python"),
]


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("c_host") / "c_host"
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    subprocess.run(["gcc", "-O2", "-Wall", "-Werror", f"-I{headers}", str(NATIVE / "c_host.c"), "-o", str(out),
                    "-ldl"], check=True, capture_output=True, text=True)
    return out


def inputs() -> np.ndarray:
    """A force with a step, a ramp and a sine: f_k at t_k = k STEP."""
    t = np.arange(N_STEPS + 1) * STEP
    return np.where(t < 1.0, 1.0, -0.5) + 0.3 * t + 0.2 * np.sin(7.0 * t)


def host_environment(preload: bool) -> dict:
    env = dict(os.environ)
    env.pop("LD_PRELOAD", None)
    if preload:
        env["LD_PRELOAD"] = str(LIBPYTHON)
    # the embedded interpreter finds the standard library from libpython's prefix; numpy, scipy and
    # this checkout may live elsewhere (a virtual environment): hand it this interpreter's path
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p and Path(p).is_dir())
    return env


def run_host(c_host: Path, fmu_path: Path, unzip: Path, preload: bool) -> subprocess.CompletedProcess:
    description = fmpy.read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    arguments = [str(c_host), str(unzip), description.coSimulation.modelIdentifier, description.guid, repr(STEP),
                 str(N_STEPS), str(vr["f"]), ",".join(str(vr[o]) for o in OUTPUTS)]
    arguments += [f"{vr[k]}={v!r}" for k, v in PARAMETERS.items()]
    stdin = "\n".join(repr(float(u)) for u in inputs()) + "\n"
    return subprocess.run(arguments, input=stdin, capture_output=True, text=True, env=host_environment(preload),
                          cwd=unzip, timeout=120)


def test_c_host_prints_the_same_outputs_as_fmpy(c_host, fmu, tmp_path):
    path = fmu("mass_spring_damper")
    unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "msd")))
    completed = run_host(c_host, path, unzip, preload=True)
    assert completed.returncode == 0, completed.stderr
    printed = np.loadtxt(completed.stdout.splitlines(), ndmin=2)
    assert printed.shape == (N_STEPS + 1, 1 + len(OUTPUTS))

    expected = []
    with open_fmu(path) as handle:
        handle.initialize(**PARAMETERS)
        for k, u in enumerate(inputs()):
            handle.set(f=float(u))
            expected.append([k * STEP, *handle.get(*OUTPUTS)])
            if k < N_STEPS:
                handle.fmu.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
    expected = np.array(expected)
    # same FMU code, same inputs, same operations: identical doubles (printed with %.17g)
    assert np.array_equal(printed, expected)
    assert np.ptp(printed[:, 1]) > 0.1  # the mass moved


def test_without_preloading_libpython_the_c_host_cannot_load_a_python_fmu(c_host, fmu, tmp_path):
    """What an importing tool must do on Linux: without LD_PRELOAD dlopen fails on a Python symbol."""
    path = fmu("mass_spring_damper")
    unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "msd")))
    completed = run_host(c_host, path, unzip, preload=False)
    assert completed.returncode == 2
    assert "undefined symbol: _Py" in completed.stderr or "undefined symbol: Py" in completed.stderr
