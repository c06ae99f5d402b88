"""Reproducible FMU archives: sorted members, fixed dates and permissions, deflate."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path
from typing import Mapping

#: The date of every archive member (the earliest a zip file can store).
FIXED_DATE = (1980, 1, 1, 0, 0, 0)


def write_archive(target: Path, files: Mapping[str, bytes]) -> Path:
    """Write ``files`` ({member name: bytes}) to the zip file ``target``, byte-identical for equal input.

    The archive is written under a temporary name and moved into place, so a reader never sees
    a half-written file.
    """
    target = Path(target)
    staged = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    with zipfile.ZipFile(staged, "w") as archive:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=FIXED_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3  # Unix, so the permissions below are read
            mode = 0o755 if name.startswith("binaries/") else 0o644
            info.external_attr = (0o100000 | mode) << 16
            archive.writestr(info, files[name], compresslevel=9)
    os.replace(staged, target)
    return target
