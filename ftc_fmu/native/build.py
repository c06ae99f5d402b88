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
import zipfile
from pathlib import Path
from typing import Dict, List, Optional
from xml.dom.minidom import parseString
from xml.etree.ElementTree import Element, SubElement, tostring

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
    sources = [str(sources_dir / s) for s in ("model.c", *RUNTIME_SOURCES)]
    command = [compiler, "-shared", *EXACT_FLAGS, "-fvisibility=hidden", f"-I{sources_dir}", *extra, *sources,
               "-o", str(output), "-lm"]
    completed = subprocess.run(command, capture_output=True, text=True)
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
    root.set("generationTool", "ftc-fmu (native)")
    return root


def python_model_description(name: str) -> Element:
    """The modelDescription of FMU ``name`` exactly as its Python FMU declares it."""
    from ..fmi.build import build_options, load_slave_class

    slave_class = load_slave_class(name)
    with tempfile.TemporaryDirectory(prefix="ftc_fmu_md_") as resources:
        instance = slave_class(instance_name="dummyInstance", resources=resources)
        return instance.to_xml(build_options(slave_class))


def write_sources(name: str, folder: Path, description: Optional[Element] = None) -> Path:
    """Write the complete C sources of native FMU ``name`` into ``folder``; returns the folder.

    ``description`` is the FMU's modelDescription (default: :func:`python_model_description`).
    """
    from ..fmi.build import load_slave_class

    block_class = load_slave_class(name).block_class
    if description is None:
        description = python_model_description(name)
    try:
        generated = generate_model(block_class, name, description)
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


def build_native_fmu(name: str, out_dir: Path) -> Path:
    """Build the native FMU ``name`` into ``out_dir/<name>.fmu`` and return its path.

    The binary for this platform is always built; ``binaries/win64`` too when the MinGW-w64
    cross compiler (``x86_64-w64-mingw32-gcc``) is on ``PATH``.

    Raises
    ------
    NativeBuildError
        If the block has no kernels, a kernel cannot be traced, or there is no C compiler.
    """
    from ..fmi.build import load_slave_class
    from ..fmi.documentation import write_documentation

    compiler = find_compiler()
    block_class = load_slave_class(name).block_class
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"ftc_fmu_native_{name}_") as temp:
        temp_dir = Path(temp)
        description = python_model_description(name)
        sources = write_sources(name, temp_dir / "sources", description)
        description = native_model_description(description)
        binaries: Dict[str, Path] = {}
        platform = _platform_folder()
        binary = temp_dir / "binaries" / platform / f"{name}{_shared_suffix(platform)}"
        binary.parent.mkdir(parents=True)
        _compile(compiler, sources, binary, ["-fPIC"] if platform != "win64" else [])
        binaries[platform] = binary
        if platform != "win64" and shutil.which(MINGW_COMPILER):
            windows = temp_dir / "binaries" / "win64" / f"{name}.dll"
            windows.parent.mkdir(parents=True)
            _compile(shutil.which(MINGW_COMPILER), sources, windows, ["-static-libgcc"])
            binaries["win64"] = windows
        documentation = temp_dir / "documentation"
        write_documentation(documentation, block_class, name)
        xml = parseString(tostring(description, "UTF-8")).toprettyxml(encoding="UTF-8")
        staging = out_dir / f".{name}.fmu.part"
        with zipfile.ZipFile(staging, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", xml)
            for platform_name, path in sorted(binaries.items()):
                archive.write(path, f"binaries/{platform_name}/{path.name}")
            for path in sorted(sources.iterdir()):
                archive.write(path, f"sources/{path.name}")
            for path in sorted(documentation.rglob("*")):
                if path.is_file():
                    archive.write(path, f"documentation/{path.relative_to(documentation)}")
        target = out_dir / f"{name}.fmu"
        os.replace(staging, target)
    return target
