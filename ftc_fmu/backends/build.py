"""Building FMUs from slave scripts, with either backend: ours in ``fmus/`` by name, or a user's script by path.

What ``ftc-fmu build`` calls: :func:`ensure_built` builds what is missing or out of date into the
build folder (:func:`fmu_path` says where each FMU goes), :func:`build_script` a user's script.
The Python backend (:mod:`ftc_fmu.backends.python.build`) and the native one
(:mod:`ftc_fmu.backends.native.build`) write the FMUs; the catalog of scripts is
:mod:`ftc_fmu.fmu.registry`.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator, List, Optional, Sequence

from .. import locations
from ..core.errors import FtcFmuError, UnknownNameError
from ..core.kernels import KernelBlock
from ..fmu.model_description_me import check_model_exchange
from ..fmu.registry import available_scripts, default_build_dir, has_kernels, is_plant, load_slave_class, script_for
from ..fmu.script import PACKAGE_DIR, load_script
from ..fmu.toolchain import windows_cross_compiler
from .native.build import PORTABLE_MATH_DIR, RUNTIME_DIR, build_native_fmu
from .python.build import build_fmu, write_python_fmu

__all__ = ["build_script", "ensure_built", "fmu_path", "is_up_to_date", "check_fmi_version", "check_interface",
           "backends_for", "BACKENDS", "BACKEND_CHOICES", "FMI_VERSIONS", "INTERFACES", "FmiVersionError"]


def _source_mtime(script: Path) -> float:
    newest = script.stat().st_mtime
    for path in PACKAGE_DIR.rglob("*"):
        if path.suffix in (".py", ".c", ".h") and "__pycache__" not in path.parts:
            newest = max(newest, path.stat().st_mtime)
    return newest


#: The backends an FMU can be built with: ``python`` (our FMI binary runs the block's Python code in
#: the importing tool's Python) and ``native`` (the block's kernels compiled to C: nothing needed to run).
BACKENDS = ("python", "native")
#: What ``--backend`` accepts: a backend, ``both``, or ``auto`` (native where the block has kernels).
BACKEND_CHOICES = ("python", "native", "both", "auto")


#: The FMI versions an FMU can be built for: 2.0 (both backends) and 3.0 (native only).
FMI_VERSIONS = (2, 3)


class FmiVersionError(FtcFmuError, ValueError):
    """An FMI version that is not supported, or not with the backend asked for."""


#: The interfaces an FMU can have: ``cs`` (co-simulation, every FMU) and ``me`` (Model Exchange:
#: native FMUs of the plants, whose blocks declare continuous states).
INTERFACES = ("cs", "me")
#: The folders under the build folder of the Model Exchange FMUs of each FMI version.
ME_FOLDERS = {2: "me", 3: "fmi3-me"}


def fmu_path(name: str, out_dir: Optional[Path] = None, backend: str = "python", fmi_version: int = 2,
             interface: str = "cs") -> Path:
    """Where FMU ``name`` is (or will be) built: ``<out>/<name>.fmu``, native ones in ``<out>/native/``,
    FMI 3.0 ones (native) in ``<out>/fmi3/``; Model Exchange ones (native) in ``<out>/me/`` (FMI 2.0)
    and ``<out>/fmi3-me/`` (FMI 3.0)."""
    base = Path(out_dir or default_build_dir())
    if interface == "me":
        return base / ME_FOLDERS[fmi_version] / f"{name}.fmu"
    if fmi_version == 3:
        return base / "fmi3" / f"{name}.fmu"
    return base / f"{name}.fmu" if backend == "python" else base / "native" / f"{name}.fmu"


def check_interface(interface: str, backend: str = "native", names: Sequence[str] = ()) -> None:
    """Refuse an unknown interface, Model Exchange with the Python backend, and Model Exchange of a
    block without continuous states (only plants), each in one line.

    Raises
    ------
    FmiVersionError
        For an interface other than cs/me or me with ``--backend python``/``both``.
    ModelExchangeError
        For a name whose block declares no continuous states.
    """
    if interface not in INTERFACES:
        raise FmiVersionError(f"interface {interface!r} is not allowed: expected cs (co-simulation) or me "
                              f"(Model Exchange)")
    if interface == "me":
        if backend not in ("native", "auto"):
            raise FmiVersionError(f"Model Exchange FMUs are native-only (the plant's kernels compiled to C): use "
                                  f"--backend native with --interface me, not --backend {backend}")
        for name in names:
            check_model_exchange(load_slave_class(name).block_class, name)


def check_fmi_version(fmi_version: int, backend: str = "native") -> None:
    """Refuse an FMI version other than 2 or 3, and FMI 3.0 with a backend other than native (or auto).

    Raises
    ------
    FmiVersionError
        With one line saying what is allowed.
    """
    if fmi_version not in FMI_VERSIONS:
        raise FmiVersionError(f"FMI version {fmi_version!r} is not allowed: expected 2 or 3")
    if fmi_version == 3 and backend not in ("native", "auto"):
        raise FmiVersionError(f"FMI 3.0 FMUs are native-only (the block's kernels compiled to C): use --backend "
                               f"native with --fmi 3, not --backend {backend}")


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
    folders = (RUNTIME_DIR, PORTABLE_MATH_DIR)
    return max(p.stat().st_mtime for folder in folders for p in folder.rglob("*") if p.is_file())


def is_up_to_date(name: str, out_dir: Optional[Path] = None, backend: str = "python", fmi_version: int = 2,
                  interface: str = "cs") -> bool:
    """True if the FMU exists and is newer than its script and the ``ftc_fmu`` sources."""
    path = fmu_path(name, out_dir, backend, fmi_version, interface)
    if not path.exists():
        return False
    newest = _source_mtime(script_for(name))
    if backend == "native":
        newest = max(newest, _native_sources_mtime())
        if _lacks_windows_binary(path):  # built before the cross compiler was installed
            return False
    return path.stat().st_mtime >= newest


def _lacks_windows_binary(path: Path) -> bool:
    """True if the MinGW-w64 cross compiler is installed and the native FMU ``path`` has no
    Windows binary (the build adds one whenever the compiler is there)."""
    import zipfile

    if windows_cross_compiler() is None:
        return False
    try:
        with zipfile.ZipFile(path) as archive:
            return not any(n.startswith(("binaries/win64/", "binaries/x86_64-windows/")) for n in archive.namelist())
    except (OSError, zipfile.BadZipFile):
        return True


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


def build_script(script_path: Path, out_dir: Optional[Path] = None, backend: str = "python") -> Path:
    """Build the FMU of slave script ``script_path`` (ours or a user's) into ``out_dir``.

    ``out_dir`` defaults to the script's folder; a native FMU (``backend`` ``native``, or ``auto``
    for a block with kernels) goes to ``<out_dir>/native/``. Raises :class:`FmuScriptError` for a
    script that cannot be used, ``NativeBuildError`` for a native build of a block without kernels.
    """
    script = load_script(Path(script_path))
    out_dir = Path(out_dir) if out_dir else script.path.parent
    if backend not in ("python", "native", "auto"):
        raise UnknownNameError(f"backend {backend!r} is not allowed for a script: expected python, native or auto")
    native = backend == "native" or (backend == "auto" and issubclass(script.slave_class.block_class, KernelBlock))
    if native:
        return build_native_fmu(script.name, out_dir / "native", slave_class=script.slave_class)
    return write_python_fmu(script, out_dir)


def ensure_built(names: Optional[Sequence[str]] = None, out_dir: Optional[Path] = None,
                 force: bool = False, backend: str = "python", fmi_version: int = 2,
                 interface: str = "cs") -> List[Path]:
    """Build the FMUs in ``names`` (default: all) that are missing or out of date; return all paths.

    ``backend`` is one of :data:`BACKEND_CHOICES`; with ``both`` each name gives two paths (Python,
    then native). Building a native FMU of a block without kernels raises ``NativeBuildError``.
    ``fmi_version=3`` builds FMI 3.0 FMUs (native only: ``backend`` must be ``native`` or ``auto``)
    into ``<out>/fmi3/``; without ``names``, of every FMU whose block has kernels.
    ``interface="me"`` builds native Model Exchange FMUs of plants (:func:`fmu_path`); without
    ``names``, of every plant; a name whose block has no continuous states is refused
    (``ModelExchangeError``).
    """
    out_dir = Path(out_dir or default_build_dir())
    check_fmi_version(fmi_version, backend)
    check_interface(interface, backend)
    if fmi_version == 3 or interface == "me":
        backend = "native"
    if interface == "me":
        names = list(names) if names else [n for n in available_scripts() if is_plant(n)]
    else:
        names = list(names) if names else [n for n in available_scripts() if fmi_version == 2 or has_kernels(n)]
    for name in names:
        script_for(name)  # fail early on an unknown name
    check_interface(interface, backend, names)
    plan = [(name, b) for name in names for b in backends_for(name, backend)]
    paths = []
    with _build_lock(out_dir):
        for name, concrete in plan:
            if force or not is_up_to_date(name, out_dir, concrete, fmi_version, interface):
                if not force and locations.copy_prebuilt(fmu_path(name, out_dir, concrete, fmi_version, interface),
                                                         out_dir):
                    pass  # the installed wheel's prebuilt FMU: built from the same sources, no compiler needed
                elif concrete == "native":
                    build_native_fmu(name, fmu_path(name, out_dir, "native", fmi_version, interface).parent,
                                     fmi_version, interface=interface)
                else:
                    build_fmu(name, out_dir)
            paths.append(fmu_path(name, out_dir, concrete, fmi_version, interface))
    return paths
