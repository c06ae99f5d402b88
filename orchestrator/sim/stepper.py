"""The master's step loop in C (``stepper.c``), compiled once per machine and cached.

Without a C compiler (or with ``FTC_FMU_STEPPER=python`` in the environment) :func:`load`
returns None and the master runs its generated Python loop instead; both make the same FMI
calls with the same arguments in the same order and record the same rows (results.csv byte for
byte); without a compiler it says so once per process, in one line. The library is cached under
``$FTC_FMU_CACHE`` (default: the per-user cache, :func:`ftc_fmu.locations.cache_dir`), named by
the hash of its source and compiler flags, written by an atomic rename (concurrent processes are
safe); a failed compile is remembered for the process only.

The loop makes FMI 2.0 and 3.0 co-simulation calls and integrates Model Exchange components (RK4,
CVode through the SUNDIALS library FMPy ships, events): :class:`Op` is one call of the master's
plan, ``orchestrator.fmu.model_exchange.MeState`` an ME component's state.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any, Dict, List, Optional

from ..fmu.model_exchange import MeState

SOURCE = Path(__file__).with_name("stepper.c")
FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fvisibility=hidden", "-fPIC", "-shared")


class Op(ctypes.Structure):
    """One FMI call of the plan (``ftc_op`` in stepper.c)."""

    _fields_ = [("kind", ctypes.c_int), ("function", ctypes.c_void_p), ("instance", ctypes.c_void_p),
                ("vr", ctypes.c_void_p), ("count", ctypes.c_size_t), ("values", ctypes.c_void_p),
                ("gather", ctypes.c_void_p), ("n_gather", ctypes.c_size_t), ("source", ctypes.c_void_p),
                ("is_real", ctypes.c_int), ("rate", ctypes.c_long), ("step", ctypes.c_double),
                ("stage_type", ctypes.c_int), ("is_get", ctypes.c_int), ("check_range", ctypes.c_int),
                ("stage", ctypes.c_void_p), ("positions", ctypes.c_void_p), ("event_needed", ctypes.c_void_p),
                ("terminate", ctypes.c_void_p), ("early_return", ctypes.c_void_p), ("last_time", ctypes.c_void_p),
                ("me", ctypes.c_void_p)]


#: ``ftc_op.kind``: the call an operation makes
CALL2, CALL3, DO_STEP2, DO_STEP3, MODEL_EXCHANGE = range(5)
#: the status of a staged FMI 3.0 get whose value does not fit the master's 32-bit integers
OUT_OF_RANGE = 0x100
#: ``ftc_op.stage_type``: the FMI 3.0 type of a staged group (DIRECT: the master's buffer type)
STAGE_TYPES = {"Float32": 1, "Int8": 2, "UInt8": 3, "Int16": 4, "UInt16": 5, "UInt32": 6, "Int64": 7,
               "Enumeration": 7, "UInt64": 8, "Boolean": 9, "Float64": 10, "Int32": 11}


class StepResult(ctypes.Structure):
    """Where ``ftc_steps`` stopped (``ftc_result`` in stepper.c)."""

    _fields_ = [("n", ctypes.c_long), ("k", ctypes.c_long), ("what", ctypes.c_int), ("op", ctypes.c_int),
                ("status", ctypes.c_int)]


_loaded = None
_library = None
_failed = False


def _cache_dir() -> Path:
    from ftc_fmu.locations import cache_dir

    return cache_dir()


def _compiler() -> Optional[List[str]]:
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
    key = hashlib.sha256(source + " ".join((*compiler, *FLAGS)).encode()).hexdigest()[:16]
    target = _cache_dir() / f"stepper-{key}.so"
    if target.exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=".stepper-", suffix=".so", dir=target.parent)
    os.close(handle)
    try:
        completed = subprocess.run([*compiler, *FLAGS, "-o", temporary, str(SOURCE), "-lm"],
                                   capture_output=True, text=True)
        if completed.returncode != 0:
            return None
        os.replace(temporary, target)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return target


def _same_layout(library) -> bool:
    """True if :class:`Op`, :class:`StepResult` and the Model Exchange ``MeState`` have the sizes of
    ``ftc_op``, ``ftc_result`` and ``ftc_me`` in the compiled library."""
    size = library.ftc_struct_size
    size.argtypes, size.restype = [ctypes.c_int], ctypes.c_size_t
    return [size(0), size(1), size(2)] == [ctypes.sizeof(Op), ctypes.sizeof(StepResult), ctypes.sizeof(MeState)]


def load():
    """``ftc_steps`` of the compiled loop (argument types set), or None: use the Python loop."""
    global _loaded, _failed, _library
    if os.environ.get("FTC_FMU_STEPPER", "").lower() == "python":
        return None
    if _loaded is not None or _failed:
        return _loaded
    try:
        path = _build()
        if path is None:
            _failed = True
            return None
        library = ctypes.CDLL(str(path))
        function = library.ftc_steps
        if not _same_layout(library):
            raise RuntimeError("the ctypes structures do not match stepper.c's")
    except Exception:  # no cache folder (no home), a compiler that fails, a library that does not load
        _failed = True
        return None
    p = ctypes.c_void_p
    function.argtypes = [ctypes.POINTER(Op), ctypes.c_int, ctypes.POINTER(Op), ctypes.c_int,
                         ctypes.c_long, ctypes.c_long, ctypes.c_double, ctypes.c_double,
                         p, ctypes.c_long, ctypes.c_int, ctypes.c_long,
                         p, p, p, ctypes.c_long, p, ctypes.c_long, ctypes.c_int, ctypes.POINTER(StepResult)]
    function.restype = None
    _loaded, _library = function, library
    return function


def functions() -> Dict[str, Any]:
    """What a Model Exchange component's CVode in the compiled loop needs of the loaded library: the
    addresses of its right-hand side, root and error functions (``rhs``, ``root``, ``error``), and
    ``cvode_step(me, t, h)`` (``ftc_me_cvode_step``: a step of that CVode made from Python)."""
    library = _library  # (called only in a run of the compiled loop: load() loaded it)
    table: Dict[str, Any] = {name: ctypes.cast(getattr(library, f"ftc_cvode_{name}"), ctypes.c_void_p).value
                             for name in ("rhs", "root", "error")}
    step = library.ftc_me_cvode_step
    step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double]
    step.restype = ctypes.c_int
    table["cvode_step"] = step
    return table
