"""``ftc-fmu compare-backends SCENARIO.toml|FOLDER ... [--stop T]``: do the native FMUs give the Python
FMUs' results? (:mod:`orchestrator.interop.compare_backends`)"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..interop.compare_backends import compare_backends, scenario_files


def _cmd_compare_backends(args: argparse.Namespace) -> int:
    files = scenario_files(args.scenarios)
    if not files:
        print("ftc-fmu compare-backends: error: no scenario files found", file=sys.stderr)
        return 2
    different = 0
    for path in files:
        comparison = compare_backends(path, args.stop)
        print(comparison.line(), flush=True)
        different += not comparison.identical
    print(f"{len(files) - different} of {len(files)} scenarios give the same results.csv with native and Python FMUs")
    return 1 if different else 0


def add_subcommands(sub) -> None:
    """``ftc-fmu compare-backends``."""
    p = sub.add_parser("compare-backends", help="run scenarios with the native and the Python FMUs and compare "
                                                "their results.csv bit for bit")
    p.add_argument("scenarios", nargs="+", type=Path, help="scenario TOML files or folders (searched recursively)")
    p.add_argument("--stop", type=float, default=None, help="stop time (s) instead of each scenario's")
    p.set_defaults(handler=_cmd_compare_backends)
