"""Building FMUs from slave scripts: ours in ``fmus/`` by name, or a user's script by path.

An FMU is written entirely by this package (no pythonfmu): ``modelDescription.xml``
(:mod:`.model_description`), our FMI binary compiled from ``wrapper/fmi2_python.c``
(:mod:`.binary`), the C source under ``sources/``, and in ``resources/`` the slave script, the
``ftc_fmu`` package, the user's bundled modules (:mod:`.bundle`) and ``fmi2_python.cfg``. The
archive is reproducible (:mod:`.archive`): the same sources give the same bytes.
"""

from __future__ import annotations

import contextlib
import os
import sys
import sysconfig
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Sequence

from .. import locations
from ..core.errors import FtcFmuError, UnknownNameError
from . import wrapper
from .archive import write_archive
from .binary import platform_folder, library_suffix, wrapper_library
from .bundle import PACKAGE_DIR, FmuScriptError, SlaveScript, copy_tree_files, load_script
from .documentation import write_documentation_files
from .model_description import model_description_bytes
from .slave import BlockSlave
from .wrapper import loader

#: Where our slave scripts live (``fmus/`` of the checkout, or of the installed wheel's data).
SCRIPTS_DIR = locations.scripts_dir()

__all__ = ["available_scripts", "script_for", "load_slave_class", "describe", "build_fmu", "build_script",
           "ensure_built", "fmu_path", "default_build_dir", "FmuScriptError"]


def default_build_dir() -> Path:
    """The build folder: ``$FTC_FMU_BUILD_DIR``, else ``<project>/build/fmus`` in a checkout (ignored by
    git), else the per-user cache (:func:`ftc_fmu.locations.build_dir`)."""
    return locations.build_dir()


def available_scripts() -> Dict[str, Path]:
    """Every FMU of ``fmus/`` that can be built, by name (the slave script's stem)."""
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


def _load(name: str) -> SlaveScript:
    return load_script(script_for(name), module_name=name)


def load_slave_class(name: str) -> type[BlockSlave]:
    """Import FMU ``name``'s slave script (raises :class:`FmuScriptError` if it cannot) and return its class."""
    return _load(name).slave_class


def describe(name: str) -> str:
    """One-line description of FMU ``name`` (the first sentence of its block's description)."""
    import re

    text = " ".join(load_slave_class(name).block_class.description.split())
    # the first sentence: a period followed by a capitalised word (not "eq. (3)" or "et al. 2015")
    return re.split(r"(?<=[a-z0-9)\]])\.\s+(?=[A-Z])", text, maxsplit=1)[0].rstrip(".")


def _source_mtime(script: Path) -> float:
    newest = script.stat().st_mtime
    for path in PACKAGE_DIR.rglob("*"):
        if path.suffix in (".py", ".c", ".h") and "__pycache__" not in path.parts:
            newest = max(newest, path.stat().st_mtime)
    return newest


#: The backends an FMU can be built with: ``python`` (pythonfmu: the block's Python code runs in the
#: importing tool's Python) and ``native`` (the block's kernels compiled to C: nothing needed to run).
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


def has_kernels(name: str) -> bool:
    """True if FMU ``name``'s block writes its math as kernels (so it can be built native)."""
    from ..core.kernels import KernelBlock

    return issubclass(load_slave_class(name).block_class, KernelBlock)


def is_plant(name: str) -> bool:
    """True if FMU ``name``'s block declares continuous states (so it can be a Model Exchange FMU)."""
    from ..core.kernels import KernelBlock

    block_class = load_slave_class(name).block_class
    return issubclass(block_class, KernelBlock) and bool(block_class.continuous_states)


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
        from .model_description_me import check_model_exchange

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
    folders = (PACKAGE_DIR / "native" / "runtime", PACKAGE_DIR / "core" / "portable_math")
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
    import shutil
    import zipfile

    from ..native.build import MINGW_COMPILER

    if shutil.which(MINGW_COMPILER) is None:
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


def _python_config() -> Dict[str, str]:
    """Where a C host finds a Python for this FMU: this interpreter's libpython and site-packages."""
    config = {"python_version": "%d.%d" % sys.version_info[:2]}
    libdir, soname = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME")
    if sysconfig.get_config_var("Py_ENABLE_SHARED") and libdir and soname:
        config["libpython"] = str(Path(libdir) / soname)
    config["libpython_soname"] = soname or f"libpython{sys.version_info[0]}.{sys.version_info[1]}.so.1.0"
    folders: List[str] = []
    for key in ("purelib", "platlib"):
        folder = sysconfig.get_paths().get(key)
        if folder and folder not in folders:
            folders.append(folder)
    if sys.prefix != sys.base_prefix:  # a virtual environment: also its base interpreter's
        for key in ("purelib", "platlib"):
            folder = sysconfig.get_paths(vars={"base": sys.base_prefix, "platbase": sys.base_prefix}).get(key)
            if folder and folder not in folders:
                folders.append(folder)
    config["site_dirs"] = os.pathsep.join(folders)
    return config


def fmu_files(script: SlaveScript, cache_dir: Path) -> Dict[str, bytes]:
    """Every member of ``script``'s FMU, by archive name."""
    slave = script.slave_class
    name = slave.fmu_name
    block_class = slave.block_class
    files: Dict[str, bytes] = {}
    for root, path in script.roots.items():
        arcname = f"resources/{path.name}" if path.is_file() else f"resources/{root}"
        files.update(copy_tree_files(path, arcname))
    if "ftc_fmu" in script.roots:
        files.update(_portable_math_extension())
    script_name = f"{name}.py"
    files[f"resources/{script_name}"] = script.path.read_bytes()
    roots = [path.name if path.is_file() else root for root, path in script.roots.items()]
    digest = _hash_of_members(files, roots)
    description, guid = model_description_bytes(slave)
    config = {"model_identifier": name, "slave_script": script_name, "slave_class": slave.__name__,
              "bundle": ",".join(roots), "bundle_hash": digest, "guid": guid, "loader": wrapper.LOADER,
              **_python_config()}
    files[f"resources/{loader.CONFIG_FILE}"] = "".join(f"{k}={v}\n" for k, v in config.items()).encode("utf-8")
    files["modelDescription.xml"] = description
    files[f"binaries/{platform_folder()}/{name}{library_suffix()}"] = wrapper_library(cache_dir).read_bytes()
    files["sources/fmi2_python.c"] = wrapper.SOURCE.read_bytes()
    for relative, data in write_documentation_files(block_class, name).items():
        files[f"documentation/{relative}"] = data
    return files


def _portable_math_extension() -> Dict[str, bytes]:
    """The compiled math extension (:mod:`ftc_fmu.core.libm`) the FMU's ``ftc_fmu`` loads first, so
    that the Python FMU computes what its native twin does without a compiler where it runs (an
    interpreter it does not load in compiles it from the sources the FMU carries, or falls back)."""
    from ..core import libm

    if libm.EXTENSION is None:
        return {}
    relative = libm.prebuilt_path().relative_to(PACKAGE_DIR).as_posix()
    return {f"resources/ftc_fmu/{relative}": Path(libm.EXTENSION.__file__).read_bytes()}


def _hash_of_members(files: Dict[str, bytes], roots: Sequence[str]) -> str:
    """The loader's content hash of the bundled roots, computed from the archive members."""
    import hashlib

    digest = hashlib.sha256()
    prefix = "resources/"
    members = sorted(n[len(prefix):] for n in files
                     if n.startswith(prefix) and (n[len(prefix):] in roots or n[len(prefix):].split("/")[0] in roots))
    for relative in members:
        data = files[prefix + relative]
        digest.update(relative.encode("utf-8") + b"\0" + str(len(data)).encode("ascii") + b"\0")
        digest.update(data)
    return digest.hexdigest()


def build_script(script_path: Path, out_dir: Optional[Path] = None, backend: str = "python") -> Path:
    """Build the FMU of slave script ``script_path`` (ours or a user's) into ``out_dir``.

    ``out_dir`` defaults to the script's folder; a native FMU (``backend`` ``native``, or ``auto``
    for a block with kernels) goes to ``<out_dir>/native/``. Raises :class:`FmuScriptError` for a
    script that cannot be used, ``NativeBuildError`` for a native build of a block without kernels.
    """
    from ..core.kernels import KernelBlock

    script = load_script(Path(script_path))
    out_dir = Path(out_dir) if out_dir else script.path.parent
    if backend not in ("python", "native", "auto"):
        raise UnknownNameError(f"backend {backend!r} is not allowed for a script: expected python, native or auto")
    native = backend == "native" or (backend == "auto" and issubclass(script.slave_class.block_class, KernelBlock))
    if native:
        from ..native.build import build_native_fmu

        return build_native_fmu(script.name, out_dir / "native", slave_class=script.slave_class)
    return _write(script, out_dir)


def _write(script: SlaveScript, out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    files = fmu_files(script, default_build_dir() / ".wrapper")
    return write_archive(out_dir / f"{script.name}.fmu", files)


def build_fmu(name: str, out_dir: Optional[Path] = None) -> Path:
    """Build FMU ``name`` of ``fmus/`` into ``out_dir`` (default :func:`default_build_dir`)."""
    script = _load(name)
    if script.name != name:
        raise FmuScriptError(f"{script.path}: the FMU name given to slave_class is {script.name!r}; "
                             f"the script of FMU {name!r} must use {name!r}")
    return _write(script, Path(out_dir or default_build_dir()))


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
                    from ..native.build import build_native_fmu

                    build_native_fmu(name, fmu_path(name, out_dir, "native", fmi_version, interface).parent,
                                     fmi_version, interface=interface)
                else:
                    build_fmu(name, out_dir)
            paths.append(fmu_path(name, out_dir, concrete, fmi_version, interface))
    return paths
