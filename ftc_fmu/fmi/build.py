"""Building FMUs from the slave scripts in ``fmus/`` with pythonfmu.

Each FMU carries a copy of the ``ftc_fmu`` package in its resources, so on the importing side it
needs only Python with numpy and scipy.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Sequence

import ftc_fmu

from ..core.errors import UnknownNameError
from .documentation import write_documentation
from .slave import BlockSlave

PACKAGE_DIR = Path(ftc_fmu.__file__).resolve().parent
PROJECT_DIR = PACKAGE_DIR.parent
#: Where the slave scripts live.
SCRIPTS_DIR = PROJECT_DIR / "fmus"


def default_build_dir() -> Path:
    """The build folder: ``$FTC_FMU_BUILD_DIR`` or ``<project>/build/fmus`` (ignored by git)."""
    return Path(os.environ.get("FTC_FMU_BUILD_DIR", PROJECT_DIR / "build" / "fmus"))


def available_scripts() -> Dict[str, Path]:
    """Every FMU that can be built, by name (the slave script's stem)."""
    return {p.stem: p for p in sorted(SCRIPTS_DIR.glob("*.py")) if not p.stem.startswith("_")}


def script_for(name: str) -> Path:
    """The slave script of FMU ``name``; raises :class:`UnknownNameError` with the known names."""
    scripts = available_scripts()
    if name not in scripts:
        import difflib

        close = difflib.get_close_matches(name, list(scripts), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise UnknownNameError(f"unknown FMU {name!r}{hint}; available: {', '.join(scripts)}")
    return scripts[name]


def load_slave_class(name: str) -> type[BlockSlave]:
    """Import FMU ``name``'s slave script under its own module name and return its slave class."""
    script = script_for(name)
    module = sys.modules.get(name)
    if module is None or Path(getattr(module, "__file__", "")).resolve() != script.resolve():
        spec = importlib.util.spec_from_file_location(name, script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    classes = [obj for obj in vars(module).values()
               if isinstance(obj, type) and issubclass(obj, BlockSlave) and obj is not BlockSlave]
    if len(classes) != 1:
        raise TypeError(f"{script}: expected exactly one BlockSlave subclass, found {len(classes)}")
    return classes[0]


def describe(name: str) -> str:
    """One-line description of FMU ``name`` (the first sentence of its block's description)."""
    import re

    text = " ".join(load_slave_class(name).block_class.description.split())
    # the first sentence: a period followed by a capitalised word (not "eq. (3)" or "et al. 2015")
    return re.split(r"(?<=[a-z0-9)\]])\.\s+(?=[A-Z])", text, maxsplit=1)[0].rstrip(".")


def _source_mtime(script: Path) -> float:
    newest = script.stat().st_mtime
    for path in PACKAGE_DIR.rglob("*.py"):
        newest = max(newest, path.stat().st_mtime)
    return newest


#: The backends an FMU can be built with: ``python`` (pythonfmu: the block's Python code runs in the
#: importing tool's Python) and ``native`` (the block's kernels compiled to C: nothing needed to run).
BACKENDS = ("python", "native")
#: What ``--backend`` accepts: a backend, ``both``, or ``auto`` (native where the block has kernels).
BACKEND_CHOICES = ("python", "native", "both", "auto")


def fmu_path(name: str, out_dir: Optional[Path] = None, backend: str = "python") -> Path:
    """Where FMU ``name`` is (or will be) built: ``<out>/<name>.fmu``, native ones in ``<out>/native/``."""
    base = Path(out_dir or default_build_dir())
    return base / f"{name}.fmu" if backend == "python" else base / "native" / f"{name}.fmu"


def has_kernels(name: str) -> bool:
    """True if FMU ``name``'s block writes its math as kernels (so it can be built native)."""
    from ..core.kernels import KernelBlock

    return issubclass(load_slave_class(name).block_class, KernelBlock)


def backends_for(name: str, backend: str) -> List[str]:
    """The concrete backends ``backend`` (one of :data:`BACKEND_CHOICES`) means for FMU ``name``."""
    if backend not in BACKEND_CHOICES:
        raise UnknownNameError(f"backend {backend!r} is not allowed: expected one of {', '.join(BACKEND_CHOICES)}")
    if backend == "both":
        return ["python", "native"]
    if backend == "auto":
        return ["native" if has_kernels(name) else "python"]
    return [backend]


def _native_sources_mtime() -> float:
    runtime = PACKAGE_DIR / "native" / "runtime"
    return max(p.stat().st_mtime for p in runtime.rglob("*") if p.is_file())


def is_up_to_date(name: str, out_dir: Optional[Path] = None, backend: str = "python") -> bool:
    """True if the FMU exists and is newer than its script and the ``ftc_fmu`` sources."""
    path = fmu_path(name, out_dir, backend)
    if not path.exists():
        return False
    newest = _source_mtime(script_for(name))
    if backend == "native":
        newest = max(newest, _native_sources_mtime())
    return path.stat().st_mtime >= newest


@contextlib.contextmanager
def _build_lock(out_dir: Path) -> Iterator[None]:
    """Serialise builds into one folder across processes (pytest-xdist workers, campaigns)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / ".build.lock", "w") as lock:
        try:
            import fcntl

            fcntl.flock(lock, fcntl.LOCK_EX)
        except ImportError:  # Windows: no cross-process lock, builds are still atomic per file
            pass
        yield


def build_options(slave_class: type[BlockSlave]) -> Dict[str, bool]:
    """The CoSimulation capability flags of an FMU (the same for every backend)."""
    return {
        "canGetAndSetFMUstate": True,
        "canSerializeFMUstate": True,
        "canHandleVariableCommunicationStepSize": not slave_class.block_class.requires_fixed_step,
    }


def build_fmu(name: str, out_dir: Optional[Path] = None) -> Path:
    """Build FMU ``name`` into ``out_dir`` (default :func:`default_build_dir`) and return its path.

    The file is written under a temporary name and moved into place, so a reader never sees a
    half-written FMU.
    """
    from pythonfmu.builder import FmuBuilder

    script = script_for(name)
    slave_class = load_slave_class(name)
    out_dir = Path(out_dir or default_build_dir())
    out_dir.mkdir(parents=True, exist_ok=True)
    options = build_options(slave_class)
    with tempfile.TemporaryDirectory(prefix=f"ftc_fmu_{name}_") as temp:
        temp_dir = Path(temp)
        documentation = temp_dir / "documentation"
        write_documentation(documentation, slave_class.block_class, name)
        built = FmuBuilder.build_FMU(script, dest=temp_dir / "out", project_files=[PACKAGE_DIR],
                                     documentation_folder=documentation, **options)
        target = fmu_path(name, out_dir)
        os.replace(built, target)
    return target


def ensure_built(names: Optional[Sequence[str]] = None, out_dir: Optional[Path] = None,
                 force: bool = False, backend: str = "python") -> List[Path]:
    """Build the FMUs in ``names`` (default: all) that are missing or out of date; return all paths.

    ``backend`` is one of :data:`BACKEND_CHOICES`; with ``both`` each name gives two paths (Python,
    then native). Building a native FMU of a block without kernels raises ``NativeBuildError``.
    """
    out_dir = Path(out_dir or default_build_dir())
    names = list(names) if names else list(available_scripts())
    for name in names:
        script_for(name)  # fail early on an unknown name
    plan = [(name, b) for name in names for b in backends_for(name, backend)]
    paths = []
    with _build_lock(out_dir):
        for name, concrete in plan:
            if force or not is_up_to_date(name, out_dir, concrete):
                if concrete == "native":
                    from ..native.build import build_native_fmu

                    build_native_fmu(name, fmu_path(name, out_dir, "native").parent)
                else:
                    build_fmu(name, out_dir)
            paths.append(fmu_path(name, out_dir, concrete))
    return paths
