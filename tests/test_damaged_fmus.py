"""Two damaged FMUs as a user's tool chain produces them (issue 25), through every command that reads
an FMU: one line naming the file and what is wrong, never a traceback.

* ``no_me.fmu``: the modelDescription of our Model Exchange FMU with the co-simulation binary (it
  lacks fmi2CompletedIntegratorStep and the other Model Exchange functions);
* ``corrupt.fmu``: our co-simulation FMU re-zipped with deflate and 40 bytes of its binary's
  compressed data damaged (``zlib.error: Error -3 while decompressing data`` before).

``run``, ``run-ssp``, ``info`` and ``validate`` exit with 2 (``validate`` prints its verdict "FAIL"
line; it exits 1 only for a readable FMU that breaks a rule), a campaign records the run as
``load_error`` with the same line.
"""

from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path

import pytest

from ftc_fmu.cli import main as cli_main
from ftc_fmu.backends.build import ensure_built

LACKS = ("its modelDescription.xml declares Model Exchange, but its binary binaries/linux64/mass_spring_damper.so "
         "lacks 10 of the FMI functions Model Exchange needs: fmi2CompletedIntegratorStep, fmi2EnterContinuousTimeMode")
DAMAGED = "member 'binaries/linux64/mass_spring_damper.so' cannot be read (Error -3 while decompressing data"


@pytest.fixture(scope="module")
def damaged(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("damaged")
    (cs,) = ensure_built(["mass_spring_damper"], backend="native")
    (me,) = ensure_built(["mass_spring_damper"], backend="native", interface="me")
    binary = "binaries/linux64/mass_spring_damper.so"
    no_me = folder / "no_me.fmu"
    with zipfile.ZipFile(me) as source, zipfile.ZipFile(cs) as other, zipfile.ZipFile(no_me, "w") as out:
        for info in source.infolist():
            out.writestr(info, other.read(binary) if info.filename == binary else source.read(info))
    deflated = folder / "deflated.fmu"
    with zipfile.ZipFile(cs) as source, zipfile.ZipFile(deflated, "w", compression=zipfile.ZIP_DEFLATED) as out:
        for info in source.infolist():
            out.writestr(info.filename, source.read(info))
    raw = bytearray(deflated.read_bytes())
    with zipfile.ZipFile(deflated) as archive:
        info = archive.getinfo(binary)
        start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    for k in range(start + 100, start + 140):
        raw[k] ^= 0x55
    corrupt = folder / "corrupt.fmu"
    corrupt.write_bytes(bytes(raw))
    scenarios = {}
    for name, path in (("no_me", no_me), ("corrupt", corrupt)):
        scenario = folder / f"{name}.toml"
        scenario.write_text(f'[experiment]\nstart = 0.0\nstop = 0.01\nstep = 0.001\n\n[output]\nfolder = "{folder}/out_{name}"\n\n'
                            f'[components.plant]\nfmu = "{path}"\nstart = {{ f = 0.0 }}\n\n[metrics]\n'
                            f'peak_x = {{ kind = "max_abs", signal = "plant.x" }}\n')
        scenarios[name] = scenario
    return {"no_me": no_me, "corrupt": corrupt, "scenarios": scenarios, "folder": folder}


def _one_error_line(capsys) -> str:
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err + captured.out
    errors = [line for line in captured.err.splitlines() if "error:" in line]
    assert len(errors) == 1, captured.err
    return errors[0]


@pytest.mark.parametrize("case,expected", [("no_me", LACKS), ("corrupt", DAMAGED)])
def test_run_names_the_file_and_what_is_wrong(damaged, capsys, case, expected):
    assert cli_main(["run", str(damaged["scenarios"][case]), "--no-plots"]) == 2
    line = _one_error_line(capsys)
    assert str(damaged[case]) in line and expected in line, line


@pytest.mark.parametrize("case,expected", [("no_me", LACKS), ("corrupt", DAMAGED)])
def test_validate_fails_the_fmu_in_one_line(damaged, capsys, case, expected):
    assert cli_main(["validate", str(damaged[case])]) == 2
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and out[0].startswith(f"FAIL  {case}.fmu: ") and expected in out[0], out


@pytest.mark.parametrize("case,expected", [("no_me", LACKS), ("corrupt", DAMAGED)])
def test_run_ssp_names_the_fmu_and_what_is_wrong(damaged, capsys, case, expected):
    ssp = damaged["folder"] / f"{case}.ssp"
    assert cli_main(["export-ssp", str(damaged["scenarios"][case]), str(ssp)]) == 0
    capsys.readouterr()
    assert cli_main(["run-ssp", str(ssp), "--out", str(damaged["folder"] / f"ssp_{case}"), "--no-plots"]) == 2
    line = _one_error_line(capsys)
    # the .ssp and the FMU's member in it, not the temporary folder it was unpacked into (gone at exit)
    assert f"{ssp}: resources/{case}.fmu" in line and expected in line, line
    assert tempfile.gettempdir() not in line.replace(str(ssp), ""), line


def test_info_of_an_fmu_with_a_damaged_model_description_is_one_line(damaged, capsys, tmp_path):
    raw = bytearray((damaged["folder"] / "deflated.fmu").read_bytes())
    with zipfile.ZipFile(damaged["folder"] / "deflated.fmu") as archive:
        info = archive.getinfo("modelDescription.xml")
        start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    for k in range(start + 50, start + 90):
        raw[k] ^= 0x55
    path = tmp_path / "damaged_description.fmu"
    path.write_bytes(bytes(raw))
    assert cli_main(["info", str(path)]) == 2
    line = _one_error_line(capsys)
    assert str(path) in line or path.name in line
    assert "Error -3 while decompressing data" in line


def test_a_campaign_records_the_load_error_with_the_same_line(damaged, capsys):
    campaign = damaged["folder"] / "campaign.toml"
    campaign.write_text(f'base = "{damaged["scenarios"]["no_me"]}"\nname = "damaged"\n\n[output]\n'
                        f'folder = "{damaged["folder"]}/campaign"\n\n[design.scenarios.one]\nplant.m = 1.0\n')
    cli_main(["campaign", str(campaign)])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    assert "load_error: FmuLoadError: " in captured.out + captured.err
    assert LACKS[:80] in captured.out + captured.err
