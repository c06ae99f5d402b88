"""A non-Python host: a C program (tests/native/c_host.c, gcc) loads our FMUs through the FMI 2.0
C API with dlopen, steps them and prints outputs; they equal FMPy's for the same inputs.

The FMU's binary (our ``fmi2_python.c``) does not link libpython: in a C host it loads the
libpython recorded at build time (or ``$FTC_FMU_LIBPYTHON``) with dlopen and starts the
interpreter itself, so no ``LD_PRELOAD`` and no ``PYTHONPATH`` are needed; it never finalizes
Python, so the host exits cleanly. The test needs a shared libpython (skip for a static build).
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


def host_environment(preload: bool = False) -> dict:
    """A plain environment: no LD_PRELOAD, no PYTHONPATH, no virtual environment (unless ``preload``)."""
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    if preload:
        env["LD_PRELOAD"] = str(LIBPYTHON)
    return env


def run_host(c_host: Path, fmu_path: Path, unzip: Path, preload: bool = False, n_steps: int = N_STEPS,
             stdin: str | None = None, parameters: dict | None = None,
             step: float = STEP) -> subprocess.CompletedProcess:
    """Run the C host on an extracted FMU: its first Real input from stdin, its first Real outputs printed."""
    description = fmpy.read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    real_inputs = [v.name for v in description.modelVariables if v.causality == "input" and v.type == "Real"]
    real_outputs = [v.name for v in description.modelVariables if v.causality == "output" and v.type == "Real"]
    outputs = [o for o in OUTPUTS if o in real_outputs] or real_outputs[:3]
    arguments = [str(c_host), str(unzip), description.coSimulation.modelIdentifier, description.guid, repr(step),
                 str(n_steps), str(vr[real_inputs[0]]) if real_inputs else "-",
                 ",".join(str(vr[o]) for o in outputs) or "-"]
    arguments += [f"{vr[k]}={v!r}" for k, v in (PARAMETERS if parameters is None else parameters).items()]
    if stdin is None:
        stdin = "\n".join(repr(float(u)) for u in inputs()[:n_steps + 1]) + "\n"
    return subprocess.run(arguments, input=stdin, capture_output=True, text=True, env=host_environment(preload),
                          cwd=unzip, timeout=120)


def test_c_host_prints_the_same_outputs_as_fmpy(c_host, fmu, tmp_path):
    path = fmu("mass_spring_damper")
    unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "msd")))
    completed = run_host(c_host, path, unzip)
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


def test_with_libpython_preloaded_the_c_host_gets_the_same_outputs(c_host, fmu, tmp_path):
    """The old recipe (LD_PRELOAD) still works: the FMU then uses the preloaded interpreter."""
    path = fmu("mass_spring_damper")
    unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "msd")))
    plain, preloaded = run_host(c_host, path, unzip), run_host(c_host, path, unzip, preload=True)
    assert plain.returncode == 0 and preloaded.returncode == 0, plain.stderr + preloaded.stderr
    assert plain.stdout == preloaded.stdout


#: Runs per FMU in test_every_fmu_runs_in_the_c_host_and_it_exits_cleanly (pythonfmu's binary
#: aborted at exit every time for 13 of the 34 FMUs; benchmarks/exit_aborts.py --c-host repeats).
REPEATS = 1


def test_every_fmu_runs_in_the_c_host_and_it_exits_cleanly(c_host, built_fmus, tmp_path):
    """All FMUs, REPEATS runs each, in a plain environment: every run exits 0 (no abort at exit)."""
    codes = {}
    for name, path in sorted(built_fmus.items()):
        unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / name)))
        for _ in range(REPEATS):
            completed = run_host(c_host, path, unzip, n_steps=20, parameters={}, step=1e-3, stdin="0.5\n" * 21)
            codes.setdefault(name, []).append(completed.returncode)
            assert completed.returncode == 0, f"{name}: exit code {completed.returncode}: {completed.stderr[-2000:]}"
            rows = np.loadtxt(completed.stdout.splitlines(), ndmin=2)
            assert rows.shape[0] == 21 and np.all(np.isfinite(rows)), name
    aborts = sum(code != 0 for runs in codes.values() for code in runs)
    scripts = {p.stem for p in (Path(__file__).resolve().parents[1] / "fmus").glob("*.py") if not p.name.startswith("_")}
    assert set(codes) == scripts and aborts == 0  # every slave script of fmus/


def test_a_c_host_without_a_usable_libpython_gets_a_clear_error(c_host, fmu, tmp_path):
    path = fmu("mass_spring_damper")
    unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "msd")))
    config = unzip / "resources" / "fmi2_python.cfg"
    lines = [line for line in config.read_text().splitlines() if not line.startswith("libpython")]
    config.write_text("\n".join(lines + ["libpython=/nonexistent/libpython3.so"]) + "\n")
    env_backup = os.environ.pop("FTC_FMU_LIBPYTHON", None)
    try:
        completed = run_host(c_host, path, unzip)
    finally:
        if env_backup is not None:
            os.environ["FTC_FMU_LIBPYTHON"] = env_backup
    assert completed.returncode == 2
    assert "cannot load a Python interpreter: tried /nonexistent/libpython3.so" in completed.stderr
    assert "FTC_FMU_LIBPYTHON" in completed.stderr
