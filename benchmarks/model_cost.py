"""Microseconds per doStep of every shipped FMU at its default settings (find the slowest model).

Each FMU is instantiated through the orchestrator's Component (raw ctypes calls), initialized
with its defaults and stepped with its default communication step, inputs at their start values.
The same block stepped directly in Python is timed alongside: the difference is the FMI cost.
With ``--backend both`` the native FMU of each block is timed in the same run.

``--baseline REV`` also times the blocks as they were at git revision REV (loaded from
``git archive`` under another package name, in this process) and prints the ratio
new / baseline: the check that writing a block's math as kernels did not slow it down.

``--baseline-fmus`` (with ``--baseline``) also builds that revision's FMUs with its own
builder and times their doStep beside today's: its Python FMUs (ratio py/old; a revision before
our own FMI binary built pythonfmu FMUs, and its builder needs pythonfmu installed)
with ``--backend python`` or ``both``, its native FMUs (ratio nat/old: today's runtime and math
functions against that revision's) with ``--backend native`` or ``both``. An FMU the revision did
not have is timed without a baseline. The old native FMUs are timed in this process, by the same
code as today's (they load no Python); the old Python FMUs, and today's beside them, in a child
process (see :class:`OldFmuTimer`). After the table: the median, min and max of each ratio over the FMUs, and
the slowest FMU by it.

Timings are CPU time of the timing process by default (``--clock wall``: wall time), the median
of ``--repeats`` interleaved timings (each variant once per round, the order reversed every other
round). A native doStep is ~100 times cheaper than a Python one: ``--native-steps`` times it over
more steps (default ``--steps``).

A check of the harness: ``--baseline HEAD --baseline-fmus`` times today's code against itself
(every ratio should be about 1.00: on a loaded 2-core machine the medians
over the FMUs came out 1.00, single FMUs mostly within 0.95 to 1.10 but a few as far as 0.57 or
1.14: repeat a run before trusting one FMU's ratio).

Usage: python benchmarks/model_cost.py [--steps N] [--native-steps N] [--backend python|native|both]
                                       [--repeats N] [--baseline REV [--baseline-fmus]] [--blocks-only]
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


def fmu_cost(name: str, steps: int, backend: str = "python", path: Optional[Path] = None,
             inputs: Optional[Dict[str, Any]] = None, step: Optional[float] = None) -> tuple:
    """(us per doStep, step s) of a fresh instance of the FMU ``name`` (at ``path``, default: today's
    build of ``backend``) initialized with its defaults, its inputs of these names set to ``inputs``
    first (scalars only), stepped ``steps`` times by ``step`` (default: its default step)."""
    description = FmuDescription(path or ensure_built([name], backend=backend)[0])
    component = Component(name, description)
    own_inputs = set(description.names("input"))
    values = {k: v for k, v in (inputs or {}).items() if k in own_inputs and isinstance(v, (bool, int, float))}
    try:
        component.initialize(0.0, 1e9, values)
        h = step or description.default_step or 1e-3
        do_step, handle = component.raw_do_step, component.handle
        start = CLOCK()
        for k in range(steps):
            if do_step(handle, k * h, h, 1) > 1:
                return float("nan"), h
        return (CLOCK() - start) / steps * 1e6, h
    finally:
        component.close()


#: The process that times the baseline revision's Python FMUs. Those of an older revision are
#: pythonfmu FMUs whose slave scripts import ``ftc_fmu`` from the code they bundle (from 1e30280
#: on, our own binary imports it as ``_ftc_fmu_<hash>.ftc_fmu``): in this process that name is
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
        # the ftc_fmu the slave ran: plain (pythonfmu's FMUs) or inside the FMU's private package
        # (our own binary's loader: _ftc_fmu_<16 hex digits>.ftc_fmu), the one of this FMU's folder
        ran = [getattr(m, "__file__", None) or "" for n, m in list(sys.modules.items())
               if n == "ftc_fmu" or (n.startswith("_ftc_fmu_") and n.endswith(".ftc_fmu"))]
        ran = [f for f in ran if f.startswith(str(extracted[path]))] or ran
        answer = {"us": cost, "h": h, "ftc_fmu": ran[0] if ran else None}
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


def revision_fmus(revision: str) -> set:
    """The FMU names (slave scripts ``fmus/<name>.py``) the project had at git ``revision``."""
    listing = subprocess.run(["git", "ls-tree", "--name-only", f"{revision}:fmus"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout
    return {Path(line).stem for line in listing.split() if line.endswith(".py") and not line.startswith("_")}


#: The child that builds a revision's FMUs with that revision's builders. Its native FMUs get this
#: platform's binary only: the timing needs no win64 DLL, so the cross compiler is hidden from it
#: (``MINGW_COMPILER``, in the module that looks for it: the native builder before the ``backends/``
#: layout, ``fmu/toolchain`` after).
_OLD_BUILD = r"""
import importlib, sys
from pathlib import Path
names, python_out, native_out = {names!r}, {python_out!r}, {native_out!r}
if python_out:
    try:
        from ftc_fmu.backends.python.build import build_fmu
    except ImportError:  # a revision before the backends/ layout
        from ftc_fmu.fmi.build import build_fmu
    for name in names:
        build_fmu(name, Path(python_out))
if native_out:
    try:
        from ftc_fmu.backends.native.build import build_native_fmu
    except ImportError:  # a revision before the backends/ layout
        from ftc_fmu.native.build import build_native_fmu
    for module in ("ftc_fmu.native.build", "ftc_fmu.fmu.toolchain", "ftc_fmu.backends.native.build"):
        try:
            module = importlib.import_module(module)
        except ImportError:
            continue
        if hasattr(module, "MINGW_COMPILER"):
            module.MINGW_COMPILER = "ftc-fmu-timing-needs-no-cross-compiler"
    for name in names:
        build_native_fmu(name, Path(native_out))
"""


def build_baseline_fmus(revision: str, names, out: Path, python: bool = True,
                        native: bool = False) -> Dict[str, Dict[str, Path]]:
    """FMUs of ``names`` built by the project as it was at git ``revision`` (its own builders, in a
    subprocess), for timing them beside today's FMUs: ``{"python": {name: path}, "native": {...}}``
    (Python FMUs if ``python``, native ones if ``native``; names the revision did not have are left out)."""
    names = [name for name in names if name in revision_fmus(revision)]
    # pyproject.toml too: from the packaging layout on, ftc_fmu finds fmus/ beside it only in a
    # folder that has one (ftc_fmu.locations.is_checkout)
    paths = ["ftc_fmu", "fmus"] + ["pyproject.toml"] * (subprocess.run(
        ["git", "cat-file", "-e", f"{revision}:pyproject.toml"], cwd=ROOT, capture_output=True).returncode == 0)
    archive = subprocess.run(["git", "archive", "--format=tar", revision, *paths], cwd=ROOT,
                             capture_output=True, check=True).stdout
    source = out / "source"
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(source)
    folders = {"python": out / "python" if python else None, "native": out / "native" if native else None}
    code = _OLD_BUILD.format(names=list(names), python_out=str(folders["python"] or ""),
                             native_out=str(folders["native"] or ""))
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment["PYTHONPATH"] = str(source)
    completed = subprocess.run([sys.executable, "-c", code], cwd=source, env=environment, capture_output=True,
                               text=True)
    if completed.returncode != 0:
        if "No module named 'pythonfmu'" in completed.stderr:  # revisions before our own FMI binary (1e30280 has it)
            raise SystemExit(f"--baseline-fmus builds the Python FMUs of {revision} with that revision's builder, "
                             f"which needs pythonfmu (not a dependency of today's ftc-fmu): pip install pythonfmu")
        raise SystemExit(f"building the baseline FMUs of {revision} failed:\n{completed.stderr[-2000:]}")
    return {backend: {name: folder / f"{name}.fmu" for name in names} if folder else {}
            for backend, folder in folders.items()}


def baseline_block_class(package: str, fmu_name: str) -> Optional[type]:
    """The block class FMU ``fmu_name``'s slave script names, from the baseline package."""
    imports = re.findall(r"^from ftc_fmu\.([\w.]+) import (\w+)", script_for(fmu_name).read_text(), re.MULTILINE)
    blocks = [(m, c) for m, c in imports if not m.startswith("fmi")]
    if not blocks:
        return None
    try:
        module = importlib.import_module(f"{package}.{blocks[0][0]}")
    except ModuleNotFoundError:  # a block the revision did not have
        return None
    return getattr(module, blocks[0][1], None)


def median_block_cost(block_class: type, steps: int, h: float, repeats: int) -> float:
    return statistics.median(block_cost(block_class, steps, h) for _ in range(repeats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--native-steps", type=int, help="steps of each native FMU timing (default: --steps)")
    parser.add_argument("--backend", choices=("python", "native", "both"), default="python")
    parser.add_argument("--baseline", help="git revision whose blocks are timed alongside (ratio new/baseline)")
    parser.add_argument("--blocks-only", action="store_true", help="time the blocks only, not the FMUs")
    parser.add_argument("--repeats", type=int, default=5, help="timings per variant (median), interleaved")
    parser.add_argument("--baseline-fmus", action="store_true",
                        help="also build the FMUs of --baseline (with that revision's builders: Python FMUs with "
                             "--backend python or both, native ones with native or both) and time them")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="time by this process's CPU time (default) or by the wall clock")
    parser.add_argument("names", nargs="*")
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    args.native_steps = args.native_steps or args.steps
    names = args.names or list(available_scripts())
    baseline = load_baseline(args.baseline) if args.baseline else None
    python = not args.blocks_only and args.backend in ("python", "both")
    native = not args.blocks_only and args.backend in ("native", "both")
    baseline_fmus: Dict[str, Dict[str, Path]] = {"python": {}, "native": {}}
    if args.baseline and args.baseline_fmus and (python or native):
        old_fmus = Path(tempfile.mkdtemp(prefix="ftc_fmu_old_fmus_"))
        atexit.register(shutil.rmtree, old_fmus, True)
        baseline_fmus = build_baseline_fmus(args.baseline, names, old_fmus, python, native)
    columns = [f"{'FMU':30s}", f"{'step s':>8s}"]
    if python:
        columns.append(f"{'python us':>10s}")
        if baseline_fmus["python"]:
            columns += [f"{'old FMU us':>10s}", f"{'py/old':>7s}"]
    if native:
        columns.append(f"{'native us':>10s}")
        if baseline_fmus["native"]:
            columns += [f"{'old nat us':>10s}", f"{'nat/old':>7s}"]
    columns.append(f"{'block us':>9s}")
    if baseline:
        columns += [f"{'baseline us':>11s}", f"{'new/base':>8s}"]
    print(" ".join(columns))
    timer = OldFmuTimer() if baseline_fmus["python"] else None
    ratios: Dict[str, Dict[str, float]] = {"py/old": {}, "nat/old": {}, "new/base": {}}
    try:
        for name in names:
            row, row_ratios = cost_row(name, args, baseline, baseline_fmus, timer)
            print(" ".join(row), flush=True)
            for key, ratio in row_ratios.items():
                ratios[key][name] = ratio
        for note in dict.fromkeys(NOTES):
            print(f"NaN: {note}")
    finally:
        if timer is not None:
            timer.close()
    what = {"py/old": "Python FMU today / at the baseline", "nat/old": "native FMU today / at the baseline",
            "new/base": "block today / at the baseline"}
    for key, by_name in ratios.items():
        print(ratio_summary(f"{key} ({what[key]})", by_name))


def ratio_summary(label: str, by_name: Dict[str, float]) -> str:
    """One line: median, min and max of the ratios ``by_name`` over the FMUs, and the slowest FMU."""
    finite = {name: r for name, r in by_name.items() if r == r}
    if not finite:
        return f"{label}: no FMU timed" if not by_name else f"{label}: every ratio NaN"
    slowest = max(finite, key=finite.get)
    fastest = min(finite, key=finite.get)
    skipped = f"; NaN for {len(by_name) - len(finite)}" if len(finite) < len(by_name) else ""
    return (f"{label}: median {statistics.median(finite.values()):.3f} over {len(finite)} FMUs, "
            f"min {finite[fastest]:.3f} ({fastest}), max {finite[slowest]:.3f} ({slowest}){skipped}")


def _median(costs) -> float:
    """Median of ``costs``; NaN when there are none or one is NaN (a failed doStep)."""
    costs = list(costs)
    if not costs or any(c != c for c in costs):
        return float("nan")
    return statistics.median(costs)


def cost_row(name: str, args, baseline: Optional[str], baseline_fmus: Dict[str, Dict[str, Path]],
             timer: Optional[OldFmuTimer]) -> tuple:
    """(the printed cells of FMU ``name``, its ratios by column name): every variant timed
    ``args.repeats`` times, interleaved (one of each after the other, the order reversed every
    other round), so that a change of the machine's load hits all alike."""
    block_class = load_slave_class(name).block_class
    h = block_class.default_experiment.step_size
    row = [f"{name:30s}", f"{h:8.2g}"]
    python = not args.blocks_only and args.backend in ("python", "both")
    native = not args.blocks_only and args.backend in ("native", "both") and has_kernels(name)
    python_path = ensure_built([name], backend="python")[0] if python else None
    native_path = ensure_built([name], backend="native")[0] if native else None
    old_path = baseline_fmus["python"].get(name) if python else None
    old_native_path = baseline_fmus["native"].get(name) if native else None
    old_class = baseline_block_class(baseline, name) if baseline else None
    inputs = start_inputs(block_class)
    timings = {
        # beside a baseline's Python FMUs, today's are timed by the same child (the same harness:
        # timed in this process instead, today's came out ~5 % faster against themselves)
        "python": python_path and ((lambda: timer.cost(python_path, args.steps, inputs)) if timer is not None
                                   else (lambda: fmu_cost(name, args.steps, path=python_path)[0])),
        "native": native_path and (lambda: fmu_cost(name, args.native_steps, path=native_path, inputs=inputs,
                                                    step=h)[0]),
        "old native": old_native_path and (lambda: fmu_cost(name, args.native_steps, path=old_native_path,
                                                            inputs=inputs, step=h)[0]),
        "old": old_path and (lambda: timer.cost(old_path, args.steps, inputs)),
        "block": lambda: block_cost(block_class, args.steps, h, inputs),
        "base": old_class and (lambda: block_cost(old_class, args.steps, h, inputs)),
    }
    timings = {key: timing for key, timing in timings.items() if timing}
    costs: Dict[str, list] = {key: [] for key in timings}
    for round_ in range(args.repeats):
        for key in (list(timings) if round_ % 2 == 0 else reversed(list(timings))):
            costs[key].append(timings[key]())
    cost = {key: _median(costs.get(key, ())) for key in ("python", "native", "old native", "old", "block", "base")}
    ratios: Dict[str, float] = {}
    if python:
        row.append(f"{cost['python']:10.1f}")
        if baseline_fmus["python"]:
            if old_path:
                ratios["py/old"] = cost["python"] / cost["old"]
                row += [f"{cost['old']:10.1f}", f"{ratios['py/old']:7.2f}"]
            else:  # an FMU the baseline did not have
                row += [f"{'-':>10s}", f"{'-':>7s}"]
    if args.backend in ("native", "both") and not args.blocks_only:  # NaN for a block without kernels
        row.append(f"{cost['native']:10.3f}")
        if baseline_fmus["native"]:
            if old_native_path:
                ratios["nat/old"] = cost["native"] / cost["old native"]
                row += [f"{cost['old native']:10.3f}", f"{ratios['nat/old']:7.3f}"]
            else:
                row += [f"{'-':>10s}", f"{'-':>7s}"]
    row.append(f"{cost['block']:9.2f}")
    if baseline:
        if old_class is not None:
            ratios["new/base"] = cost["block"] / cost["base"]
            row += [f"{cost['base']:11.2f}", f"{ratios['new/base']:8.2f}"]
        else:
            row += [f"{'-':>11s}", f"{'-':>8s}"]
    return row, ratios


if __name__ == "__main__":
    main()
