"""The wheel as a user gets it: built from the sdist, installed into a fresh venv outside the
checkout, run from an empty folder, with and without a C compiler (issue 27).

One session fixture builds the sdist and wheel (``python -m build --no-isolation``: no network)
and installs the wheel (``pip install --no-deps``) into a fresh venv that sees this interpreter's
installed dependencies (``--system-site-packages`` and, in a venv, a ``.pth`` naming its
site-packages; never the checkout). The wheel's prebuilt FMUs are built by its own build hook; it
reuses the up-to-date FMUs of the checkout's build folder (the same up-to-date rule as ``ftc-fmu
build``: the sdist keeps the sources' modification times), so a warm checkout builds nothing.
Across pytest-xdist workers the wheel is built once (a file lock in the session's base folder).

The commands run as a user's would: ``HOME`` a fresh folder (so the per-user cache is
``$HOME/.cache/ftc-fmu``), no ``FTC_FMU_*`` variables, no ``PYTHONPATH``, bytecode writing on.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path
from typing import Dict, List, Tuple

import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

from ftc_fmu import __version__
from ftc_fmu import locations

pytestmark = pytest.mark.install

ROOT = Path(__file__).resolve().parents[1]
#: One scenario per research system, and the demo loop: (scenario name, --stop in s).
SCENARIOS = [("agv/dlc_pos_cbc", 0.1), ("arm/case1", 0.1), ("halfcar/s1_passive", 0.1),
             ("hosys/ex1_loe", 0.1), ("mimo/pend_loe", 0.1)]
#: Variables a user's shell would not have set (they would point into this checkout or its caches).
_CLEARED = ("FTC_FMU_BUILD_DIR", "FTC_FMU_CACHE", "FTC_FMU_STEPPER", "PYTHONPATH", "PYTHONDONTWRITEBYTECODE",
            "PYTHONHOME", "VIRTUAL_ENV", "XDG_CACHE_HOME", "CC", "MPLCONFIGDIR")


class Installed:
    """The built distributions and the fresh venv they were installed into."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.dist = folder / "dist"
        self.venv = folder / "venv"
        self.bin = self.venv / ("Scripts" if os.name == "nt" else "bin")
        self.python = self.bin / "python"
        self.ftc_fmu = self.bin / "ftc-fmu"

    @property
    def wheel(self) -> Path:
        return next(self.dist.glob("*.whl"))

    @property
    def sdist(self) -> Path:
        return next(self.dist.glob("*.tar.gz"))

    def site_packages(self) -> List[Path]:
        code = "import json, sysconfig; p = sysconfig.get_paths(); print(json.dumps([p['purelib'], p['platlib']]))"
        out = subprocess.run([str(self.python), "-c", code], capture_output=True, text=True, check=True).stdout
        return sorted({Path(p) for p in json.loads(out)})

    def listing(self) -> Dict[str, Tuple[int, int]]:
        """Every file under the venv's site-packages: relative path -> (size, mtime in ns)."""
        files = {}
        for folder in self.site_packages():
            for path in folder.rglob("*"):
                if path.is_file() or path.is_symlink():
                    stat = path.lstat()
                    files[str(path.relative_to(folder))] = (stat.st_size, stat.st_mtime_ns)
        return files


def _clean_env(**extra: str) -> Dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in _CLEARED}
    env.update(extra)
    return env


def _build_and_install(folder: Path) -> None:
    """Build the sdist and the wheel into ``folder/dist`` and install the wheel into ``folder/venv``."""
    pytest.importorskip("build", reason="python -m build is a test extra (pip install -e '.[test]')")
    dist = folder / "dist"
    env = _clean_env(FTC_FMU_BUILD_DIR=str(locations.build_dir()))  # reuse the checkout's up-to-date FMUs
    completed = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(dist), str(ROOT)],
                               capture_output=True, text=True, env=env, cwd=folder, timeout=1800)
    (folder / "build.log").write_text(completed.stdout + completed.stderr)
    assert completed.returncode == 0, completed.stdout[-3000:] + completed.stderr[-3000:]
    venv = folder / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", "--system-site-packages", str(venv)],
                   check=True, timeout=300)
    installed = Installed(folder)
    if sys.prefix != sys.base_prefix:  # this interpreter is a venv: its site-packages holds the dependencies
        own = [p for p in {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}]
        (installed.site_packages()[0] / "_test_dependencies.pth").write_text("\n".join(own) + "\n")
    completed = subprocess.run([sys.executable, "-m", "pip", "--python", str(installed.python), "install",
                                "--no-deps", "--no-index", "--disable-pip-version-check", "--quiet",
                                str(installed.wheel)], capture_output=True, text=True, env=_clean_env(), timeout=600)
    assert completed.returncode == 0, completed.stdout + completed.stderr


@pytest.fixture(scope="session")
def installed(tmp_path_factory) -> Installed:
    """The wheel built and installed once per session (across xdist workers: under a file lock)."""
    base = tmp_path_factory.getbasetemp()  # pytest-N/, or pytest-N/popen-gwK/ in an xdist worker
    root = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "wheel_install"
    root.mkdir(exist_ok=True)
    with open(root / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = root / "installed.ok"
        if not done.exists():
            if (root / "dist").exists():  # a build that failed half-way in another worker
                shutil.rmtree(root / "dist")
            if (root / "venv").exists():
                shutil.rmtree(root / "venv")
            _build_and_install(root)
            done.write_text("ok\n")
    return Installed(root)


def _user(installed: Installed, home: Path, path: str) -> Dict[str, str]:
    home.mkdir(parents=True, exist_ok=True)
    return _clean_env(HOME=str(home), PATH=path)


def _run(installed: Installed, cwd: Path, env: Dict[str, str], *args: str, timeout: float = 900) \
        -> subprocess.CompletedProcess:
    return subprocess.run([str(installed.ftc_fmu), *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


def _ok(completed: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    assert completed.returncode == 0, f"{completed.args}:\n{completed.stdout[-2000:]}\n{completed.stderr[-2000:]}"
    return completed


def _no_compiler_path(folder: Path) -> str:
    """A PATH of the venv's bin only: no cc, gcc, clang (nor MinGW)."""
    for name in ("cc", "gcc", "clang", "x86_64-w64-mingw32-gcc"):
        assert shutil.which(name, path=str(folder)) is None
    return str(folder)


def test_the_wheel_carries_what_a_user_runs_and_the_sdist_the_sources(installed):
    with zipfile.ZipFile(installed.wheel) as wheel:
        names = wheel.namelist()
        tags = wheel.read(f"ftc_fmu-{__version__}.dist-info/WHEEL").decode()
        metadata = wheel.read(f"ftc_fmu-{__version__}.dist-info/METADATA").decode()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"ftc_fmu", "orchestrator", f"ftc_fmu-{__version__}.dist-info"}  # no top-level 'fmus'
    scripts = sorted(p.name for p in (ROOT / "fmus").glob("*.py"))
    assert sorted(n.rsplit("/", 1)[1] for n in names if n.startswith("ftc_fmu/_data/fmus/")) == scripts
    scenarios = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "scenarios").rglob("*.toml"))
    assert sorted(n[len("ftc_fmu/_data/"):] for n in names
                  if n.startswith("ftc_fmu/_data/scenarios/") and n.endswith(".toml")) == scenarios
    assert {n for n in names if n.startswith("ftc_fmu/_data/campaigns/")} == \
        {f"ftc_fmu/_data/campaigns/{p.name}" for p in (ROOT / "campaigns").glob("*.toml")}
    # every FMU prebuilt native (FMI 2.0 CS), with linux64 binaries (and win64 where MinGW-w64 built it)
    prebuilt = sorted(n for n in names if n.startswith("ftc_fmu/_data/prebuilt/native/"))
    assert [n.rsplit("/", 1)[1] for n in prebuilt] == [s.replace(".py", ".fmu") for s in scripts]
    with zipfile.ZipFile(installed.wheel) as wheel, zipfile.ZipFile(wheel.open(prebuilt[0])) as fmu:
        binaries = {n.split("/")[1] for n in fmu.namelist() if n.startswith("binaries/")}
    assert "linux64" in binaries
    if shutil.which("x86_64-w64-mingw32-gcc"):
        assert "win64" in binaries
    assert "ftc_fmu/_data/prebuilt/wrapper/linux64/fmi2_python.so" in names
    assert "Tag: py3-none-manylinux_2_" in tags and installed.wheel.name.startswith(f"ftc_fmu-{__version__}-py3-none-")
    assert f"\nVersion: {__version__}\n" in metadata and "Requires-Dist: platformdirs" in metadata
    with tarfile.open(installed.sdist) as sdist:
        members = {m.split("/", 1)[1] for m in sdist.getnames() if "/" in m}
    for needed in ("setup.py", "MANIFEST.in", "pyproject.toml", "CHANGELOG.md", "fmus/pid_controller.py",
                   "scenarios/demo.toml", "scenarios/arm/case1.toml", "campaigns/pid_gains_lhs.toml",
                   "orchestrator/sim/stepper.c", "ftc_fmu/backends/python/wrapper/fmi2_python.c"):
        assert needed in members, needed
    assert not any(m.startswith("ftc_fmu/_data") for m in members)  # the sdist has the sources, not the build


def test_build_and_twine_check_are_clean(installed):
    log = (installed.folder / "build.log").read_text()
    warnings = [line for line in log.splitlines() if "warning" in line.lower() or "deprecat" in line.lower()]
    assert warnings == []
    pytest.importorskip("twine", reason="twine is a test extra (pip install -e '.[test]')")
    completed = subprocess.run([sys.executable, "-m", "twine", "check", "--strict", str(installed.wheel),
                                str(installed.sdist)], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert completed.stdout.count("PASSED") == 2 and "WARNING" not in completed.stdout


def test_installed_wheel_runs_everything_from_an_empty_folder(installed, tmp_path):
    before = installed.listing()
    home, work = tmp_path / "home", tmp_path / "work"
    work.mkdir()
    env = _user(installed, home, f"{installed.bin}{os.pathsep}{os.environ.get('PATH', '')}")
    where = _ok(subprocess.run([str(installed.python), "-c", "import ftc_fmu, orchestrator; print(ftc_fmu.__file__); "
                                "print(orchestrator.__file__)"], env=env, cwd=work, capture_output=True, text=True))
    site = installed.site_packages()
    assert all(any(Path(line).is_relative_to(s) for s in site) for line in where.stdout.split())
    assert subprocess.run([str(installed.python), "-c", "import fmus"], env=env, cwd=work,
                          capture_output=True).returncode != 0  # no top-level 'fmus' package
    assert _ok(_run(installed, work, env, "--version")).stdout.strip() == f"ftc-fmu {__version__}"

    demo = _ok(_run(installed, work, env, "demo", "--no-plots"))
    assert "-> results/demo" in demo.stdout and (work / "results" / "demo" / "results.csv").is_file()
    cache = home / ".cache" / "ftc-fmu" / "fmus" / __version__  # platformdirs' user cache on Linux
    assert sorted(p.name for p in (cache / "native").glob("*.fmu")) == \
        sorted(p.stem + ".fmu" for p in (ROOT / "fmus").glob("*.py"))
    for name, stop in SCENARIOS:
        completed = _ok(_run(installed, work, env, "run", name, "--stop", str(stop), "--no-plots"))
        assert completed.stdout.startswith(f"{name}: ")
        assert (work / "results").is_dir()
    for name, _ in SCENARIOS:  # each wrote its output.folder, relative to the current folder (as from a checkout)
        folder = tomllib.loads((ROOT / "scenarios" / f"{name}.toml").read_text(encoding="utf-8"))["output"]["folder"]
        assert (work / folder / "results.csv").is_file(), name

    _ok(_run(installed, work, env, "scenarios", "list"))
    copied = _ok(_run(installed, work, env, "scenarios", "copy", "examples"))
    assert (work / "examples" / "scenarios" / "arm" / "case1.toml").read_bytes() == \
        (ROOT / "scenarios" / "arm" / "case1.toml").read_bytes()
    assert "copied" in copied.stdout
    (work / "small.toml").write_text(
        'base = "examples/campaigns/demo_actuator_fault_loop.toml"\nname = "small"\n'
        '[experiment]\nstop = 0.3\n[output]\nfolder = "results/campaigns/small"\n'
        '[design.fixed]\nactuator.activation_1 = "window"\nactuator.t_on_1 = 0.1\n'
        '[design.scenarios.healthy]\nactuator.effect_1 = "none"\n'
        '[design.scenarios.loe_50]\nactuator.effect_1 = "loe"\nactuator.rho_offset_1 = 0.5\n')
    campaign = _ok(_run(installed, work, env, "campaign", "small.toml", "--workers", "0", "--no-progress",
                        "--no-plots"))
    assert "2 runs" in campaign.stdout and (work / "results" / "campaigns" / "small").is_dir()
    validate = _ok(_run(installed, work, env, "validate", "pid_controller"))
    assert validate.stdout.startswith("OK ")

    assert installed.listing() == before  # nothing written under site-packages


def test_installed_wheel_without_a_c_compiler(installed, tmp_path):
    before = installed.listing()
    home, work, reference = tmp_path / "home", tmp_path / "work", tmp_path / "with_compiler"
    work.mkdir()
    reference.mkdir()
    env = _user(installed, home, _no_compiler_path(installed.bin))

    demo = _ok(_run(installed, work, env, "demo", "--no-plots"))
    notes = [line for line in demo.stderr.splitlines() if line.strip()]
    assert len(notes) == 1 and "no C compiler" in notes[0] and "Python loop" in notes[0], demo.stderr
    # the prebuilt FMUs and the Python step loop give the demo of a machine with a compiler byte for byte
    with_compiler = _user(installed, tmp_path / "home2", f"{installed.bin}{os.pathsep}{os.environ.get('PATH', '')}")
    _ok(_run(installed, reference, with_compiler, "demo", "--no-plots"))
    assert (work / "results/demo/results.csv").read_bytes() == (reference / "results/demo/results.csv").read_bytes()

    forced = _run(installed, work, env, "build", "--force", "pid_controller")
    assert forced.returncode == 2 and forced.stdout == ""
    lines = forced.stderr.strip().splitlines()
    assert len(lines) == 1 and "needs a C compiler" in lines[0]
    assert all(word in lines[0] for word in ("cc", "gcc", "clang", "CC"))

    # Python FMUs build too (the wheel's prebuilt fmi2_python binary) and run as the native ones
    python_fmu = _ok(_run(installed, work, env, "build", "--backend", "python", "pid_controller"))
    assert python_fmu.stdout.strip().endswith("pid_controller.fmu")
    for backend in ("python", "native"):
        _ok(_run(installed, work, env, "run", "demo", "--stop", "2", "--no-plots", "--backend", backend,
                 "--out", f"results/{backend}"))
    assert (work / "results/python/results.csv").read_bytes() == (work / "results/native/results.csv").read_bytes()
    assert installed.listing() == before
