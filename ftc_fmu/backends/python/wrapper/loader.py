"""The Python side of ``fmi2_python.c``: imports an FMU's slave from the code the FMU carries.

The FMU's binary executes this file (``resources/<loader>`` of ``fmi2_python.cfg``) once per loaded
library and calls :func:`instantiate` for every ``fmi2Instantiate``/``fmi2Reset``. Only the
standard library is used here, and nothing of the host's ``ftc_fmu``.

How an FMU runs its own code
----------------------------
Everything the FMU bundles (``ftc_fmu`` and, for a user's block, the user's modules) is imported
as submodules of one private package named after a content hash of those files,
``_ftc_fmu_<16 hex digits>``, whose ``__path__`` is the FMU's ``resources`` folder. Absolute
imports of a bundled name (``from ftc_fmu.core import Block``, ``import mypackage``) inside
bundled code and inside the slave script are redirected to that private package, so

* the host's own ``ftc_fmu`` (the orchestrator's, say) is never used by an FMU;
* two builds whose bundled code differs by one byte never share a module;
* identical bundled code (every FMU of one build) is imported once per process, and may be:
  the hash is recomputed here from the files of each folder before it is used;
* when a folder the private package was imported from is deleted (FMPy removes an FMU's
  extraction folder after a simulation), the next FMU with the same hash re-points the
  package's ``__path__`` (and that of every loaded subpackage) to its own, live folder, so later
  lazy imports find their files.

The slave script itself is imported as ``<private>._fmu_<name>_<hash of the script>``.
"""

from __future__ import annotations

import builtins
import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
import threading
from typing import Any, Dict, Iterable, List, Optional, Tuple

#: The configuration file in ``resources/`` written by the builder (``key=value`` lines).
CONFIG_FILE = "fmi2_python.cfg"
#: Prefix of the private package names.
PREFIX = "_ftc_fmu_"
_SKIPPED_DIRS = {"__pycache__"}
_LOCK = threading.RLock()
#: Content hashes already computed in this process, by (folder, roots).
_HASHES: Dict[Tuple[str, Tuple[str, ...]], str] = {}


def read_config(resources: str) -> Dict[str, str]:
    """The ``key=value`` pairs of ``resources/fmi2_python.cfg``."""
    config: Dict[str, str] = {}
    with open(os.path.join(resources, CONFIG_FILE), encoding="utf-8") as file:
        for line in file:
            key, sep, value = line.rstrip("\r\n").partition("=")
            if sep:
                config[key] = value
    return config


def bundle_files(resources: str, roots: Iterable[str]) -> List[Tuple[str, str]]:
    """(relative posix path, absolute path) of every bundled file, sorted; bytecode caches skipped.

    A root is a package folder (``ftc_fmu``) or a module file (``gain.py``) in ``resources``.
    """
    files: List[Tuple[str, str]] = []
    for root in roots:
        top = os.path.join(resources, root)
        if os.path.isfile(top):
            files.append((root, top))
            continue
        for folder, dirs, names in os.walk(top):
            dirs[:] = sorted(d for d in dirs if d not in _SKIPPED_DIRS)
            for name in names:
                if name.endswith((".pyc", ".pyo")):
                    continue
                path = os.path.join(folder, name)
                files.append((os.path.relpath(path, resources).replace(os.sep, "/"), path))
    return sorted(files)


def content_hash(resources: str, roots: Iterable[str]) -> str:
    """SHA-256 (hex) over the relative paths and bytes of the bundled files."""
    digest = hashlib.sha256()
    for relative, path in bundle_files(resources, roots):
        with open(path, "rb") as file:
            data = file.read()
        digest.update(relative.encode("utf-8") + b"\0" + str(len(data)).encode("ascii") + b"\0")
        digest.update(data)
    return digest.hexdigest()


def file_hash(path: str) -> str:
    """SHA-256 (hex) of one file."""
    with open(path, "rb") as file:
        return hashlib.sha256(file.read()).hexdigest()


class _BundleLoader(importlib.abc.Loader):
    """Executes a bundled module with the bundle's import redirection in its builtins."""

    def __init__(self, inner: Any, module_builtins: Dict[str, Any]) -> None:
        self.inner = inner
        self.module_builtins = module_builtins

    def create_module(self, spec):
        return self.inner.create_module(spec)

    def exec_module(self, module) -> None:
        module.__dict__["__builtins__"] = self.module_builtins
        self.inner.exec_module(module)

    def get_source(self, fullname: str):  # tracebacks and inspect
        return self.inner.get_source(fullname)


class _BundleFinder(importlib.abc.MetaPathFinder):
    """Finds the submodules of one private package and gives them the redirecting builtins."""

    def __init__(self, package: str, roots: Tuple[str, ...]) -> None:
        self.package = package
        self.roots = roots
        self.module_builtins = dict(builtins.__dict__)
        self.module_builtins["__import__"] = self._import

    def _import(self, name: str, globals=None, locals=None, fromlist=(), level: int = 0):
        if level == 0:
            top = name.partition(".")[0]
            if top in self.roots:
                private = f"{self.package}.{name}"
                module = builtins.__import__(private, globals, locals, fromlist, 0)
                return module if fromlist else sys.modules[f"{self.package}.{top}"]
        return builtins.__import__(name, globals, locals, fromlist, level)

    def find_spec(self, fullname: str, path=None, target=None):
        if not fullname.startswith(self.package + "."):
            return None
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        if spec is not None and spec.loader is not None:
            spec.loader = _BundleLoader(spec.loader, self.module_builtins)
        return spec


def _repoint(package: str, old_root: str, new_root: str) -> None:
    """Point the private package and its loaded subpackages from ``old_root`` to ``new_root``."""
    prefix = package + "."
    for name, module in list(sys.modules.items()):
        if name != package and not name.startswith(prefix):
            continue
        paths = getattr(module, "__path__", None)
        if paths is None:
            continue
        moved = []
        for entry in list(paths):
            relative = os.path.relpath(entry, old_root)
            moved.append(new_root if relative == "." else os.path.join(new_root, relative))
        paths[:] = moved
    sys.modules[package].__ftc_fmu_bundle__["folder"] = new_root


def bundle_package(resources: str, roots: Tuple[str, ...]) -> Tuple[str, bool]:
    """Import (or reuse) the private package of the code bundled in ``resources``.

    Returns its name and whether it was already imported in this process (shared).
    """
    key = (os.path.realpath(resources), roots)
    digest = _HASHES.get(key)
    if digest is None:
        digest = _HASHES[key] = content_hash(resources, roots)
    package = PREFIX + digest[:16]
    module = sys.modules.get(package)
    if module is None:
        spec = importlib.machinery.ModuleSpec(package, None, is_package=True)
        module = importlib.util.module_from_spec(spec)
        module.__path__ = [resources]
        finder = _BundleFinder(package, tuple(r[:-3] if r.endswith(".py") else r for r in roots))
        module.__ftc_fmu_bundle__ = {"hash": digest, "folder": resources, "roots": roots, "finder": finder}
        sys.modules[package] = module
        sys.meta_path.insert(0, finder)
        return package, False
    folder = module.__ftc_fmu_bundle__["folder"]
    if os.path.realpath(folder) != key[0]:
        # the same code from another folder, maybe since deleted: continue from this live one
        _repoint(package, folder, resources)
    return package, True


def _add_build_site_dirs(config: Dict[str, str]) -> None:
    """In an interpreter the FMU's binary started (a C host): the build's site-packages, if usable."""
    if config.get("python_version") != "%d.%d" % sys.version_info[:2]:
        return
    import site

    for folder in filter(None, config.get("site_dirs", "").split(os.pathsep)):
        if os.path.isdir(folder) and folder not in sys.path:
            site.addsitedir(folder)


def instantiate(resources: str, instance_name: str, guid: Optional[str], visible: bool, logging_on: bool,
                embedded: bool) -> Any:
    """A new slave object of the FMU in ``resources`` (called by the binary, GIL held)."""
    with _LOCK:
        config = read_config(resources)
        expected = config.get("guid")
        if guid is not None and expected and guid != expected:
            raise ValueError(f"fmi2Instantiate: GUID {guid!r} does not match this FMU's {expected!r}")
        if embedded:
            _add_build_site_dirs(config)
        roots = tuple(filter(None, config.get("bundle", "ftc_fmu").split(",")))
        package, shared = bundle_package(resources, roots)
        script = os.path.join(resources, config["slave_script"])
        name = f"{package}._fmu_{config['model_identifier']}_{file_hash(script)[:12]}"
        module = sys.modules.get(name)
        if module is None:
            finder = sys.modules[package].__ftc_fmu_bundle__["finder"]
            spec = importlib.util.spec_from_file_location(name, script)
            spec.loader = _BundleLoader(spec.loader, finder.module_builtins)
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            try:
                spec.loader.exec_module(module)
            except BaseException:
                del sys.modules[name]
                raise
        slave_class = getattr(module, config["slave_class"])
        slave = slave_class(instance_name=instance_name, resources=resources, visible=bool(visible),
                            logging_on=bool(logging_on))
        slave.code_identity = {"hash": sys.modules[package].__ftc_fmu_bundle__["hash"][:16], "package": package,
                               "shared": shared}
        return slave
