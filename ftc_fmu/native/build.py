"""Building native FMUs: the block's kernels traced to C, compiled with the generic runtime.

A native FMU needs nothing in the importing tool but the C library: no Python, numpy or scipy.
Its modelDescription.xml is the Python FMU's (same names, value references, units, ranges and
model structure) with ``needsExecutionTool="false"`` and the list of its C sources, which it
carries in ``sources/`` so that an importer on another platform can compile it (FMPy:
``fmpy.util.compile_platform_binary``).

The same kernels and the same generic runtime (``runtime/ftc_instance.c``) make FMI 2.0 and
FMI 3.0 co-simulation FMUs (``fmi_version``); only the thin API layer differs
(``runtime/fmi2_cosim.c``, ``runtime/fmi3_cosim.c``). An FMI 3.0 FMU has its own modelDescription
(:mod:`ftc_fmu.fmi.model_description3`), lists its sources in ``sources/buildDescription.xml``
and keeps its binary in ``binaries/<platform tuple>/`` (``x86_64-linux``, ...).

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

from ..core import libm
from ..core.errors import FtcFmuError
from .model import NativeModelError, generate_model

RUNTIME_DIR = Path(__file__).resolve().parent / "runtime"
#: The math functions every native FMU compiles (musl's, shared with the Python path: ftc_fmu.core.libm).
LIBM_DIR = libm.SOURCE_DIR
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


#: FMI 3.0's platform tuple of each FMI 2.0 binary folder (64-bit x86; ARM macOS below).
_PLATFORM_TUPLES = {"linux64": "x86_64-linux", "darwin64": "x86_64-darwin", "win64": "x86_64-windows"}


def _binary_folder(platform: str, fmi_version: int) -> str:
    """The folder under ``binaries/`` of FMI ``fmi_version`` for FMI 2.0 platform ``platform``."""
    if fmi_version == 2:
        return platform
    import platform as host

    if platform == "darwin64" and host.machine().lower() in ("arm64", "aarch64"):
        return "aarch64-darwin"
    if platform == "linux64" and host.machine().lower() in ("arm64", "aarch64"):
        return "aarch64-linux"
    return _PLATFORM_TUPLES[platform]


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


def _compile(compiler: str, sources_dir: Path, output: Path, extra: List[str], fmi_version: int = 2,
             interface: str = "cs") -> None:
    # relative file names, compiled in the sources folder, the output too (MinGW's linker derives
    # a DLL's image base from the output's name): nothing of the build machine's paths ends up in
    # the binary (-ffile-prefix-map too, for __FILE__ and any debug information a user's CFLAGS
    # add), so the same sources give the same bytes (tests/test_reproducible_builds.py)
    sources = ["model.c", *runtime_sources(fmi_version, interface)]
    command = [compiler, "-shared", *EXACT_FLAGS, f"-ffile-prefix-map={sources_dir}=.", "-fvisibility=hidden",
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
    from ..fmi.build import load_slave_class
    from ..fmi.model_description import model_description, signed_model_description

    slave_class = slave_class or load_slave_class(name)
    return signed_model_description(lambda guid: native_model_description(model_description(slave_class, guid)))


def native_model_description3_bytes(name: str, slave_class: Optional[type] = None) -> Tuple[bytes, str]:
    """``(modelDescription.xml, instantiation token)`` of the FMI 3.0 native FMU ``name``."""
    from ..fmi.build import load_slave_class
    from ..fmi.model_description3 import model_description3_bytes

    return model_description3_bytes(slave_class or load_slave_class(name))


def native_me_model_description_bytes(name: str, fmi_version: int = 2,
                                      slave_class: Optional[type] = None) -> Tuple[bytes, str]:
    """``(modelDescription.xml, GUID or instantiation token)`` of the Model Exchange FMU of plant ``name``."""
    from ..fmi.build import load_slave_class
    from ..fmi.model_description_me import model_description_me_bytes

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
    from ..fmi.build import load_slave_class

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
        shutil.copyfile(LIBM_DIR / file_name, folder / file_name)
    for file_name in FMI_HEADERS[fmi_version]:
        shutil.copyfile(RUNTIME_DIR / f"fmi{fmi_version}" / file_name, folder / file_name)
    if fmi_version == 3:
        from ..fmi.model_description3 import build_description_bytes

        (folder / "buildDescription.xml").write_bytes(build_description_bytes(
            name, ("model.c", *runtime_sources(3, interface)), " ".join(EXACT_FLAGS)))
    return folder


def build_native_fmu(name: str, out_dir: Path, fmi_version: int = 2, slave_class: Optional[type] = None,
                     interface: str = "cs") -> Path:
    """Build the native FMI ``fmi_version`` (2 or 3) FMU ``name`` into ``out_dir/<name>.fmu``; returns its path.

    ``interface`` is ``"cs"`` (co-simulation) or ``"me"`` (Model Exchange: plants only, those
    whose block declares ``continuous_states``; see :mod:`ftc_fmu.fmi.model_description_me`).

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
    from ..fmi.archive import write_archive
    from ..fmi.build import load_slave_class
    from ..fmi.documentation import write_documentation_files

    _check_version(fmi_version)
    _check_interface(interface)
    slave_class = slave_class or load_slave_class(name)
    block_class = slave_class.block_class
    if interface == "me":
        from ..fmi.model_description_me import check_model_exchange

        check_model_exchange(block_class, name)
    compiler = find_compiler()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    description = _description_bytes(name, fmi_version, interface, slave_class)
    files: Dict[str, bytes] = {"modelDescription.xml": description}
    with tempfile.TemporaryDirectory(prefix=f"ftc_fmu_native_{name}_") as temp:
        sources = write_sources(name, Path(temp) / "sources", description, fmi_version, slave_class, interface)
        platform = _platform_folder()
        binary = Path(temp) / f"{name}{_shared_suffix(platform)}"
        # no libm: every math function is ftc_libm.c's, and a call left to the platform's fails the link
        linux = ["-fPIC", "-Wl,--no-undefined"] if platform == "linux64" else []
        _compile(compiler, sources, binary, linux or (["-fPIC"] if platform != "win64" else []), fmi_version,
                 interface)
        files[f"binaries/{_binary_folder(platform, fmi_version)}/{binary.name}"] = binary.read_bytes()
        mingw = shutil.which(MINGW_COMPILER)
        if platform != "win64" and mingw:
            windows = Path(temp) / f"{name}.dll"
            _compile(mingw, sources, windows, ["-static-libgcc", "-Wl,--no-insert-timestamp"], fmi_version,
                     interface)
            files[f"binaries/{_binary_folder('win64', fmi_version)}/{windows.name}"] = windows.read_bytes()
        for path in sorted(sources.iterdir()):
            files[f"sources/{path.name}"] = path.read_bytes()
    for relative, data in write_documentation_files(block_class, name).items():
        files[f"documentation/{relative}"] = data
    return write_archive(out_dir / f"{name}.fmu", files)
