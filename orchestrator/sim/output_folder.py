"""Where commands write: output folders and files checked before anything runs, and locked.

* :func:`check_folder` / :func:`check_file_target` raise :class:`OutputError` (one clear line:
  the path, what is wrong, what to do) when an output folder is an existing file, cannot be
  created or is not writable, or an output file's path is a folder.
* :class:`OutputLock` makes a command the only writer of a folder (or of one output file):
  a second ``ftc-fmu run`` (``campaign``, ``export-*``) on the same output fails at once with
  the folder and the other process's pid. The lock is an ``fcntl`` lock on a ``.ftc-fmu.lock``
  file, released by the kernel if the process dies; the file is removed when the lock is released.
* :func:`plain_file_name` is the rule for names that become files inside an output folder
  (figure names).
"""

from __future__ import annotations

import os
import re
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import Optional, Type, Union

from ftc_fmu.core.errors import FtcFmuError

LOCK_NAME = ".ftc-fmu.lock"
_PLAIN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")


class OutputError(FtcFmuError):
    """An output path cannot be used; the message names it and says what to do."""


class OutputBusyError(OutputError):
    """Another process writes into the same output (``pid``: its process id, or None)."""

    def __init__(self, message: str, pid: Optional[int]) -> None:
        super().__init__(message)
        self.pid = pid


def plain_file_name(name: object) -> bool:
    """True if ``name`` is a plain file name: letters, digits, ``_ . + -``, not starting with
    ``.`` or ``-``, no path separator (so it stays inside the folder it is written into)."""
    return isinstance(name, str) and bool(_PLAIN.match(name)) and name not in (".", "..")


#: What :func:`plain_file_name` allows, for error messages.
FIGURE_NAME_RULE = ("a figure name is a plain file name (letters, digits, _ . + -, not starting with . or -, no / "
                    "or \\), written as <name>.<format> inside the output folder")


def check_folder(folder: Union[str, Path], option: str = "--out") -> Path:
    """Create ``folder`` if needed and check that files can be written into it.

    Parameters
    ----------
    folder : path
        The output folder.
    option : str
        How the user chooses it (named in the message), e.g. ``"--out"``.

    Raises
    ------
    OutputError
        The folder is an existing file, cannot be created, or is not writable.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"output folder {folder} is an existing file, not a folder: choose another {option}")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"output folder {folder} cannot be created: a part of its path is an existing file; "
                          f"choose another {option}") from None
    except OSError as exc:
        raise OutputError(f"output folder {folder} cannot be created ({exc.strerror or exc}): choose another "
                          f"{option} or fix its permissions") from None
    try:
        probe = tempfile.NamedTemporaryFile(dir=folder, prefix=".ftc-fmu-probe-", delete=True)
        probe.close()
    except OSError as exc:
        raise OutputError(f"output folder {folder} is not writable ({exc.strerror or exc}): choose another "
                          f"{option} or fix its permissions") from None
    return folder


def check_file_target(path: Union[str, Path], option: str = "OUT") -> Path:
    """Check that the output file ``path`` can be written (its folder is created if needed).

    Raises
    ------
    OutputError
        ``path`` is a folder, or its folder cannot be created or written into.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"output file {path} is an existing folder: give a file path as {option}")
    folder = path.parent
    for part in (folder, *folder.parents):
        if part.exists():
            if not part.is_dir():
                raise OutputError(f"output file {path} cannot be created: {part} is an existing file, not a folder; "
                                  f"give another {option}")
            break
    try:
        check_folder(folder, option)
    except OutputError as error:
        raise OutputError(f"output file {path} cannot be written: {error}") from None
    return path


def _read_pid(handle) -> Optional[int]:
    try:
        handle.seek(0)
        text = handle.read(64).decode("ascii", "replace").split()
        return int(text[0]) if text else None
    except (OSError, ValueError):
        return None


class OutputLock:
    """An exclusive lock on an output folder (or on one output file beside its folder's other files).

    Use as a context manager::

        with OutputLock(folder):
            ...  # this process is the only ftc-fmu writer of folder

    Parameters
    ----------
    target : path
        The output folder, or with ``file=True`` the output file.
    file : bool
        ``target`` is a file: the lock is ``.<name>.ftc-fmu.lock`` beside it.
    option : str
        How the user chooses the output (named in the message).

    Raises
    ------
    OutputBusyError
        On entering, if another process holds the lock (the message names the folder and pid).
    """

    def __init__(self, target: Union[str, Path], file: bool = False, option: str = "--out") -> None:
        self.target = Path(target)
        self.option = option
        self.path = (self.target.parent / f".{self.target.name}{LOCK_NAME}") if file else self.target / LOCK_NAME
        self._handle = None

    def acquire(self) -> "OutputLock":
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no cross-process lock
            return self
        for _ in range(20):
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                handle = open(self.path, "a+b")
            except OSError as exc:
                raise OutputError(f"cannot create the lock file {self.path} ({exc.strerror or exc}): choose "
                                  f"another {self.option} or fix its permissions") from None
            try:
                fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                pid = _read_pid(handle)
                handle.close()
                what = "folder" if self.path.name == LOCK_NAME else "file"
                raise OutputBusyError(f"output {what} {self.target} is in use by another ftc-fmu process "
                                      f"(pid {pid if pid is not None else 'unknown'}): wait until it ends or choose "
                                      f"another {self.option}", pid) from None
            try:  # the file may have been removed by its previous holder between open and flock
                same = os.fstat(handle.fileno()).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                handle.close()
                continue
            handle.seek(0)
            handle.truncate()
            handle.write(f"{os.getpid()} {time.strftime('%Y-%m-%dT%H:%M:%S')}\n".encode())
            handle.flush()
            self._handle = handle
            return self
        raise OutputError(f"could not lock {self.path}: it keeps being replaced")  # pragma: no cover

    def release(self) -> None:
        if self._handle is None:
            return
        try:
            os.unlink(self.path)  # while still holding the lock: a waiter re-checks the inode
        except OSError:
            pass
        self._handle.close()
        self._handle = None

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, kind: Optional[Type[BaseException]], value: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> None:
        self.release()
