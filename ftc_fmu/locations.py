"""Where ftc-fmu finds its files and writes its builds, in a checkout and in an installed wheel.

Every path the package needs at run time is decided here, and only here:

=====================  ====================================  ===========================================
what                   in a checkout (``pip install -e .``)   in an installed wheel
=====================  ====================================  ===========================================
slave scripts          ``<repo>/fmus/``                      ``ftc_fmu/_data/fmus/``
scenario files         ``<repo>/scenarios/``                 ``ftc_fmu/_data/scenarios/``
campaign files         ``<repo>/campaigns/``                 ``ftc_fmu/_data/campaigns/``
prebuilt FMUs          none                                  ``ftc_fmu/_data/prebuilt/`` (if built)
built FMUs             ``<repo>/build/fmus/``                ``<user cache>/fmus/<version>/``
=====================  ====================================  ===========================================

``$FTC_FMU_BUILD_DIR`` overrides the build folder in both cases, ``$FTC_FMU_CACHE`` the per-user
cache folder (default: platformdirs' user cache folder of ``ftc-fmu``, ``~/.cache/ftc-fmu`` on
Linux). Nothing is ever written under the installed package: the wheel's files are read only.

The wheel's ``_data`` folder is made by ``setup.py`` (its ``build_py``): it copies ``fmus/``,
``scenarios/`` and ``campaigns/`` there and, where a C compiler is found, builds the prebuilt
native FMUs (FMI 2.0 co-simulation, ``binaries/linux64`` and ``binaries/win64``) and the Python
FMUs' binary (``fmi2_python``) into ``_data/prebuilt/`` from the very files it ships.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Dict, List, Optional

from .core.errors import UnknownNameError

#: The ``ftc_fmu`` package folder.
PACKAGE_DIR = Path(__file__).resolve().parent
#: The folder of the data an installed wheel carries (absent in a checkout).
DATA_DIR = PACKAGE_DIR / "_data"
#: The folder of the prebuilt FMUs inside :data:`DATA_DIR`, laid out like a build folder.
PREBUILT_DIR = DATA_DIR / "prebuilt"
#: The name of the per-user cache folder (platformdirs' ``appname``).
APP_NAME = "ftc-fmu"

__all__ = ["PACKAGE_DIR", "DATA_DIR", "is_checkout", "project_dir", "scripts_dir", "scenarios_dir",
           "campaigns_dir", "cache_dir", "build_dir", "prebuilt_fmu", "prebuilt_wrapper", "is_packaged_data",
           "packaged_scenarios", "packaged_campaigns", "resolve_scenario", "resolve_campaign", "copy_examples"]


def is_checkout() -> bool:
    """True if ftc_fmu runs from a source tree (its parent folder holds ``fmus/`` and ``pyproject.toml``)
    rather than from an installed wheel (which carries its data in ``ftc_fmu/_data/``)."""
    root = PACKAGE_DIR.parent
    return not DATA_DIR.is_dir() and (root / "fmus").is_dir() and (root / "pyproject.toml").is_file()


def project_dir() -> Optional[Path]:
    """The checkout's root folder, or None for an installed package."""
    return PACKAGE_DIR.parent if is_checkout() else None


def _data_root() -> Path:
    """The folder holding ``fmus/``, ``scenarios/`` and ``campaigns/``."""
    return PACKAGE_DIR.parent if is_checkout() else DATA_DIR


def scripts_dir() -> Path:
    """The folder of our slave scripts, one ``<fmu name>.py`` per FMU."""
    return _data_root() / "fmus"


def scenarios_dir() -> Path:
    """The folder of the scenario files of every research system (``<system>/<scenario>.toml``)."""
    return _data_root() / "scenarios"


def campaigns_dir() -> Path:
    """The folder of the example campaign files (and the base scenario they share)."""
    return _data_root() / "campaigns"


def version() -> str:
    """The package's version (``ftc_fmu.__version__``, the one place it is written)."""
    from . import __version__

    return __version__


def cache_dir() -> Path:
    """The per-user cache folder: ``$FTC_FMU_CACHE``, else platformdirs' user cache folder of ftc-fmu
    (``~/.cache/ftc-fmu`` on Linux, ``%LOCALAPPDATA%\\ftc-fmu\\Cache`` on Windows)."""
    configured = os.environ.get("FTC_FMU_CACHE")
    if configured:
        return Path(configured)
    import platformdirs

    return Path(platformdirs.user_cache_dir(APP_NAME, appauthor=False))


def build_dir() -> Path:
    """Where FMUs are built: ``$FTC_FMU_BUILD_DIR``; else ``<repo>/build/fmus`` in a checkout (ignored
    by git), else ``<user cache>/fmus/<version>`` (one folder per installed version)."""
    configured = os.environ.get("FTC_FMU_BUILD_DIR")
    if configured:
        return Path(configured)
    root = project_dir()
    if root is not None:
        return root / "build" / "fmus"
    return cache_dir() / "fmus" / version()


def prebuilt_fmu(relative: Path) -> Optional[Path]:
    """The wheel's prebuilt FMU at ``relative`` (a path inside a build folder, e.g. ``native/x.fmu``),
    or None (a checkout, a wheel built without a compiler, or an FMU that is not prebuilt)."""
    path = PREBUILT_DIR / relative
    return path if path.is_file() else None


def copy_prebuilt(target: Path, build_folder: Path) -> bool:
    """Copy the prebuilt FMU that ``target`` (inside ``build_folder``) would be, if the wheel has it;
    True if copied. The copy is written beside ``target`` and renamed, so it is whole or absent."""
    try:
        relative = Path(target).resolve().relative_to(Path(build_folder).resolve())
    except ValueError:
        return False
    source = prebuilt_fmu(relative)
    if source is None:
        return False
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    staged = target.with_name(f".{target.name}.{os.getpid()}")
    shutil.copyfile(source, staged)  # a new mtime: newer than the installed sources it was built from
    os.replace(staged, target)
    return True


def prebuilt_wrapper() -> Optional[Path]:
    """The wheel's prebuilt binary of our Python FMUs (``fmi2_python``) for this machine, or None."""
    from .fmu.toolchain import host_platform, shared_library_suffix

    try:
        platform = host_platform()
        path = PREBUILT_DIR / "wrapper" / platform / f"fmi2_python{shared_library_suffix(platform)}"
    except Exception:  # a platform Python FMUs are not built for
        return None
    return path if path.is_file() else None


def is_packaged_data(path: Path) -> bool:
    """True for a file of the wheel's ``_data`` folder (not code: never bundled into a Python FMU)."""
    try:
        Path(path).resolve().relative_to(DATA_DIR)
    except ValueError:
        return False
    return True


def _tomls(folder: Path) -> Dict[str, Path]:
    """The TOML files under ``folder`` by name: the relative path without ``.toml``, with ``/``."""
    if not folder.is_dir():
        return {}
    return {p.relative_to(folder).with_suffix("").as_posix(): p for p in sorted(folder.rglob("*.toml"))}


def packaged_scenarios() -> Dict[str, Path]:
    """Every scenario shipped with ftc-fmu, by name: ``demo``, ``arm/case1``, ``halfcar/s1_passive`` ..."""
    return _tomls(scenarios_dir())


def packaged_campaigns() -> Dict[str, Path]:
    """Every campaign file shipped with ftc-fmu, by name (``pid_gains_lhs`` ...); the base scenario
    the campaigns share (``demo_actuator_fault_loop``, not a campaign) is left out."""
    return {name: path for name, path in _tomls(campaigns_dir()).items()
            if "base" in _top_keys(path)}


def _top_keys(path: Path) -> List[str]:
    """The top-level keys of a TOML file, cheaply (``key = ...`` lines before the first table)."""
    keys = []
    for line in path.read_text(encoding="utf-8").splitlines():
        text = line.strip()
        if text.startswith("["):
            break
        if "=" in text and not text.startswith("#"):
            keys.append(text.split("=", 1)[0].strip())
    return keys


def _resolve(text: str, known: Dict[str, Path], what: str) -> Path:
    """``text`` as a path if that exists, else the packaged file it names (with or without ``.toml``,
    with or without the folder's name in front), else the path unchanged if it ends in ``.toml`` (the
    caller's "does not exist" names it), else an error naming the closest packaged name."""
    path = Path(text)
    if path.exists() or path.is_absolute():
        return path
    name = path.as_posix()
    name = name[: -len(".toml")] if name.endswith(".toml") else name
    for prefix in (f"{what}s/", f"./{what}s/"):
        if name.startswith(prefix) and name[len(prefix):] in known:
            name = name[len(prefix):]
    if name in known:
        return known[name]
    if text.endswith(".toml"):
        return path
    import difflib

    close = difflib.get_close_matches(name, list(known), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise UnknownNameError(f"{what} {text!r} is neither a file nor one of ftc-fmu's {what}s{hint}; "
                           f"'ftc-fmu scenarios list' shows them")


def resolve_scenario(text) -> Path:
    """A scenario given on the command line: a file path if it exists, else a packaged scenario by
    name (``arm/case1``, ``arm/case1.toml`` or ``scenarios/arm/case1.toml``; see :func:`packaged_scenarios`).

    Raises
    ------
    UnknownNameError
        For a name (no ``.toml``) that is neither, with the closest packaged name.
    """
    return _resolve(str(text), packaged_scenarios(), "scenario")


def resolve_campaign(text) -> Path:
    """A campaign given on the command line: a file path if it exists, else a packaged campaign by
    name (``pid_gains_lhs``, ``pid_gains_lhs.toml`` or ``campaigns/pid_gains_lhs.toml``)."""
    return _resolve(str(text), packaged_campaigns(), "campaign")


def copy_examples(destination: Path) -> List[Path]:
    """Copy every packaged scenario and campaign into ``destination`` (``scenarios/`` and ``campaigns/``
    side by side, so the campaigns' relative ``base`` paths still hold); return the files written.

    Raises
    ------
    FileExistsError
        If a file to write exists already (nothing is overwritten; nothing is written then).
    """
    destination = Path(destination)
    plan = []
    for folder in (scenarios_dir(), campaigns_dir()):
        for path in sorted(folder.rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                plan.append((path, destination / folder.name / path.relative_to(folder)))
    existing = [target for _, target in plan if target.exists()]
    if existing:
        raise FileExistsError(17, f"{len(existing)} of the {len(plan)} files exist already (nothing was "
                                  f"copied; choose an empty folder)", str(existing[0]))
    for source, target in plan:
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)
    return [target for _, target in plan]
