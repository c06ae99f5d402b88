"""Whether an FMU archive is intact and complete: every member readable (a damaged deflate stream
or CRC is named, not a ``zlib.error`` traceback), and the binary exports every FMI function of
each interface its modelDescription declares (FMPy binds them all and fails on the first missing
one with ``AttributeError: ...: undefined symbol: ...``).
"""

from __future__ import annotations

import ctypes
import inspect
import os
import zipfile
import zlib
from pathlib import Path
from typing import List

#: An FMU's interfaces by modelDescription element, as the messages name them.
INTERFACE_NAMES = {"CoSimulation": "co-simulation", "ModelExchange": "Model Exchange"}


def damaged_members(path: Path) -> List[str]:
    """What is wrong with each member of the zip archive ``path`` that cannot be read back
    (checksum or compressed data damaged), e.g. ``member 'binaries/linux64/x.so' cannot be read
    (Error -3 while decompressing data: invalid distances set)``; [] if all read."""
    problems = []
    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            try:
                with archive.open(info) as member:
                    while member.read(1 << 20):
                        pass
            except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError) as exc:
                problems.append(f"member {info.filename!r} cannot be read ({exc})")
    return problems


def fmpy_class(fmi_major: int, kind: str) -> type:
    """FMPy's class for FMI ``fmi_major`` (2 or 3) and interface ``kind`` ("CoSimulation" or
    "ModelExchange")."""
    if fmi_major == 2:
        from fmpy.fmi2 import FMU2Model, FMU2Slave

        return FMU2Slave if kind == "CoSimulation" else FMU2Model
    from fmpy.fmi3 import FMU3Model, FMU3Slave

    return FMU3Slave if kind == "CoSimulation" else FMU3Model


def needed_functions(fmpy_class_: type, fmi_major: int) -> List[str]:
    """The C functions FMPy's ``fmpy_class_`` binds when it loads a binary (its ``fmi2*`` or
    ``fmi3*`` methods: the FMI functions of that version and interface)."""
    prefix = f"fmi{fmi_major}"
    return sorted(name for name, _ in inspect.getmembers(fmpy_class_) if name.startswith(prefix))


def missing_functions(library: Path, functions: List[str]) -> List[str]:
    """The names in ``functions`` that the shared library ``library`` does not export.

    Raises
    ------
    OSError
        If the library cannot be loaded.
    """
    loaded = ctypes.CDLL(str(library), mode=getattr(os, "RTLD_LOCAL", 0))
    return [name for name in functions if not hasattr(loaded, name)]


def lacking_message(interface: str, relative: str, missing: List[str]) -> str:
    """"its modelDescription.xml declares <interface>, but its binary <relative> lacks ...": the
    words every command uses for a binary without the functions its interface needs."""
    shown = ", ".join(missing[:8]) + (f" and {len(missing) - 8} more" if len(missing) > 8 else "")
    return (f"its modelDescription.xml declares {interface}, but its binary {relative} lacks {len(missing)} of the "
            f"FMI functions {interface} needs: {shown}")
