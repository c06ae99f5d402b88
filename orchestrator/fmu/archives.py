"""Reading FMU and SSP archives (zip files from anywhere) safely.

:func:`check_members` refuses an archive with a member whose path is absolute or climbs out of
the archive with ``..`` (zip's "path traversal"), and :func:`extract` unpacks an archive into a
new temporary folder, checking every member's CRC; when anything fails the folder is removed
and :class:`~orchestrator.errors.FmuLoadError` (a :class:`ScenarioError`) names the archive,
the member and what is allowed, so no half-extracted folder is left behind.

A process removes its extracted folders when it exits; one killed (SIGKILL, a CI timeout) cannot.
So a folder's name carries the host and the process id (``ftc_fmu_fmu_<host>-<pid>-...``), and
each :func:`extract` first removes the folders of processes of this host that no longer exist
(:func:`remove_orphaned_folders`; POSIX only).

:func:`extract_fmu` extracts an FMU once per process (every component of it shares the folder);
:func:`remove_extracted` deletes those folders (at exit, or before ``os._exit``).
"""

from __future__ import annotations

import atexit
import hashlib
import os
import re
import shutil
import socket
import tempfile
import threading
import time
import zipfile
import zlib
from pathlib import Path
from typing import Dict, List, Optional, Tuple

from ..errors import FmuLoadError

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


#: Prefixes whose orphaned folders this process has removed.
_SWEPT: set = set()

#: Seconds an orphaned folder is left alone (a process that just started may not be seen yet).
ORPHAN_AGE = 60.0


def _host_tag() -> str:
    """Six hex digits of this host's name: process ids are compared only between folders of one
    host (containers sharing a /tmp have their own process ids and, as a rule, their own names)."""
    return hashlib.sha256(socket.gethostname().encode()).hexdigest()[:6]


def _process_exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # signal 0: only asks whether the process exists
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True


def remove_orphaned_folders(prefix: str, folder: Optional[str] = None) -> List[str]:
    """Remove the folders ``<prefix><host>-<pid>-*`` in ``folder`` (default: the temporary folder)
    whose process ``pid`` of this host has ended, which are ours and at least :data:`ORPHAN_AGE`
    seconds old; return their paths. Nothing on Windows, where ``os.kill`` would end a process."""
    if os.name != "posix":
        return []
    root = Path(folder or tempfile.gettempdir())
    pattern = re.compile(re.escape(prefix + _host_tag()) + r"-(\d+)-")
    removed = []
    try:
        entries = list(os.scandir(root))
    except OSError:
        return []
    now = time.time()
    for entry in entries:
        match = pattern.match(entry.name)
        if match is None or int(match.group(1)) == os.getpid():
            continue
        try:
            info = entry.stat(follow_symlinks=False)
            if not entry.is_dir(follow_symlinks=False) or info.st_uid != os.getuid() or now - info.st_mtime < ORPHAN_AGE:
                continue
        except OSError:
            continue
        if not _process_exists(int(match.group(1))):
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(entry.path)
    return removed


def process_folder(prefix: str) -> str:
    """A new temporary folder named for this host and process (see the module docstring), after
    removing the orphaned folders of ``prefix`` (once per process)."""
    if prefix not in _SWEPT:
        _SWEPT.add(prefix)
        remove_orphaned_folders(prefix)
    return tempfile.mkdtemp(prefix=f"{prefix}{_host_tag()}-{os.getpid()}-")


def extract(path: Path, kind: str, prefix: str, source: Optional[str] = None, entry: Optional[str] = None) -> str:
    """Extract the archive ``path`` into a new temporary folder and return the folder.

    Every member is checked (path and CRC-32); on any failure the folder is removed and
    :class:`FmuLoadError` names the archive and the member.
    """
    folder = process_folder(prefix)
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                if unsafe_member(info.filename):
                    check_members(archive, path, kind, source, entry)
                try:
                    archive.extract(info, folder)
                except (zipfile.BadZipFile, zlib.error) as exc:  # "Bad CRC-32 for file ...", "Error -3 while ..."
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


_EXTRACTED: Dict[Tuple[str, float], str] = {}
_EXTRACT_LOCK = threading.Lock()


def extract_fmu(path: Path) -> str:
    """Extract ``path`` once per process (keyed by path and modification time).

    The folders are removed when the process exits, so repeated runs leave no temporary folders.
    """
    key = (str(path.resolve()), path.stat().st_mtime)
    with _EXTRACT_LOCK:
        if key not in _EXTRACTED:
            if not _EXTRACTED:
                atexit.register(remove_extracted)
            _EXTRACTED[key] = extract(path, "FMU", "ftc_fmu_fmu_")  # paths and CRCs checked; nothing left on failure
        return _EXTRACTED[key]


def remove_extracted() -> None:
    """Delete every folder this process extracted FMUs into."""
    with _EXTRACT_LOCK:
        for folder in _EXTRACTED.values():
            shutil.rmtree(folder, ignore_errors=True)
        _EXTRACTED.clear()
