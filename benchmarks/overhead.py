"""Framework overhead per communication step, on Python and native FMUs, against the in-process
floor and other masters.

One loop -- reference -> PID controller -> actuator fault (LOE 0.8) -> mass-spring-damper, 10 s
at 1 ms -- run by:

  (a) the same blocks called directly in Python, no FMI (ftc_fmu.core.BlockDiagram): the floor
  (b) our orchestrator (Gauss-Seidel, batched ctypes calls); (b') recording every output; (b2)
      and (b3) streaming every recorded row to results.csv, written at least every 0.2 s of wall
      time / in 4096-row blocks only (their ratio is the cost of the time-based writes)
  (c) a hand-written FMPy loop (FMU2Slave: per step and component one setReal of its inputs,
      one getReal per output read, one doStep; value references and lists precomputed)
  (d) libcosim through libcosimpy (if installed)
  (e) a container FMU of the same loop run by FMPy simulate_fmu (if the container export works)

(b)-(e) each run the loop on the Python FMUs (``--backend python``: the blocks' Python code
inside our Python-FMU binary) and on the native FMUs (the blocks' kernels compiled to C), printed
side by side; (b") is (b) with the master's generated Python loop instead of its compiled one
(what runs where no C compiler is). Every variant is timed once per round, the rounds
interleaved (a change of the machine's load hits all alike); the table gives the median over
rounds of microseconds per macro step and the ratios are medians of the per-round ratios. Each
variant is timed without its setup and teardown: (b) from its first progress call to its last
(after the recorder's close), (c) around its for loop, (d) around libcosim's
``execution.step``, (e) between FMPy's first and last ``step_finished`` call; (a) from the
difference between a run of the full horizon and one of a tenth of it.

The breakdown at the end splits (b)'s step into the work inside the FMUs, the FMI calls
themselves (as many calls that have nothing to do), the C loop with its finite test and row, and
the Python per chunk (driver, recorder), by timing the orchestrator's own code with parts left
out; and the same for the Python loop (where the calls go through ctypes one by one).

Usage: python benchmarks/overhead.py [--repeats N] [--stop T] [--clock cpu|wall] [--profile python|native]
"""

from __future__ import annotations

import argparse
import atexit
import shutil
import statistics
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple

from ftc_fmu.controllers.pid import PID
from ftc_fmu.core import BlockDiagram
from ftc_fmu.faults import ActuatorFault1
from ftc_fmu.backends.build import ensure_built
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper
from ftc_fmu.sources.signal import SignalSource
from orchestrator import System

STEP = 1e-3
#: The clock of every timing: this process's CPU time (``--clock cpu``, the default: the time
#: slices other processes take on a shared machine do not count; libcosim's worker threads do)
#: or the wall clock (``--clock wall``).
CLOCK = time.process_time
BACKENDS = ("python", "native")
PARAMETERS = {
    "ref": ("signal_source", {"shape": "step", "amplitude": 1.0, "t_start": 1.0}),
    "ctrl": ("pid_controller", {"kp": 20.0, "ki": 10.0, "kd": 2.0, "tf": 0.01}),
    "fault": ("actuator_fault_1", {"effect_1": "loe", "activation_1": "window", "t_on_1": 2.0, "rho_offset_1": 0.8}),
    "plant": ("mass_spring_damper", {"x0": 0.0}),
}
LINKS = [("ref.y", "ctrl.r"), ("plant.x", "ctrl.y"), ("ctrl.u", "fault.u_1"), ("fault.y_1", "plant.f")]

#: A variant: run the loop for ``stop`` s, return its cost in us per step.
Runner = Callable[[float], float]


def _extract(path) -> str:
    """``fmpy.extract`` of ``path`` into a temporary folder removed when the script ends."""
    import fmpy

    folder = fmpy.extract(str(path))
    atexit.register(shutil.rmtree, folder, True)
    return folder


def floor(stop: float) -> None:
    diagram = BlockDiagram()
    diagram.add("ref", SignalSource(**PARAMETERS["ref"][1]))
    diagram.add("ctrl", PID(**PARAMETERS["ctrl"][1]))
    diagram.add("fault", ActuatorFault1(**PARAMETERS["fault"][1]))
    diagram.add("plant", MassSpringDamper(**PARAMETERS["plant"][1]))
    for source, target in LINKS:
        diagram.connect(source, target)
    diagram.run(0.0, stop, STEP)


def _system(stop: float, backend: str, record_all: bool = False) -> System:
    system = System(stop=stop, step=STEP, backend=backend)
    for name, (fmu, parameters) in PARAMETERS.items():
        system.add(name, fmu, parameters=parameters)
    for source, target in LINKS:
        system.connect(source, target)
    if not record_all:  # record what the hand-written loop reads
        system.record = [source for source, _ in LINKS]
    return system


class SteadyClock:
    """The orchestrator's ``progress`` callback as a clock: the time from its first call (after
    step 0) to its last one (after the last step and the recorder's close, which writes the rows
    still pending), per step: the loop's cost with all of its recording, setup and teardown of the
    FMUs left out."""

    def __init__(self) -> None:
        self.marks: List[Tuple[int, float]] = []

    def __call__(self, k: int, n: int) -> None:
        self.marks.append((k, CLOCK()))

    def per_step(self) -> float:
        if len(self.marks) < 2:
            return float("nan")
        (k0, t0), (k1, t1) = self.marks[0], self.marks[-1]
        return (t1 - t0) / (k1 - k0) * 1e6


def orchestrator(backend: str, record_all: bool = False, python_loop: bool = False) -> Runner:
    """(b) on ``backend``; ``python_loop``: with the master's generated Python loop instead of the
    compiled one (``FTC_FMU_STEPPER=python``)."""
    import os

    def run(stop: float) -> float:
        clock = SteadyClock()
        saved = os.environ.get("FTC_FMU_STEPPER")
        if python_loop:
            os.environ["FTC_FMU_STEPPER"] = "python"
        try:
            _system(stop, backend, record_all).run(progress=clock)
        finally:
            if python_loop:
                if saved is None:
                    del os.environ["FTC_FMU_STEPPER"]
                else:
                    os.environ["FTC_FMU_STEPPER"] = saved
        return clock.per_step()
    return run


def streaming(backend: str, flush_interval: float) -> Runner:
    """(b) streaming every recorded row to a CSV file, rows written at least every
    ``flush_interval`` s of wall time (``inf``: in 4096-row blocks only, the clock never decides)."""
    import tempfile

    from orchestrator.sim import recorder

    folder = Path(tempfile.mkdtemp(prefix="overhead_csv_"))

    def run(stop: float) -> float:
        saved, recorder.FLUSH_INTERVAL = recorder.FLUSH_INTERVAL, flush_interval
        clock = SteadyClock()
        try:
            _system(stop, backend).run(stream_csv=folder / "results.csv", progress=clock)
        finally:
            recorder.FLUSH_INTERVAL = saved
        return clock.per_step()
    return run


def fmpy_loop(backend: str) -> Runner:
    """(c) the loop a user writes with FMPy's FMU2Slave: value references and the lists passed
    to FMPy resolved before the loop, per step one setReal of each component's inputs, one
    getReal per output read, one doStep per component."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    paths = dict(zip(PARAMETERS, ensure_built([f for f, _ in PARAMETERS.values()], backend=backend)))
    descriptions = {name: fmpy.read_model_description(str(path)) for name, path in paths.items()}
    unzipped = {name: _extract(path) for name, path in paths.items()}

    def run(stop: float) -> float:
        fmus, vr = {}, {}
        for name, description in descriptions.items():
            vr[name] = {v.name: v.valueReference for v in description.modelVariables}
            fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped[name],
                            modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            for key, value in PARAMETERS[name][1].items():
                if isinstance(value, str):
                    fmu.setString([vr[name][key]], [value])
                else:
                    fmu.setReal([vr[name][key]], [float(value)])
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmus[name] = fmu
        ref, ctrl, fault, plant = fmus["ref"], fmus["ctrl"], fmus["fault"], fmus["plant"]
        ref_y, plant_x, ctrl_u, fault_y = ([vr[c][v]] for c, v in (("ref", "y"), ("plant", "x"), ("ctrl", "u"),
                                                                   ("fault", "y_1")))
        ctrl_in, fault_in, plant_in = [vr["ctrl"]["r"], vr["ctrl"]["y"]], [vr["fault"]["u_1"]], [vr["plant"]["f"]]
        everyone = list(fmus.values())
        n = int(round(stop / STEP))
        start = CLOCK()
        for k in range(n):
            t = k * STEP
            r = ref.getReal(ref_y)[0]
            x = plant.getReal(plant_x)[0]
            ctrl.setReal(ctrl_in, [r, x])
            u = ctrl.getReal(ctrl_u)[0]
            fault.setReal(fault_in, [u])
            uf = fault.getReal(fault_y)[0]
            plant.setReal(plant_in, [uf])
            for fmu in everyone:
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        per_step = (CLOCK() - start) / n * 1e6
        for fmu in everyone:
            fmu.terminate()
            fmu.freeInstance()
        return per_step
    return run


def libcosim_runner(backend: str) -> Optional[Runner]:
    from orchestrator.interop.libcosim import libcosim_missing, run_libcosim

    if libcosim_missing():
        return None
    from libcosimpy.CosimExecution import CosimExecution

    def run(stop: float) -> float:
        """libcosim's own stepping (``execution.step(n)``, its observer recording the same
        signals), timed around that call: setup and the result's conversion left out."""
        timings = []
        original = CosimExecution.step

        def step(self, *args, **kwargs):
            start = CLOCK()
            try:
                return original(self, *args, **kwargs)
            finally:
                timings.append(CLOCK() - start)
        CosimExecution.step = step
        try:
            run_libcosim(_system(stop, backend))
        finally:
            CosimExecution.step = original
        return sum(timings) / int(round(stop / STEP)) * 1e6
    return run


def container_runner(backend: str) -> Optional[Runner]:
    import tempfile

    import fmpy
    from orchestrator.interop.container import export_container

    folder = Path(tempfile.mkdtemp(prefix="overhead_container_"))
    try:
        container = export_container(_system(1.0, backend), folder / "loop.fmu", algorithm="gauss-seidel")
    except Exception as exc:  # shown as n/a with the reason
        print(f"(e) on {backend} FMUs not available: {type(exc).__name__}: {str(exc)[:200]}")
        return None
    unzipped = _extract(container)

    def run(stop: float) -> float:
        marks = []

        def step_finished(t, recorder) -> bool:  # FMPy calls it after each step: a clock
            marks.append(CLOCK())
            return True
        fmpy.simulate_fmu(unzipped, stop_time=stop, step_size=STEP, output_interval=STEP,
                          step_finished=step_finished)
        return (marks[-1] - marks[0]) / (len(marks) - 1) * 1e6
    return run


def difference(function: Callable[[float], None]) -> Runner:
    """A runner of ``function`` whose cost per step (us) is the difference of a long and a short
    run (setup cancels; for a master without a clock inside its loop)."""
    def run(stop: float) -> float:
        short = stop / 10.0
        start = CLOCK()
        function(short)
        middle = CLOCK()
        function(stop)
        end = CLOCK()
        return ((end - middle) - (middle - start)) / ((stop - short) / STEP) * 1e6
    return run


FLOOR = "(a) blocks in Python, no FMI (floor)"
ORCH = "(b) ftc-fmu orchestrator"
PYLOOP = "(b\") (b) with its Python loop (no compiler)"
TIMED = "(b2) (b) + results.csv, rows out <= 0.2 s"
BLOCKS = "(b3) (b) + results.csv, 4096-row blocks"
FMPY = "(c) hand-written FMPy loop"
LIBCOSIM = "(d) libcosim (libcosimpy)"
CONTAINER = "(e) container FMU + simulate_fmu"


def runners() -> Dict[Tuple[str, str], Optional[Runner]]:
    """Every variant, by (row label, backend); ``None``: not available here. The floor has no
    backend (it is listed under ``python``)."""
    table: Dict[Tuple[str, str], Optional[Runner]] = {(FLOOR, "python"): difference(floor)}
    for backend in BACKENDS:
        table[(ORCH, backend)] = orchestrator(backend)
        table[(PYLOOP, backend)] = orchestrator(backend, python_loop=True)
        table[("(b') orchestrator recording every output", backend)] = orchestrator(backend, record_all=True)
        table[(TIMED, backend)] = streaming(backend, 0.2)
        table[(BLOCKS, backend)] = streaming(backend, float("inf"))
        table[(FMPY, backend)] = fmpy_loop(backend)
        table[(LIBCOSIM, backend)] = libcosim_runner(backend)
        table[(CONTAINER, backend)] = container_runner(backend)
    return table


def _median_ratio(costs: Dict[Tuple[str, str], List[float]], top: Tuple[str, str],
                  bottom: Tuple[str, str]) -> Optional[float]:
    """Median over rounds of costs[top] / costs[bottom] (the two timed in the same round)."""
    if not costs.get(top) or not costs.get(bottom):
        return None
    return statistics.median(a / b for a, b in zip(costs[top], costs[bottom]))


# --------------------------------------------------------------------------- breakdown
def _loop_function(name: str, body: List[str], bindings: Dict, h: float):
    from orchestrator.sim.master import Master

    lines = ["    for k in range(k0, k1):", "        t = _t0 + k * _h"] + ["        " + line for line in body]
    return Master._generate(name, ["k0", "k1"], lines, {**bindings, "_t0": 0.0, "_h": h})


NULL = "FMI calls with nothing to do"


def breakdown_parts(backend: str, steps: int) -> Tuple[Dict[str, Callable[[], float]], int, Callable[[], None]]:
    """Timers (us per step) of the parts of the orchestrator's step on ``backend``, each running
    the orchestrator's own code (or a part of it) for ``steps`` steps on freshly initialized
    components: the whole run; the compiled loop (stepper.c) with all its calls, with the gets
    and sets only, the doSteps only, with as many calls that have nothing to do (fmi2GetReal of
    0 values), with no call; and the same parts of the generated Python loop (without its finite
    test and row). Returns the timers, the count of FMI calls per step, and a closer."""
    import ctypes

    from orchestrator.sim import stepper
    from orchestrator.fmu.status import status_function
    from orchestrator.sim.master import Master
    from orchestrator.sim.recorder import Recorder

    system = _system(steps * STEP, backend)
    system.validate()
    master = Master(system)
    rates = {name: spec.rate for name, spec in system.components.items()}
    master._failures, master._state = [], [0, 0, 0.0]
    bindings = {"_fail": master._fail}
    exchange_ops, advance_ops = [], []
    exchange = master._exchange_lines(rates, bindings, exchange_ops)
    advance = master._advance_lines(rates, h=STEP, bindings=bindings, ops=advance_ops)
    calls = len(exchange_ops) + len(advance_ops)
    first = next(iter(master.components.values()))
    null_values = (ctypes.c_double * 1)()
    bindings.update({"_null": status_function(first.raw_get_real), "_nh": ctypes.c_void_p(first.handle),
                     "_nvr": (ctypes.c_uint * 1)(0), "_n0": ctypes.c_size_t(0), "_np": null_values})
    null_op = {"index": 0, "function": first.raw_get_real, "instance": first.handle, "vr": bindings["_nvr"],
               "count": 0, "values": null_values, "gather": None, "source": null_values, "is_real": True,
               "rate": 1}
    recorder = Recorder(master.real_names + master.int_names, (master.real_values, master.int_values),
                        list(range(len(master.real_names) + len(master.int_names))))
    times, blocks = recorder.pending_arrays()
    compiled = stepper.load()

    def c_loop(exchange_part, advance_part):
        steps_function = master._compiled_steps(compiled, exchange_part, advance_part, STEP, 0.0, times, blocks,
                                                1, True)

        def run(k0: int, k1: int) -> None:
            for start in range(k0, k1, 4096):  # rows overwrite the pending block: timing only
                steps_function(start, min(k1, start + 4096), 0)
        return run

    functions: Dict[str, Callable[[int, int], None]] = {}
    if compiled is not None:
        functions.update({
            "C: the compiled steps (all calls, test, row)": c_loop(exchange_ops, advance_ops),
            "C: gets and sets only": c_loop(exchange_ops, []),
            "C: doSteps only": c_loop([], advance_ops),
            f"C: {calls} {NULL}": c_loop([null_op] * calls, []),
            "C: no call (loop, finite test, row)": c_loop([], []),
        })
    functions.update({
        "Python: exchange + doSteps": _loop_function("both", exchange + advance, bindings, STEP),
        "Python: gets and sets only": _loop_function("exchange", exchange, bindings, STEP),
        "Python: doSteps only": _loop_function("advance", advance, bindings, STEP),
        f"Python: {calls} {NULL}": _loop_function("null", ["s = _null(_nh, _nvr, _n0, _np)"] * calls, bindings,
                                                 STEP),
        "Python: no call (for k, t = t0 + k h)": _loop_function("bare", ["pass"], bindings, STEP),
    })

    def timer(function) -> Callable[[], float]:
        def run() -> float:
            master.initialize()  # fresh (reset) components at t = 0
            start = CLOCK()
            function(0, steps)
            return (CLOCK() - start) / steps * 1e6
        return run

    def whole() -> float:
        clock = SteadyClock()
        master.run(progress=clock)
        return clock.per_step()

    parts = {"(b) the whole run (Master.run, steady state)": whole}
    parts.update({label: timer(function) for label, function in functions.items()})
    return parts, calls, master.close


def print_breakdown(args) -> None:
    steps = int(round(args.stop / STEP))
    timers, closers, calls = {}, [], 0
    for backend in BACKENDS:
        timers[backend], calls, close = breakdown_parts(backend, steps)
        closers.append(close)
    labels = list(timers["python"])
    timings: Dict[Tuple[str, str], List[float]] = {(label, b): [] for label in labels for b in BACKENDS}
    try:
        for backend in BACKENDS:
            for label in labels:
                timers[backend][label]()  # warm up
        for _ in range(args.repeats):
            for backend in BACKENDS:
                for label in labels:
                    timings[(label, backend)].append(timers[backend][label]())
    finally:
        for close in closers:
            close()
    m = {key: statistics.median(values) for key, values in timings.items()}
    print(f"\nwhere (b)'s step goes: the orchestrator's own code with parts left out, {steps} steps, median of "
          f"{args.repeats} interleaved rounds (us/step)")
    print(f"{'':52s} {'python FMUs':>12s} {'native FMUs':>12s}")
    for label in labels:
        print(f"  {label:50s} {m[(label, 'python')]:12.2f} {m[(label, 'native')]:12.2f}")

    def row(label, function):
        values = [function(b) for b in BACKENDS]
        print(f"  {label:50s} " + " ".join(f"{v:12.2f}" for v in values))

    whole = "(b) the whole run (Master.run, steady state)"
    print("  so, of (b):")
    if ("C: no call (loop, finite test, row)", "python") in m:
        c_all, c_none = "C: the compiled steps (all calls, test, row)", "C: no call (loop, finite test, row)"
        row("inside the FMUs (C all - C no call)", lambda b: m[(c_all, b)] - m[(c_none, b)])
        row(f"the {calls} calls themselves, from C (null - no call)",
            lambda b: m[(f"C: {calls} {NULL}", b)] - m[(c_none, b)])
        row("C loop, finite test, row into the pending block", lambda b: m[(c_none, b)])
        row("Python per chunk: driver, ctypes, recorder, flush", lambda b: m[(whole, b)] - m[(c_all, b)])
        row("share inside the FMUs (%)", lambda b: 100 * (m[(c_all, b)] - m[(c_none, b)]) / m[(whole, b)])
    bare = "Python: no call (for k, t = t0 + k h)"
    print("  with the Python loop instead (b\"):")
    row(f"the {calls} calls themselves, via ctypes (null - no call)",
        lambda b: m[(f"Python: {calls} {NULL}", b)] - m[(bare, b)])
    row("inside the FMUs (exchange + doSteps - null)",
        lambda b: m[("Python: exchange + doSteps", b)] - m[(f"Python: {calls} {NULL}", b)])


def profile(stop: float, backend: str) -> None:
    """cProfile of the orchestrator's run loop (setup excluded), sorted by own time."""
    import cProfile
    import pstats

    from orchestrator.sim.master import Master

    system = _system(stop, backend)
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
    print(f"(b) on {backend} FMUs under cProfile, {steps:.0f} steps (profiling inflates the times; compare the "
          f"shares; the compiled loop, or the ctypes calls of the Python loop, count as the own time of "
          f"master.py's steps):")
    stats.sort_stats("tottime").print_stats(15)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="rounds (every variant timed once per round)")
    parser.add_argument("--stop", type=float, default=10.0)
    parser.add_argument("--profile", choices=BACKENDS, help="instead: profile (b) on these FMUs with cProfile")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="time by this process's CPU time (default) or by the wall clock")
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    if args.profile:
        profile(args.stop, args.profile)
        return
    for backend in BACKENDS:
        ensure_built([f for f, _ in PARAMETERS.values()], backend=backend)
    table = runners()
    available = {key: runner for key, runner in table.items() if runner is not None}
    for runner in available.values():
        runner(min(args.stop, 1.0))  # warm up: build, extract, import
    costs: Dict[Tuple[str, str], List[float]] = {key: [] for key in available}
    for _ in range(args.repeats):
        for key, runner in available.items():
            costs[key].append(runner(args.stop))
    base = statistics.median(costs[(FLOOR, "python")])
    print(f"loop: ref -> PID -> actuator fault -> mass-spring-damper, {args.stop:g} s at {STEP:g} s, "
          f"median of {args.repeats} interleaved rounds; us per macro step, (x): ratio to the floor (a)")
    print(f"{'runner':42s} {'python FMUs':>18s} {'native FMUs':>18s}")
    labels = list(dict.fromkeys(label for label, _ in table))
    for label in labels:
        cells = []
        for backend in BACKENDS:
            if (label, backend) not in table:
                cells.append(f"{'-':>18s}")
            elif (label, backend) not in available:
                cells.append(f"{'n/a':>18s}")
            else:
                value = statistics.median(costs[(label, backend)])
                cells.append(f"{value:10.1f} ({value / base:5.2f})")
        print(f"{label:42s} " + " ".join(cells))
    print("ratios (median of the per-round ratios):")
    for text, top, bottom in (("(c) hand-written FMPy loop / (b) orchestrator", FMPY, ORCH),
                              ("(c) FMPy loop / (b\") Python loop", FMPY, PYLOOP),
                              ("(d) libcosim / (b) orchestrator", LIBCOSIM, ORCH),
                              ("(b) orchestrator / (a) floor", ORCH, None)):
        cells = []
        for backend in BACKENDS:
            ratio = _median_ratio(costs, (top, backend), (bottom, backend) if bottom else (FLOOR, "python"))
            cells.append(f"{ratio:18.2f}" if ratio is not None else f"{'n/a':>18s}")
        print(f"  {text:40s} " + " ".join(cells))
    cells = [f"{_median_ratio(costs, (ORCH, 'python'), (ORCH, 'native')):18.2f}", f"{'':18s}"]
    print(f"  {'(b) on python / (b) on native FMUs':40s} " + " ".join(cells))
    for backend in BACKENDS:
        paired = [a / b for a, b in zip(costs[(TIMED, backend)], costs[(BLOCKS, backend)])]
        print(f"(b2) / (b3) on {backend} FMUs, the cost of writing rows at least every 0.2 s (median of "
              f"{len(paired)} rounds): {statistics.median(paired):.3f}")
    print_breakdown(args)


if __name__ == "__main__":
    main()
