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

Timings are CPU time of the timing process by default (``--clock wall``: wall time), the median
of ``--repeats`` interleaved timings.

Usage: python benchmarks/model_cost.py [--steps N] [--backend python|native|both] [--repeats N]
                                       [--baseline REV [--baseline-fmus]] [--blocks-only]
                                       [--clock cpu|wall] [NAME ...]
"""

from __future__ import annotations

import argparse
import atexit
import importlib.util
import os
import re
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path
from typing import Any, Dict, Optional

from ftc_fmu.backends.build import ensure_built
from ftc_fmu.fmu.registry import available_scripts, has_kernels, load_slave_class, script_for
from orchestrator.fmu.component import Component
from orchestrator.fmu.description import FmuDescription

ROOT = Path(__file__).resolve().parents[1]
#: The clock of every timing: CPU time of this process (``--clock cpu``, the default: the time
#: slices other processes take on a shared machine do not count) or wall time (``--clock wall``).
CLOCK = time.process_time


def fmu_cost(name: str, steps: int, backend: str = "python", path: Optional[Path] = None) -> tuple:
    description = FmuDescription(path or ensure_built([name], backend=backend)[0])
    component = Component(name, description)
    try:
        component.initialize(0.0, 1e9, {})
        h = description.default_step or 1e-3
        do_step, handle = component.raw_do_step, component.handle
        start = CLOCK()
        for k in range(steps):
            if do_step(handle, k * h, h, 1) > 1:
                return float("nan"), h
        return (CLOCK() - start) / steps * 1e6, h
    finally:
        component.close()


#: The process that times the baseline revision's Python FMUs. Those are pythonfmu FMUs whose
#: slave scripts import ``ftc_fmu`` from the code they bundle: in this process that name is
#: today's package (already imported), whose slave classes pythonfmu's loader does not find
#: ("module 'x' has no attribute ''", fmi2Instantiate fails) -- and had it found them, the old
#: FMU would have run today's code. So they run in a child that never imports today's ftc_fmu
#: (started outside the worktree, so ``''`` on sys.path is not the worktree) and reports which
#: ftc_fmu their slaves ran. One timing per request, on a fresh instance, like :func:`fmu_cost`.
_OLD_FMU_WORKER = r"""
import atexit, ctypes, json, shutil, sys, time
import fmpy
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
log = []
callbacks = fmi2CallbackFunctions()
callbacks.logger = fmi2CallbackLoggerTYPE(lambda c, i, s, cat, m: log.append((s, m)))
callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
extracted = {}
for line in sys.stdin:
    request = json.loads(line)
    path, steps = request["path"], request["steps"]
    try:
        description = fmpy.read_model_description(path)
        if path not in extracted:
            extracted[path] = fmpy.extract(path)
            atexit.register(shutil.rmtree, extracted[path], True)
        fmu = FMU2Slave(guid=description.guid, unzipDirectory=extracted[path],
                        modelIdentifier=description.coSimulation.modelIdentifier, instanceName="old")
        fmu.instantiate(callbacks=callbacks, loggingOn=True)
        fmu.setupExperiment(startTime=0.0, stopTime=1e9)
        fmu.enterInitializationMode()
        variables = {v.name: v for v in description.modelVariables if v.causality == "input"}
        for name, value in request.get("inputs", {}).items():
            variable = variables.get(name)
            if variable is None:
                continue
            if variable.type == "Real":
                fmu.setReal([variable.valueReference], [float(value)])
            elif variable.type == "Boolean":
                fmu.setBoolean([variable.valueReference], [bool(value)])
            elif variable.type in ("Integer", "Enumeration"):
                fmu.setInteger([variable.valueReference], [int(value)])
        fmu.exitInitializationMode()
        experiment = description.defaultExperiment
        h = float(experiment.stepSize) if experiment is not None and experiment.stepSize else 1e-3
        do_step = fmu.dll.fmi2DoStep
        handle = fmu.component
        cost = None
        clock = time.process_time if request.get("clock") == "cpu" else time.perf_counter
        start = clock()
        for k in range(steps):
            if do_step(handle, k * h, h, 1) > 1:
                cost = float("nan")
                break
        if cost is None:
            cost = (clock() - start) / steps * 1e6
        fmu.terminate()
        fmu.freeInstance()
        module = sys.modules.get("ftc_fmu")
        answer = {"us": cost, "h": h, "ftc_fmu": getattr(module, "__file__", None)}
    except Exception as exc:
        answer = {"error": f"{type(exc).__name__}: {exc}; log: {[m for _, m in log[-3:]]}"}
    print(json.dumps(answer), flush=True)
"""


class OldFmuTimer:
    """Times FMUs in a child process that has not imported today's ``ftc_fmu`` (see above)."""

    def __init__(self) -> None:
        import json

        self._json = json
        environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        self._folder = tempfile.mkdtemp(prefix="ftc_fmu_old_worker_")
        self._process = subprocess.Popen([sys.executable, "-c", _OLD_FMU_WORKER], cwd=self._folder,
                                         env=environment, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         text=True)

    def cost(self, path: Path, steps: int, inputs: Optional[Dict[str, Any]] = None) -> float:
        """us per doStep of the FMU at ``path`` (fresh instance, defaults, ``steps`` steps), its
        inputs of these names set to ``inputs`` first (today's start values: the same work)."""
        inputs = {k: v for k, v in (inputs or {}).items() if isinstance(v, (bool, int, float))}
        request = {"path": str(path), "steps": steps, "inputs": inputs,
                   "clock": "cpu" if CLOCK is time.process_time else "wall"}
        self._process.stdin.write(self._json.dumps(request) + "\n")
        self._process.stdin.flush()
        line = self._process.stdout.readline()
        if not line:
            raise SystemExit(f"the process timing the baseline FMUs ended (exit status {self._process.wait()}) "
                             f"while timing {path}")
        answer = self._json.loads(line)
        if "error" in answer:
            raise SystemExit(f"timing the baseline FMU {path} failed: {answer['error']}")
        code = answer.get("ftc_fmu") or ""
        if not code.startswith(str(Path(tempfile.gettempdir()))) or "/resources/" not in code:
            raise SystemExit(f"the baseline FMU {path} ran ftc_fmu from {code or '(nowhere)'}, not from the code it "
                             f"bundles: its timing would not be the baseline's")
        return answer["us"]

    def close(self) -> None:
        try:
            self._process.stdin.close()
            self._process.wait(timeout=30)  # pythonfmu's binary may abort at interpreter exit: ignored
        except Exception:
            self._process.kill()
        shutil.rmtree(self._folder, ignore_errors=True)


def block_cost(block_class: type, steps: int, h: float, inputs: Optional[Dict[str, Any]] = None) -> float:
    """us per ``step`` of a fresh ``block_class()`` at its defaults, ``inputs`` set first (those it
    has: today's start values, so that a baseline block whose start values differed does the same
    work); NaN if the block raises (noted in :data:`NOTES`)."""
    block = block_class()
    for name, value in (inputs or {}).items():
        if hasattr(block, name):
            block.set_input(name, value)
    start = CLOCK()
    try:
        for k in range(steps):
            block.step(k * h, h)
    except Exception as exc:
        NOTES.append(f"{block_class.__module__}.{block_class.__name__} raised at step {k}: "
                     f"{type(exc).__name__}: {str(exc)[:160]}")
        return float("nan")
    return (CLOCK() - start) / steps * 1e6


#: Why a timing is NaN (printed after the table).
NOTES: list = []


def start_inputs(block_class: type) -> Dict[str, Any]:
    """The input values of a fresh ``block_class()`` (its start values), by name."""
    block = block_class()
    return {port.name: getattr(block, port.name) for port in block_class.inputs}


def load_baseline(revision: str) -> str:
    """Extract ``ftc_fmu`` at git ``revision`` and import it as package ``ftc_fmu_baseline``."""
    archive = subprocess.run(["git", "archive", "--format=tar", revision, "ftc_fmu"], cwd=ROOT,
                             capture_output=True, check=True).stdout
    folder = Path(tempfile.mkdtemp(prefix="ftc_fmu_baseline_"))
    atexit.register(shutil.rmtree, folder, True)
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
    if importlib.util.find_spec("pythonfmu") is None:
        raise SystemExit(f"--baseline-fmus builds the Python FMUs of {revision} with that revision's builder, which "
                         f"needs pythonfmu (not a dependency of today's ftc-fmu): pip install pythonfmu")
    archive = subprocess.run(["git", "archive", "--format=tar", revision, "ftc_fmu", "fmus"], cwd=ROOT,
                             capture_output=True, check=True).stdout
    source = out / "source"
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(source)
    code = ("import sys\nfrom pathlib import Path\n"
            "try:\n    from ftc_fmu.backends.python.build import build_fmu\n"
            "except ImportError:  # a revision before the backends/ layout\n    from ftc_fmu.fmi.build import build_fmu\n"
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
    parser.add_argument("--repeats", type=int, default=5, help="timings per variant (median), interleaved")
    parser.add_argument("--baseline-fmus", action="store_true",
                        help="also build the Python FMUs of --baseline (with that revision's builder) and time them")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="time by this process's CPU time (default) or by the wall clock")
    parser.add_argument("names", nargs="*")
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    names = args.names or list(available_scripts())
    baseline = load_baseline(args.baseline) if args.baseline else None
    baseline_fmus: Dict[str, Path] = {}
    if args.baseline and args.baseline_fmus:
        old_fmus = Path(tempfile.mkdtemp(prefix="ftc_fmu_old_fmus_"))
        atexit.register(shutil.rmtree, old_fmus, True)
        baseline_fmus = build_baseline_fmus(args.baseline, names, old_fmus)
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
    timer = OldFmuTimer() if baseline_fmus else None
    try:
        for name in names:
            print(" ".join(cost_row(name, args, baseline, baseline_fmus, timer)), flush=True)
        for note in dict.fromkeys(NOTES):
            print(f"NaN: {note}")
    finally:
        if timer is not None:
            timer.close()


def _median(costs) -> float:
    """Median of ``costs``; NaN when there are none or one is NaN (a failed doStep)."""
    costs = list(costs)
    if not costs or any(c != c for c in costs):
        return float("nan")
    return statistics.median(costs)


def cost_row(name: str, args, baseline: Optional[str], baseline_fmus: Dict[str, Path],
             timer: Optional[OldFmuTimer]) -> list:
    """The printed cells of FMU ``name``: every variant timed ``args.repeats`` times, interleaved
    (one of each after the other), so that a change of the machine's load hits all alike."""
    block_class = load_slave_class(name).block_class
    h = block_class.default_experiment.step_size
    row = [f"{name:30s}", f"{h:8.2g}"]
    python_path = native_path = None
    if not args.blocks_only:
        if args.backend in ("python", "both"):
            python_path = ensure_built([name], backend="python")[0]
        if args.backend in ("native", "both") and has_kernels(name):
            native_path = ensure_built([name], backend="native")[0]
    old_path = baseline_fmus.get(name) if not args.blocks_only else None
    old_class = baseline_block_class(baseline, name) if baseline else None
    inputs = start_inputs(block_class)
    costs: Dict[str, list] = {"python": [], "native": [], "old": [], "block": [], "base": []}
    for _ in range(args.repeats):
        if python_path is not None:
            costs["python"].append(fmu_cost(name, args.steps, path=python_path)[0])
        if native_path is not None:
            costs["native"].append(fmu_cost(name, args.steps, path=native_path)[0])
        if old_path is not None:
            costs["old"].append(timer.cost(old_path, args.steps, inputs))
        costs["block"].append(block_cost(block_class, args.steps, h, inputs))
        if old_class is not None:
            costs["base"].append(block_cost(old_class, args.steps, h, inputs))
    python, native, old, new, base = (_median(costs[k]) for k in ("python", "native", "old", "block", "base"))
    if not args.blocks_only:
        if args.backend in ("python", "both"):
            row.append(f"{python:10.1f}")
        if args.backend in ("native", "both"):
            row.append(f"{native:10.2f}")
        if baseline_fmus:
            row += [f"{old:10.1f}", f"{python / old:7.2f}"]
    row.append(f"{new:9.2f}")
    if baseline:
        row += [f"{base:11.2f}", f"{new / base:8.2f}"]
    return row


if __name__ == "__main__":
    main()
