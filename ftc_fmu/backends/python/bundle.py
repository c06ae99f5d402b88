"""What a Python FMU carries besides its binary: the files of its bundled code, and their identity.

A Python FMU's ``resources/`` holds the slave script, the ``ftc_fmu`` package and the user's modules
the script needs (:func:`ftc_fmu.fmu.script.bundled_roots`), copied by :func:`copy_tree_files`.
Inside the FMU they are imported under a private name derived from a content hash
(``wrapper/loader.py``); :func:`code_identity` reads that hash back from an FMU.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Dict, Optional

from ... import locations
from .wrapper import loader

#: Files never bundled.
_SKIPPED_SUFFIXES = (".pyc", ".pyo", ".so", ".o", ".dll", ".dylib", ".fmu")


def copy_tree_files(root: Path, arcname: str) -> Dict[str, bytes]:
    """The files of a bundled root as {archive name: bytes}, without caches and binaries."""
    if root.is_file():
        return {arcname: root.read_bytes()}
    files: Dict[str, bytes] = {}
    for path in sorted(root.rglob("*")):
        if not path.is_file() or "__pycache__" in path.parts or path.name.endswith(_SKIPPED_SUFFIXES):
            continue
        if any(part.startswith(".") for part in path.relative_to(root).parts) or locations.is_packaged_data(path):
            continue  # hidden files, and the installed wheel's data (scripts, scenarios, prebuilt FMUs)
        files[f"{arcname}/{path.relative_to(root).as_posix()}"] = path.read_bytes()
    return files


def code_identity(fmu: Path) -> Optional[Dict[str, str]]:
    """The bundled-code hash of an ftc-fmu Python FMU ({'hash', 'package'}), or None for other FMUs."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            text = archive.read(f"resources/{loader.CONFIG_FILE}").decode("utf-8")
    except (KeyError, OSError, zipfile.BadZipFile):
        return None
    config = dict(line.partition("=")[::2] for line in text.splitlines() if "=" in line)
    digest = config.get("bundle_hash", "")
    return {"hash": digest[:16], "package": loader.PREFIX + digest[:16]} if digest else None
