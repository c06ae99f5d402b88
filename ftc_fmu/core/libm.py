"""The math functions of the Python path: the native FMUs' own C code, as a CPython extension.

Every native FMU compiles ``portable_math/ftc_libm.c`` (musl's libm, MIT, see
``portable_math/LICENSE-musl.txt``) for its ``sin``, ``exp``, ``pow`` ...; the platform's C library
is not called. The Python blocks (their generated kernels, :data:`~ftc_fmu.core.kernels.FLOAT_OPS`,
the tracer's constants, the tables sources build) call the same C code through the extension
module ``ftc_fmu_libm`` (``portable_math/ftc_libm_python.c``), compiled once per machine with the
native FMUs' flags and cached, like the orchestrator's C step loop. So a Python block and its
native FMU give the same bits, and both give them on any platform: glibc's own ``sin``/``exp``/
``pow`` pick FMA variants by CPU, MinGW-w64's use the x87, numpy's array functions SIMD code by CPU.

Where this machine has no C compiler the extension cannot be built: :data:`FUNCTIONS` are then
Python's ``math`` module's (the platform's C library), one warning says so, and results equal
the native FMUs' only where that library rounds as musl does (most values, not all).
``FTC_FMU_LIBM=math`` in the environment chooses that fallback on purpose.

The exact functions (``sqrt``, ``floor``, ``ceil``, ``copysign``, ``fabs``, ``isfinite``) are the
``math`` module's in :data:`FUNCTIONS` too: IEEE 754 fixes their results, every platform's agree.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import math
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import types
import warnings
from pathlib import Path
from typing import List, Optional

#: The C sources: the library every native FMU compiles, and the extension's binding.
SOURCE_DIR = Path(__file__).resolve().with_name("portable_math")
LIBRARY_SOURCES = ("ftc_libm.c",)
LIBRARY_HEADERS = ("ftc_libm.h", "ftc_normal.h")
LICENSE = "LICENSE-musl.txt"
BINDING_SOURCE = "ftc_libm_python.c"
#: Flags without which C would not repeat the same IEEE operations everywhere: no fused
#: multiply-add, no replacement of libm calls by the compiler's own (pow(x, 2.0) -> x*x ...).
#: The native FMUs are compiled with them too (``ftc_fmu.backends.native.build``).
EXACT_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-builtin", "-fno-fast-math")
EXTENSION_NAME = "ftc_fmu_libm"
#: The functions computed by ftc_libm.c (the others of FUNCTIONS are exact).
COMPUTED = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "expm1",
            "log", "log1p", "pow")
#: Taken from the math module in every case: exactly rounded by IEEE 754 (or exact).
EXACT = ("sqrt", "floor", "ceil", "copysign", "fabs", "isfinite", "isnan", "isinf")
#: ``FTC_FMU_LIBM=math``: use Python's math module (the platform's C library) instead.
ENVIRONMENT = "FTC_FMU_LIBM"


def extension_file_name() -> str:
    """The extension's file name for this interpreter (``ftc_fmu_libm.cpython-311-x86_64-linux-gnu.so``)."""
    return EXTENSION_NAME + (sysconfig.get_config_var("EXT_SUFFIX") or importlib.machinery.EXTENSION_SUFFIXES[0])


def prebuilt_path() -> Path:
    """Where a Python FMU carries the extension it was built with (next to the sources)."""
    return SOURCE_DIR / extension_file_name()


def _cache_dir() -> Path:
    """``$FTC_FMU_CACHE``, else the per-user cache folder: what :func:`ftc_fmu.locations.cache_dir`
    gives (a layer above core, so not imported here)."""
    configured = os.environ.get("FTC_FMU_CACHE")
    if configured:
        return Path(configured)
    try:
        import platformdirs
    except ImportError:
        return Path.home() / ".cache" / "ftc-fmu"
    return Path(platformdirs.user_cache_dir("ftc-fmu", appauthor=False))


def find_c_compiler() -> Optional[List[str]]:
    """The C compiler as command words: ``$CC`` split as a shell splits it (``CC="ccache gcc"``
    gives ``[".../ccache", "gcc"]``, its first word looked up on ``PATH``), else the first of cc,
    gcc, clang on ``PATH``; None if there is none. The one compiler finder of the project
    (:func:`ftc_fmu.fmu.toolchain.find_compiler` raises where this returns None)."""
    variable = os.environ.get("CC", "").strip()
    if variable:
        words = shlex.split(variable, posix=os.name != "nt")
        found = shutil.which(words[0])
        return [found, *words[1:]] if found else None
    for candidate in ("cc", "gcc", "clang"):
        found = shutil.which(candidate)
        if found:
            return [found]
    return None


def _compile_command(compiler: List[str], output: str) -> List[str]:
    include = sysconfig.get_paths()["include"]
    return [*compiler, "-shared", "-fPIC", *EXACT_FLAGS, f"-ffile-prefix-map={SOURCE_DIR}=.", "-fvisibility=hidden",
            "-I.", f"-I{include}", *LIBRARY_SOURCES, BINDING_SOURCE, "-o", output]


def build_extension(target: Path, compiler: Optional[List[str]] = None) -> Path:
    """Compile the extension into the file ``target`` (written by an atomic rename); returns it.

    The compiler runs in the sources folder on relative file names, so the same sources and
    compiler give the same bytes.

    Raises
    ------
    RuntimeError
        If there is no C compiler or it fails (the message has its output).
    """
    compiler = compiler or find_c_compiler()
    if compiler is None:
        raise RuntimeError("no C compiler (looked for $CC, cc, gcc, clang)")
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=".libm-", suffix=".so", dir=target.parent)
    os.close(handle)
    try:
        command = _compile_command(compiler, temporary)
        completed = subprocess.run(command, capture_output=True, text=True, cwd=SOURCE_DIR)
        if completed.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed:\n{completed.stderr.strip()}")
        os.replace(temporary, target)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return target


def cached_extension_path(compiler: List[str]) -> Path:
    """The cache file of the extension compiled by ``compiler`` from the present sources."""
    digest = hashlib.sha256()
    for name in (*LIBRARY_SOURCES, *LIBRARY_HEADERS, BINDING_SOURCE):
        digest.update((SOURCE_DIR / name).read_bytes())
    digest.update(" ".join((*compiler, *EXACT_FLAGS, sys.version)).encode())
    return _cache_dir() / f"libm-{digest.hexdigest()[:16]}{Path(extension_file_name()).suffix}"


def _import_extension(path: Path) -> types.ModuleType:
    loader = importlib.machinery.ExtensionFileLoader(EXTENSION_NAME, str(path))
    spec = importlib.util.spec_from_file_location(EXTENSION_NAME, str(path), loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def _load_extension() -> Optional[types.ModuleType]:
    """The extension module (a Python FMU's prebuilt one, else the cached or newly compiled one)."""
    if os.environ.get(ENVIRONMENT, "").lower() == "math":
        return None
    prebuilt = prebuilt_path()
    if prebuilt.exists():
        try:
            return _import_extension(prebuilt)
        except ImportError:  # built for another platform: compile it here
            pass
    compiler = find_c_compiler()
    if compiler is None:
        return None
    try:
        target = cached_extension_path(compiler)
        if not target.exists():
            build_extension(target, compiler)
        return _import_extension(target)
    except (OSError, RuntimeError, ImportError):
        return None


def _functions(extension: Optional[types.ModuleType]) -> types.ModuleType:
    """The namespace :data:`FUNCTIONS`: a module object, not a ``SimpleNamespace``, because CPython
    specializes attribute loads from a module (``_m.sin`` in a generated kernel: about 50 ns per
    call less, ``benchmarks/model_cost.py``)."""
    source = extension if extension is not None else math
    functions = {name: getattr(source, name) for name in COMPUTED}
    functions.update({name: getattr(math, name) for name in EXACT})
    functions["standard_normal"] = extension.standard_normal if extension is not None else _numpy_standard_normal
    namespace = types.ModuleType(f"{__name__}.FUNCTIONS", "The math functions of the Python path (ftc_fmu.core.libm).")
    namespace.__dict__.update(pi=math.pi, e=math.e, inf=math.inf, nan=math.nan, **functions)
    return namespace


def _numpy_standard_normal(generator) -> float:
    return float(generator.standard_normal())


#: The loaded extension module, or None (no compiler, or ``FTC_FMU_LIBM=math``).
EXTENSION: Optional[types.ModuleType] = _load_extension()
#: True where :data:`FUNCTIONS` compute with ftc_libm.c (the native FMUs' functions).
PORTABLE = EXTENSION is not None
#: The math functions of the Python path, by the ``math`` module's names (``FUNCTIONS.sin`` ...),
#: and ``standard_normal(generator)``: a numpy Generator's ``standard_normal()`` computed as the
#: native FMUs do (``portable_math/ftc_normal.h``; numpy's calls the platform's exp and log1p).
FUNCTIONS = _functions(EXTENSION)

if not PORTABLE and os.environ.get(ENVIRONMENT, "").lower() != "math":
    warnings.warn("ftc_fmu: no C compiler could build the portable math functions (ftc_fmu/core/portable_math); "
                  "Python blocks use the math module instead, whose last bits may differ from the native FMUs' "
                  "(install gcc or clang, or set CC)", RuntimeWarning, stacklevel=2)
