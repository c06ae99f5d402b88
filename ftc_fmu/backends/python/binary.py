"""Compiling the FMU binary (``wrapper/fmi2_python.c``) with the system C compiler.

The shared library is the same for every FMU (the FMI functions are not prefixed); it is
compiled once per source, compiler and flags, cached, and copied into each FMU as
``binaries/<platform>/<modelIdentifier>.so``. It does not link libpython.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import List

from ...core.errors import FtcFmuError
from ...fmu.toolchain import ToolchainError, find_compiler, host_platform, shared_library_suffix
from .wrapper import SOURCE

#: Compiler flags: no debug info and no build paths in the output, so builds are byte-identical.
CFLAGS = ["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wextra", "-Wno-format-truncation",
          "-Werror"]
LIBS = ["-ldl", "-lpthread"]


class WrapperBuildError(FtcFmuError):
    """The FMU binary cannot be compiled (a compiler error, or a platform without Python FMUs)."""


def platform_folder() -> str:
    """The FMI 2.0 ``binaries/`` folder of this machine (``linux64`` ...): Linux and macOS only."""
    if not (sys.platform.startswith("linux") or sys.platform == "darwin"):
        raise WrapperBuildError(f"building Python FMUs on {sys.platform} is not supported (Linux and macOS only)")
    return host_platform()


def library_suffix() -> str:
    """The suffix of the binary of this machine (``.so``, ``.dylib``)."""
    return shared_library_suffix(platform_folder())


def _compiler_version(command: List[str]) -> str:
    try:
        return subprocess.run([*command, "--version"], capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        raise WrapperBuildError(f"the C compiler {' '.join(command)} cannot be run: {exc}") from None


def wrapper_library(cache_dir: Path) -> Path:
    """The compiled FMU binary, built into ``cache_dir`` if not there yet (without a C compiler: the
    installed wheel's prebuilt one, if it has one)."""
    try:
        command = find_compiler()
    except ToolchainError:
        from ...locations import prebuilt_wrapper

        if prebuilt_wrapper() is None:
            raise
        return prebuilt_wrapper()
    source = SOURCE.read_bytes()
    key = hashlib.sha256(source + repr((command, CFLAGS, LIBS)).encode() +
                         _compiler_version(command).encode()).hexdigest()[:16]
    target = Path(cache_dir) / f"fmi2_python-{key}{library_suffix()}"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ftc_fmu_wrapper_") as temp:
        # compile a copy by its bare file name, so no build path reaches the output
        local = Path(temp) / "fmi2_python.c"
        local.write_bytes(source)
        output = Path(temp) / target.name
        completed = subprocess.run([*command, *CFLAGS, "-o", output.name, local.name, *LIBS], cwd=temp,
                                   capture_output=True, text=True)
        if completed.returncode != 0:
            raise WrapperBuildError(f"compiling {SOURCE} failed:\n{completed.stderr.strip()}")
        staged = target.with_name(f".{target.name}.{os.getpid()}")
        shutil.copyfile(output, staged)
        os.chmod(staged, 0o755)
        os.replace(staged, target)  # atomic: concurrent builds never see half a library
    return target
