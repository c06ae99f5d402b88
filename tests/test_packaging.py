"""What the distribution ships: py.typed in both packages (PEP 561), the changelog."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_both_packages_ship_py_typed(tmp_path):
    """setuptools' build_py (what a wheel is made of) copies py.typed into ftc_fmu/ and orchestrator/."""
    completed = subprocess.run([sys.executable, "-c", "from setuptools import setup; setup()", "build_py",
                                "--build-lib", str(tmp_path)], cwd=ROOT, capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "ftc_fmu" / "py.typed").is_file() and (tmp_path / "orchestrator" / "py.typed").is_file()
    assert (tmp_path / "orchestrator" / "cli" / "plot.py").is_file() and (tmp_path / "fmus").is_dir()
    assert (tmp_path / "orchestrator" / "sim" / "stepper.c").is_file()  # the compiled step loop's source


def test_changelog_follows_keep_a_changelog():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert text.startswith("# Changelog") and "keepachangelog.com" in text
    assert "## [Unreleased]" in text and "## [0.1.0] - " in text and "### Added" in text
