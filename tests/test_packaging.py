"""What the distribution ships: py.typed in both packages (PEP 561), the changelog."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_both_packages_ship_py_typed(tmp_path):
    """setup.py's build_py (what a wheel is made of) copies py.typed into ftc_fmu/ and orchestrator/,
    the package data, and the slave scripts, scenarios and campaigns into ftc_fmu/_data/ (no
    top-level ``fmus`` package); FTC_FMU_PREBUILT=0 leaves out the prebuilt FMUs (that build is
    tests/test_wheel_install.py's)."""
    env = dict(os.environ, FTC_FMU_PREBUILT="0")
    completed = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(tmp_path)],
                               cwd=ROOT, capture_output=True, text=True, env=env)
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "ftc_fmu" / "py.typed").is_file() and (tmp_path / "orchestrator" / "py.typed").is_file()
    assert (tmp_path / "orchestrator" / "cli" / "plot.py").is_file()
    assert not (tmp_path / "fmus").exists()
    data = tmp_path / "ftc_fmu" / "_data"
    assert (data / "fmus" / "mass_spring_damper.py").is_file() and (data / "scenarios" / "demo.toml").is_file()
    assert (data / "campaigns").is_dir() and not (data / "prebuilt").exists()
    assert (tmp_path / "orchestrator" / "sim" / "stepper.c").is_file()  # the compiled step loop's source
    assert (tmp_path / "orchestrator" / "campaign" / "templates" / "campaign_report.html.j2").is_file()


def test_changelog_follows_keep_a_changelog():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert text.startswith("# Changelog") and "keepachangelog.com" in text
    assert "## [Unreleased]" in text and "## [0.1.0] - " in text and "### Added" in text
