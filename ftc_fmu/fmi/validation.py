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
        start = float(experiment.startTime) if experiment and experiment.startTime else 0.0
        stop = float(experiment.stopTime) if experiment and experiment.stopTime else start + 1.0  # FMPy's default
        messages: List[str] = []
        errors: List[str] = []

        def logger(component, instance, status, category, message):
            if message:
                text = message.decode("utf-8", "replace")
                (errors if status >= 3 else messages).append(text)  # fmi2Error, fmi2Fatal first

        result = fmpy.simulate_fmu(str(path), output_interval=step, step_size=step, logger=logger)
        verdict.simulated_steps = len(result) - 1
        import numpy as np

        for name in result.dtype.names[1:]:
            if result[name].dtype.kind == "f" and not np.all(np.isfinite(result[name])):
                verdict.problems.append(f"output {name} is not finite in the default experiment")
        reached = float(result["time"][-1]) if len(result) else start
        # FMPy ends a run quietly when doStep returns fmi2Discard with fmi2Terminated: check the end
        if reached < stop - max(1e-9 * abs(stop), 0.5 * step):
            if not errors and not messages:  # run again with the FMU's logging on, to say why
                fmpy.simulate_fmu(str(path), output_interval=step, step_size=step, logger=logger,
                                  debug_logging=True, stop_time=min(stop, reached + 2 * step))
            cause = f"; FMU log: {(errors or messages)[-1]}" if errors or messages else ""
            verdict.problems.append(f"the default experiment ({start:g} .. {stop:g} s, step {step:g} s, inputs at "
                                    f"their start values) stopped at t = {reached:.9g} s{cause}")
    except Exception as exc:  # report, never a traceback: the verdict says what failed
        verdict.problems.append(f"simulation of the default experiment failed: {type(exc).__name__}: {exc}")
    return verdict
