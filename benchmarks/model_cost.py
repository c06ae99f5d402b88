"""Microseconds per doStep of every shipped FMU at its default settings (find the slowest model).

Each FMU is instantiated through the orchestrator's Component (raw ctypes calls), initialized
with its defaults and stepped with its default communication step, inputs at their start values.
The same block stepped directly in Python is timed alongside: the difference is the FMI cost.
With ``--backend both`` the native FMU of each block is timed in the same run.

``--baseline REV`` also times the blocks as they were at git revision REV (loaded from
``git archive`` under another package name, in this process) and prints the ratio
new / baseline: the check that writing a block's math as kernels did not slow it down.

``--baseline-fmus`` (with ``--baseline``) also builds that revision's Python FMUs with its own
builder (then pythonfmu's) and times their doStep beside today's Python FMUs (ratio py/old).

Usage: python benchmarks/model_cost.py [--steps N] [--backend python|native|both]
                                       [--baseline REV [--baseline-fmus]] [--blocks-only] [NAME ...]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path
from typing import Dict, Optional

from ftc_fmu.fmi.build import available_scripts, ensure_built, has_kernels, load_slave_class, script_for
from orchestrator.component import Component, FmuDescription

ROOT = Path(__file__).resolve().parents[1]


def fmu_cost(name: str, steps: int, backend: str = "python", path: Optional[Path] = None) -> tuple:
    description = FmuDescription(path or ensure_built([name], backend=backend)[0])
    component = Component(name, description)
    try:
        component.initialize(0.0, 1e9, {})
        h = description.default_step or 1e-3
        do_step, handle = component.raw_do_step, component.handle
        start = time.perf_counter()
        for k in range(steps):
            if do_step(handle, k * h, h, 1) > 1:
                return float("nan"), h
        return (time.perf_counter() - start) / steps * 1e6, h
    finally:
        component.close()


def block_cost(block_class: type, steps: int, h: float) -> float:
    block = block_class()
    start = time.perf_counter()
    for k in range(steps):
        block.step(k * h, h)
    return (time.perf_counter() - start) / steps * 1e6


def load_baseline(revision: str) -> str:
    """Extract ``ftc_fmu`` at git ``revision`` and import it as package ``ftc_fmu_baseline``."""
    archive = subprocess.run(["git", "archive", "--format=tar", revision, "ftc_fmu"], cwd=ROOT,
                             capture_output=True, check=True).stdout
    folder = Path(tempfile.mkdtemp(prefix="ftc_fmu_baseline_"))
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(folder)
    name = "ftc_fmu_baseline"
    spec = importlib.util.spec_from_file_location(name, folder / "ftc_fmu" / "__init__.py",
                                                  submodule_search_locations=[str(folder / "ftc_fmu")])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return name


def build_baseline_fmus(revision: str, names, out: Path) -> Dict[str, Path]:
    """Python FMUs of ``names`` built by the project as it was at git ``revision`` (its own
    builder, in a subprocess), for timing them beside today's FMUs."""
    archive = subprocess.run(["git", "archive", "--format=tar", revision, "ftc_fmu", "fmus"], cwd=ROOT,
                             capture_output=True, check=True).stdout
    source = out / "source"
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(source)
    code = ("import sys; from pathlib import Path; from ftc_fmu.fmi.build import build_fmu; "
            f"[build_fmu(n, Path({str(out)!r})) for n in {list(names)!r}]")
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment["PYTHONPATH"] = str(source)
    completed = subprocess.run([sys.executable, "-c", code], cwd=source, env=environment, capture_output=True,
                               text=True)
    if completed.returncode != 0:
        raise SystemExit(f"building the baseline FMUs of {revision} failed:\n{completed.stderr[-2000:]}")
    return {name: out / f"{name}.fmu" for name in names}


def baseline_block_class(package: str, fmu_name: str) -> Optional[type]:
    """The block class FMU ``fmu_name``'s slave script names, from the baseline package."""
    imports = re.findall(r"^from ftc_fmu\.([\w.]+) import (\w+)", script_for(fmu_name).read_text(), re.MULTILINE)
    blocks = [(m, c) for m, c in imports if not m.startswith("fmi")]
    if not blocks:
        return None
    module = importlib.import_module(f"{package}.{blocks[0][0]}")
    return getattr(module, blocks[0][1], None)


def median_block_cost(block_class: type, steps: int, h: float, repeats: int) -> float:
    return statistics.median(block_cost(block_class, steps, h) for _ in range(repeats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--backend", choices=("python", "native", "both"), default="python")
    parser.add_argument("--baseline", help="git revision whose blocks are timed alongside (ratio new/baseline)")
    parser.add_argument("--blocks-only", action="store_true", help="time the blocks only, not the FMUs")
    parser.add_argument("--repeats", type=int, default=5, help="block timings per variant (median)")
    parser.add_argument("--baseline-fmus", action="store_true",
                        help="also build the Python FMUs of --baseline (with that revision's builder) and time them")
    parser.add_argument("names", nargs="*")
    args = parser.parse_args()
    names = args.names or list(available_scripts())
    baseline = load_baseline(args.baseline) if args.baseline else None
    baseline_fmus: Dict[str, Path] = {}
    if args.baseline and args.baseline_fmus:
        baseline_fmus = build_baseline_fmus(args.baseline, names, Path(tempfile.mkdtemp(prefix="ftc_fmu_old_fmus_")))
    columns = [f"{'FMU':30s}", f"{'step s':>8s}"]
    if not args.blocks_only:
        if args.backend in ("python", "both"):
            columns.append(f"{'python us':>10s}")
        if args.backend in ("native", "both"):
            columns.append(f"{'native us':>10s}")
        if baseline_fmus:
            columns += [f"{'old FMU us':>10s}", f"{'py/old':>7s}"]
    columns.append(f"{'block us':>9s}")
    if baseline:
        columns += [f"{'baseline us':>11s}", f"{'new/base':>8s}"]
    print(" ".join(columns))
    for name in names:
        block_class = load_slave_class(name).block_class
        h = block_class.default_experiment.step_size
        row = [f"{name:30s}", f"{h:8.2g}"]
        if not args.blocks_only:
            python_cost = float("nan")
            if args.backend in ("python", "both"):
                python_cost = fmu_cost(name, args.steps, "python")[0]
                row.append(f"{python_cost:10.1f}")
            if args.backend in ("native", "both"):
                cost = fmu_cost(name, args.steps, "native")[0] if has_kernels(name) else float("nan")
                row.append(f"{cost:10.2f}")
            if baseline_fmus:
                old_cost = fmu_cost(name, args.steps, path=baseline_fmus[name])[0]
                row += [f"{old_cost:10.1f}", f"{python_cost / old_cost:7.2f}"]
        old_class = baseline_block_class(baseline, name) if baseline else None
        new_costs, old_costs = [], []
        for _ in range(args.repeats):  # interleaved, so that machine load hits both alike
            new_costs.append(block_cost(block_class, args.steps, h))
            if old_class is not None:
                old_costs.append(block_cost(old_class, args.steps, h))
        new = statistics.median(new_costs)
        row.append(f"{new:9.1f}")
        if baseline:
            old = statistics.median(old_costs) if old_costs else float("nan")
            row += [f"{old:11.1f}", f"{new / old:8.2f}"]
        print(" ".join(row), flush=True)


if __name__ == "__main__":
    main()
