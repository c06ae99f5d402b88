"""Building Python FMUs: the block's Python code, run by our FMI 2.0 binary in the importer's Python.

A Python FMU is written entirely by this package (no pythonfmu): ``modelDescription.xml``
(:mod:`ftc_fmu.fmu.model_description`), our FMI binary compiled from ``wrapper/fmi2_python.c``
(:mod:`.binary`), the C source under ``sources/``, and in ``resources/`` the slave script, the
``ftc_fmu`` package, the user's bundled modules (:mod:`.bundle`) and ``fmi2_python.cfg``. The
archive is reproducible (:mod:`ftc_fmu.fmu.archive`): the same sources give the same bytes.
"""

from __future__ import annotations

import os
import sys
import sysconfig
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from ...core import libm
from ...fmu.archive import write_archive
from ...fmu.documentation import write_documentation_files
from ...fmu.model_description import model_description_bytes
from ...fmu.registry import default_build_dir, load_named_script
from ...fmu.script import FmuScriptError, SlaveScript
from . import wrapper
from .binary import library_suffix, platform_folder, wrapper_library
from .bundle import copy_tree_files
from .wrapper import loader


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
    if libm.EXTENSION is None:
        return {}
    relative = libm.prebuilt_path().relative_to(libm.SOURCE_DIR.parents[1]).as_posix()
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


def write_python_fmu(script: SlaveScript, out_dir: Path) -> Path:
    """Write the Python FMU of the loaded slave ``script`` to ``out_dir/<name>.fmu``; returns its path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = fmu_files(script, default_build_dir() / ".wrapper")
    return write_archive(out_dir / f"{script.name}.fmu", files)


def build_fmu(name: str, out_dir: Optional[Path] = None) -> Path:
    """Build the Python FMU ``name`` of ``fmus/`` into ``out_dir`` (default: the build folder)."""
    script = load_named_script(name)
    if script.name != name:
        raise FmuScriptError(f"{script.path}: the FMU name given to slave_class is {script.name!r}; "
                             f"the script of FMU {name!r} must use {name!r}")
    return write_python_fmu(script, Path(out_dir or default_build_dir()))
