"""Framework overhead per communication step, against the in-process floor and other masters.

One loop -- reference -> PID controller -> actuator fault (LOE 0.8) -> mass-spring-damper, 10 s
at 1 ms -- run by:

  (a) the same blocks called directly in Python, no FMI (ftc_fmu.core.BlockDiagram): the floor
  (b) our orchestrator (Gauss-Seidel, batched ctypes calls); (b2) and (b3) the same streaming
      every recorded row to results.csv, written at least every 0.2 s of wall time / in 4096-row
      blocks only (their ratio is the cost of the time-based writes)
  (c) a hand-written FMPy loop with one setReal/getReal per variable (what users write today)
  (d) libcosim through libcosimpy (if installed)
  (e) a container FMU of the same loop run by FMPy simulate_fmu (if the container export exists)

Prints the median over repeats of microseconds per macro step (from the difference between a
run of the full horizon and one of a tenth of it, so setup costs cancel) and the ratio to (a),
all measured in this one invocation.  Usage: python benchmarks/overhead.py [--repeats N] [--stop T]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Callable, Dict, Optional

from ftc_fmu.controllers.pid import PID
from ftc_fmu.core import BlockDiagram
from ftc_fmu.faults import ActuatorFault1
from ftc_fmu.fmi.build import ensure_built
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper
from ftc_fmu.sources.signal import SignalSource
from orchestrator import System

STEP = 1e-3
PARAMETERS = {
    "ref": ("signal_source", {"shape": "step", "amplitude": 1.0, "t_start": 1.0}),
    "ctrl": ("pid_controller", {"kp": 20.0, "ki": 10.0, "kd": 2.0, "tf": 0.01}),
    "fault": ("actuator_fault_1", {"effect_1": "loe", "activation_1": "window", "t_on_1": 2.0, "rho_offset_1": 0.8}),
    "plant": ("mass_spring_damper", {"x0": 0.0}),
}
LINKS = [("ref.y", "ctrl.r"), ("plant.x", "ctrl.y"), ("ctrl.u", "fault.u_1"), ("fault.y_1", "plant.f")]


def floor(stop: float) -> None:
    diagram = BlockDiagram()
    diagram.add("ref", SignalSource(**PARAMETERS["ref"][1]))
    diagram.add("ctrl", PID(**PARAMETERS["ctrl"][1]))
    diagram.add("fault", ActuatorFault1(**PARAMETERS["fault"][1]))
    diagram.add("plant", MassSpringDamper(**PARAMETERS["plant"][1]))
    for source, target in LINKS:
        diagram.connect(source, target)
    diagram.run(0.0, stop, STEP)


def orchestrator(stop: float, record_all: bool = False, stream: Optional[Path] = None) -> None:
    system = System(stop=stop, step=STEP)
    if not record_all:  # record what the hand-written loop reads
        system.record = [source for source, _ in LINKS]
    for name, (fmu, parameters) in PARAMETERS.items():
        system.add(name, fmu, parameters=parameters)
    for source, target in LINKS:
        system.connect(source, target)
    system.run(stream_csv=stream)


def streaming(flush_interval: float) -> Callable[[float], None]:
    """(b) streaming every recorded row to a CSV file, rows written at least every
    ``flush_interval`` s of wall time (``inf``: in 4096-row blocks only, the clock never decides)."""
    import tempfile

    from orchestrator import recorder

    folder = Path(tempfile.mkdtemp(prefix="overhead_csv_"))

    def run(stop: float) -> None:
        saved, recorder.FLUSH_INTERVAL = recorder.FLUSH_INTERVAL, flush_interval
        try:
            orchestrator(stop, stream=folder / "results.csv")
        finally:
            recorder.FLUSH_INTERVAL = saved
    return run


TIMED = "(b2) (b) + results.csv, rows out <= 0.2 s"
BLOCKS = "(b3) (b) + results.csv, 4096-row blocks"


def fmpy_loop(stop: float) -> None:
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    paths = dict(zip(PARAMETERS, ensure_built([f for f, _ in PARAMETERS.values()])))
    fmus, vr = {}, {}
    for name, path in paths.items():
        description = fmpy.read_model_description(str(path))
        vr[name] = {v.name: v.valueReference for v in description.modelVariables}
        fmu = FMU2Slave(guid=description.guid, unzipDirectory=fmpy.extract(str(path)),
                        modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        for key, value in PARAMETERS[name][1].items():
            if isinstance(value, str):
                fmu.setString([vr[name][key]], [value])
            else:
                fmu.setReal([vr[name][key]], [float(value)])
        fmu.exitInitializationMode()
        fmus[name] = fmu
    n = int(round(stop / STEP))
    for k in range(n):
        t = k * STEP
        r = fmus["ref"].getReal([vr["ref"]["y"]])[0]
        x = fmus["plant"].getReal([vr["plant"]["x"]])[0]
        fmus["ctrl"].setReal([vr["ctrl"]["r"]], [r])
        fmus["ctrl"].setReal([vr["ctrl"]["y"]], [x])
        u = fmus["ctrl"].getReal([vr["ctrl"]["u"]])[0]
        fmus["fault"].setReal([vr["fault"]["u_1"]], [u])
        uf = fmus["fault"].getReal([vr["fault"]["y_1"]])[0]
        fmus["plant"].setReal([vr["plant"]["f"]], [uf])
        for fmu in fmus.values():
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
    for fmu in fmus.values():
        fmu.terminate()
        fmu.freeInstance()


def _system(stop: float) -> System:
    system = System(stop=stop, step=STEP)
    for name, (fmu, parameters) in PARAMETERS.items():
        system.add(name, fmu, parameters=parameters)
    for source, target in LINKS:
        system.connect(source, target)
    system.record = [source for source, _ in LINKS]
    return system


def libcosim_runner() -> Optional[Callable[[float], None]]:
    from orchestrator.libcosim import libcosim_missing, run_libcosim

    if libcosim_missing():
        return None
    return lambda stop: run_libcosim(_system(stop))


def container_runner() -> Optional[Callable[[float], None]]:
    import tempfile

    import fmpy
    from orchestrator.container import export_container

    folder = Path(tempfile.mkdtemp(prefix="overhead_container_"))
    container = export_container(_system(1.0), folder / "loop.fmu", algorithm="gauss-seidel")
    unzipped = fmpy.extract(str(container))
    return lambda stop: fmpy.simulate_fmu(unzipped, stop_time=stop, step_size=STEP, output_interval=STEP)


def measure(function: Callable[[float], None], stop: float, repeats: int) -> float:
    """Median cost per step (us), from the difference of a long and a short run (setup cancels)."""
    short = stop / 10.0
    function(short)  # warm up: build, extract, import
    costs = []
    for _ in range(repeats):
        start = time.perf_counter()
        function(short)
        middle = time.perf_counter()
        function(stop)
        end = time.perf_counter()
        costs.append(((end - middle) - (middle - start)) / ((stop - short) / STEP) * 1e6)
    return statistics.median(costs)


def paired_ratio(first: Callable[[float], None], second: Callable[[float], None], stop: float,
                 repeats: int) -> float:
    """Median over ``repeats`` of cost(first) / cost(second), the two measured alternately (one
    pair after the other), so that a drift of the machine's load cancels in each ratio."""
    ratios = [measure(first, stop, 1) / measure(second, stop, 1) for _ in range(repeats)]
    return statistics.median(ratios)


def native_chain(stop: float, count: int = 4):
    """Runners for a chain of ``count`` native C FMUs (the test suite's first-order lag):
    the framework's own cost, without pythonfmu's per-call cost on the FMU side."""
    import sys
    import tempfile

    import fmpy
    from fmpy.fmi2 import FMU2Slave

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tests.native_fmu import build_native_lag

    lag = build_native_lag(Path(tempfile.mkdtemp(prefix="overhead_native_")))

    def orchestrated(stop: float) -> None:
        system = System(stop=stop, step=STEP)
        for i in range(count):
            system.add(f"lag{i}", str(lag), start={"u": 1.0} if i == 0 else None)
            if i:
                system.connect(f"lag{i - 1}.y", f"lag{i}.u")
        system.record = [f"lag{i}.y" for i in range(count)]
        system.run()

    def hand_written(stop: float) -> None:
        description = fmpy.read_model_description(str(lag))
        unzipped = fmpy.extract(str(lag))
        fmus = []
        for i in range(count):
            fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped, modelIdentifier="native_lag",
                            instanceName=f"lag{i}")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmus.append(fmu)
        fmus[0].setReal([0], [1.0])
        for k in range(int(round(stop / STEP))):
            for i in range(1, count):
                fmus[i].setReal([0], fmus[i - 1].getReal([1]))
            for fmu in fmus:
                fmu.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        for fmu in fmus:
            fmu.terminate()
            fmu.freeInstance()

    return orchestrated, hand_written


def profile(stop: float) -> None:
    """cProfile of the orchestrator's run loop (setup excluded), sorted by own time."""
    import cProfile
    import pstats

    from orchestrator.master import Master

    system = _system(stop)
    system.validate()
    master = Master(system)
    try:
        master.run()  # warm up
        profiler = cProfile.Profile()
        profiler.enable()
        master.run()
        profiler.disable()
    finally:
        master.close()
    steps = stop / STEP
    stats = pstats.Stats(profiler)
    print(f"(b) under cProfile, {steps:.0f} steps (profiling inflates the times; compare the shares):")
    stats.sort_stats("tottime").print_stats(15)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--stop", type=float, default=10.0)
    parser.add_argument("--profile", action="store_true",
                        help="instead: profile (b) with cProfile and print where the time goes")
    args = parser.parse_args()
    if args.profile:
        profile(args.stop)
        return
    ensure_built([f for f, _ in PARAMETERS.values()])
    runners: Dict[str, Optional[Callable[[float], None]]] = {
        "(a) blocks in Python, no FMI (floor)": floor,
        "(b) ftc-fmu orchestrator": orchestrator,
        "(b') orchestrator recording every output": lambda stop: orchestrator(stop, record_all=True),
        TIMED: streaming(0.2),
        BLOCKS: streaming(float("inf")),
        "(c) hand-written FMPy loop": fmpy_loop,
        "(d) libcosim (libcosimpy)": libcosim_runner(),
        "(e) container FMU + simulate_fmu": container_runner(),
    }
    results = {}
    for label, runner in runners.items():
        results[label] = None if runner is None else measure(runner, args.stop, args.repeats)
    orchestrated, hand_written = native_chain(args.stop)
    native = {"(b) orchestrator": measure(orchestrated, args.stop, args.repeats),
              "(c) hand-written FMPy loop": measure(hand_written, args.stop, args.repeats)}
    base = results["(a) blocks in Python, no FMI (floor)"]
    print(f"loop: ref -> PID -> actuator fault -> mass-spring-damper, {args.stop:g} s at {STEP:g} s, "
          f"median of {args.repeats}")
    print(f"{'runner':40s} {'us/step':>10s} {'ratio to (a)':>13s}")
    for label, value in results.items():
        if value is None:
            print(f"{label:40s} {'n/a':>10s} {'(not available here)':>13s}")
        else:
            print(f"{label:40s} {value:10.1f} {value / base:13.2f}")
    paired = paired_ratio(streaming(0.2), streaming(float("inf")), args.stop, 2 * args.repeats + 1)
    print(f"(b2) / (b3), the cost of writing rows at least every 0.2 s (measured in alternating pairs, median of "
          f"{2 * args.repeats + 1}): {paired:.3f}")
    print("\nthe same comparison on a chain of 4 native C FMUs (no Python inside the FMUs):")
    for label, value in native.items():
        print(f"{label:40s} {value:10.1f} us/step")
    print(f"hand-written FMPy loop / orchestrator: {native['(c) hand-written FMPy loop'] / native['(b) orchestrator']:.2f}")


if __name__ == "__main__":
    main()
