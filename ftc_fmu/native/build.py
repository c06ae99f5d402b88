"""Building native FMUs: the block's kernels traced to C, compiled with the generic runtime.

A native FMU needs nothing in the importing tool but the C library: no Python, numpy or scipy.
Its modelDescription.xml is the Python FMU's (same names, value references, units, ranges and
model structure) with ``needsExecutionTool="false"`` and the list of its C sources, which it
carries in ``sources/`` so that an importer on another platform can compile it (FMPy:
``fmpy.util.compile_platform_binary``).

Building needs a C compiler (``$CC``, else ``cc``/``gcc``/``clang`` on ``PATH``); running does not.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Dict, List, Optional, Tuple
from xml.etree.ElementTree import Element, SubElement, fromstring

from ..core.errors import FtcFmuError
from .model import NativeModelError, generate_model

RUNTIME_DIR = Path(__file__).resolve().parent / "runtime"
#: Runtime sources every native FMU compiles, besides its generated model.c.
RUNTIME_SOURCES = ("fmi2_cosim.c", "ftc_format.c", "ftc_strings.c", "ftc_rng.c")
RUNTIME_HEADERS = ("ftc_runtime.h", "ftc_rng.h")
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: Flags without which C would not repeat Python's arithmetic exactly: no fused multiply-add,
#: and no replacement of libm calls by inline approximations (pow(x, 2.0) -> x*x and the like).
EXACT_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-builtin", "-fno-fast-math")
MINGW_COMPILER = "x86_64-w64-mingw32-gcc"


class NativeBuildError(FtcFmuError, RuntimeError):
    """A native FMU could not be built (no compiler, a compiler error, a block without kernels)."""


def find_compiler() -> str:
    """The C compiler to use: ``$CC`` or the first of cc, gcc, clang on ``PATH``.

    Raises
    ------
    NativeBuildError
        If there is none (the message says how to get one, or to build the Python FMU instead).
    """
    candidates = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for candidate in candidates:
        found = shutil.which(candidate)
        if found:
            return found
    raise NativeBuildError(
        "building a native FMU needs a C compiler and none was found (looked for "
        f"{', '.join(candidates)}; set CC to choose one). Install gcc or clang (Debian/Ubuntu: apt install gcc; "
        "macOS: xcode-select --install; Windows: MinGW-w64), or build Python FMUs: ftc-fmu build --backend python")


def _platform_folder() -> str:
    if sys.platform.startswith("linux"):
        return "linux64"
    if sys.platform == "darwin":
        return "darwin64"
    if sys.platform == "win32":
        return "win64"
    raise NativeBuildError(f"no FMI binary folder is defined for platform {sys.platform!r}")


def _shared_suffix(platform: str) -> str:
    return {"linux64": ".so", "darwin64": ".dylib", "win64": ".dll"}[platform]


def _compile(compiler: str, sources_dir: Path, output: Path, extra: List[str]) -> None:
    # relative file names, compiled in the sources folder: nothing of the build machine's paths
    # ends up in the binary, so the same sources give the same bytes
    sources = ["model.c", *RUNTIME_SOURCES]
    command = [compiler, "-shared", *EXACT_FLAGS, "-fvisibility=hidden", "-I.", *extra, *sources,
               "-o", str(output), "-lm"]
    completed = subprocess.run(command, capture_output=True, text=True, cwd=sources_dir)
    if completed.returncode != 0:
        raise NativeBuildError(f"compiling {output.name} failed ({' '.join(command)}):\n{completed.stderr.strip()}")


def native_model_description(python_description: Element) -> Element:
    """The Python FMU's modelDescription made native: no execution tool, the C sources listed."""
    root = python_description
    cosimulation = root.find("CoSimulation")
    cosimulation.set("needsExecutionTool", "false")
    for old in cosimulation.findall("SourceFiles"):
        cosimulation.remove(old)
    files = SubElement(cosimulation, "SourceFiles")
    for name in ("model.c", *RUNTIME_SOURCES):
        SubElement(files, "File", name=name)
    return root


def native_model_description_bytes(name: str, slave_class: Optional[type] = None) -> Tuple[bytes, str]:
    """``(modelDescription.xml, GUID)`` of native FMU ``name``: the Python FMU's declarations.

    ``slave_class`` is the FMU's slave class (default: the one of our script ``fmus/<name>.py``).
    """
    from ..fmi.build import load_slave_class
    from ..fmi.model_description import model_description, signed_model_description

    slave_class = slave_class or load_slave_class(name)
    return signed_model_description(lambda guid: native_model_description(model_description(slave_class, guid)))


def write_sources(name: str, folder: Path, description: Optional[bytes] = None,
                  slave_class: Optional[type] = None) -> Path:
    """Write the complete C sources of native FMU ``name`` into ``folder``; returns the folder.

    ``description`` is the FMU's modelDescription.xml (default: :func:`native_model_description_bytes`).
    """
    from ..fmi.build import load_slave_class

    slave_class = slave_class or load_slave_class(name)
    block_class = slave_class.block_class
    if description is None:
        description, _ = native_model_description_bytes(name, slave_class)
    try:
        generated = generate_model(block_class, name, fromstring(description))
    except NativeModelError as exc:
        raise NativeBuildError(str(exc)) from None
    folder.mkdir(parents=True, exist_ok=True)
    for file_name, text in generated.items():
        (folder / file_name).write_text(text)
    for file_name in (*RUNTIME_SOURCES, *RUNTIME_HEADERS, "LICENSE-numpy.txt"):
        shutil.copyfile(RUNTIME_DIR / file_name, folder / file_name)
    for file_name in FMI2_HEADERS:
        shutil.copyfile(RUNTIME_DIR / "fmi2" / file_name, folder / file_name)
    return folder


def build_native_fmu(name: str, out_dir: Path, slave_class: Optional[type] = None) -> Path:
    """Build the native FMU ``name`` into ``out_dir/<name>.fmu`` and return its path.

    The binary for this platform is always built; ``binaries/win64`` too when the MinGW-w64
    cross compiler (``x86_64-w64-mingw32-gcc``) is on ``PATH``. The same sources give the same
    bytes (reproducible).

    Raises
    ------
    NativeBuildError
        If the block has no kernels, a kernel cannot be traced, or there is no C compiler.
    """
    from ..fmi.archive import write_archive
    from ..fmi.build import load_slave_class
    from ..fmi.documentation import write_documentation_files

    compiler = find_compiler()
    slave_class = slave_class or load_slave_class(name)
    block_class = slave_class.block_class
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    description, _ = native_model_description_bytes(name, slave_class)
    files: Dict[str, bytes] = {"modelDescription.xml": description}
    with tempfile.TemporaryDirectory(prefix=f"ftc_fmu_native_{name}_") as temp:
        sources = write_sources(name, Path(temp) / "sources", description, slave_class)
        platform = _platform_folder()
        binary = Path(temp) / f"{name}{_shared_suffix(platform)}"
        _compile(compiler, sources, binary, ["-fPIC"] if platform != "win64" else [])
        files[f"binaries/{platform}/{binary.name}"] = binary.read_bytes()
        mingw = shutil.which(MINGW_COMPILER)
        if platform != "win64" and mingw:
            windows = Path(temp) / f"{name}.dll"
            _compile(mingw, sources, windows, ["-static-libgcc"])
            files[f"binaries/win64/{windows.name}"] = windows.read_bytes()
        for path in sorted(sources.iterdir()):
            files[f"sources/{path.name}"] = path.read_bytes()
    for relative, data in write_documentation_files(block_class, name).items():
        files[f"documentation/{relative}"] = data
    return write_archive(out_dir / f"{name}.fmu", files)
