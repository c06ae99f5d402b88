"""The wheel's build hook (everything else is in pyproject.toml).

``build_py`` puts into the wheel's ``ftc_fmu/_data/`` what a user runs besides the code:

- ``fmus/`` (the slave scripts), ``scenarios/`` and ``campaigns/`` of the source tree, copied;
- ``prebuilt/``: the native FMU (FMI 2.0 co-simulation) of every FMU and the Python FMUs' binary
  ``fmi2_python``, built by ``python -m ftc_fmu.prebuilt`` from the very files the wheel ships,
  when a C compiler is found (``$CC``, cc, gcc, clang); with MinGW-w64 (``x86_64-w64-mingw32-gcc``)
  each native FMU carries ``binaries/win64`` beside ``binaries/linux64``;
- ``ftc_fmu/core/portable_math/ftc_fmu_libm<EXT_SUFFIX>``: the math extension of the Python path
  (:mod:`ftc_fmu.core.libm`), compiled for the building interpreter, so that an installed wheel
  computes as its native FMUs do without a compiler (another interpreter compiles its own or
  falls back to ``math``, saying so).

A wheel with prebuilt FMUs is tagged for the platform of their binaries (``manylinux_2_X_x86_64``,
X the newest glibc symbol version they use); without a compiler, or with ``FTC_FMU_PREBUILT=0``, the
wheel is ``py3-none-any`` and FMUs are built on first use. ``$FTC_FMU_BUILD_DIR`` names a build
folder whose up-to-date FMUs are reused (the same up-to-date rule as ``ftc-fmu build``). An editable
install (``pip install -e .``) reads the source tree and gets none of this.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

try:
    from setuptools.command.bdist_wheel import bdist_wheel
except ImportError:  # setuptools < 70.1: the wheel package's
    from wheel.bdist_wheel import bdist_wheel

HERE = Path(__file__).resolve().parent
#: Source folders copied into the wheel's ``ftc_fmu/_data/``.
DATA_FOLDERS = ("fmus", "scenarios", "campaigns")
#: Where they go inside the wheel.
DATA_PACKAGE = Path("ftc_fmu") / "_data"


def _prebuilt_wanted() -> bool:
    if os.environ.get("FTC_FMU_PREBUILT", "1").strip().lower() in ("0", "no", "false", "off"):
        return False
    if os.environ.get("CC"):
        return shutil.which(os.environ["CC"].split()[0]) is not None
    return any(shutil.which(name) for name in ("cc", "gcc", "clang"))


class BuildPyWithData(build_py):
    """``build_py`` that also writes ``ftc_fmu/_data/`` (see the module docstring)."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads fmus/, scenarios/, campaigns/ from the source tree
        data = Path(self.build_lib) / DATA_PACKAGE
        if data.exists():
            shutil.rmtree(data)  # never ship what an earlier build left (stale prebuilt FMUs)
        for name in DATA_FOLDERS:
            shutil.copytree(HERE / name, data / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        if not _prebuilt_wanted():
            print("ftc-fmu: no C compiler (or FTC_FMU_PREBUILT=0): a wheel without prebuilt FMUs (py3-none-any)")
            return
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(self.build_lib).resolve()),
                                                            os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
        completed = subprocess.run([sys.executable, "-m", "ftc_fmu.prebuilt", str(data / "prebuilt")], env=env)
        if completed.returncode != 0:
            raise SystemExit(f"ftc-fmu: building the prebuilt FMUs failed (exit {completed.returncode}); "
                             f"FTC_FMU_PREBUILT=0 builds a wheel without them")
        # the portable math functions of the Python path (ftc_fmu.core.libm), compiled for this
        # interpreter next to their sources: loaded first, so that no compiler is needed to use them
        # (an explicit target in build_lib: "python -c" imports the source tree's ftc_fmu, whose
        # prebuilt_path() is the source folder, not the wheel's)
        target = (Path(self.build_lib) / "ftc_fmu" / "core" / "portable_math").resolve()
        completed = subprocess.run([sys.executable, "-c", "import sys; from pathlib import Path; "
                                    "from ftc_fmu.core import libm; "
                                    "libm.build_extension(Path(sys.argv[1]) / libm.extension_file_name())",
                                    str(target)], env=env)
        if completed.returncode != 0:
            raise SystemExit(f"ftc-fmu: building the math extension failed (exit {completed.returncode})")


def _linux_binaries(prebuilt: Path):
    """The bytes of every linux64 binary of the prebuilt set."""
    for fmu in sorted((prebuilt / "native").glob("*.fmu")):
        with zipfile.ZipFile(fmu) as archive:
            for name in archive.namelist():
                if name.startswith("binaries/linux64/"):
                    yield archive.read(name)
    for library in sorted((prebuilt / "wrapper").rglob("*.so")):
        yield library.read_bytes()


def platform_tag(prebuilt: Path) -> str:
    """The wheel's platform tag for the prebuilt set: ``manylinux_2_X_<arch>`` with X the newest
    ``GLIBC_2.X`` symbol version any linux64 binary needs (they link libc, libm, libdl only)."""
    platform = sysconfig.get_platform()  # linux-x86_64
    arch = platform.split("-", 1)[1].replace("-", "_").replace(".", "_") if "-" in platform else platform
    if not platform.startswith("linux"):
        return platform.replace("-", "_").replace(".", "_")
    versions = [int(minor) for data in _linux_binaries(prebuilt) for minor in re.findall(rb"GLIBC_2\.(\d+)", data)]
    return f"manylinux_2_{max(versions + [17])}_{arch}"


class PlatformWheel(bdist_wheel):
    """``bdist_wheel`` tagged for the platform of the prebuilt FMUs' binaries when the wheel has them."""

    def get_tag(self):
        build_lib = Path(self.get_finalized_command("build_py").build_lib)
        prebuilt = build_lib / DATA_PACKAGE / "prebuilt"
        if any((prebuilt / "native").glob("*.fmu")):
            return "py3", "none", platform_tag(prebuilt)
        return "py3", "none", "any"


setup(cmdclass={"build_py": BuildPyWithData, "bdist_wheel": PlatformWheel})
