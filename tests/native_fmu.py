"""Compile the test suite's native C FMU (tests/native/native_lag.c) with gcc into an .fmu."""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy

HERE = Path(__file__).resolve().parent / "native"


def build_native_lag(out_dir: Path) -> Path:
    """Build ``native_lag.fmu`` into ``out_dir`` and return its path (linux64 binary)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    library = out_dir / "native_lag.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{headers}", str(HERE / "native_lag.c"),
                    "-o", str(library), "-lm"], check=True, capture_output=True)
    fmu = out_dir / "native_lag.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(HERE / "modelDescription.xml", "modelDescription.xml")
        archive.write(library, "binaries/linux64/native_lag.so")
    return fmu
