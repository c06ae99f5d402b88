"""The C toolchain of FMU builds: the C compiler, the MinGW-w64 cross compiler, platform folders.

Both backends compile C when an FMU is built: the Python FMU its binary
(``backends/python/wrapper/fmi2_python.c``), the native FMU its generated model and the runtime.
Running an FMU needs no compiler. The folders under ``binaries/`` are FMPy's names
(``fmpy.platform``: FMI 2.0's ``linux64``, ``darwin64``, ``win64``; ``fmpy.platform_tuple``: FMI
3.0's ``x86_64-linux``, ``aarch64-darwin``, ...), so an FMU built here is one FMPy finds the binary of.
"""

from __future__ import annotations

import os
import shutil
from typing import List, Optional

from ..core.errors import FtcFmuError
from ..core.libm import find_c_compiler

#: The MinGW-w64 cross compiler: native FMUs built on Linux or macOS get a Windows binary too where it is installed.
MINGW_COMPILER = "x86_64-w64-mingw32-gcc"
#: The FMI 2.0 platform of the Windows binary the cross compiler makes.
WINDOWS_PLATFORM = "win64"
#: FMI 3.0's platform tuple of each FMI 2.0 binaries folder of a 64-bit x86 machine (another
#: machine's own folder is FMPy's ``platform_tuple``).
_PLATFORM_TUPLES = {"linux64": "x86_64-linux", "darwin64": "x86_64-darwin", "win64": "x86_64-windows"}
_SHARED_SUFFIXES = {"linux": ".so", "darwin": ".dylib", "win": ".dll"}


class ToolchainError(FtcFmuError, RuntimeError):
    """The C compiler an FMU build needs is not there."""


def find_compiler() -> List[str]:
    """The C compiler to use, as command words: ``$CC`` (split as a shell splits it, so
    ``CC="ccache gcc"`` works) or the first of cc, gcc, clang on ``PATH``
    (:func:`ftc_fmu.core.libm.find_c_compiler`).

    Raises
    ------
    ToolchainError
        If there is none (the message says how to get one).
    """
    found = find_c_compiler()
    if found:
        return found
    looked = f"CC={os.environ['CC']!r}" if os.environ.get("CC", "").strip() else "cc, gcc, clang"
    raise ToolchainError(
        "building an FMU needs a C compiler and none was found (looked for "
        f"{looked}; set CC to choose one). Install gcc or clang (Debian/Ubuntu: apt install gcc; "
        "macOS: xcode-select --install; Windows: MinGW-w64)")


def windows_cross_compiler() -> Optional[str]:
    """The path of the MinGW-w64 cross compiler (:data:`MINGW_COMPILER`), or None where it is not installed."""
    return shutil.which(MINGW_COMPILER)


def host_platform() -> str:
    """The FMI 2.0 ``binaries/`` folder of this machine, FMPy's ``fmpy.platform`` (``linux64`` ...)."""
    import fmpy

    return fmpy.platform


def binaries_folder(platform: str, fmi_version: int) -> str:
    """The folder under ``binaries/`` of FMI ``fmi_version`` for the FMI 2.0 platform ``platform``:
    ``platform`` itself in FMI 2.0, its platform tuple in FMI 3.0 (FMPy's ``platform_tuple`` for
    this machine, e.g. ``aarch64-darwin``)."""
    if fmi_version == 2:
        return platform
    if platform == host_platform():
        import fmpy

        return fmpy.platform_tuple
    return _PLATFORM_TUPLES[platform]


def shared_library_suffix(platform: str) -> str:
    """``.so``, ``.dylib`` or ``.dll``: the shared-library suffix of the FMI 2.0 platform ``platform``."""
    return _SHARED_SUFFIXES[platform.rstrip("0123456789")]
