"""Native FMUs give the same bits on win64 (under Wine) as on linux64, over a driven run.

Every native FMU (FMI 2.0 co-simulation) runs 2,000 steps of its default step size in a plain C
host (``tests/native/platform_host.c``), its inputs set at every step (a triangle wave of each
around its start value, inside its range); the host writes every output of every step. The host is
compiled by gcc (linux64: the FMU's ``binaries/linux64`` library) and by MinGW-w64 (win64: its
``binaries/win64`` DLL, run by Wine with the x87 control word an MSVC-built importer such as
Windows' python.exe runs at, 0x027F; MinGW programs start at 0x037F), and the two output files are
compared byte for byte. Before the native runtime carried its own math functions (ftc_libm.c) the
DLLs called MinGW-w64's x87 ``sin``, ``exp`` ..., and 13 of the FMUs differed.

Needs Wine (Debian: ``apt install wine64``) and MinGW-w64 (``apt install gcc-mingw-w64-x86-64-win32``);
a missing one skips the tests, naming it. The Wine prefix is kept in ``$FTC_FMU_CACHE/wine-prefix``
(default ``~/.cache/ftc-fmu/wine-prefix``): the first run creates it (half a minute).
"""

from __future__ import annotations

import math
import os
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Dict, List, Optional

import fmpy
import pytest

from ftc_fmu.fmu.registry import available_scripts, has_kernels

NATIVE = Path(__file__).resolve().parent / "native"
KERNEL_FMUS = sorted(name for name in available_scripts() if has_kernels(name))
STEPS = 2000
#: The x87 control word of an MSVC-built host (53-bit precision, all exceptions masked).
MSVC_CONTROL_WORD = 0x027F
#: MinGW-w64's own start value (64-bit precision), the other one a Windows importer may have.
MINGW_CONTROL_WORD = 0x037F
MINGW = shutil.which("x86_64-w64-mingw32-gcc")
GCC = shutil.which("gcc")


def _wine() -> Optional[str]:
    for candidate in ("wine64", "/usr/lib/wine/wine64", "wine"):
        found = shutil.which(candidate)
        if found:
            return found
    return None


WINE = _wine()
_MISSING = [what for what, found in (("Wine (apt install wine64)", WINE),
                                     ("MinGW-w64 (apt install gcc-mingw-w64-x86-64-win32)", MINGW),
                                     ("gcc", GCC)) if not found]
pytestmark = [
    pytest.mark.skipif(sys.platform != "linux", reason="linux64 is one of the two platforms compared"),
    pytest.mark.skipif(bool(_MISSING), reason=f"not installed: {', '.join(_MISSING)}"),
]


def _bits(x: float) -> str:
    return "%016x" % struct.unpack("<Q", struct.pack("<d", float(x)))[0]


def _cache() -> Path:
    return Path(os.environ.get("FTC_FMU_CACHE") or Path.home() / ".cache" / "ftc-fmu")


@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> Dict[str, Path]:
    """The host compiled for linux64 (gcc) and win64 (MinGW-w64)."""
    out = tmp_path_factory.mktemp("platform_host")
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    source = str(NATIVE / "platform_host.c")
    flags = ["-O2", "-Wall", "-Wextra", "-Werror", f"-I{headers}"]
    subprocess.run([GCC, *flags, source, "-o", str(out / "platform_host"), "-ldl"], check=True)
    subprocess.run([MINGW, *flags, source, "-o", str(out / "platform_host.exe")], check=True)
    return {"linux64": out / "platform_host", "win64": out / "platform_host.exe"}


@pytest.fixture(scope="module")
def wine_environment() -> Dict[str, str]:
    """Wine's environment (its prefix in the cache, no debug output, headless) with a wineserver
    kept running for the module's runs (it ends itself 60 s after the last)."""
    prefix = _cache() / "wine-prefix"
    prefix.mkdir(parents=True, exist_ok=True)
    environment = {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml="}
    environment.pop("DISPLAY", None)
    server = shutil.which("wineserver") or str(Path(WINE).with_name("wineserver"))
    subprocess.run([server, "-p60"], env=environment, check=False)
    return environment


def _windows_path(path: Path) -> str:
    return "Z:" + str(path).replace("/", "\\")


def _plan(unzip: Path, library: str, control: int) -> str:
    """The run: every Real input a triangle wave around its start (inside its min/max), periods
    97, 110, 123 ... steps; every Real output recorded."""
    description = fmpy.read_model_description(str(unzip))
    lines = [f"library {library}", f"guid {description.guid}", f"resources {(unzip / 'resources').as_uri()}",
             f"control {control:04X}", f"step {_bits(float(description.defaultExperiment.stepSize))}",
             f"steps {STEPS}"]
    inputs = [v for v in description.modelVariables if v.causality == "input" and v.type == "Real"]
    for i, variable in enumerate(inputs):
        start = float(variable.start or 0.0)
        low = float(variable.min) if variable.min is not None else -math.inf
        high = float(variable.max) if variable.max is not None else math.inf
        amplitude = min(0.1 * max(1.0, abs(start)), start - low, high - start)
        lines.append(f"input {variable.valueReference} {_bits(start)} {_bits(amplitude)} {97 + 13 * i}")
    for variable in description.modelVariables:
        if variable.causality == "output" and variable.type == "Real":
            lines.append(f"output {variable.valueReference}")
    return "\n".join(lines) + "\n"


def _read(path: Path):
    data = path.read_bytes()
    magic, control, n_outputs, completed = struct.unpack("<4I", data[:16])
    assert magic == 0x46544348
    return control, n_outputs, completed, data[16:]


def _run(hosts, wine_environment, unzip: Path, name: str, platform: str, control: int, work: Path):
    suffix = {"linux64": ".so", "win64": ".dll"}[platform]
    library = unzip / "binaries" / platform / f"{name}{suffix}"
    assert library.exists(), f"{name}: no binaries/{platform} in the FMU"
    plan, output = work / f"{platform}-{control:04x}.plan", work / f"{platform}-{control:04x}.out"
    if platform == "linux64":
        plan.write_text(_plan(unzip, str(library), control))
        command, environment = [str(hosts["linux64"]), str(plan), str(output)], None
    else:
        plan.write_text(_plan(unzip, _windows_path(library), control))
        command = [WINE, str(hosts["win64"]), _windows_path(plan), _windows_path(output)]
        environment = wine_environment
    # outputs to files, not pipes (Wine and pipes: the output file is what counts)
    with open(work / f"{platform}-{control:04x}.log", "wb") as log:
        completed = subprocess.run(command, stdout=log, stderr=subprocess.STDOUT, env=environment, timeout=600)
    assert completed.returncode == 0, (work / f"{platform}-{control:04x}.log").read_text(errors="replace")
    return _read(output)


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_win64_under_wine_equals_linux64(hosts, wine_environment, native_fmu, tmp_path, name):
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(native_fmu(name)) as archive:
        archive.extractall(unzip)
    linux = _run(hosts, wine_environment, unzip, name, "linux64", 0, tmp_path)
    windows = _run(hosts, wine_environment, unzip, name, "win64", MSVC_CONTROL_WORD, tmp_path)
    assert windows[0] == MSVC_CONTROL_WORD, f"the host ran at x87 control word {windows[0]:#06x}"
    assert linux[2] == windows[2] == STEPS, f"{name}: steps completed linux64 {linux[2]}, win64 {windows[2]}"
    assert linux[1] == windows[1]
    if linux[3] != windows[3]:
        width = 8 * (linux[1] + 1)
        first = next(i for i in range(0, len(linux[3]), 8) if linux[3][i:i + 8] != windows[3][i:i + 8])
        step, column = divmod(first, width)
        pytest.fail(f"{name}: win64 differs from linux64 first at step {step}, value {column // 8} "
                    f"(0 = doStep status, then the outputs)")


@pytest.mark.parametrize("name", ["arm_one_link", "halfcar_road"])
def test_the_x87_control_word_does_not_matter(hosts, wine_environment, native_fmu, tmp_path, name):
    """At MinGW's own 0x037F (64-bit x87 precision) too: the FMU does no x87 arithmetic."""
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(native_fmu(name)) as archive:
        archive.extractall(unzip)
    msvc = _run(hosts, wine_environment, unzip, name, "win64", MSVC_CONTROL_WORD, tmp_path)
    mingw = _run(hosts, wine_environment, unzip, name, "win64", MINGW_CONTROL_WORD, tmp_path)
    assert (msvc[0], mingw[0]) == (MSVC_CONTROL_WORD, MINGW_CONTROL_WORD)
    assert msvc[2] == mingw[2] == STEPS and msvc[3] == mingw[3]
