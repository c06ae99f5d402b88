"""The prebuilt FMUs of a wheel: ``python -m ftc_fmu.prebuilt FOLDER`` (run by ``setup.py``).

Builds, from the ftc_fmu it is imported from (the wheel's own files), into ``FOLDER``:

- ``native/<name>.fmu``: the native FMU (FMI 2.0 co-simulation) of every FMU, which is what
  ``ftc-fmu demo``, ``ftc-fmu run`` and ``ftc-fmu build`` (backend auto) use; each carries
  ``binaries/linux64`` and, when MinGW-w64 is installed, ``binaries/win64``, and its C sources;
- ``wrapper/<platform>/fmi2_python.so``: the binary of our Python FMUs (the same for every FMU; it
  loads the user's libpython at run time), so ``--backend python`` builds without a compiler too.

An installed package copies a prebuilt FMU into its build folder instead of compiling it
(:func:`ftc_fmu.locations.copy_prebuilt`). FMI 3.0 and Model Exchange FMUs are not prebuilt (no
shipped scenario uses them; ``ftc-fmu build --fmi 3`` / ``--interface me`` compile them).
The FMUs are built in ``$FTC_FMU_BUILD_DIR`` if set (its up-to-date FMUs are reused, by the same
rule as ``ftc-fmu build``), else in a temporary folder.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import List


def build_prebuilt(folder: Path, work: Path) -> List[Path]:
    """Build the prebuilt set (see the module docstring) in ``work`` and copy it into ``folder``.

    Returns
    -------
    list of Path
        The files written into ``folder``.
    """
    from .backends.build import ensure_built
    from .backends.python.binary import library_suffix, platform_folder, wrapper_library

    folder = Path(folder)
    written = []
    for path in ensure_built(backend="native", out_dir=work):
        target = folder / "native" / path.name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
        written.append(target)
    library = wrapper_library(Path(work) / ".wrapper")
    target = folder / "wrapper" / platform_folder() / f"fmi2_python{library_suffix()}"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(library, target)
    written.append(target)
    return written


def main(argv: List[str]) -> int:
    if len(argv) != 1:
        print("usage: python -m ftc_fmu.prebuilt FOLDER", file=sys.stderr)
        return 2
    from .core.errors import FtcFmuError

    configured = os.environ.get("FTC_FMU_BUILD_DIR")
    try:
        if configured:
            written = build_prebuilt(Path(argv[0]), Path(configured))
        else:
            with tempfile.TemporaryDirectory(prefix="ftc_fmu_prebuilt_") as work:
                written = build_prebuilt(Path(argv[0]), Path(work))
    except FtcFmuError as exc:
        print(f"ftc_fmu.prebuilt: error: {exc}", file=sys.stderr)
        return 1
    fmus = sum(1 for p in written if p.suffix == ".fmu")
    print(f"ftc_fmu.prebuilt: {fmus} native FMUs and the Python FMUs' binary in {argv[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
