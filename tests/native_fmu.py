"""Compile the test suite's native C FMU (tests/native/native_lag.c) with gcc into an .fmu."""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy

HERE = Path(__file__).resolve().parent / "native"


def build_native_lag(out_dir: Path, terminate_at: float = 1e300) -> Path:
    """Build ``native_lag.fmu`` into ``out_dir`` and return its path (linux64 binary).

    ``terminate_at`` (s): the default of the parameter of that name compiled into the binary (an
    FMU whose own default experiment ends early, with fmi2Discard + fmi2Terminated).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    library = out_dir / "native_lag.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{headers}", f"-DTERMINATE_AT={terminate_at!r}",
                    str(HERE / "native_lag.c"), "-o", str(library), "-lm"], check=True, capture_output=True)
    fmu = out_dir / "native_lag.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(HERE / "modelDescription.xml", "modelDescription.xml")
        archive.write(library, "binaries/linux64/native_lag.so")
    return fmu


def with_enumeration(lag: Path, out: Path, declared_type: bool = True) -> Path:
    """A copy of ``native_lag.fmu`` whose ``fail_status`` is an Enumeration (2 discard, 3 error,
    4 fatal), with its ``declaredType`` (valid FMI 2.0) or without it (what some tools write)."""
    text = (HERE / "modelDescription.xml").read_text()
    types = ('  <TypeDefinitions><SimpleType name="FailStatus"><Enumeration><Item name="discard" value="2"/>'
             '<Item name="error" value="3"/><Item name="fatal" value="4"/></Enumeration></SimpleType>'
             '</TypeDefinitions>\n')
    text = text.replace("  <DefaultExperiment", types + "  <DefaultExperiment")
    declared = ' declaredType="FailStatus"' if declared_type else ""
    text = text.replace('<Integer start="3" min="2" max="4"/>', f'<Enumeration{declared} start="3"/>')
    with zipfile.ZipFile(lag) as source, zipfile.ZipFile(out, "w") as archive:
        for info in source.infolist():
            data = text.encode() if info.filename == "modelDescription.xml" else source.read(info)
            archive.writestr(info.filename, data)
    return out


#: The test suite's own FMI 3.0 and Model Exchange FMUs (tests/native/<name>.c + <name>.xml).
TEST_FMUS = {"lag3": 3, "msd_me2": 2, "msd_me3": 3}


def build_test_fmu(name: str, out_dir: Path) -> Path:
    """Compile ``tests/native/<name>.c`` with gcc and zip it with ``<name>.xml`` into
    ``out_dir/<name>.fmu`` (linux64 binary; FMI 3.0: ``binaries/x86_64-linux``); see TEST_FMUS."""
    out_dir.mkdir(parents=True, exist_ok=True)
    fmi = TEST_FMUS[name]
    runtime = Path(__file__).resolve().parent.parent / "ftc_fmu" / "backends" / "native" / "runtime"
    library = out_dir / f"{name}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{runtime / f'fmi{fmi}'}", f"-I{HERE}",
                    str(HERE / f"{name}.c"), "-o", str(library), "-lm"], check=True, capture_output=True, text=True)
    fmu = out_dir / f"{name}.fmu"
    platform = "linux64" if fmi == 2 else "x86_64-linux"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(HERE / f"{name}.xml", "modelDescription.xml")
        archive.write(library, f"binaries/{platform}/{name}.so")
    return fmu


#: Modelica's Reference FMUs (tests/reference_fmus: their sources, BSD 2-clause, vendored verbatim
#: from github.com/modelica/Reference-FMUs at 1258711a): the standard foreign FMUs for a master.
REFERENCE = Path(__file__).resolve().parent / "reference_fmus"


def build_reference_fmu(model: str, fmi: int, out_dir: Path) -> Path:
    """Compile Reference FMU ``model`` for FMI ``fmi`` (2 or 3) as their CMake build does
    (``src/fmi<fmi>Functions.c``, ``src/cosimulation.c`` and the model's ``model.c``) and zip it
    into ``out_dir/<model>.fmu`` with its model description, resources and sources."""
    out_dir.mkdir(parents=True, exist_ok=True)
    folder = REFERENCE / model
    library = out_dir / f"{model}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-DFMI_VERSION={fmi}", "-DDISABLE_PREFIX",
                    f"-I{REFERENCE / 'include'}", f"-I{folder}", str(REFERENCE / "src" / f"fmi{fmi}Functions.c"),
                    str(REFERENCE / "src" / "cosimulation.c"), str(folder / "model.c"), "-o", str(library), "-lm"],
                   check=True, capture_output=True, text=True)
    fmu = out_dir / f"{model}.fmu"
    platform = "linux64" if fmi == 2 else "x86_64-linux"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(folder / f"FMI{fmi}.xml", "modelDescription.xml")
        archive.write(library, f"binaries/{platform}/{model}.so")
        for source in (folder / "config.h", folder / "model.c", REFERENCE / "include" / "model.h",
                       REFERENCE / "include" / "cosimulation.h", REFERENCE / "src" / f"fmi{fmi}Functions.c",
                       REFERENCE / "src" / "cosimulation.c"):
            archive.write(source, f"sources/{source.name}")
        if (folder / "y.txt").exists():
            archive.write(folder / "y.txt", "resources/y.txt")
    return fmu
