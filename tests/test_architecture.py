"""The architecture, read from the code: no import circle, imports only downward, small folders.

Every ``import`` and ``from ... import`` of ``ftc_fmu/`` and ``orchestrator/`` is read with ``ast``,
also those inside functions (a deferred import is still a dependency). The layers, bottom up::

    0 ftc_fmu.core                                   Block, ports, ops, kernels, tracer, integrators, RNG
    1 ftc_fmu.{plants,controllers,faults,sources,detectors}   models, knowing only core
    2 ftc_fmu.fmu, ftc_fmu.locations                 what every FMU needs, whichever backend; every path
    3 ftc_fmu.backends, ftc_fmu.fmi (public re-exports), ftc_fmu.prebuilt   the Python FMU and the native FMU
    4 orchestrator (but its cli)                     co-simulation of FMUs
    5 ftc_fmu.cli, ftc_fmu.scenarios_cli, ftc_fmu.terminal, orchestrator.cli   the command line

A module may import its own layer (without a circle) and any layer below; ``ftc_fmu`` and
``ftc_fmu.__init__`` (the version) are importable from everywhere.
"""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Dict, List, Optional, Set

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("ftc_fmu", "orchestrator")
MAX_MODULES_PER_FOLDER = 15

LAYERS = [  # (module prefix, layer); the longest matching prefix wins
    ("ftc_fmu.core", 0),
    ("ftc_fmu.plants", 1), ("ftc_fmu.controllers", 1), ("ftc_fmu.faults", 1), ("ftc_fmu.sources", 1),
    ("ftc_fmu.detectors", 1),
    ("ftc_fmu.fmu", 2), ("ftc_fmu.locations", 2),
    ("ftc_fmu.backends", 3), ("ftc_fmu.fmi", 3), ("ftc_fmu.prebuilt", 3),
    ("orchestrator", 4),
    ("ftc_fmu.cli", 5), ("ftc_fmu.__main__", 5), ("orchestrator.cli", 5), ("ftc_fmu.scenarios_cli", 5),
    ("ftc_fmu.terminal", 5),
]
LAYER_NAMES = {0: "core", 1: "models", 2: "fmu", 3: "backends", 4: "orchestrator", 5: "cli"}


def module_files() -> Dict[str, Path]:
    """``{"ftc_fmu.core.block": path, ...}`` for every Python module of our two packages."""
    modules = {}
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            parts = list(path.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def layer_of(module: str) -> int:
    """The layer of ``module`` (-1: none); ``ftc_fmu`` itself (the version) is at the bottom."""
    if module == "ftc_fmu":
        return 0
    best, layer = "", -1
    for prefix, value in LAYERS:
        if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > len(best):
            best, layer = prefix, value
    return layer


def _resolve(module: str, path: Path, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(module: str, path: Path, modules: Dict[str, Path]) -> Dict[str, int]:
    """``{imported module: line}`` of our own modules that ``module`` imports (anywhere in the file)."""
    found: Dict[str, int] = {}

    def add(name: str, line: int) -> None:
        while name and name not in modules:  # "orchestrator.system.System" -> "orchestrator.system"
            name = name.rpartition(".")[0]
        if name and name != module:
            found.setdefault(name, line)

    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, path, node)
            for alias in node.names:
                add(f"{target}.{alias.name}" if f"{target}.{alias.name}" in modules else target, node.lineno)
    return found


@pytest.fixture(scope="module")
def graph():
    modules = module_files()
    return modules, {m: imports_of(m, p, modules) for m, p in modules.items()}


def _is_parent_package(importer: str, imported: str) -> bool:
    """``orchestrator.sim.master`` importing ``orchestrator.sim`` (its own package's ``__init__``)."""
    return importer.startswith(imported + ".")


def find_cycle(edges: Dict[str, Set[str]]) -> Optional[List[str]]:
    """One import circle (``[a, b, ..., a]``), or None: depth-first search over the graph."""
    state: Dict[str, int] = {}
    stack: List[str] = []

    def visit(node: str) -> Optional[List[str]]:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def test_every_module_has_a_layer(graph):
    modules, _ = graph
    assert [m for m in modules if layer_of(m) < 0] == []


def test_no_import_against_the_layers(graph):
    modules, imports = graph
    upward = []
    for importer, targets in imports.items():
        for imported, line in targets.items():
            if layer_of(imported) > layer_of(importer) and imported != "ftc_fmu":
                upward.append(f"{modules[importer].relative_to(REPO)}:{line}: {importer} "
                              f"({LAYER_NAMES.get(layer_of(importer), 'no layer')}) imports {imported} "
                              f"({LAYER_NAMES.get(layer_of(imported), 'no layer')})")
    assert upward == [], "imports against the layers:\n" + "\n".join(upward)


def test_no_import_circle(graph):
    modules, imports = graph
    edges = {m: {t for t in targets if not _is_parent_package(m, t)} for m, targets in imports.items()}
    cycles = []
    while True:
        cycle = find_cycle(edges)
        if cycle is None:
            break
        cycles.append(" -> ".join(cycle))
        edges[cycle[0]].discard(cycle[1])  # report each circle once, then look for the next one
    assert cycles == [], "import circles:\n" + "\n".join(cycles)


def test_no_import_of_a_private_name_across_modules(graph):
    modules, _ = graph
    private = []
    for module, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                for alias in node.names:
                    source = _resolve(module, path, node)
                    ours = source.split(".")[0] in PACKAGES
                    if ours and alias.name.startswith("_") and not alias.name.startswith("__"):
                        private.append(f"{path.relative_to(REPO)}:{node.lineno}: {alias.name} from {source}")
    assert private == [], "private names imported across modules:\n" + "\n".join(private)


def test_no_folder_has_more_than_15_modules():
    crowded = []
    for package in PACKAGES:
        for folder in [REPO / package, *(p for p in (REPO / package).rglob("*") if p.is_dir())]:
            count = len([p for p in folder.glob("*.py") if p.name != "__init__.py"])
            if count > MAX_MODULES_PER_FOLDER:
                crowded.append(f"{folder.relative_to(REPO)}: {count} modules")
    assert crowded == [], f"folders with more than {MAX_MODULES_PER_FOLDER} modules:\n" + "\n".join(crowded)


# -------------------------------------------------------------------------- the checker itself
def test_the_cycle_finder_finds_a_known_circle_and_none_in_a_tree():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_deferred_and_relative_imports_are_read(tmp_path):
    pkg = tmp_path / "orchestrator"
    (pkg / "sim").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sim" / "__init__.py").write_text("")
    (pkg / "sim" / "master.py").write_text("def f():\n    from ..results import metrics\n")
    (pkg / "results").mkdir()
    (pkg / "results" / "__init__.py").write_text("")
    (pkg / "results" / "metrics.py").write_text("from ..sim.master import f\n")
    modules = {"orchestrator": pkg / "__init__.py", "orchestrator.sim": pkg / "sim" / "__init__.py",
               "orchestrator.sim.master": pkg / "sim" / "master.py",
               "orchestrator.results": pkg / "results" / "__init__.py",
               "orchestrator.results.metrics": pkg / "results" / "metrics.py"}
    edges = {m: set(imports_of(m, p, modules)) for m, p in modules.items()}
    assert edges["orchestrator.sim.master"] == {"orchestrator.results.metrics"}
    assert edges["orchestrator.results.metrics"] == {"orchestrator.sim.master"}
    assert find_cycle(edges) is not None
    assert layer_of("orchestrator.cli.run") == 5 and layer_of("ftc_fmu.backends.native.codegen") == 3
