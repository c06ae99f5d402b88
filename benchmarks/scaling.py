"""Cost of the orchestrator versus the number of steps and the number of components.

1. Steps: the demo loop (reference -> PID -> mass-spring-damper) for 1e3 ... 1e6 steps (1e5 with
   --quick); the cost must grow linearly: prints the linear fit (setup + cost per step) and the
   largest deviation from it.
2. Components: a chain of 3 ... 30 FMUs (a source feeding a chain of PID controllers, each reading
   the previous one's command), 2,000 steps; prints the fitted cost per component and step.

Usage: python benchmarks/scaling.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from orchestrator import System


def loop(steps: int) -> System:
    system = System(stop=steps * 1e-3, step=1e-3)
    system.add("ref", "signal_source", parameters={"shape": "step", "t_start": 0.1})
    system.add("ctrl", "pid_controller", parameters={"kp": 20.0, "ki": 10.0, "kd": 2.0})
    system.add("plant", "mass_spring_damper", parameters={"x0": 0.0})
    system.connect("ref.y", "ctrl.r")
    system.connect("plant.x", "ctrl.y")
    system.connect("ctrl.u", "plant.f")
    system.record = ["plant.x", "ctrl.u"]
    return system


def chain(count: int, steps: int = 2000) -> System:
    system = System(stop=steps * 1e-3, step=1e-3)
    system.add("c0", "signal_source", parameters={"shape": "sine"})
    for i in range(1, count):
        system.add(f"c{i}", "pid_controller", parameters={"kp": 0.5}, start={"r": 0.0})
        system.connect(f"c{i - 1}." + ("y" if i == 1 else "u"), f"c{i}.y")
    system.record = [f"c{count - 1}.u"]
    return system


def timed(system: System) -> float:
    start = time.perf_counter()
    system.run()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="stop at 1e5 steps")
    args = parser.parse_args()
    timed(loop(100))  # warm up
    counts = [1_000, 10_000, 100_000] + ([] if args.quick else [1_000_000])
    seconds = [timed(loop(n)) for n in counts]
    print(f"{'steps':>10s} {'wall s':>10s} {'us/step':>10s}")
    for n, s in zip(counts, seconds):
        print(f"{n:10d} {s:10.3f} {s / n * 1e6:10.1f}")
    per_step, setup = np.polyfit(counts, seconds, 1)
    deviation = max(abs(s - (setup + per_step * n)) / s for n, s in zip(counts, seconds))
    print(f"linear fit: time = {setup:.3f} s + {per_step * 1e6:.2f} us x steps; largest relative deviation "
          f"from the fit {deviation:.1%}")

    sizes = [3, 6, 12, 20, 30]
    chain_seconds = [timed(chain(n)) for n in sizes]
    print(f"\n{'components':>10s} {'wall s':>10s} {'us/step/comp':>13s}")
    for n, s in zip(sizes, chain_seconds):
        print(f"{n:10d} {s:10.3f} {s / 2000 / n * 1e6:13.1f}")
    per_component, fixed = np.polyfit(sizes, chain_seconds, 1)
    deviation = max(abs(s - (fixed + per_component * n)) / s for n, s in zip(sizes, chain_seconds))
    print(f"linear fit: {per_component / 2000 * 1e6:.2f} us per component per step (+ {fixed:.3f} s); "
          f"largest relative deviation from the fit {deviation:.1%}")


if __name__ == "__main__":
    main()
