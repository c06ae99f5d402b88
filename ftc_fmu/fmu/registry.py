"""The catalog of our FMUs: one slave script per FMU in ``fmus/``, by name, and where builds go.

``available_scripts()`` lists them, :func:`load_slave_class` imports one (its FMU class, an
:class:`~ftc_fmu.fmu.declaration.FmuDeclaration`), :func:`has_kernels` and :func:`is_plant` say
which backends and interfaces its block allows. Building is
:mod:`ftc_fmu.backends.build`'s (``ftc-fmu build``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Dict

from .. import locations
from ..core.errors import UnknownNameError
from ..core.kernels import KernelBlock
from .declaration import FmuDeclaration
from .script import PACKAGE_DIR, SlaveScript, load_script

#: Where our slave scripts live (``fmus/`` of the checkout, or of the installed wheel's data).
SCRIPTS_DIR = locations.scripts_dir()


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


def load_named_script(name: str) -> SlaveScript:
    """Import FMU ``name``'s slave script (raises :class:`~ftc_fmu.fmu.script.FmuScriptError` if it cannot)."""
    return load_script(script_for(name), module_name=name)


def load_slave_class(name: str) -> type[FmuDeclaration]:
    """Import FMU ``name``'s slave script (raises :class:`FmuScriptError` if it cannot) and return its class."""
    return load_named_script(name).slave_class


def describe(name: str) -> str:
    """One-line description of FMU ``name`` (the first sentence of its block's description)."""
    import re

    text = " ".join(load_slave_class(name).block_class.description.split())
    # the first sentence: a period followed by a capitalised word (not "eq. (3)" or "et al. 2015")
    return re.split(r"(?<=[a-z0-9)\]])\.\s+(?=[A-Z])", text, maxsplit=1)[0].rstrip(".")


def has_kernels(name: str) -> bool:
    """True if FMU ``name``'s block writes its math as kernels (so it can be built native)."""
    return issubclass(load_slave_class(name).block_class, KernelBlock)


def is_plant(name: str) -> bool:
    """True if FMU ``name``'s block declares continuous states (so it can be a Model Exchange FMU)."""
    block_class = load_slave_class(name).block_class
    return issubclass(block_class, KernelBlock) and bool(block_class.continuous_states)
