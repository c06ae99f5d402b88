"""Slave scripts: the ``.py`` file that declares an FMU, and the user's own modules it needs.

A slave script is any ``.py`` file that makes exactly one FMU class with
:func:`~ftc_fmu.fmi.slave_class` (ours in ``fmus/``, or a user's anywhere; the class is an
:class:`~ftc_fmu.fmu.declaration.FmuDeclaration`). :func:`load_script` imports it, whichever backend
then builds the FMU. Its modules are ``ftc_fmu`` plus every module or package *next to the
script* that the script imports (and that those import in turn), plus what ``[tool.ftc-fmu]
bundle`` lists in the nearest ``pyproject.toml`` above the script::

    [tool.ftc-fmu]
    bundle = ["src/mypackage", "helpers.py"]     # paths relative to the pyproject.toml

The script is imported with their folders on the path; a Python FMU carries them all
(:mod:`ftc_fmu.backends.python.bundle`) and imports them under a private name derived from a
content hash (see ``ftc_fmu/backends/python/wrapper/loader.py``).
"""

from __future__ import annotations

import ast
import contextlib
import importlib.util
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Set

import ftc_fmu

from ..core.errors import FtcFmuError
from .declaration import FmuDeclaration

PACKAGE_DIR = Path(ftc_fmu.__file__).resolve().parent
#: Names a bundled module may not have: the Python FMU's binary (``fmi2_python``) and the prefix of
#: the private packages its loader imports bundled code under (``wrapper/loader.py``'s ``PREFIX``).
RESERVED_MODULE_NAMES = ("fmi2_python", "_ftc_fmu")


class FmuScriptError(FtcFmuError):
    """A slave script cannot be used: it does not import, or does not make one slave class."""


@dataclass
class SlaveScript:
    """A loaded slave script and what its FMU bundles.

    Attributes
    ----------
    path : Path
        The script file.
    slave_class : type
        Its FMU class (an :class:`~ftc_fmu.fmu.declaration.FmuDeclaration`; the Python backend's
        ``BlockSlave``).
    roots : dict
        Bundled top-level name -> file or folder (``ftc_fmu`` first).
    """

    path: Path
    slave_class: type
    roots: Dict[str, Path] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The FMU name (model identifier)."""
        return self.slave_class.fmu_name


def _top_level_imports(path: Path) -> Set[str]:
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    except (SyntaxError, UnicodeDecodeError, OSError):
        return set()
    names: Set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.partition(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.partition(".")[0])
    return names


def _local_module(folder: Path, name: str) -> Optional[Path]:
    package = folder / name
    if package.is_dir() and any(package.rglob("*.py")):
        return package
    module = folder / f"{name}.py"
    return module if module.is_file() else None


def _python_files(root: Path) -> List[Path]:
    return [root] if root.is_file() else sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)


def _pyproject_roots(script: Path) -> Dict[str, Path]:
    """``[tool.ftc-fmu] bundle`` of the nearest pyproject.toml above ``script``."""
    for folder in script.resolve().parents:
        pyproject = folder / "pyproject.toml"
        if not pyproject.is_file():
            continue
        try:
            import tomllib
        except ImportError:  # Python 3.10
            import tomli as tomllib
        try:
            table = tomllib.loads(pyproject.read_text(encoding="utf-8")).get("tool", {}).get("ftc-fmu", {})
        except (tomllib.TOMLDecodeError, OSError) as exc:
            raise FmuScriptError(f"{pyproject}: cannot be read: {exc}") from None
        entries = table.get("bundle", [])
        if not isinstance(entries, list) or not all(isinstance(e, str) for e in entries):
            raise FmuScriptError(f"{pyproject}: [tool.ftc-fmu] bundle must be a list of paths")
        roots: Dict[str, Path] = {}
        for entry in entries:
            path = (folder / entry).resolve()
            if not path.exists():
                raise FmuScriptError(f"{pyproject}: [tool.ftc-fmu] bundle entry {entry!r}: {path} does not exist")
            roots[path.stem if path.is_file() else path.name] = path
        return roots
    return {}


def bundled_roots(script: Path) -> Dict[str, Path]:
    """``ftc_fmu`` plus the user's modules the script needs (see the module docstring)."""
    script = script.resolve()
    roots: Dict[str, Path] = {"ftc_fmu": PACKAGE_DIR}
    extra = _pyproject_roots(script)
    search = [script.parent, *{p.parent for p in extra.values()}]
    pending = [script, *extra.values()]
    roots.update(extra)
    seen: Set[Path] = set()
    while pending:
        current = pending.pop()
        for path in _python_files(current):
            if path in seen:
                continue
            seen.add(path)
            for name in _top_level_imports(path):
                if name in roots or name == "ftc_fmu":
                    continue
                for folder in search:
                    found = _local_module(folder, name)
                    if found is not None and found.resolve() != script:
                        roots[name] = found.resolve()
                        pending.append(found.resolve())
                        break
    for name, path in roots.items():
        if name != "ftc_fmu" and name in RESERVED_MODULE_NAMES:
            raise FmuScriptError(f"{script}: the bundled module name {name!r} is reserved")
        if name == "ftc_fmu" and path != PACKAGE_DIR:
            raise FmuScriptError(f"{script}: a bundled module may not be called 'ftc_fmu' ({path})")
    return roots


@contextlib.contextmanager
def _import_path(folders: List[Path]) -> Iterator[None]:
    added = [str(f) for f in folders if str(f) not in sys.path]
    sys.path[:0] = added
    try:
        yield
    finally:
        for entry in added:
            with contextlib.suppress(ValueError):
                sys.path.remove(entry)


def load_script(path: Path, module_name: Optional[str] = None) -> SlaveScript:
    """Import slave script ``path`` and return it with its slave class and bundled roots.

    Raises :class:`FmuScriptError` naming the file and the cause (never a traceback).
    """
    path = Path(path)
    if not path.is_file():
        raise FmuScriptError(f"{path}: no such slave script")
    if path.suffix != ".py":
        raise FmuScriptError(f"{path}: a slave script is a .py file")
    roots = bundled_roots(path)
    name = module_name or f"_ftc_fmu_script_{path.stem}"
    module = sys.modules.get(name)
    if module is None or Path(getattr(module, "__file__", "")).resolve() != path.resolve():
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        folders = [path.resolve().parent, *{p.parent for n, p in roots.items() if n != "ftc_fmu"}]
        try:
            with _import_path(folders):
                spec.loader.exec_module(module)
        except SyntaxError as exc:
            raise FmuScriptError(f"{exc.filename or path}:{exc.lineno}: cannot be imported: SyntaxError: "
                                 f"{exc.msg}") from None
        except Exception as exc:
            raise FmuScriptError(f"{path}: cannot be imported: {type(exc).__name__}: {exc}") from None
        sys.modules[name] = module
    classes = [obj for obj in vars(module).values()
               if isinstance(obj, type) and issubclass(obj, FmuDeclaration) and obj.fmu_name]
    if len(classes) != 1:
        found = ", ".join(c.__name__ for c in classes) or "none"
        raise FmuScriptError(f"{path}: a slave script makes exactly one slave class with "
                             f"slave_class(BlockClass, 'fmu_name'); found {found}")
    return SlaveScript(path.resolve(), classes[0], roots)
