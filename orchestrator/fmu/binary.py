"""Check an FMU's shared library before FMPy loads it: it exists and exports every FMI function
the interface the orchestrator runs needs, each missing one named in one line
(:mod:`ftc_fmu.fmu.integrity`; FMPy would fail on the first with an ``AttributeError`` traceback).
"""

from __future__ import annotations

from pathlib import Path

from ftc_fmu.fmu.integrity import lacking_message, missing_functions, needed_functions

from ..errors import FmuLoadError


def library_path(folder: str, model_identifier: str, fmi_major: int) -> Path:
    """Where FMPy looks for the FMU's binary on this platform (FMI 2.0: ``binaries/linux64``,
    FMI 3.0: ``binaries/x86_64-linux`` and so on)."""
    from fmpy import platform, platform_tuple, sharedLibraryExtension

    return Path(folder) / "binaries" / (platform if fmi_major == 2 else platform_tuple) / \
        f"{model_identifier}{sharedLibraryExtension}"


def check_binary(fmu: Path, folder: str, model_identifier: str, fmpy_class: type, fmi_major: int,
                 interface: str) -> None:
    """Raise :class:`FmuLoadError` naming ``fmu`` if its binary for this platform is missing,
    cannot be loaded, or lacks FMI functions that ``interface`` (e.g. "Model Exchange") needs."""
    library = library_path(folder, model_identifier, fmi_major)
    relative = library.relative_to(folder).as_posix()
    if not library.is_file():
        raise FmuLoadError(f"{fmu}: the FMU has no binary for this platform ({relative} is missing)")
    try:
        missing = missing_functions(library, needed_functions(fmpy_class, fmi_major))
    except OSError as exc:
        raise FmuLoadError(f"{fmu}: its binary {relative} cannot be loaded ({exc})") from None
    if missing:
        raise FmuLoadError(f"{fmu}: {lacking_message(interface, relative, missing)}")
