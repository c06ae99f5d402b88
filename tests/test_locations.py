"""Where ftc-fmu finds its files and builds (ftc_fmu.locations) in a checkout, the packaged scenario
names of ``ftc-fmu run``/``campaign``, ``ftc-fmu scenarios list|copy``, the prebuilt-FMU copy, and
the version in one place. The installed wheel itself: tests/test_wheel_install.py."""

from __future__ import annotations

import re
import subprocess
import sys
from importlib.metadata import version as distribution_version
from pathlib import Path

import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

import ftc_fmu
from ftc_fmu import locations
from ftc_fmu.core.errors import UnknownNameError

ROOT = Path(__file__).resolve().parents[1]
#: The showcase campaigns (campaigns/showcase/), shipped by name with their folder.
SHOWCASE = {"showcase/halfcar_active_vs_passive", "showcase/pendulum_bsmc_vs_abaftc", "showcase/agv_ppc_ftc_vs_cbc"}


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ftc_fmu.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def test_a_checkout_reads_its_own_folders_and_builds_into_build_fmus(monkeypatch):
    monkeypatch.delenv("FTC_FMU_BUILD_DIR", raising=False)
    assert locations.is_checkout() and locations.project_dir() == ROOT
    assert locations.scripts_dir() == ROOT / "fmus"
    assert locations.scenarios_dir() == ROOT / "scenarios" and locations.campaigns_dir() == ROOT / "campaigns"
    assert locations.build_dir() == ROOT / "build" / "fmus"
    monkeypatch.setenv("FTC_FMU_BUILD_DIR", "/somewhere/else")
    assert locations.build_dir() == Path("/somewhere/else")
    assert locations.prebuilt_fmu(Path("native/pid_controller.fmu")) is None  # a checkout has no prebuilt FMUs


def test_an_installed_package_builds_into_the_per_user_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("FTC_FMU_BUILD_DIR", raising=False)
    monkeypatch.delenv("FTC_FMU_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setattr(locations, "is_checkout", lambda: False)
    assert locations.cache_dir() == tmp_path / "xdg" / "ftc-fmu"  # platformdirs' user cache on Linux
    assert locations.build_dir() == tmp_path / "xdg" / "ftc-fmu" / "fmus" / ftc_fmu.__version__
    monkeypatch.setenv("FTC_FMU_CACHE", str(tmp_path / "mine"))
    assert locations.build_dir() == tmp_path / "mine" / "fmus" / ftc_fmu.__version__
    assert locations.scripts_dir() == locations.DATA_DIR / "fmus"


def test_a_prebuilt_fmu_is_copied_whole_into_the_build_folder(monkeypatch, tmp_path):
    prebuilt = tmp_path / "prebuilt"
    (prebuilt / "native").mkdir(parents=True)
    (prebuilt / "native" / "pid_controller.fmu").write_bytes(b"PK fake archive")
    monkeypatch.setattr(locations, "PREBUILT_DIR", prebuilt)
    build = tmp_path / "build"
    assert locations.copy_prebuilt(build / "native" / "pid_controller.fmu", build)
    assert (build / "native" / "pid_controller.fmu").read_bytes() == b"PK fake archive"
    assert sorted(p.name for p in (build / "native").iterdir()) == ["pid_controller.fmu"]  # no staged leftovers
    assert not locations.copy_prebuilt(build / "pid_controller.fmu", build)  # the Python FMU is not prebuilt
    assert not locations.copy_prebuilt(tmp_path / "elsewhere" / "native" / "pid_controller.fmu", build)


def test_scenario_and_campaign_names_resolve_to_the_packaged_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    case1 = ROOT / "scenarios" / "arm" / "case1.toml"
    for text in ("arm/case1", "arm/case1.toml", "scenarios/arm/case1.toml"):
        assert locations.resolve_scenario(text) == case1
    assert locations.resolve_scenario("demo") == ROOT / "scenarios" / "demo.toml"
    (tmp_path / "arm").mkdir()
    (tmp_path / "arm" / "case1.toml").write_text("# mine\n")
    assert locations.resolve_scenario("arm/case1.toml") == Path("arm/case1.toml")  # a file path comes first
    assert locations.resolve_scenario("missing.toml") == Path("missing.toml")  # the caller says it does not exist
    with pytest.raises(UnknownNameError, match=r"'arm/casex' is neither a file nor .*did you mean 'arm/case"):
        locations.resolve_scenario("arm/casex")
    assert locations.resolve_campaign("pid_gains_lhs") == ROOT / "campaigns" / "pid_gains_lhs.toml"
    assert locations.resolve_campaign("campaigns/markov_actuator.toml") == ROOT / "campaigns" / "markov_actuator.toml"
    # the base scenario the campaigns share is a scenario file, not a campaign
    assert set(locations.packaged_campaigns()) == {"markov_actuator", "pid_gains_lhs"} | SHOWCASE
    scenarios = locations.packaged_scenarios()
    assert set(scenarios) == {p.relative_to(ROOT / "scenarios").with_suffix("").as_posix()
                              for p in (ROOT / "scenarios").rglob("*.toml")}


def test_scenarios_copy_copies_every_file_and_overwrites_nothing(tmp_path):
    completed = run_cli("scenarios", "copy", str(tmp_path / "mine"))
    assert completed.returncode == 0, completed.stderr
    for folder in ("scenarios", "campaigns"):
        sources = sorted(p.relative_to(ROOT / folder) for p in (ROOT / folder).rglob("*")
                         if p.is_file() and "__pycache__" not in p.parts)
        copies = sorted(p.relative_to(tmp_path / "mine" / folder) for p in (tmp_path / "mine" / folder).rglob("*")
                        if p.is_file())
        assert copies == sources
        assert all((tmp_path / "mine" / folder / p).read_bytes() == (ROOT / folder / p).read_bytes() for p in sources)
    (tmp_path / "mine" / "scenarios" / "demo.toml").write_text("# edited\n")
    again = run_cli("scenarios", "copy", str(tmp_path / "mine"))
    assert again.returncode == 2 and "exist already" in again.stderr and "nothing was copied" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1
    assert (tmp_path / "mine" / "scenarios" / "demo.toml").read_text() == "# edited\n"


def test_scenarios_list_names_each_system_s_scenarios_and_the_campaigns():
    completed = run_cli("scenarios", "list")
    assert completed.returncode == 0, completed.stderr
    names = [line.split()[0] for line in completed.stdout.splitlines() if line.startswith("  ")]
    assert set(names) == set(locations.packaged_scenarios()) | {"markov_actuator", "pid_gains_lhs"} | SHOWCASE
    only_arm = run_cli("scenarios", "list", "arm")
    assert {line.split()[0] for line in only_arm.stdout.splitlines() if line.startswith("  ")} == \
        {n for n in locations.packaged_scenarios() if n.startswith("arm/")}
    unknown = run_cli("scenarios", "list", "boat")
    assert unknown.returncode == 2 and "no scenario folder 'boat'" in unknown.stderr
    assert "expected one of agv, arm, detection, faults, halfcar, hosys, mimo" in unknown.stderr


def test_the_version_is_written_in_one_place():
    assert ftc_fmu.__version__ == distribution_version("ftc-fmu")  # the metadata reads ftc_fmu.__version__
    completed = run_cli("--version")
    assert completed.stdout.strip() == f"ftc-fmu {ftc_fmu.__version__}"
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    released = [h for h in re.findall(r"^## \[([^\]]+)\]", changelog, flags=re.MULTILINE) if h != "Unreleased"]
    assert released[0] == ftc_fmu.__version__  # the newest release of the changelog is this version
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in pyproject["project"] and "version" in pyproject["project"]["dynamic"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "ftc_fmu.__version__"}
