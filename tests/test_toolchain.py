"""The C compiler is found as a user's build environment names it: ``$CC`` may be a command with
words (``CC="ccache gcc"``, ``CC="gcc -m64"``), split as a shell splits it; a ``$CC`` that is not
on ``PATH`` is a clear error naming it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from ftc_fmu.core.libm import find_c_compiler
from ftc_fmu.fmu.toolchain import ToolchainError, find_compiler

REPO = Path(__file__).resolve().parents[1]
GCC = shutil.which("gcc")

pytestmark = pytest.mark.skipif(GCC is None or shutil.which("env") is None, reason="needs gcc and env on PATH")


def test_cc_with_words_is_split_and_its_first_word_looked_up(monkeypatch):
    monkeypatch.setenv("CC", "env  gcc -m64")
    assert find_compiler() == [shutil.which("env"), "gcc", "-m64"]
    assert find_c_compiler() == find_compiler()


def test_a_cc_that_is_not_on_path_is_an_error_naming_it(monkeypatch):
    monkeypatch.setenv("CC", "no-such-cc --flag")
    assert find_c_compiler() is None
    with pytest.raises(ToolchainError, match=r"looked for CC='no-such-cc --flag'"):
        find_compiler()


def test_a_native_fmu_builds_with_a_wrapped_compiler_to_the_same_bytes(tmp_path, native_fmu):
    """``CC="env gcc"`` (a wrapper in front of the compiler, as ccache is) builds the same FMU,
    byte for byte, as the compiler found on ``PATH`` by the suite's build."""
    environment = {**os.environ, "CC": f"env {GCC}"}
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "build", "pid_controller", "--backend", "native",
                                "--force", "--out", str(tmp_path)], capture_output=True, text=True, cwd=REPO,
                               env=environment, timeout=600)
    assert completed.returncode == 0, completed.stderr[-2000:]
    with zipfile.ZipFile(tmp_path / "native" / "pid_controller.fmu") as wrapped, \
            zipfile.ZipFile(native_fmu("pid_controller")) as plain:
        linux = [n for n in plain.namelist() if n.startswith("binaries/linux64/")]
        assert linux and all(wrapped.read(n) == plain.read(n) for n in linux)
