"""Do the native FMUs give the Python FMUs' results? A scenario run with both, results compared.

``ftc-fmu compare-backends SCENARIO.toml|FOLDER ... [--stop T]`` runs each scenario twice, with
the Python FMUs and with the native FMUs of our blocks (``backend = "python"`` and ``"auto"``:
a block without kernels stays Python), and compares the two ``results.csv`` byte for byte. A
scenario that stops early must stop alike (same time, same message) with the same rows.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence

import numpy as np

from ..errors import SimulationError


@dataclass
class BackendComparison:
    """The outcome of one scenario run with both backends."""

    scenario: Path
    identical: bool
    rows: int
    stop: float
    status: str
    differing: List[str] = field(default_factory=list)
    max_abs_difference: float = 0.0
    max_rel_difference: float = 0.0
    message: str = ""

    def line(self) -> str:
        """One verdict line."""
        verdict = "SAME" if self.identical else "DIFFERENT"
        detail = f"{self.rows} rows to t = {self.stop:g} s, {self.status}"
        if not self.identical:
            detail += (f"; {len(self.differing)} signal(s) differ (max abs {self.max_abs_difference:.3g}, "
                       f"max rel {self.max_rel_difference:.3g}): {', '.join(self.differing[:5])}")
        if self.message:
            detail += f"; {self.message}"
        return f"{verdict:9s} {self.scenario}: {detail}"


def _run(scenario: Path, backend: str, stop: Optional[float], folder: Path) -> tuple:
    from ..sim.scenario import run_scenario

    try:
        result = run_scenario(scenario, out=folder, stop=stop, plots=False, backend=backend)
        status, message, time = "completed", "", result.time[-1] if len(result.time) else math.nan
    except SimulationError as error:
        status, message, time = "failed", str(error), error.time
    csv = folder / "results.csv"
    return (csv.read_bytes() if csv.exists() else b""), status, message, time


def compare_backends(scenario: Path, stop: Optional[float] = None) -> BackendComparison:
    """Run ``scenario`` with the Python and the native FMUs and compare their results.

    Parameters
    ----------
    scenario : Path
        A scenario TOML file.
    stop : float, optional
        Stop time (s) instead of the scenario's.
    """
    with tempfile.TemporaryDirectory(prefix="ftc_fmu_backends_") as temp:
        python = _run(Path(scenario), "python", stop, Path(temp) / "python")
        native = _run(Path(scenario), "auto", stop, Path(temp) / "native")
    python_csv, python_status, python_message, python_time = python
    native_csv, native_status, native_message, native_time = native
    identical = python_csv == native_csv and python_status == native_status
    comparison = BackendComparison(Path(scenario), identical, max(python_csv.count(b"\n") - 1, 0),
                                   float(python_time), python_status,
                                   message=python_message if python_status != "completed" else "")
    if python_status != native_status:
        comparison.message = f"Python run {python_status}, native run {native_status}: {native_message or python_message}"
    if python_csv != native_csv:
        comparison.differing, comparison.max_abs_difference, comparison.max_rel_difference = \
            _differences(python_csv, native_csv)
    return comparison


def _differences(a: bytes, b: bytes) -> tuple:
    """(differing signals, max abs, max rel difference) of two results.csv texts."""
    import io

    def table(text: bytes):
        return np.genfromtxt(io.BytesIO(text), delimiter=",", names=True, dtype=float)

    left, right = table(a), table(b)
    if left.shape != right.shape or left.dtype.names != right.dtype.names:
        return ["(the tables' shapes or columns differ)"], math.inf, math.inf
    differing, abs_max, rel_max = [], 0.0, 0.0
    for name in left.dtype.names:
        x, y = left[name], right[name]
        if x.tobytes() != y.tobytes():
            differing.append(name)
            delta = np.abs(x - y)
            abs_max = max(abs_max, float(np.nanmax(delta)))
            scale = np.maximum(np.abs(x), np.abs(y))
            with np.errstate(invalid="ignore", divide="ignore"):
                rel = np.where(scale > 0, delta / scale, 0.0)
            rel_max = max(rel_max, float(np.nanmax(rel)))
    return differing, abs_max, rel_max


def scenario_files(paths: Iterable[Path]) -> List[Path]:
    """The scenario files named, folders searched recursively (sorted)."""
    files: List[Path] = []
    for path in paths:
        path = Path(path)
        files += sorted(path.rglob("*.toml")) if path.is_dir() else [path]
    return files
