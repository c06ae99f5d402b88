"""Validating built FMUs: FMPy's validator, then a simulation of the default experiment."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Tuple

from .integrity import INTERFACE_NAMES, damaged_members, fmpy_class, lacking_message, missing_functions, needed_functions


@dataclass
class Verdict:
    """The outcome of validating one FMU."""

    path: Path
    problems: List[str] = field(default_factory=list)
    simulated_steps: int = 0
    #: (what was simulated, e.g. "FMI 3.0 co-simulation", steps) per interface of the FMU
    runs: List[Tuple[str, int]] = field(default_factory=list)
    #: True when the file cannot be read as an FMU at all (missing, not a zip, damaged archive
    #: members, unreadable modelDescription.xml, FMI functions missing from the binary): bad
    #: input rather than an FMU that breaks a rule (``ftc-fmu validate`` exits 2 then, not 1)
    unreadable: bool = False

    @property
    def ok(self) -> bool:
        return not self.problems

    def line(self, label: Optional[str] = None) -> str:
        """A one-line verdict for the console, naming the FMU ``label`` (default: its file name)."""
        label = label or self.path.name
        if self.ok:
            runs = ", ".join(f"{steps} steps ({what})" for what, steps in self.runs)
            return f"OK    {label}: 0 problems, simulated {runs or '0 steps'}"
        return f"FAIL  {label}: " + "; ".join(self.problems)


def validate(path: Path, simulate: bool = True) -> Verdict:
    """Run ``fmpy.validation.validate_fmu`` on ``path`` and simulate its default experiment.

    FMI 2.0 and 3.0, co-simulation and Model Exchange (with FMPy's CVode); an FMU with both
    interfaces is simulated through each.

    The simulation uses ``output_interval`` equal to the default step, so FMPy does not coarsen
    the communication step. The default experiment (inputs at their start values) must reach
    its stop time: FMPy itself ends a run without an error when a step is discarded with
    fmi2Terminated, so a run that ends early is reported as a problem, with the FMU's last
    error message.
    """
    import fmpy
    from fmpy.validation import validate_fmu

    path = Path(path)
    verdict = Verdict(path)
    if not path.is_file():
        verdict.problems.append(f"no such file: {path}")
        verdict.unreadable = True
        return verdict
    import zipfile

    if not zipfile.is_zipfile(path):
        verdict.problems.append("not an FMU: the file is not a zip archive")
        verdict.unreadable = True
        return verdict
    damaged = damaged_members(path)
    if damaged:
        verdict.problems.append("a damaged archive: " + "; ".join(damaged))
        verdict.unreadable = True
        return verdict
    try:
        verdict.problems.extend(validate_fmu(str(path)))
    except Exception as exc:  # FMPy raises on some malformed archives instead of reporting
        verdict.problems.append(f"FMPy's validator failed: {type(exc).__name__}: {exc}")
    if verdict.problems or not simulate:
        return verdict
    try:
        description = fmpy.read_model_description(str(path))
    except Exception as exc:
        verdict.problems.append(f"modelDescription.xml cannot be read: {type(exc).__name__}: {exc}")
        verdict.unreadable = True
        return verdict
    version = "3.0" if str(description.fmiVersion).startswith("3") else str(description.fmiVersion)
    interfaces = [(kind, label) for kind, label, element in (
        ("CoSimulation", "co-simulation", description.coSimulation),
        ("ModelExchange", "Model Exchange, CVode", description.modelExchange)) if element is not None]
    if not interfaces:
        verdict.problems.append(f"FMI {version}: neither co-simulation nor Model Exchange (Scheduled Execution is "
                                f"not simulated)")
        return verdict
    for kind, label in interfaces:
        lacking = _lacking_functions(path, description, kind, version)
        if lacking:
            verdict.problems.append(lacking)
            verdict.unreadable = True
            continue
        steps = _simulate(path, description, kind, verdict.problems,
                          f"{label}: " if len(interfaces) > 1 else "")
        if steps is not None:
            verdict.runs.append((f"FMI {version} {label}", steps))
    if verdict.runs:
        verdict.simulated_steps = verdict.runs[0][1]
    return verdict


def _lacking_functions(path: Path, description, kind: str, version: str) -> str:
    """"" if the FMU's binary for this platform exports every FMI function interface ``kind``
    needs (or there is no such binary: FMPy's validator and the simulation say so), else what lacks."""
    import tempfile
    import zipfile

    from fmpy import platform, platform_tuple, sharedLibraryExtension

    major = 3 if version.startswith("3") else 2
    element = description.coSimulation if kind == "CoSimulation" else description.modelExchange
    relative = f"binaries/{platform if major == 2 else platform_tuple}/{element.modelIdentifier}{sharedLibraryExtension}"
    with zipfile.ZipFile(path) as archive:
        if relative not in archive.namelist():
            return ""
        with tempfile.TemporaryDirectory(prefix="ftc_fmu_validate_") as folder:
            library = Path(archive.extract(relative, folder))
            try:
                missing = missing_functions(library, needed_functions(fmpy_class(major, kind), major))
            except OSError as exc:
                return f"its binary {relative} cannot be loaded ({exc})"
    return lacking_message(INTERFACE_NAMES[kind], relative, missing) if missing else ""


def _simulate(path: Path, description, fmi_type: str, problems: List[str], prefix: str):
    """Simulate the default experiment of one interface (``fmi_type``) with FMPy; the number of
    steps, or None after appending the problems (prefixed with ``prefix``)."""
    import fmpy
    import numpy as np

    try:
        experiment = description.defaultExperiment
        step = float(experiment.stepSize) if experiment and experiment.stepSize else 1e-3
        start = float(experiment.startTime) if experiment and experiment.startTime else 0.0
        stop = float(experiment.stopTime) if experiment and experiment.stopTime else start + 1.0  # FMPy's default
        messages: List[str] = []
        errors: List[str] = []

        def logger(*args):  # FMI 2.0: (component, instance, status, category, message); FMI 3.0: (env, status, ...)
            status, message = args[-3], args[-1]
            if message:
                text = message.decode("utf-8", "replace")
                (errors if status >= 3 else messages).append(text)  # fmi2Error, fmi2Fatal first

        options = dict(output_interval=step, step_size=step, logger=logger, fmi_type=fmi_type)
        if fmi_type == "ModelExchange":
            options["record_events"] = False
        result = fmpy.simulate_fmu(str(path), **options)
        found = len(problems)
        for name in result.dtype.names[1:]:
            if result[name].dtype.kind == "f" and not np.all(np.isfinite(result[name])):
                problems.append(f"{prefix}output {name} is not finite in the default experiment")
        reached = float(result["time"][-1]) if len(result) else start
        # FMPy ends a run quietly when doStep returns fmi2Discard with fmi2Terminated: check the end
        if reached < stop - max(1e-9 * abs(stop), 0.5 * step):
            if not errors and not messages:  # run again with the FMU's logging on, to say why
                fmpy.simulate_fmu(str(path), debug_logging=True, stop_time=min(stop, reached + 2 * step), **options)
            cause = f"; FMU log: {(errors or messages)[-1]}" if errors or messages else ""
            problems.append(f"{prefix}the default experiment ({start:g} .. {stop:g} s, step {step:g} s, inputs at "
                            f"their start values) stopped at t = {reached:.9g} s{cause}")
        return len(result) - 1 if len(problems) == found else None
    except Exception as exc:  # report, never a traceback: the verdict says what failed
        problems.append(f"{prefix}simulation of the default experiment failed: {type(exc).__name__}: {exc}")
        return None
