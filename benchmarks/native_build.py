"""Compile time and per-step cost of native FMUs, today's code against a baseline revision.

For each FMU the baseline revision's code (``git archive REV``, run in a child process with
that tree first on ``PYTHONPATH``) and today's code each build the native FMU (what ``ftc-fmu
build --force NAME`` does: generate the C, compile it for this platform, and for Windows when
MinGW-w64 is installed); the CPU time of the build (the child and its compilers) is timed,
interleaved, ``--repeats`` times (median). Then both FMUs' ``doStep`` is timed with
``benchmarks/model_cost.py``'s :func:`fmu_cost` (CPU time, default inputs and step; interleaved,
median of ``--repeats``). Printed:
the lines of each ``model.c`` and the ratios new / baseline.

Usage: python benchmarks/native_build.py [--baseline REV] [--repeats N] [--steps N] [NAME ...]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import zipfile
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FAULT_FMUS = [f"{kind}_fault_{n}" for kind in ("actuator", "sensor") for n in (1, 2, 3, 4)]

_BUILD = r"""
import sys
from pathlib import Path
import ftc_fmu
from ftc_fmu.backends.native.build import build_native_fmu
assert Path(ftc_fmu.__file__).resolve().is_relative_to(Path(sys.argv[1]).resolve()), ftc_fmu.__file__
build_native_fmu(sys.argv[2], Path(sys.argv[3]))
"""


def _load_model_cost():
    spec = importlib.util.spec_from_file_location("model_cost", ROOT / "benchmarks" / "model_cost.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def build_cpu_seconds(tree: Path, name: str, out: Path) -> float:
    """CPU seconds (user + system, the child and its compilers) of building native FMU ``name`` with ``tree``'s code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    environment = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    subprocess.run([sys.executable, "-c", _BUILD, str(tree), name, str(out)], check=True, cwd=tree, env=environment)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def model_c_lines(fmu: Path) -> int:
    with zipfile.ZipFile(fmu) as archive:
        return archive.read("sources/model.c").decode().count("\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=FAULT_FMUS)
    parser.add_argument("--baseline", default="main", help="git revision of the baseline code (default main)")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    model_cost = _load_model_cost()
    with tempfile.TemporaryDirectory(prefix="ftc_native_build_") as temp:
        baseline = Path(temp) / "baseline"
        baseline.mkdir()
        archive = subprocess.run(["git", "archive", args.baseline], cwd=ROOT, check=True, capture_output=True).stdout
        tarfile.open(fileobj=BytesIO(archive)).extractall(baseline)
        trees = {"baseline": baseline, "new": ROOT}
        print(f"baseline {args.baseline}; CPU s per build (median of {args.repeats}); us per doStep (CPU, "
              f"{args.steps} steps)")
        print(f"{'FMU':<20} {'lines old':>9} {'lines new':>9} {'build old':>9} {'build new':>9} {'ratio':>6} "
              f"{'step old':>9} {'step new':>9} {'ratio':>6}")
        totals = {"baseline": 0.0, "new": 0.0}
        for name in args.names:
            seconds = {"baseline": [], "new": []}
            fmus = {}
            for _ in range(args.repeats):
                for label, tree in trees.items():
                    out = Path(temp) / label
                    seconds[label].append(build_cpu_seconds(tree, name, out))
                    fmus[label] = out / f"{name}.fmu"
            build = {label: statistics.median(values) for label, values in seconds.items()}
            for label in totals:
                totals[label] += build[label]
            steps = {label: [] for label in fmus}
            for _ in range(args.repeats):  # interleaved, like the builds
                for label, path in fmus.items():
                    steps[label].append(model_cost.fmu_cost(name, args.steps, "native", path)[0])
            step = {label: statistics.median(values) for label, values in steps.items()}
            lines = {label: model_c_lines(path) for label, path in fmus.items()}
            print(f"{name:<20} {lines['baseline']:>9} {lines['new']:>9} {build['baseline']:>9.2f} {build['new']:>9.2f} "
                  f"{build['new'] / build['baseline']:>6.2f} {step['baseline']:>9.3f} {step['new']:>9.3f} "
                  f"{step['new'] / step['baseline']:>6.2f}")
        print(f"{'total build':<20} {'':>9} {'':>9} {totals['baseline']:>9.2f} {totals['new']:>9.2f} "
              f"{totals['new'] / totals['baseline']:>6.2f}")


if __name__ == "__main__":
    main()
