"""Memory and temporary folders over many load/run/free cycles of our FMUs in one process.

Each cycle builds a System of a signal source driving the mass-spring-damper plus an actuator
fault, runs it for 50 steps and frees every instance. Prints the resident memory, the number of
temporary folders and the length of sys.path every 100 cycles, and the growth per cycle.

Usage: python benchmarks/resource_hygiene.py [--cycles 1000]
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import tempfile
from pathlib import Path

from orchestrator import System
from orchestrator.fmu.archives import remove_extracted


def rss_megabytes() -> float:
    with open("/proc/self/statm") as stream:
        return int(stream.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def temp_folders() -> int:
    return sum(1 for p in Path(tempfile.gettempdir()).iterdir() if p.name.startswith("tmp"))


def cycle() -> None:
    system = System(stop=0.05, step=1e-3)
    system.add("ref", "signal_source", parameters={"shape": "sine"})
    system.add("act", "actuator_fault_1", parameters={"effect_1": "noise", "noise_std_1": 0.1})
    system.add("plant", "mass_spring_damper")
    system.connect("ref.y", "plant.f", through="act")
    system.run()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=1000)
    args = parser.parse_args()
    tempfile.tempdir = tempfile.mkdtemp(prefix="hygiene_")  # count only this process's folders
    for _ in range(20):
        cycle()
    gc.collect()
    start_rss, start_folders, start_path = rss_megabytes(), temp_folders(), len(sys.path)
    print(f"{'cycles':>7s} {'RSS MB':>8s} {'tmp folders':>12s} {'sys.path':>9s}")
    print(f"{0:7d} {start_rss:8.1f} {start_folders:12d} {start_path:9d}")
    for k in range(1, args.cycles + 1):
        cycle()
        if k % 100 == 0:
            gc.collect()
            print(f"{k:7d} {rss_megabytes():8.1f} {temp_folders():12d} {len(sys.path):9d}")
    growth = rss_megabytes() - start_rss
    print(f"RSS growth {growth:.1f} MB over {args.cycles} cycles ({growth / args.cycles * 1e3:.1f} kB per cycle); "
          f"temporary folders {temp_folders() - start_folders:+d}; sys.path {len(sys.path) - start_path:+d}")
    remove_extracted()
    print(f"after removing the extracted FMUs: temporary folders {temp_folders() - start_folders:+d} "
          f"(relative to the start, which already held this process's extractions)")


if __name__ == "__main__":
    main()
