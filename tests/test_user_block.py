"""The README recipe "Writing a block and its FMU", done exactly as written, outside the repository."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import fmpy
import numpy as np
import pytest

from ftc_fmu.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"


def _recipe_files() -> dict:
    """The files of the recipe, cut out of the README (so the test follows the README)."""
    text = README.read_text()
    section = text[text.index("### Writing a block and its FMU"):]
    section = section[:section.index("\n## ", 1)]
    files = {}
    for block in section.split("```python\n")[1:]:
        code = block[:block.index("```")]
        first = code.splitlines()[0]
        assert first.startswith("# "), first
        files[first[2:].split()[0]] = code
    return files


def _ftc_fmu(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-m", "ftc_fmu.cli", *args], cwd=cwd, capture_output=True, text=True,
                          env=env, timeout=600)


@pytest.fixture(scope="module")
def user_folder(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("my_blocks")
    for name, code in _recipe_files().items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(code)
    return folder


def test_the_recipe_builds_validates_and_runs_in_fmpy_and_a_scenario(user_folder):
    assert set(_recipe_files()) == {"mypackage/__init__.py", "mypackage/gain.py", "gain.py"}
    built = _ftc_fmu("build", "gain.py", cwd=user_folder)
    assert built.returncode == 0, built.stderr
    fmu = user_folder / "gain.fmu"
    assert built.stdout.strip() == str(fmu)
    validated = _ftc_fmu("validate", "gain.fmu", cwd=user_folder)
    assert validated.returncode == 0 and validated.stdout.startswith("OK    gain.fmu: 0 problems"), validated.stdout

    result = fmpy.simulate_fmu(str(fmu), start_values={"k": 3.0, "u": 2.0}, stop_time=0.1, step_size=0.01,
                               output_interval=0.01)
    assert np.all(result["y"] == 6.0)

    scenario = user_folder / "gain_scenario.toml"
    scenario.write_text(textwrap.dedent("""
        [experiment]
        stop = 1.0
        step = 0.01
        [components.source]
        fmu = "signal_source"
        parameters = { shape = "ramp", slope = 1.0 }
        [components.gain]
        fmu = "gain.fmu"
        parameters = { k = -2.0 }
        [[connections]]
        from = "source.y"
        to = "gain.u"
        """))
    ran = _ftc_fmu("run", str(scenario), "--out", "out", "--no-plots", cwd=user_folder)
    assert ran.returncode == 0, ran.stderr
    summary = json.loads((user_folder / "out" / "summary.json").read_text())
    assert summary["status"] == "completed" and "gain" in summary["fmu_code"]
    import csv

    rows = list(csv.DictReader(open(user_folder / "out" / "results.csv")))
    assert float(rows[-1]["gain.y"]) == pytest.approx(-2.0 * float(rows[-1]["source.y"]))


def test_the_user_package_travels_inside_the_fmu(user_folder, tmp_path):
    """FMPy in a process where neither mypackage nor the user's folder is on sys.path."""
    fmu = user_folder / "gain.fmu"
    if not fmu.exists():
        assert _ftc_fmu("build", "gain.py", cwd=user_folder).returncode == 0
    moved = tmp_path / "elsewhere.fmu"
    shutil.copy(fmu, moved)
    code = ("import fmpy, sys; r = fmpy.simulate_fmu(sys.argv[1], start_values={'k': 5.0, 'u': 1.0}, "
            "stop_time=0.02, step_size=0.01, output_interval=0.01); print(r['y'][-1])")
    completed = subprocess.run([sys.executable, "-I", "-c", code, str(moved)], capture_output=True, text=True,
                               cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == "5.0"


def test_a_broken_user_script_is_one_clear_error_without_traceback(tmp_path):
    (tmp_path / "broken.py").write_text("from ftc_fmu.fmi import slave_class\nimport nothere\n")
    completed = _ftc_fmu("build", "broken.py", cwd=tmp_path)
    assert completed.returncode == 2
    assert completed.stderr.strip() == ("ftc-fmu build: error: broken.py: cannot be imported: "
                                        "ModuleNotFoundError: No module named 'nothere'")
    (tmp_path / "no_slave.py").write_text("x = 1\n")
    completed = _ftc_fmu("build", "no_slave.py", cwd=tmp_path)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert "a slave script makes exactly one slave class" in completed.stderr


def test_one_broken_script_in_fmus_does_not_hide_the_others(tmp_path, monkeypatch, capsys):
    import ftc_fmu.fmu.registry as registry

    for name in ("mass_spring_damper", "pid_controller"):
        shutil.copy(registry.SCRIPTS_DIR / f"{name}.py", tmp_path)
    (tmp_path / "aaa_broken.py").write_text("import nothere\n")
    monkeypatch.setattr(registry, "SCRIPTS_DIR", tmp_path)
    assert main(["list"]) == 1
    out, err = capsys.readouterr()
    assert [line.split()[0] for line in out.splitlines()] == ["mass_spring_damper", "pid_controller"]
    assert "aaa_broken.py: cannot be imported: ModuleNotFoundError: No module named 'nothere'" in err
    assert "Traceback" not in err
