"""Building native FMUs: the block's kernels traced to C, compiled with the generic runtime.

A native FMU needs nothing in the importing tool but the C library: no Python, numpy or scipy.
Its modelDescription.xml is the Python FMU's (same names, value references, units, ranges and
model structure) with ``needsExecutionTool="false"`` and the list of its C sources, which it
carries in ``sources/`` so that an importer on another platform can compile it (FMPy:
``fmpy.util.compile_platform_binary``).

The same kernels and the same generic runtime (``runtime/ftc_instance.c``) make FMI 2.0 and
FMI 3.0 co-simulation FMUs (``fmi_version``); only the thin API layer differs
(``runtime/fmi2_cosim.c``, ``runtime/fmi3_cosim.c``). An FMI 3.0 FMU has its own modelDescription
(:mod:`ftc_fmu.fmu.model_description3`), lists its sources in ``sources/buildDescription.xml``
and keeps its binary in ``binaries/<platform tuple>/`` (``x86_64-linux``, ...).

Building needs a C compiler (``$CC``, else ``cc``/``gcc``/``clang`` on ``PATH``:
:mod:`ftc_fmu.fmu.toolchain`); running does not.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Dict, List, Optional, Tuple
from xml.etree.ElementTree import Element, SubElement, fromstring

from ...core import libm
from ...core.errors import FtcFmuError
from ...fmu.archive import write_archive
from ...fmu.description_xml import signed_model_description
from ...fmu.documentation import write_documentation_files
from ...fmu.model_description import model_description
from ...fmu.model_description3 import build_description_bytes, model_description3_bytes
from ...fmu.model_description_me import check_model_exchange, model_description_me_bytes
from ...fmu.registry import load_slave_class
from ...fmu.toolchain import (WINDOWS_PLATFORM, ToolchainError, binaries_folder, find_compiler, host_platform,
                              shared_library_suffix, windows_cross_compiler)
from .codegen import NativeModelError, generate_model

RUNTIME_DIR = Path(__file__).resolve().parent / "runtime"
#: The math functions every native FMU compiles (musl's, shared with the Python path: ftc_fmu.core.libm).
PORTABLE_MATH_DIR = libm.SOURCE_DIR
LIBM_SOURCES = libm.LIBRARY_SOURCES
LIBM_FILES = (*libm.LIBRARY_HEADERS, libm.LICENSE)
#: Runtime sources every native FMU compiles, whatever its FMI version, besides its generated model.c.
COMMON_SOURCES = ("ftc_instance.c", "ftc_format.c", "ftc_strings.c", "ftc_rng.c", *LIBM_SOURCES)
#: The API layer of each FMI version.
FMI_SOURCES = {2: "fmi2_cosim.c", 3: "fmi3_cosim.c"}
#: The interfaces a native FMU can have: co-simulation, and Model Exchange (plants only).
INTERFACES = ("cs", "me")
#: The Model Exchange API layer of each FMI version (it includes the co-simulation one's shared part).
FMI_ME_SOURCES = {2: "fmi2_me.c", 3: "fmi3_me.c"}
#: What a Model Exchange FMU compiles besides the API layer and the common sources.
ME_SOURCES = ("ftc_me.c",)
ME_HEADERS = ("ftc_me.h",)
#: Runtime sources of an FMI 2.0 native FMU.
RUNTIME_SOURCES = (FMI_SOURCES[2], *COMMON_SOURCES)
RUNTIME_HEADERS = ("ftc_runtime.h", "ftc_rng.h")
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
#: The FMI headers of each version (in ``runtime/fmi2/``, ``runtime/fmi3/``).
FMI_HEADERS = {2: FMI2_HEADERS, 3: FMI3_HEADERS}
FMI_VERSIONS = (2, 3)
#: Flags without which C would not repeat Python's arithmetic exactly: no fused multiply-add,
#: and no replacement of libm calls by inline approximations (pow(x, 2.0) -> x*x and the like).
EXACT_FLAGS = libm.EXACT_FLAGS


class NativeBuildError(FtcFmuError, RuntimeError):
    """A native FMU could not be built (no compiler, a compiler error, a block without kernels)."""


def runtime_sources(fmi_version: int = 2, interface: str = "cs") -> Tuple[str, ...]:
    """The runtime sources an FMI ``fmi_version`` native FMU compiles besides its model.c."""
    _check_version(fmi_version)
    _check_interface(interface)
    if interface == "me":
        return (FMI_ME_SOURCES[fmi_version], *ME_SOURCES, *COMMON_SOURCES)
    return (FMI_SOURCES[fmi_version], *COMMON_SOURCES)


def _check_interface(interface: str) -> None:
    if interface not in INTERFACES:
        raise NativeBuildError(f"interface {interface!r} is not supported: expected cs (co-simulation) or me "
                               f"(Model Exchange)")


def _check_version(fmi_version: int) -> None:
    if fmi_version not in FMI_VERSIONS:
        raise NativeBuildError(f"FMI version {fmi_version!r} is not supported: expected one of "
                               f"{', '.join(map(str, FMI_VERSIONS))}")


def _compile(compiler: List[str], sources_dir: Path, output: Path, extra: List[str], fmi_version: int = 2,
             interface: str = "cs") -> None:
    # relative file names, compiled in the sources folder, the output too (MinGW's linker derives
    # a DLL's image base from the output's name): nothing of the build machine's paths ends up in
    # the binary (-ffile-prefix-map too, for __FILE__ and any debug information a user's CFLAGS
    # add), so the same sources give the same bytes (tests/test_reproducible_builds.py)
    sources = ["model.c", *runtime_sources(fmi_version, interface)]
    command = [*compiler, "-shared", *EXACT_FLAGS, f"-ffile-prefix-map={sources_dir}=.", "-fvisibility=hidden",
               "-I.", *extra, *sources, "-o", output.name]
    completed = subprocess.run(command, capture_output=True, text=True, cwd=sources_dir)
    if completed.returncode != 0:
        raise NativeBuildError(f"compiling {output.name} failed ({' '.join(command)}):\n{completed.stderr.strip()}")
    shutil.move(str(sources_dir / output.name), str(output))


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
    slave_class = slave_class or load_slave_class(name)
    return signed_model_description(lambda guid: native_model_description(model_description(slave_class, guid)))


def native_model_description3_bytes(name: str, slave_class: Optional[type] = None) -> Tuple[bytes, str]:
    """``(modelDescription.xml, instantiation token)`` of the FMI 3.0 native FMU ``name``."""
    return model_description3_bytes(slave_class or load_slave_class(name))


def native_me_model_description_bytes(name: str, fmi_version: int = 2,
                                      slave_class: Optional[type] = None) -> Tuple[bytes, str]:
    """``(modelDescription.xml, GUID or instantiation token)`` of the Model Exchange FMU of plant ``name``."""
    return model_description_me_bytes(slave_class or load_slave_class(name), fmi_version,
                                      ("model.c", *runtime_sources(fmi_version, "me")))


def _description_bytes(name: str, fmi_version: int, interface: str, slave_class: type) -> bytes:
    if interface == "me":
        return native_me_model_description_bytes(name, fmi_version, slave_class)[0]
    return (native_model_description_bytes(name, slave_class) if fmi_version == 2
            else native_model_description3_bytes(name, slave_class))[0]


def write_sources(name: str, folder: Path, description: Optional[bytes] = None, fmi_version: int = 2,
                  slave_class: Optional[type] = None, interface: str = "cs") -> Path:
    """Write the complete C sources of native FMU ``name`` into ``folder``; returns the folder.

    ``description`` is the FMU's modelDescription.xml (default: :func:`native_model_description_bytes`,
    or :func:`native_model_description3_bytes` for ``fmi_version=3``, which also writes
    ``buildDescription.xml``).
    """
    _check_version(fmi_version)
    _check_interface(interface)
    slave_class = slave_class or load_slave_class(name)
    block_class = slave_class.block_class
    if description is None:
        description = _description_bytes(name, fmi_version, interface, slave_class)
    try:
        generated = generate_model(block_class, name, fromstring(description), interface)
    except NativeModelError as exc:
        raise NativeBuildError(str(exc)) from None
    folder.mkdir(parents=True, exist_ok=True)
    for file_name, text in generated.items():
        (folder / file_name).write_text(text)
    # a Model Exchange layer includes the co-simulation one (the functions both interfaces have)
    included = (FMI_SOURCES[fmi_version], *ME_HEADERS) if interface == "me" else ()
    for file_name in (*runtime_sources(fmi_version, interface), *included, *RUNTIME_HEADERS, "LICENSE-numpy.txt"):
        if file_name not in LIBM_SOURCES:
            shutil.copyfile(RUNTIME_DIR / file_name, folder / file_name)
    for file_name in (*LIBM_SOURCES, *LIBM_FILES):
        shutil.copyfile(PORTABLE_MATH_DIR / file_name, folder / file_name)
    for file_name in FMI_HEADERS[fmi_version]:
        shutil.copyfile(RUNTIME_DIR / f"fmi{fmi_version}" / file_name, folder / file_name)
    if fmi_version == 3:
        (folder / "buildDescription.xml").write_bytes(build_description_bytes(
            name, ("model.c", *runtime_sources(3, interface)), " ".join(EXACT_FLAGS)))
    return folder


def build_native_fmu(name: str, out_dir: Path, fmi_version: int = 2, slave_class: Optional[type] = None,
                     interface: str = "cs") -> Path:
    """Build the native FMI ``fmi_version`` (2 or 3) FMU ``name`` into ``out_dir/<name>.fmu``; returns its path.

    ``interface`` is ``"cs"`` (co-simulation) or ``"me"`` (Model Exchange: plants only, those
    whose block declares ``continuous_states``; see :mod:`ftc_fmu.fmu.model_description_me`).

    ``slave_class`` is the FMU's slave class (default: the one of our script ``fmus/<name>.py``).

    The binary for this platform is always built; the Windows one too when the MinGW-w64 cross
    compiler (``x86_64-w64-mingw32-gcc``) is on ``PATH``. The same sources give the same bytes
    (reproducible).

    Raises
    ------
    NativeBuildError
        If the block has no kernels, a kernel cannot be traced, there is no C compiler, or the
        FMI version is not 2 or 3.
    """
    _check_version(fmi_version)
    _check_interface(interface)
    slave_class = slave_class or load_slave_class(name)
    block_class = slave_class.block_class
    if interface == "me":
        check_model_exchange(block_class, name)
    try:
        compiler = find_compiler()
    except ToolchainError as exc:
        raise NativeBuildError(f"{exc}, or build Python FMUs: ftc-fmu build --backend python") from None
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    description = _description_bytes(name, fmi_version, interface, slave_class)
    files: Dict[str, bytes] = {"modelDescription.xml": description}
    with tempfile.TemporaryDirectory(prefix=f"ftc_fmu_native_{name}_") as temp:
        sources = write_sources(name, Path(temp) / "sources", description, fmi_version, slave_class, interface)
        platform = host_platform()
        binary = Path(temp) / f"{name}{shared_library_suffix(platform)}"
        # no libm: every math function is ftc_libm.c's, and a call left to the platform's fails the link
        extra = ["-fPIC", "-Wl,--no-undefined"] if platform == "linux64" else (
            ["-fPIC"] if platform != WINDOWS_PLATFORM else [])
        _compile(compiler, sources, binary, extra, fmi_version, interface)
        files[f"binaries/{binaries_folder(platform, fmi_version)}/{binary.name}"] = binary.read_bytes()
        mingw = windows_cross_compiler()
        if platform != WINDOWS_PLATFORM and mingw:
            windows = Path(temp) / f"{name}{shared_library_suffix(WINDOWS_PLATFORM)}"
            _compile([mingw], sources, windows, ["-static-libgcc", "-Wl,--no-insert-timestamp"], fmi_version,
                     interface)
            files[f"binaries/{binaries_folder(WINDOWS_PLATFORM, fmi_version)}/{windows.name}"] = windows.read_bytes()
        for path in sorted(sources.iterdir()):
            files[f"sources/{path.name}"] = path.read_bytes()
    for relative, data in write_documentation_files(block_class, name).items():
        files[f"documentation/{relative}"] = data
    return write_archive(out_dir / f"{name}.fmu", files)
