"""Validating built FMUs: FMPy's validator, then a simulation of the default experiment."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import List


@dataclass
class Verdict:
    """The outcome of validating one FMU."""

    path: Path
    problems: List[str] = field(default_factory=list)
    simulated_steps: int = 0

    @property
    def ok(self) -> bool:
        return not self.problems

    def line(self) -> str:
        """A one-line verdict for the console."""
        if self.ok:
            return f"OK    {self.path.name}: 0 problems, simulated {self.simulated_steps} steps"
        return f"FAIL  {self.path.name}: " + "; ".join(self.problems)


def validate(path: Path, simulate: bool = True) -> Verdict:
    """Run ``fmpy.validation.validate_fmu`` on ``path`` and simulate its default experiment.

    The simulation uses ``output_interval`` equal to the default step, so FMPy does not coarsen
    the communication step.
    """
    import fmpy
    from fmpy.validation import validate_fmu

    path = Path(path)
    verdict = Verdict(path)
    if not path.is_file():
        verdict.problems.append(f"no such file: {path}")
        return verdict
    import zipfile

    if not zipfile.is_zipfile(path):
        verdict.problems.append("not an FMU: the file is not a zip archive")
        return verdict
    try:
        verdict.problems.extend(validate_fmu(str(path)))
    except Exception as exc:  # FMPy raises on some malformed archives instead of reporting
        verdict.problems.append(f"FMPy's validator failed: {type(exc).__name__}: {exc}")
    if verdict.problems or not simulate:
        return verdict
    try:
        description = fmpy.read_model_description(str(path))
        experiment = description.defaultExperiment
        step = float(experiment.stepSize) if experiment and experiment.stepSize else 1e-3
        result = fmpy.simulate_fmu(str(path), output_interval=step, step_size=step)
        verdict.simulated_steps = len(result) - 1
        import numpy as np

        for name in result.dtype.names[1:]:
            if result[name].dtype.kind == "f" and not np.all(np.isfinite(result[name])):
                verdict.problems.append(f"output {name} is not finite in the default experiment")
    except Exception as exc:  # report, never a traceback: the verdict says what failed
        verdict.problems.append(f"simulation of the default experiment failed: {type(exc).__name__}: {exc}")
    return verdict
