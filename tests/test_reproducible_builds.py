"""Native FMUs are reproducible: two ``ftc-fmu build --force`` runs give the same bytes.

Each build compiles in its own temporary folder (another path every time) into another output
folder; the archives must be byte-identical, their ``binaries/win64`` DLLs included (MinGW-w64's
linker writes a PE time stamp unless told not to: ``-Wl,--no-insert-timestamp``), and no binary may
contain a path of the build machine (its temporary folders, the output folder, the checkout).
The FMUs: one per research system whose kernels call math functions, and the AGV path reference
(its DLC table is data in its C code).
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
NAMES = ["arm_one_link", "agv_path_reference", "halfcar_road", "hosys_ppf_nn_controller3",
         "mimo_quadrotor_attitude_plant"]
MINGW = shutil.which("x86_64-w64-mingw32-gcc")

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="needs a C compiler")


def _build(out: Path, temporary: Path) -> None:
    temporary.mkdir(parents=True)
    environment = {**os.environ, "TMPDIR": str(temporary)}
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "build", *NAMES, "--backend", "native", "--force",
                                "--out", str(out)], capture_output=True, text=True, cwd=REPO, env=environment,
                               timeout=1800)
    assert completed.returncode == 0, completed.stderr[-3000:]


def _pe_time_stamp(dll: bytes) -> int:
    """The TimeDateStamp of a PE file's COFF header."""
    (offset,) = struct.unpack_from("<I", dll, 0x3C)
    assert dll[offset:offset + 4] == b"PE\0\0"
    (stamp,) = struct.unpack_from("<I", dll, offset + 8)
    return stamp


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    root = tmp_path_factory.mktemp("reproducible")
    for label in ("first", "second"):
        _build(root / label, root / f"{label}-tmp")
    return root


@pytest.mark.parametrize("name", NAMES)
def test_two_builds_are_byte_identical(builds, name):
    first, second = ((builds / label / "native" / f"{name}.fmu").read_bytes() for label in ("first", "second"))
    assert first == second, f"{name}: two builds differ"


@pytest.mark.parametrize("name", NAMES)
def test_no_build_path_and_no_time_stamp_in_the_binaries(builds, name):
    with zipfile.ZipFile(builds / "first" / "native" / f"{name}.fmu") as archive:
        binaries = {n: archive.read(n) for n in archive.namelist() if n.startswith("binaries/")}
    platforms = {n.split("/")[1] for n in binaries}
    assert "linux64" in platforms if sys.platform == "linux" else platforms
    if MINGW and sys.platform == "linux":
        assert "win64" in platforms, f"{name}: MinGW-w64 is installed but the FMU has no win64 DLL"
    paths = [str(builds).encode(), str(REPO).encode(), b"/tmp/", b"ftc_fmu_native_", str(Path.home()).encode()]
    for member, data in binaries.items():
        found = [p.decode() for p in paths if p in data]
        assert not found, f"{member} contains {found}"
        if member.endswith(".dll"):
            assert _pe_time_stamp(data) == 0, f"{member}: PE time stamp {_pe_time_stamp(data):#x}"
