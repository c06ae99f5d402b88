"""Reading FMU and SSP archives (zip files from anywhere) safely.

:func:`check_members` refuses an archive with a member whose path is absolute or climbs out of
the archive with ``..`` (zip's "path traversal"), and :func:`extract` unpacks an archive into a
new temporary folder, checking every member's CRC; when anything fails the folder is removed
and :class:`~orchestrator.errors.FmuLoadError` (a :class:`ScenarioError`) names the archive,
the member and what is allowed, so no half-extracted folder is left behind.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import List, Optional

from .errors import FmuLoadError

_DRIVE = re.compile(r"^[A-Za-z]:")


def unsafe_member(name: str) -> bool:
    """True if the member ``name`` would be written outside the folder it is extracted into."""
    text = name.replace("\\", "/")
    return text.startswith("/") or bool(_DRIVE.match(text)) or ".." in text.split("/")


def check_members(archive: zipfile.ZipFile, path: Path, kind: str, source: Optional[str] = None,
                  entry: Optional[str] = None) -> List[str]:
    """The member names of ``archive``; raise :class:`FmuLoadError` on an absolute or ``..`` path.

    Parameters
    ----------
    archive : zipfile.ZipFile
        The open archive.
    path : Path
        Its file (named in the message).
    kind : str
        ``"FMU"`` or ``"SSP"`` (named in the message).
    """
    names = archive.namelist()
    for name in names:
        if unsafe_member(name):
            raise FmuLoadError(f"{path} is not a valid {kind}: its member {name!r} has an absolute path or '..'; "
                               f"every file of an {kind} must lie inside the archive", source, entry)
    return names


def extract(path: Path, kind: str, prefix: str, source: Optional[str] = None, entry: Optional[str] = None) -> str:
    """Extract the archive ``path`` into a new temporary folder and return the folder.

    Every member is checked (path and CRC-32); on any failure the folder is removed and
    :class:`FmuLoadError` names the archive and the member.
    """
    folder = tempfile.mkdtemp(prefix=prefix)
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                if unsafe_member(info.filename):
                    check_members(archive, path, kind, source, entry)
                try:
                    archive.extract(info, folder)
                except zipfile.BadZipFile as exc:  # e.g. "Bad CRC-32 for file ..."
                    raise FmuLoadError(f"{path} is a corrupt {kind}: member {info.filename!r} cannot be read ({exc}); "
                                       f"rebuild or download the {kind} again", source, entry) from None
                except (OSError, EOFError, NotImplementedError, RuntimeError) as exc:
                    raise FmuLoadError(f"{path}: member {info.filename!r} cannot be extracted ({exc})", source,
                                       entry) from None
    except zipfile.BadZipFile as exc:
        shutil.rmtree(folder, ignore_errors=True)
        raise FmuLoadError(f"{path} is a corrupt {kind} archive: {exc}", source, entry) from None
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder
