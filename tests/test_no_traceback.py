"""Issue 17, no traceback, nothing written where it should not be, no temporary folder left.

Every failing command ends in one clear line naming the file and what to do (exit code 2, or 1
for a run or export that started and failed); none leaves a temporary folder behind.
"""

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from orchestrator import ScenarioError, System, load_scenario, run_scenario
from orchestrator.interop.container import export_container
from orchestrator.interop.ssp import FTC_ANNOTATION, NS, export_ssp, import_ssp

from .native_fmu import build_native_lag, with_enumeration

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "demo.toml"
CLI = [sys.executable, "-m", "ftc_fmu.cli"]


@pytest.fixture(scope="module")
def native_lag(tmp_path_factory):
    return build_native_lag(tmp_path_factory.mktemp("native"))


def run_cli(*args, tmpdir=None, cwd=None, module=None):
    env = dict(os.environ)
    if tmpdir is not None:
        env["TMPDIR"] = str(tmpdir)
    command = [sys.executable, "-m", module, *args] if module else [*CLI, *args]
    return subprocess.run(command, capture_output=True, text=True, env=env, cwd=cwd, timeout=600)


def one_line_error(completed, *fragments, code=2):
    """The command failed with ``code`` and one stderr line holding every fragment, no traceback."""
    lines = [line for line in completed.stderr.splitlines() if line.strip()]
    assert completed.returncode == code, completed.stdout + completed.stderr
    assert "Traceback" not in completed.stderr, completed.stderr
    assert len(lines) == 1, completed.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def lag_scenario(folder: Path, fmu: Path, name: str = "lag.toml", extra: str = "") -> Path:
    path = folder / name
    path.write_text(f'[experiment]\nstop = 0.1\nstep = 0.01\n[components.lag]\nfmu = "{fmu}"\n'
                    f'start = {{ u = 1.0 }}\n{extra}')
    return path


# ------------------------------------------------------------------------------------------ item 6
def test_an_output_path_that_is_an_existing_file_or_folder_is_one_clear_line(tmp_path, native_lag):
    scenario = lag_scenario(tmp_path, native_lag)
    a_file = tmp_path / "taken"
    a_file.write_text("not a folder")
    one_line_error(run_cli("run", str(scenario), "--out", str(a_file)),
                   f"output folder {a_file} is an existing file, not a folder: choose another --out")
    one_line_error(run_cli("run", str(scenario), "--out", str(a_file / "sub")),
                   f"output folder {a_file / 'sub'} cannot be created", "choose another --out")
    one_line_error(run_cli("campaign", str(ROOT / "campaigns" / "markov_actuator.toml"), "--out", str(a_file),
                           "--workers", "0"), f"output folder {a_file} is an existing file")
    one_line_error(run_cli("build", "signal_source", "--out", str(a_file)), f"output folder {a_file} is an existing file")
    one_line_error(run_cli("export-ssp", str(scenario), str(tmp_path)),
                   f"output file {tmp_path} is an existing folder: give a file path as OUT")
    one_line_error(run_cli("export-container", str(scenario), str(a_file / "x.fmu")),
                   f"output file {a_file / 'x.fmu'} cannot be created: {a_file} is an existing file, not a folder")
    assert a_file.read_text() == "not a folder"


def _read_only_works(folder: Path) -> bool:
    if not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c",
                            f"mount --bind {folder} {folder} && mount -o remount,bind,ro {folder}"], capture_output=True)
    return probe.returncode == 0


def test_an_output_folder_that_is_not_writable_is_one_clear_line(tmp_path, native_lag):
    """The folder is made read-only by a read-only bind mount in a private namespace (the tests
    run as root here, for whom permission bits do not stop a write)."""
    locked = tmp_path / "locked"
    locked.mkdir()
    if os.geteuid() != 0:
        locked.chmod(0o555)
        prefix = ""
    elif _read_only_works(locked):
        prefix = f"mount --bind {locked} {locked} && mount -o remount,bind,ro {locked} && "
    else:
        pytest.skip("running as root without unprivileged mount namespaces: no way to make a folder read-only")
    scenario = lag_scenario(tmp_path, native_lag)
    commands = {
        "run": ["run", str(scenario), "--out", str(locked / "out")],
        "run-into": ["run", str(scenario), "--out", str(locked)],
        "export-ssp": ["export-ssp", str(scenario), str(locked / "x.ssp")],
        "export-container": ["export-container", str(scenario), str(locked / "x.fmu")],
        "campaign": ["campaign", str(ROOT / "campaigns" / "markov_actuator.toml"), "--out", str(locked / "c"),
                     "--workers", "0"],
        "build": ["build", "signal_source", "--out", str(locked / "fmus")],
    }
    script = prefix + " ; ".join(
        f"{' '.join(CLI)} {' '.join(args)} > {tmp_path}/{name}.out 2> {tmp_path}/{name}.err; "
        f"echo $? > {tmp_path}/{name}.rc" for name, args in commands.items())
    wrapper = ["unshare", "-rm", "sh", "-c", script] if prefix else ["sh", "-c", script]
    subprocess.run(wrapper, check=True, timeout=600)
    for name in commands:
        rc = int((tmp_path / f"{name}.rc").read_text())
        err = (tmp_path / f"{name}.err").read_text()
        lines = [line for line in err.splitlines() if line.strip()]
        assert rc == 2 and "Traceback" not in err and len(lines) == 1, (name, rc, err)
        assert str(locked) in lines[0] and ("Read-only file system" in lines[0] or "Permission denied" in lines[0]), \
            (name, lines[0])
    assert not list(locked.iterdir())


# ------------------------------------------------------------------------------------------ item 7
def _copy_with(source: Path, target: Path, extra=None, corrupt: str = None) -> Path:
    """A copy of the FMU ``source``: stored (uncompressed) members, optionally one more member
    ``extra = (name, data)``, and optionally one byte of member ``corrupt`` flipped (bad CRC)."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_STORED) as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, zin.read(info))
        if extra:
            zout.writestr(zipfile.ZipInfo(extra[0]), extra[1])
    if corrupt:
        with zipfile.ZipFile(target) as archive:
            info = archive.getinfo(corrupt)
        data = bytearray(target.read_bytes())
        start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
        data[start + info.compress_size // 2] ^= 0xFF
        target.write_bytes(bytes(data))
    return target


@pytest.mark.parametrize("case, expected", [
    ("crc", "is a corrupt FMU: member 'binaries/linux64/native_lag.so' cannot be read (Bad CRC-32"),
    ("dotdot", "its member '../escaped.txt' has an absolute path or '..'"),
    ("absolute", "its member '/tmp/escaped.txt' has an absolute path or '..'"),
])
def test_a_corrupt_or_escaping_fmu_is_one_clear_line_and_leaves_no_folder(tmp_path, native_lag, case, expected):
    fmu = tmp_path / f"{case}.fmu"
    if case == "crc":
        _copy_with(native_lag, fmu, corrupt="binaries/linux64/native_lag.so")
    else:
        _copy_with(native_lag, fmu, extra=("../escaped.txt" if case == "dotdot" else "/tmp/escaped.txt", b"x"))
    temp = tmp_path / "temp"
    temp.mkdir()
    completed = run_cli("run", str(lag_scenario(tmp_path, fmu)), "--out", str(tmp_path / "out"), tmpdir=temp)
    one_line_error(completed, str(fmu), expected)
    assert not list(temp.iterdir())
    assert not (tmp_path / "escaped.txt").exists()


# ------------------------------------------------------------------------------------------ item 8
@pytest.fixture(scope="module")
def demo_ssp(tmp_path_factory):
    return export_ssp(DEMO, tmp_path_factory.mktemp("ssp") / "demo.ssp")


def _edited_ssp(ssp: Path, target: Path, edit) -> Path:
    """A copy of ``ssp`` whose SystemStructure.ssd is changed by ``edit(root, scenario_element)``."""
    with zipfile.ZipFile(ssp) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "SystemStructure.ssd":
                root = etree.fromstring(data)
                scenario = root.find(f".//{{{NS['ftc']}}}Scenario")
                edit(root, scenario)
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            zout.writestr(info, data)
    return target


def _json_edit(change):
    def edit(root, scenario):
        extras = json.loads(scenario.text)
        change(extras)
        scenario.text = json.dumps(extras)
    return edit


def _component_rate(value):
    def edit(root, scenario):
        component = root.find(f".//{{{NS['ssd']}}}Component")
        annotations = etree.SubElement(component, f"{{{NS['ssd']}}}Annotations")
        annotation = etree.SubElement(annotations, f"{{{NS['ssc']}}}Annotation", type=FTC_ANNOTATION)
        etree.SubElement(annotation, f"{{{NS['ftc']}}}Component", rate=value)
    return edit


SSP_CASES = [
    ("step", lambda r, s: s.set("step", "fast"), "ftc:Scenario@step: 'fast' is not allowed: expected the base step"),
    ("step-negative", lambda r, s: s.set("step", "-0.001"), "ftc:Scenario@step: '-0.001' is not allowed"),
    ("json", lambda r, s: setattr(s, "text", "{output: "), "ftc:Scenario: the annotation's text is not valid JSON"),
    ("json-list", lambda r, s: setattr(s, "text", "[1, 2]"), "the annotation's text is a JSON list"),
    ("rate", _component_rate("1.5"), "ftc:Component@rate: '1.5' is not allowed: expected an integer >= 1"),
    ("loop-iterations", lambda r, s: s.set("loopMaxIterations", "many"),
     "ftc:Scenario@loopMaxIterations: 'many' is not allowed: expected an integer >= 1"),
    ("loop-tolerance", lambda r, s: s.set("loopTolerance", "nan"), "ftc:Scenario@loopTolerance: 'nan' is not allowed"),
    ("loop-solver", lambda r, s: s.set("loopSolver", "newton"),
     "ftc:Scenario@loopSolver: 'newton' is not allowed: expected one of error, fixed-point"),
    ("algorithm", lambda r, s: s.set("algorithm", "parallel"), "ftc:Scenario@algorithm: 'parallel' is not allowed"),
    ("nonfinite", lambda r, s: s.set("allowNonfinite", "maybe"), "ftc:Scenario@allowNonfinite: 'maybe' is not allowed"),
    ("figure-signal", _json_edit(lambda e: e["figures"][0]["panels"][0].update(signals=["plant.nope"])),
     "figures.tracking.panels[0]: component 'plant' has no variable 'nope'"),
    ("figure-panels", _json_edit(lambda e: e["figures"][0].update(panels="plant.x")),
     "figures[0].panels: panels must be a list"),
    ("figure-signals-type", _json_edit(lambda e: e["figures"][0]["panels"][0].update(signals="plant.x")),
     "figures[0].panels[0].signals: signals must be a list"),
    ("decimation", _json_edit(lambda e: e["output"].update(decimation=0.5)),
     "output.decimation: output.decimation = 0.5 is not allowed"),
    ("metrics", _json_edit(lambda e: e.update(metrics=["rms"])), "metrics must be an object"),
    ("metric-kind", _json_edit(lambda e: e["metrics"]["peak_force"].update(kind="peak")),
     "metrics.peak_force.kind: kind = 'peak' is not allowed"),
]


@pytest.mark.parametrize("name, edit, expected", SSP_CASES, ids=[c[0] for c in SSP_CASES])
def test_bad_values_in_our_ssp_annotation_are_scenario_errors_naming_the_entry(tmp_path, demo_ssp, name, edit,
                                                                              expected):
    ssp = _edited_ssp(demo_ssp, tmp_path / f"{name}.ssp", edit)
    with pytest.raises(ScenarioError) as info:
        system = import_ssp(ssp)
        system.validate()
    assert str(info.value).startswith(str(ssp)) and expected in str(info.value), str(info.value)


def test_a_bad_ssp_annotation_on_the_command_line_is_one_line(tmp_path, demo_ssp):
    ssp = _edited_ssp(demo_ssp, tmp_path / "bad.ssp", lambda r, s: s.set("step", "fast"))
    one_line_error(run_cli("run", str(ssp), "--out", str(tmp_path / "out")), str(ssp), "@step: 'fast' is not allowed")


# ------------------------------------------------------------------------------------------ item 9
@pytest.mark.parametrize("name", ["../outside", "/tmp/absolute", "sub/dir", "", ".hidden", "a\\b"])
def test_a_figure_name_must_be_a_plain_file_name(tmp_path, name):
    text = DEMO.read_text().replace('name = "tracking"', f"name = {json.dumps(name)}")
    scenario = tmp_path / "figures.toml"
    scenario.write_text(text)
    with pytest.raises(ScenarioError, match=r"figures\[0\]\.name: name = .* is not allowed: a figure name is a plain "
                                            r"file name"):
        system = load_scenario(scenario)  # refused when the file is read
        system.base_dir = DEMO.parent
        run_scenario(system, out=tmp_path / "out", stop=0.1)
    system = load_scenario(DEMO)  # and a System built in Python, when it runs
    system.figures[0].name = name
    with pytest.raises(ScenarioError, match=r"figures\[0\]\.name: name = .* is not allowed: a figure name is a plain "
                                            r"file name"):
        run_scenario(system, out=tmp_path / "out", stop=0.1)
    assert not (tmp_path / "out").exists()
    assert not (tmp_path / "outside.png").exists() and not Path("/tmp/absolute.png").exists()


@pytest.mark.parametrize("folder", ["../escaped", "/tmp/ftc_fmu_absolute_out", "results/../../escaped"])
def test_an_imported_ssp_output_folder_must_stay_inside_the_working_directory(tmp_path, demo_ssp, folder,
                                                                              monkeypatch):
    ssp = _edited_ssp(demo_ssp, tmp_path / "folder.ssp", _json_edit(lambda e: e["output"].update(folder=folder)))
    work = tmp_path / "work"
    work.mkdir()
    completed = run_cli("run", str(ssp), "--stop", "0.05", "--no-plots", cwd=work)  # refused before any FMU loads
    one_line_error(completed, f"output folder {folder!r} is not allowed", "inside the working directory",
                   "--out")
    assert not (tmp_path / "escaped").exists() and not Path("/tmp/ftc_fmu_absolute_out").exists()
    # the runs that do load FMUs run in this process (a pythonfmu library in a short-lived child can
    # abort at interpreter exit, see the README)
    monkeypatch.chdir(work)
    result = run_scenario(import_ssp(ssp, stop=0.05), out=work / "chosen", plots=False)
    assert result.info["status"] == "completed"  # with --out the SSP's folder is not used
    inside = _edited_ssp(demo_ssp, tmp_path / "inside.ssp", _json_edit(lambda e: e["output"].update(folder="a/../b")))
    run_scenario(import_ssp(inside, stop=0.05), plots=False)
    assert (work / "b" / "results.csv").is_file()


# ------------------------------------------------------------------------------------------ item 10
def test_no_command_leaves_a_temporary_folder(tmp_path, native_lag, demo_ssp, built_fmus):
    from orchestrator.interop.libcosim import libcosim_missing

    temp = tmp_path / "temp"
    temp.mkdir()
    scenario = lag_scenario(tmp_path, native_lag)
    crc = _copy_with(native_lag, tmp_path / "crc.fmu", corrupt="binaries/linux64/native_lag.so")
    campaign = tmp_path / "campaign.toml"
    campaign.write_text(f'base = "{ROOT / "campaigns" / "demo_actuator_fault_loop.toml"}"\nname = "tiny"\n'
                        f'[experiment]\nstop = 0.05\n[design.seeds]\ncount = 2\nparameters = ["actuator.seed"]\n'
                        f'[metrics]\nrms = {{ kind = "rms", signal = "controller.e" }}\n')
    commands = [
        (0, ["list"]), (0, ["info", "pid_controller"]),
        (0, ["validate", str(built_fmus["signal_source"])]),
        (0, ["run", str(DEMO), "--stop", "0.05", "--out", str(tmp_path / "demo")]),
        (2, ["run", str(DEMO), "--stop", "0.05", "--out", str(tmp_path / "bad"), "--set", "controller.kpp=1"]),
        (2, ["run", str(lag_scenario(tmp_path, crc, "crc.toml")), "--out", str(tmp_path / "crc")]),
        (1, ["run", str(lag_scenario(tmp_path, native_lag, "fails.toml", "parameters = { fail_at = 0.05 }\n")),
             "--out", str(tmp_path / "fails")]),
        (0, ["export-ssp", str(DEMO), str(tmp_path / "demo.ssp")]),
        (0, ["run", str(demo_ssp), "--stop", "0.05", "--out", str(tmp_path / "ssp")]),
        (2, ["run", str(tmp_path / "demo"), "--out", str(tmp_path / "x")]),
        (0, ["export-container", str(scenario), str(tmp_path / "lag.fmu")]),
        (2, ["export-container", str(DEMO), str(tmp_path)]),
        (0, ["campaign", str(campaign), "--workers", "0", "--out", str(tmp_path / "campaign"), "--no-plot"]),
    ]
    for code, args in commands:
        completed = run_cli(*args, tmpdir=temp)
        assert completed.returncode == code, (args, completed.stdout, completed.stderr)
        assert "Traceback" not in completed.stderr, (args, completed.stderr)
        assert not list(temp.iterdir()), (args, list(temp.iterdir()))
    if libcosim_missing():
        return
    for code, args in [(0, [str(demo_ssp), str(tmp_path / "lc.csv"), "--stop", "0.05", "--consistent"]),
                       (1, [str(tmp_path / "crc.toml"), str(tmp_path / "lc2.csv")])]:
        completed = run_cli(*args, tmpdir=temp, module="orchestrator.interop.libcosim")
        assert completed.returncode == code, (args, completed.stderr)
        assert not list(temp.iterdir()), (args, list(temp.iterdir()))


# ------------------------------------------------------------------------------------------ item 11
def test_an_enumeration_with_its_declared_type_goes_into_a_container(tmp_path, native_lag):
    import fmpy

    enum = with_enumeration(native_lag, tmp_path / "enum.fmu", declared_type=True)
    system = System(stop=1.0, step=0.01)
    system.add("lag", str(enum), parameters={"fail_status": 2}, start={"u": 1.0})
    path = export_container(system, tmp_path / "container.fmu", validate=True)
    variable = {v.name: v for v in fmpy.read_model_description(str(path)).modelVariables}["lag.fail_status"]
    assert variable.type == "Enumeration" and [i.value for i in variable.declaredType.items] == ["2", "3", "4"]
    result = fmpy.simulate_fmu(str(path), output=["lag.y", "lag.fail_status"], start_values={"lag.fail_status": 4})
    assert result["lag.fail_status"][-1] == 4 and result["lag.y"][-1] == pytest.approx(2 * (1 - 2.718281828459045 ** -2))


def test_an_enumeration_without_declared_type_is_refused_up_front(tmp_path, native_lag):
    enum = with_enumeration(native_lag, tmp_path / "untyped.fmu", declared_type=False)
    scenario = lag_scenario(tmp_path, enum)
    completed = run_cli("export-container", str(scenario), str(tmp_path / "out.fmu"))
    one_line_error(completed, str(enum), "Enumeration", "'declaredType' is required but missing")
    assert not (tmp_path / "out.fmu").exists()


def test_a_container_that_fails_its_validation_leaves_nothing_at_the_output_path(tmp_path, native_lag, monkeypatch):
    from ftc_fmu.fmu import validation
    from orchestrator.interop.container import ContainerValidationError

    def failing(path, simulate=True):
        verdict = validation.Verdict(Path(path))
        verdict.problems.append("injected problem")
        return verdict

    monkeypatch.setattr(validation, "validate", failing)
    system = System(stop=0.1, step=0.01)
    system.add("lag", str(native_lag), start={"u": 1.0})
    with pytest.raises(ContainerValidationError, match=r"does not validate, so nothing was written to .*: injected"):
        export_container(system, tmp_path / "out.fmu", validate=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == []
