"""Native FMUs are reproducible: every one, built again elsewhere, is the same bytes.

For every native FMU (every slave script of ``fmus/`` whose block has kernels), the suite's own
build (``build/fmus/native``, through :func:`~ftc_fmu.backends.build.ensure_built`, which builds
there what is missing or older than its sources) is compared with one fresh
``ftc-fmu build --backend native --force --out OTHER`` of all of them, run in a subprocess that
differs from the suite's build in everything a build could leak:

* another temporary folder (``TMPDIR``: the sources are compiled there), another output folder,
  another working folder and Python's hash seed drawn anew;
* another cache folder (``FTC_FMU_CACHE``), so the math extension the build computes its tables
  with (:mod:`ftc_fmu.core.libm`) is compiled again and nothing is served from a cache
  (``--force`` rebuilds every FMU; a native build compiles from scratch, it keeps no objects);
* numpy's other CPU dispatch (``NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"``: on an
  AVX-512 machine the AVX2 code), so this comparison also shows that a native FMU built under
  either dispatch is the same bytes (``tests/test_cpu_dispatch.py`` runs the scenarios).

The archives must be byte-identical, their ``binaries/win64`` DLLs included (MinGW-w64's linker
writes a PE time stamp unless told not to: ``-Wl,--no-insert-timestamp``), no binary may contain
a path of the build machine (temporary folders, output folders, the checkout, the home folder),
and every native FMU has a win64 DLL where MinGW-w64 is installed.

The fresh build of every FMU (minutes of CPU) runs once per suite run, also under
``pytest -n auto``: it is one test function, which compares every FMU and names every one that
differs; the binaries' contents are checked per FMU on the suite's build (cheap: the FMUs the
rest of the suite uses). Should the suite's build not be what the present sources build (a
folder whose files kept older times, another compiler since), the modification times
``ensure_built`` decides by cannot tell; a third build, of the FMUs that differ only, tells a
stale build folder (two fresh builds agree) from a build that is not reproducible, and the
message says which.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import pytest

from ftc_fmu.backends.build import ensure_built
from ftc_fmu.fmu.registry import available_scripts, default_build_dir, has_kernels

REPO = Path(__file__).resolve().parents[1]
#: Every native FMU.
NAMES = [name for name in available_scripts() if has_kernels(name)]
MINGW = shutil.which("x86_64-w64-mingw32-gcc")
#: numpy's AVX2 code on an AVX-512 machine (tests/test_cpu_dispatch.py).
DISABLED = "X86_V4 AVX512_ICL AVX512_SPR"

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="needs a C compiler")


def _start_build(root: Path, names: Sequence[str], disabled: Optional[str]) -> subprocess.Popen:
    """Start a fresh native build of ``names`` into ``root/out``, everything else of its own under ``root``."""
    for folder in ("tmp", "cache", "cwd"):
        (root / folder).mkdir(parents=True)
    environment = {key: value for key, value in os.environ.items()
                   if key not in ("NPY_DISABLE_CPU_FEATURES", "PYTHONHASHSEED", "FTC_FMU_BUILD_DIR")}
    environment.update(TMPDIR=str(root / "tmp"), FTC_FMU_CACHE=str(root / "cache"))
    if disabled is not None:
        environment["NPY_DISABLE_CPU_FEATURES"] = disabled
    return subprocess.Popen([sys.executable, "-m", "ftc_fmu.cli", "build", *names, "--backend", "native", "--force",
                             "--out", str(root / "out")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=root / "cwd", env=environment)


def _finish_build(process: subprocess.Popen, root: Path, names: Sequence[str]) -> Dict[str, bytes]:
    try:
        _, stderr = process.communicate(timeout=3600)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        raise
    assert process.returncode == 0, stderr[-3000:]
    return {name: (root / "out" / "native" / f"{name}.fmu").read_bytes() for name in names}


def _members(archive_bytes: bytes, directory: Path) -> Dict[str, bytes]:
    path = directory / "archive.fmu"
    path.write_bytes(archive_bytes)
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def _differing_members(first: bytes, second: bytes, directory: Path) -> List[str]:
    """The members that differ between two FMU archives (or are in one only)."""
    directory.mkdir(parents=True, exist_ok=True)
    a, b = _members(first, directory), _members(second, directory)
    return sorted(name for name in set(a) | set(b) if a.get(name) != b.get(name)) or ["(the zip structure only)"]


def _pe_time_stamp(dll: bytes) -> int:
    """The TimeDateStamp of a PE file's COFF header."""
    (offset,) = struct.unpack_from("<I", dll, 0x3C)
    assert dll[offset:offset + 4] == b"PE\0\0"
    (stamp,) = struct.unpack_from("<I", dll, offset + 8)
    return stamp


def _machine_paths(*extra: Path) -> List[bytes]:
    """Paths of the build machine that no binary may contain."""
    paths = [str(p) for p in (REPO, default_build_dir(), Path.home(), *extra)]
    paths += [os.path.join(tempfile.gettempdir(), ""), "/tmp/", "ftc_fmu_native_"]
    return sorted({p.encode() for p in paths})


def _binaries(archive: zipfile.ZipFile) -> Dict[str, bytes]:
    return {n: archive.read(n) for n in archive.namelist() if n.startswith("binaries/") and not n.endswith("/")}


def test_every_native_fmu_built_again_elsewhere_is_the_same_bytes(tmp_path):
    fresh_root = tmp_path / "fresh"
    process = _start_build(fresh_root, NAMES, DISABLED)  # runs while the suite's build is made or checked
    suite = dict(zip(NAMES, (p.read_bytes() for p in ensure_built(NAMES, backend="native"))))
    fresh = _finish_build(process, fresh_root, NAMES)

    leaks = []
    for name in NAMES:
        with zipfile.ZipFile(fresh_root / "out" / "native" / f"{name}.fmu") as archive:
            for member, data in _binaries(archive).items():
                found = [p.decode() for p in _machine_paths(tmp_path) if p in data]
                if found:
                    leaks.append(f"{name}: {member} contains {found}")
    assert not leaks, "fresh build: binaries with a path of the build machine:\n" + "\n".join(leaks)

    different = [name for name in NAMES if suite[name] != fresh[name]]
    if not different:
        return
    third_root = tmp_path / "third"
    third = _finish_build(_start_build(third_root, different, None), third_root, different)
    stale = [name for name in different if third[name] == fresh[name]]
    lines = []
    for name in different:
        members = ", ".join(_differing_members(suite[name], fresh[name], tmp_path / "members" / name))
        if name in stale:
            lines.append(f"{name}: {default_build_dir() / 'native'} holds another build than these sources give "
                         f"(two fresh builds agree; ensure_built took it for up to date by its modification time; "
                         f"rebuild: ftc-fmu build --backend native --force): {members}")
        else:
            lines.append(f"{name}: NOT reproducible (the builds differ in {members}; a third build, default "
                         f"dispatch, {'equals the suite' if third[name] == suite[name] else 'equals neither'})")
    pytest.fail(f"{len(different)} of {len(NAMES)} native FMUs differ between two builds:\n" + "\n".join(lines))


@pytest.mark.parametrize("name", NAMES)
def test_no_build_path_and_no_time_stamp_in_the_binaries(native_fmu, name):
    with zipfile.ZipFile(native_fmu(name)) as archive:
        binaries = _binaries(archive)
    platforms = {n.split("/")[1] for n in binaries}
    assert "linux64" in platforms if sys.platform == "linux" else platforms
    if MINGW and sys.platform == "linux":
        assert "win64" in platforms, f"{name}: MinGW-w64 is installed but the FMU has no win64 DLL"
    for member, data in binaries.items():
        found = [p.decode() for p in _machine_paths() if p in data]
        assert not found, f"{member} contains {found}"
        if member.endswith(".dll"):
            assert _pe_time_stamp(data) == 0, f"{member}: PE time stamp {_pe_time_stamp(data):#x}"
