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


def test_validate_with_both_backends_tells_the_two_fmus_apart(built_fmus, native_fmu):
    """``--backend both`` validates a Python and a native FMU of one name: each line says which."""
    completed = run_cli("validate", "pid_controller", "--backend", "both", "--no-simulate")
    assert completed.returncode == 0, completed.stdout + completed.stderr
    labels = [line.split()[1].rstrip(":") for line in completed.stdout.strip().splitlines()]
    assert labels == ["pid_controller.fmu", "native/pid_controller.fmu"], completed.stdout


def test_validate_fails_on_a_broken_fmu(tmp_path, built_fmus):
    broken = tmp_path / "broken.fmu"
    broken.write_bytes(b"not a zip file")
    completed = run_cli("validate", str(built_fmus["signal_source"]), str(broken))
    assert completed.returncode == 2  # not a readable FMU: bad input (1 is for an FMU that breaks a rule)
    assert "OK    signal_source.fmu" in completed.stdout
    assert "FAIL  broken.fmu: not an FMU: the file is not a zip archive" in completed.stdout


def test_unknown_fmu_name_gives_a_clear_error():
    completed = run_cli("build", "mass_spring_dampr")
    assert completed.returncode == 2
    assert "unknown FMU 'mass_spring_dampr' (did you mean 'mass_spring_damper'?)" in completed.stderr
    assert "Traceback" not in completed.stderr


def test_build_into_a_chosen_folder(tmp_path):
    completed = run_cli("build", "signal_source", "--out", str(tmp_path))
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "native" / "signal_source.fmu").is_file()  # the default backend: native
    completed = run_cli("build", "signal_source", "--out", str(tmp_path), "--backend", "python")
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "signal_source.fmu").is_file()


# ---------------------------------------------------------------------------------------- issue 19 item 10
import json
import re
from importlib.metadata import version

import pytest

from ftc_fmu.cli import range_text

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def test_version():
    completed = run_cli("--version")
    assert completed.returncode == 0 and completed.stdout.strip() == f"ftc-fmu {version('ftc-fmu')}"


def test_list_fits_a_100_column_line(capsys):
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) > 20 and max(len(line) for line in lines) <= 100
    # long descriptions are shortened, not wrapped; each line ends with what the FMU builds as
    assert any("...  [FMI " in line for line in lines)
    assert all(line.endswith("]") for line in lines)


@pytest.mark.parametrize("kind, low, high, text", [
    ("Integer", 0, 2147483647, ">= 0"), ("Integer", 1, 100000, "[1, 100000]"), ("Real", 1e-9, 1e9, "[1e-09, 1e+09]"),
    ("Real", -1e300, 1e300, "any"), ("Real", None, 5.0, "<= 5"), ("Real", 0.0, None, ">= 0"),
    ("Integer", -2147483648, 2147483647, "any"), ("Boolean", None, None, "true or false"), ("String", None, None, ""),
])
def test_ranges_read_as_people_write_them(kind, low, high, text):
    assert range_text(kind, low, high) == text


def test_info_takes_any_fmu_file(tmp_path, built_fmus):
    from .native_fmu import build_native_lag

    lag = build_native_lag(tmp_path)
    completed = run_cli("info", str(lag))
    assert completed.returncode == 0, completed.stderr
    out = completed.stdout
    assert out.startswith("native_lag.fmu: ") and "FMI 2.0 co-simulation" in out and "linux64" in out
    rows = {line.split()[1]: line for line in out.splitlines()[3:] if line.split()}
    assert "[-100, 100]" in rows["K"] and "[1e-06, 1e+06]" in rows["T"] and " s " in rows["T"]
    assert "[2, 4]" in rows["fail_status"] and rows["u"].startswith("input") and "state output" in rows["y"]
    completed = run_cli("info", str(built_fmus["sensor_fault_1"]))
    assert completed.returncode == 0, completed.stderr
    seed = next(line for line in completed.stdout.splitlines() if line.split()[:2] == ["parameter", "seed"])
    assert re.match(r"parameter\s+seed\s+Integer\s+0\s+>= 0\s", seed)  # not [0, 2.14748e+09]
    assert "state output" in completed.stdout or "reads" in completed.stdout
    completed = run_cli("info", str(tmp_path / "missing.fmu"))
    assert completed.returncode == 2 and "does not exist" in completed.stderr


def test_one_spelling_of_no_plots_with_the_old_one_hidden():
    for command in ("run", "run-ssp", "demo", "campaign"):
        help_text = run_cli(command, "--help").stdout
        assert "--no-plots" in help_text, command
        assert "--no-plot " not in help_text and "--no-plot\n" not in help_text and "--no-plot," not in help_text
    from ftc_fmu.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["run", "x.toml", "--no-plot"]).no_plots
    assert parser.parse_args(["campaign", "c.toml", "--no-plot"]).no_plots


def test_campaign_shows_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path):
    campaign = tmp_path / "tiny.toml"
    campaign.write_text(f'base = "{ROOT / "campaigns" / "demo_actuator_fault_loop.toml"}"\n'
                        f'[experiment]\nstop = 0.3\nstep = 0.01\n[design.grid]\n"controller.kp" = [10.0, 20.0]\n')
    completed = run_cli("campaign", str(campaign), "--workers", "0", "--out", str(tmp_path / "out"), "--no-plots")
    assert completed.returncode == 0, completed.stderr
    assert "\r" not in completed.stderr and "run/s" not in completed.stderr and "%|" not in completed.stderr
    assert "2 of 2 runs done: 2 completed, 0 failed" in completed.stdout
    assert not (tmp_path / "out" / "summary.png").exists()


def _lag_scenario(tmp_path) -> "Path":
    from .native_fmu import build_native_lag

    lag = build_native_lag(tmp_path / "fmu")
    path = tmp_path / "lag.toml"
    path.write_text(f'[experiment]\nstop = 0.1\nstep = 0.01\n[components.lag]\nfmu = "{lag}"\nstart = {{ u = 1.0 }}\n'
                    f'parameters = {{ fail_at = 0.05, fail_status = 2 }}\n')
    return path


def test_fmu_logging_prints_the_fmus_own_messages(tmp_path):
    path = _lag_scenario(tmp_path)
    quiet = run_cli("run", str(path), "--out", str(tmp_path / "a"), "--no-plots")
    assert quiet.returncode == 1 and "[fmu lag]" not in quiet.stderr
    loud = run_cli("run", str(path), "--out", str(tmp_path / "b"), "--no-plots", "--fmu-logging")
    assert loud.returncode == 1
    assert "[fmu lag] WARNING: native_lag: injected failure in doStep at t = 0.05 s" in loud.stderr.splitlines()


def test_log_level_shows_what_the_orchestrator_does(tmp_path):
    path = _lag_scenario(tmp_path)
    path.write_text(path.read_text().replace("fail_at = 0.05", "fail_at = 1.0"))
    quiet = run_cli("run", str(path), "--out", str(tmp_path / "a"), "--no-plots")
    assert quiet.returncode == 0 and "INFO" not in quiet.stderr
    loud = run_cli("--log-level", "info", "run", str(path), "--out", str(tmp_path / "b"), "--no-plots")
    assert loud.returncode == 0, loud.stderr
    assert f"ftc-fmu: INFO: orchestrator: running {path}" in loud.stderr
    assert f"ftc-fmu: INFO: orchestrator: writing the outputs of {path} into {tmp_path / 'b'}" in loud.stderr
    debug = run_cli("--log-level", "debug", "run", str(path), "--out", str(tmp_path / "c"), "--no-plots")
    assert "DEBUG: orchestrator: instantiated lag" in debug.stderr
    summary = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert summary["status"] == "completed"
