"""Microseconds per doStep of every shipped FMU at its default settings (find the slowest model).

Each FMU is instantiated through the orchestrator's Component (raw ctypes calls), initialized
with its defaults and stepped with its default communication step, inputs at their start values.
The same block stepped directly in Python is timed alongside: the difference is the FMI cost.

Usage: python benchmarks/model_cost.py [--steps N] [NAME ...]
"""

from __future__ import annotations

import argparse
import time

from ftc_fmu.fmi.build import available_scripts, ensure_built, load_slave_class
from orchestrator.component import Component, FmuDescription


def fmu_cost(name: str, steps: int) -> tuple:
    description = FmuDescription(ensure_built([name])[0])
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


def block_cost(name: str, steps: int, h: float) -> float:
    block = load_slave_class(name).block_class()
    start = time.perf_counter()
    for k in range(steps):
        block.step(k * h, h)
    return (time.perf_counter() - start) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("names", nargs="*")
    args = parser.parse_args()
    names = args.names or list(available_scripts())
    rows = []
    for name in names:
        fmu_us, h = fmu_cost(name, args.steps)
        rows.append((name, h, fmu_us, block_cost(name, args.steps, h)))
    rows.sort(key=lambda r: -r[2])
    print(f"{'FMU':34s} {'step s':>9s} {'doStep us':>10s} {'block us':>10s} {'FMI cost us':>12s}")
    for name, h, fmu_us, block_us in rows:
        print(f"{name:34s} {h:9.2g} {fmu_us:10.1f} {block_us:10.1f} {fmu_us - block_us:12.1f}")


if __name__ == "__main__":
    main()
