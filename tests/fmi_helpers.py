"""Driving built FMUs through FMPy's low-level API in tests."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from contextlib import contextmanager
from ctypes import c_char_p, c_int, c_void_p
from pathlib import Path
from typing import Dict, Iterator, List, Tuple

import fmpy
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi1 import calloc, free


#: FMUs extracted by this process: (path, mtime, size) -> folder; all under one folder removed at exit.
_EXTRACTED: Dict[Tuple[str, int, int], str] = {}
_EXTRACT_ROOT: List[str] = []


def extracted(path) -> str:
    """The folder of ``path`` extracted, once per FMU file (and version of it) per process.

    Instantiating many times from one folder is what importers do; extracting per instance left
    one folder per call in the temporary directory (tens of thousands per test run).
    """
    resolved = Path(path).resolve()
    stat = resolved.stat()
    key = (str(resolved), stat.st_mtime_ns, stat.st_size)
    if key not in _EXTRACTED:
        if not _EXTRACT_ROOT:
            _EXTRACT_ROOT.append(tempfile.mkdtemp(prefix="ftc_fmu_tests_"))
            atexit.register(shutil.rmtree, _EXTRACT_ROOT[0], True)
        _EXTRACTED[key] = fmpy.extract(str(resolved), unzipdir=tempfile.mkdtemp(dir=_EXTRACT_ROOT[0]))
    return _EXTRACTED[key]


class OpenFmu:
    """An instantiated co-simulation FMU with value references by name and a captured log."""

    def __init__(self, path: Path, instance_name: str = "instance", unzip_dir: str | None = None) -> None:
        self.description = fmpy.read_model_description(str(path))
        self.unzip_dir = unzip_dir or extracted(path)
        self.vr: Dict[str, int] = {v.name: v.valueReference for v in self.description.modelVariables}
        self.types: Dict[str, str] = {v.name: v.type for v in self.description.modelVariables}
        self.log: List[str] = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self.unzip_dir,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        try:
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception as exc:
            raise RuntimeError(f"{path}: {exc}; FMU log: {' | '.join(self.log) or '(empty)'}") from None

    def _logger(self, component: c_void_p, instance: c_char_p, status: c_int, category: c_char_p,
                message: c_char_p) -> None:
        self.log.append(message.decode("utf-8", "replace"))

    def initialize(self, start_time: float = 0.0, **values: float) -> None:
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.set(**values)
        self.fmu.exitInitializationMode()

    def set(self, **values) -> None:
        for name, value in values.items():
            kind = self.types[name]
            if kind == "Real":
                self.fmu.setReal([self.vr[name]], [float(value)])
            elif kind == "Integer":
                self.fmu.setInteger([self.vr[name]], [int(value)])
            elif kind == "Boolean":
                self.fmu.setBoolean([self.vr[name]], [bool(value)])
            else:
                self.fmu.setString([self.vr[name]], [str(value)])

    def get(self, *names: str) -> List[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self) -> None:
        """fmi2Terminate where FMI allows it, then fmi2FreeInstance (always).

        A test may leave the instance instantiated or in the error state, where fmi2Terminate is
        not allowed: its refusal is then dropped from the log (it is not what the test checks).
        """
        mark = len(self.log)
        try:
            self.fmu.terminate()
        except Exception:
            del self.log[mark:]
        self.fmu.freeInstance()


@contextmanager
def open_fmu(path: Path, instance_name: str = "instance", unzip_dir: str | None = None) -> Iterator[OpenFmu]:
    """Instantiate ``path``; the instance is terminated and freed on exit."""
    handle = OpenFmu(path, instance_name, unzip_dir)
    try:
        yield handle
    finally:
        try:
            handle.close()
        except Exception:
            pass


def bundled_module(path: Path, module: str):
    """The module ``module`` (e.g. ``ftc_fmu.controllers.pid``) as FMU ``path`` runs it in this process.

    Our Python FMUs import their own copy of ``ftc_fmu`` under a private package name; a test that
    patches a block inside an FMU patches that copy. The FMU must have been instantiated once.
    """
    import importlib
    import sys

    from ftc_fmu.backends.python.bundle import code_identity

    identity = code_identity(Path(path))
    if identity is None or identity["package"] not in sys.modules:
        raise LookupError(f"{path}: not instantiated in this process")
    return importlib.import_module(f"{identity['package']}.{module}")
