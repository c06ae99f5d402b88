"""The ftc-fmu command line: list, info, build, validate and their errors."""

import subprocess
import sys

from ftc_fmu.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "ftc_fmu.cli", *args], capture_output=True, text=True)


def test_list_shows_every_fmu_with_a_description(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "mass_spring_damper" in out and "Mass-spring-damper" in out
    assert "signal_source" in out


def test_info_prints_variables_with_units(capsys):
    assert main(["info", "mass_spring_damper"]) == 0
    out = capsys.readouterr().out
    assert "parameter  m" in out and "kg" in out
    assert "reads f" in out and "state output" in out


def test_validate_prints_one_verdict_per_fmu_and_exits_zero(built_fmus):
    completed = run_cli("validate", str(built_fmus["pid_controller"]), str(built_fmus["signal_source"]))
    assert completed.returncode == 0, completed.stdout + completed.stderr
    lines = completed.stdout.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("OK") and "0 problems" in line for line in lines)


def test_validate_fails_on_a_broken_fmu(tmp_path, built_fmus):
    broken = tmp_path / "broken.fmu"
    broken.write_bytes(b"not a zip file")
    completed = run_cli("validate", str(built_fmus["signal_source"]), str(broken))
    assert completed.returncode == 1
    assert "FAIL  broken.fmu" in completed.stdout


def test_unknown_fmu_name_gives_a_clear_error():
    completed = run_cli("build", "mass_spring_dampr")
    assert completed.returncode == 2
    assert "unknown FMU 'mass_spring_dampr' (did you mean 'mass_spring_damper'?)" in completed.stderr
    assert "Traceback" not in completed.stderr


def test_build_into_a_chosen_folder(tmp_path):
    completed = run_cli("build", "signal_source", "--out", str(tmp_path))
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "signal_source.fmu").is_file()
