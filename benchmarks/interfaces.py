"""Microseconds per macro step of the demo loop by interface, through the compiled and the Python loop.

One loop -- reference -> PID controller -> actuator fault (LOE 0.8) -> mass-spring-damper, 10 s at
1 ms, our native FMUs (the loop of ``benchmarks/overhead.py``) -- run by our orchestrator with:

  FMI 2.0 CS        every component an FMI 2.0 co-simulation FMU (the baseline)
  FMI 3.0 CS        every component an FMI 3.0 co-simulation FMU
  ME + RK4          the plant as our FMI 2.0 Model Exchange FMU, RK4 with 10 sub-steps (the
                    arithmetic the CS plant does inside its doStep: 40 derivative evaluations)
  ME + CVode        the plant as that ME FMU under CVode (tolerance 1e-6, the default)

each through the master's compiled step loop (``orchestrator/sim/stepper.c``) and through its
generated Python loop (``FTC_FMU_STEPPER=python``, what runs where no C compiler is), side by side.
Every variant is timed once per round, the rounds interleaved (a change of the machine's load hits
all alike); the table gives the median over rounds, the ratios are medians of the per-round ratios.
A run is timed from its first progress call (after step 0) to its last (after the recorder's
close): setup and teardown of the FMUs are left out. Every pair of loops writes the same rows
(``tests/test_stepper_interfaces.py``, ``tests/step_loops.py``); the script checks it once too.

Targets (issue 28): FMI 3.0 CS within 1.2x of FMI 2.0 CS; ME + RK4 within 2x of FMI 2.0 CS;
ME + CVode through the compiled loop at least 3x faster than through the Python loop.

Usage: python benchmarks/interfaces.py [--repeats N] [--stop T] [--clock cpu|wall]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Callable, Dict, List, Tuple

import numpy as np

from orchestrator import System
from orchestrator.sim import stepper

STEP = 1e-3
CLOCK = time.process_time
PARAMETERS = {
    "ref": ("signal_source", {"shape": "step", "amplitude": 1.0, "t_start": 1.0}),
    "ctrl": ("pid_controller", {"kp": 20.0, "ki": 10.0, "kd": 2.0, "tf": 0.01}),
    "fault": ("actuator_fault_1", {"effect_1": "loe", "activation_1": "window", "t_on_1": 2.0, "rho_offset_1": 0.8}),
    "plant": ("mass_spring_damper", {"x0": 0.0}),
}
LINKS = [("ref.y", "ctrl.r"), ("plant.x", "ctrl.y"), ("ctrl.u", "fault.u_1"), ("fault.y_1", "plant.f")]
#: interface -> the keys of each component (``System.add``), by component
INTERFACES: Dict[str, Callable[[str], dict]] = {
    "FMI 2.0 CS": lambda name: {},
    "FMI 3.0 CS": lambda name: {"fmi": 3},
    "ME + RK4 (10 sub-steps)": lambda name: ({"interface": "model-exchange", "solver": "rk4", "substeps": 10}
                                             if name == "plant" else {}),
    "ME + CVode": lambda name: {"interface": "model-exchange", "solver": "cvode"} if name == "plant" else {},
}
LOOPS = ("compiled", "python")


def demo(interface: str, stop: float) -> System:
    system = System(stop=stop, step=STEP, backend="native")
    for name, (fmu, parameters) in PARAMETERS.items():
        system.add(name, fmu, parameters=parameters, **INTERFACES[interface](name))
    for source, target in LINKS:
        system.connect(source, target)
    system.record = [source for source, _ in LINKS]
    return system


class SteadyClock:
    """The ``progress`` callback as a clock: from its first call to its last, per step (us)."""

    def __init__(self) -> None:
        self.marks: List[Tuple[int, float]] = []

    def __call__(self, k: int, n: int) -> None:
        self.marks.append((k, CLOCK()))

    def per_step(self) -> float:
        (k0, t0), (k1, t1) = self.marks[0], self.marks[-1]
        return (t1 - t0) / (k1 - k0) * 1e6


def run(interface: str, loop: str, stop: float, stream_csv=None) -> Tuple[float, str]:
    """(us per macro step, the loop that ran) of ``interface``'s demo through ``loop``."""
    saved = os.environ.pop("FTC_FMU_STEPPER", None)
    if loop == "python":
        os.environ["FTC_FMU_STEPPER"] = "python"
    try:
        clock = SteadyClock()
        result = demo(interface, stop).run(progress=clock, stream_csv=stream_csv)
    finally:
        os.environ.pop("FTC_FMU_STEPPER", None)
        if saved is not None:
            os.environ["FTC_FMU_STEPPER"] = saved
    return clock.per_step(), result.info["step_loop"]


def check_same_rows(stop: float) -> None:
    """Each interface's results.csv through both loops: byte for byte (else the comparison is void)."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        for interface in INTERFACES:
            rows = {}
            for loop in LOOPS:
                path = Path(folder) / f"{loop}.csv"
                _, ran = run(interface, loop, stop, stream_csv=path)
                if ran != loop:
                    raise SystemExit(f"{interface}: asked for the {loop} loop, the {ran} loop ran")
                rows[loop] = path.read_bytes()
            if rows["compiled"] != rows["python"]:
                raise SystemExit(f"{interface}: the compiled and the Python loop wrote different rows")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="rounds (every variant timed once per round)")
    parser.add_argument("--stop", type=float, default=10.0)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="time by this process's CPU time (default) or by the wall clock")
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    if stepper.load() is None:
        raise SystemExit("no C compiler here: the compiled loop cannot be measured")
    check_same_rows(min(args.stop, 1.0))  # also the warm-up: builds, extracts, imports
    costs: Dict[Tuple[str, str], List[float]] = {(i, loop): [] for i in INTERFACES for loop in LOOPS}
    for _ in range(args.repeats):
        for key in costs:
            costs[key].append(run(*key, args.stop)[0])
    median = {key: statistics.median(values) for key, values in costs.items()}

    def ratio(top: Tuple[str, str], bottom: Tuple[str, str]) -> float:
        return float(np.median(np.array(costs[top]) / np.array(costs[bottom])))

    base = ("FMI 2.0 CS", "compiled")
    print(f"demo loop (ref -> PID -> actuator fault -> mass-spring-damper, native FMUs), {args.stop:g} s at "
          f"{STEP:g} s, median of {args.repeats} interleaved rounds ({args.clock} clock); us per macro step")
    print(f"{'interface':26s} {'compiled loop':>14s} {'Python loop':>12s} {'Python/compiled':>16s} "
          f"{'compiled / FMI 2.0 CS compiled':>31s}")
    for interface in INTERFACES:
        c, p = (interface, "compiled"), (interface, "python")
        print(f"{interface:26s} {median[c]:14.2f} {median[p]:12.2f} {ratio(p, c):15.2f}x {ratio(c, base):30.2f}x")
    print("targets (issue 28):")
    checks = [("FMI 3.0 CS / FMI 2.0 CS, compiled loop (<= 1.2)", ratio(("FMI 3.0 CS", "compiled"), base), 1.2, "<="),
              ("ME + RK4 / FMI 2.0 CS, compiled loop (<= 2)", ratio(("ME + RK4 (10 sub-steps)", "compiled"), base),
               2.0, "<="),
              ("ME + CVode, Python loop / compiled loop (>= 3)",
               ratio(("ME + CVode", "python"), ("ME + CVode", "compiled")), 3.0, ">=")]
    for label, value, target, sense in checks:
        met = value <= target if sense == "<=" else value >= target
        print(f"  {label:52s} {value:6.2f}x  {'met' if met else 'NOT met'}")


if __name__ == "__main__":
    main()
