"""The master's step loop in C (``stepper.c``), compiled once per machine and cached.

Without a C compiler (or with ``FTC_FMU_STEPPER=python`` in the environment) :func:`load`
returns None and the master runs its generated Python loop instead; both make the same FMI
calls with the same arguments in the same order and record the same rows (results.csv byte for
byte); without a compiler it says so once per process, in one line. The library is cached under
``$FTC_FMU_CACHE`` (default: the per-user cache, :func:`ftc_fmu.locations.cache_dir`), named by
the hash of its source and compiler flags, written by an atomic rename (concurrent processes are
safe); a failed compile is remembered for the process only.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Optional

SOURCE = Path(__file__).with_name("stepper.c")
FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fvisibility=hidden", "-fPIC", "-shared")


class Op(ctypes.Structure):
    """One FMI call of the plan (``ftc_op`` in stepper.c)."""

    _fields_ = [("function", ctypes.c_void_p), ("instance", ctypes.c_void_p), ("vr", ctypes.c_void_p),
                ("count", ctypes.c_size_t), ("values", ctypes.c_void_p), ("gather", ctypes.c_void_p),
                ("source", ctypes.c_void_p), ("is_real", ctypes.c_int), ("is_do_step", ctypes.c_int),
                ("rate", ctypes.c_long), ("step", ctypes.c_double)]


class StepResult(ctypes.Structure):
    """Where ``ftc_steps`` stopped (``ftc_result`` in stepper.c)."""

    _fields_ = [("n", ctypes.c_long), ("k", ctypes.c_long), ("what", ctypes.c_int), ("op", ctypes.c_int),
                ("status", ctypes.c_int)]


_loaded = None
_failed = False


def _cache_dir() -> Path:
    from ftc_fmu.locations import cache_dir

    return cache_dir()


def _compiler() -> Optional[str]:
    try:
        from ftc_fmu.fmu.toolchain import find_compiler

        return find_compiler()
    except Exception:
        return None


def _build() -> Optional[Path]:
    if sys.platform == "win32":
        return None  # no compiler is assumed there: the Python loop
    compiler = _compiler()
    if compiler is None:
        import logging

        logging.getLogger("orchestrator").warning(
            "no C compiler (cc, gcc, clang or $CC) for the master's C step loop: it runs its Python loop "
            "(the same results, slower)")
        return None
    source = SOURCE.read_bytes()
    key = hashlib.sha256(source + " ".join((compiler,) + FLAGS).encode()).hexdigest()[:16]
    target = _cache_dir() / f"stepper-{key}.so"
    if target.exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=".stepper-", suffix=".so", dir=target.parent)
    os.close(handle)
    try:
        completed = subprocess.run([compiler, *FLAGS, "-o", temporary, str(SOURCE), "-lm"],
                                   capture_output=True, text=True)
        if completed.returncode != 0:
            return None
        os.replace(temporary, target)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return target


def load():
    """``ftc_steps`` of the compiled loop (argument types set), or None: use the Python loop."""
    global _loaded, _failed
    if os.environ.get("FTC_FMU_STEPPER", "").lower() == "python":
        return None
    if _loaded is not None or _failed:
        return _loaded
    try:
        path = _build()
        if path is None:
            _failed = True
            return None
        function = ctypes.CDLL(str(path)).ftc_steps
    except Exception:  # no cache folder (no home), a compiler that fails, a library that does not load
        _failed = True
        return None
    p = ctypes.c_void_p
    function.argtypes = [ctypes.POINTER(Op), ctypes.c_int, ctypes.POINTER(Op), ctypes.c_int,
                         ctypes.c_long, ctypes.c_long, ctypes.c_double, ctypes.c_double,
                         p, ctypes.c_long, ctypes.c_int, ctypes.c_long,
                         p, p, p, ctypes.c_long, p, ctypes.c_long, ctypes.POINTER(StepResult)]
    function.restype = None
    _loaded = function
    return function
