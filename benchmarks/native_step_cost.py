"""Nanoseconds per fmi2DoStep of native FMUs built by two revisions (the FMI state machine's cost).

``--before DIR`` and ``--after DIR`` are build folders (``<checkout>/build/fmus/native`` of each
revision); every FMU in both is instantiated with its defaults (inputs at their start values) and
stepped with its default step through raw ctypes calls of ``fmi2DoStep``, the variants timed in
interleaved rounds (which one goes first alternates) (CPU time of this process), medians; prints ns/step of each and the ratio
after/before per FMU and the median ratio.

Usage: python benchmarks/native_step_cost.py --before DIR --after DIR [--steps N] [--repeats N] [NAME ...]
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import sys
import tempfile
import time
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave


def _open(path: Path, folder: str):
    description = fmpy.read_model_description(str(path))
    unzip = fmpy.extract(str(path), unzipdir=folder)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzip,
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="cost")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    step = float(description.defaultExperiment.stepSize) if description.defaultExperiment and \
        description.defaultExperiment.stepSize else 1e-3
    do_step = fmu.dll.fmi2DoStep
    do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    do_step.restype = ctypes.c_int
    return fmu, do_step, step


def _time(handle, steps: int, state: dict) -> float:
    fmu, do_step, h = handle
    component = fmu.component
    t = state["t"]
    started = time.process_time()
    for _ in range(steps):
        if do_step(component, t, h, 1) > 1:
            raise RuntimeError("doStep failed")
        t += h
    elapsed = time.process_time() - started
    state["t"] = t
    return elapsed / steps * 1e9


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, required=True)
    parser.add_argument("--after", type=Path, required=True)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("names", nargs="*")
    args = parser.parse_args(argv)
    names = args.names or sorted(p.stem for p in args.before.glob("*.fmu") if (args.after / p.name).exists())
    ratios = []
    with tempfile.TemporaryDirectory(prefix="step_cost_") as temp:
        for name in names:
            handles, states = {}, {}
            for label, folder in (("before", args.before), ("after", args.after)):
                handles[label] = _open(folder / f"{name}.fmu", tempfile.mkdtemp(dir=temp))
                states[label] = {"t": 0.0}
            times = {"before": [], "after": []}
            for round_ in range(args.repeats):
                for label in (("before", "after") if round_ % 2 == 0 else ("after", "before")):  # alternate who goes first
                    times[label].append(_time(handles[label], args.steps, states[label]))
            before, after = statistics.median(times["before"]), statistics.median(times["after"])
            ratios.append(after / before)
            print(f"{name:32s} before {before:10.1f} ns  after {after:10.1f} ns  after/before {after / before:6.3f}",
                  flush=True)
            for fmu, _, _ in handles.values():
                fmu.terminate()
                fmu.freeInstance()
    print(f"median after/before over {len(ratios)} FMUs: {statistics.median(ratios):.3f} "
          f"(min {min(ratios):.3f}, max {max(ratios):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
