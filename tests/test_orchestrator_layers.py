"""The orchestrator's sub-packages import only downward, in the order README's "Layout" lists them.

``tests/test_architecture.py`` checks circles and the layers of the two packages (core <- models <-
fmu <- backends <- orchestrator <- cli); this checks the order inside ``orchestrator/``, bottom up::

    errors, logs          (importable from everywhere)
    fmu                   the FMUs: description, status codes, components, archives
    figures               figure schema and plotting
    results               result, units sidecar, formats, metrics
    sim                   system, scenarios, masters, step loop, recorder, run, output folders
    campaign | interop    (side by side: neither imports the other)
    cli                   the commands
    libcosim, outputs     thin re-exports kept for old import paths (``python -m orchestrator.libcosim``)
    orchestrator          the package's own public names
"""

from __future__ import annotations

from .test_architecture import imports_of, module_files

ORDER = {"errors": 0, "logs": 0, "fmu": 1, "figures": 2, "results": 3, "sim": 4, "campaign": 5, "interop": 5,
         "cli": 6, "libcosim": 7, "outputs": 7, "": 8}


def _part(module: str) -> str:
    """``"sim"`` for ``orchestrator.sim.master``, ``""`` for ``orchestrator`` itself."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_every_orchestrator_module_is_in_a_known_part():
    unknown = [m for m in module_files() if m.startswith("orchestrator") and _part(m) not in ORDER]
    assert unknown == [], f"modules outside the parts of {__name__}: {unknown}"


def test_orchestrator_sub_packages_import_only_downward():
    modules = module_files()
    against = []
    for module, path in modules.items():
        if not module.startswith("orchestrator"):
            continue
        for imported, line in imports_of(module, path, modules).items():
            if not imported.startswith("orchestrator"):
                continue
            low, high = _part(imported), _part(module)
            upward = ORDER[low] > ORDER[high]
            sideways = ORDER[low] == ORDER[high] == 5 and low != high  # campaign <-> interop
            if upward or sideways:
                against.append(f"{path.name}:{line}: {module} ({high or 'orchestrator'}) imports {imported}")
    assert against == [], "imports against the orchestrator's order:\n" + "\n".join(against)
